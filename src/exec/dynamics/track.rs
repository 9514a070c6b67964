//! `TrackModes` stage (Model 3's modal track): the Track stage's FEM track (calibrated,
//! stand-in or uniform seats, in its own coordinates) embedded at the scenario's
//! `track_position` in a uniform track of the declared seat template that covers every run
//! reading this stage, then condensed once to one master per seat and reduced to the
//! declared number of modes with the declared modal damping (`dvti_dyn::ModalTrack`, residual
//! flexibility on, so statics stay exact whatever the number of modes).
//!
//! The stage reads the frames of the runs it serves (the study runs on this track and these
//! modal settings, or one scenario's run): they may differ in speed, geometry and length, so
//! the track covers the union of their ranges. Runs that place the region at different
//! positions get one modal track per position. Its hash depends on the frames' values, not
//! on who runs on it, so scenarios with the same track and frame share one condensation.

use super::frame::FrameOutput;
use crate::diag::Diagnostic;
use crate::exec::estimate::{self, Env, Estimate};
use crate::exec::stiffness::{fem_rail, seat_template, TrackOutput, DEFAULT_OVERHANG};
use crate::exec::{fields, need, Exec, ExecError, StageCtx};
use crate::ir;
use crate::plan::{Handle, Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_dyn::{
    embed_region, ModalTrack, ModalTrackParams, ModalTrackStats, TrackLayout, TrackModel,
};
use serde::Serialize;
use std::sync::Arc;

/// Mode shapes drawn in the report.
const SHAPES_SHOWN: usize = 4;

/// One condensed modal track.
#[derive(Debug, Clone, Serialize)]
pub struct BuiltTrack {
    /// The IR track's name.
    pub track: String,
    /// Run coordinate of the region's x = 0, m.
    pub track_position: f64,
    /// Rail covered (first and last seat), m, run coordinates.
    pub range: (f64, f64),
    /// The region's first and last seat, m, run coordinates.
    pub region: (f64, f64),
    /// Seats of the long track.
    pub seats: usize,
    /// Seat spacing outside the region, m.
    pub spacing: f64,
    /// Modal settings used.
    pub params: ModalTrackParams,
    /// Condensation counters.
    pub stats: ModalTrackStats,
    /// Frequencies of the kept modes, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Critical speed of the softest seat as a Winkler beam, m/s.
    pub critical_speed: Option<f64>,
    /// Position of that seat, m (run coordinates).
    pub critical_seat_x: Option<f64>,
    /// The modal track, shared by every run (not serialised).
    #[serde(skip)]
    pub model: Arc<TrackModel>,
    /// First mode shapes at the seats, each scaled to max |1| (not serialised).
    #[serde(skip)]
    pub shapes: Vec<Vec<f64>>,
    /// Seat positions, m (not serialised).
    #[serde(skip)]
    pub seat_x: Vec<f64>,
}

/// The seat spacing of the uniform track outside the region, m.
pub fn spacing_of(t: &ir::Track) -> f64 {
    match &t.spacing {
        ir::Spacing::Uniform(a) => *a,
        ir::Spacing::Bays(b) if !b.is_empty() => b.iter().sum::<f64>() / b.len() as f64,
        ir::Spacing::Bays(_) => f64::NAN,
    }
}

/// The modal tracks of a TrackModes stage, one per track position of the runs it serves.
#[derive(Debug, Clone, Default)]
pub struct ModalTracks {
    /// In the order the positions first appear.
    pub tracks: Vec<Arc<BuiltTrack>>,
}

impl ModalTracks {
    /// The track built for the region placed at `track_position`.
    pub fn at(&self, track_position: f64) -> Option<&Arc<BuiltTrack>> {
        self.tracks
            .iter()
            .find(|b| b.track_position.to_bits() == track_position.to_bits())
    }
}

/// The `TrackModes` stage.
pub struct TrackModesStage {
    /// The IR track (layout outside the region, messages).
    pub track_ir: ir::Track,
    /// The Track stage.
    pub track: Handle<TrackOutput>,
    /// The frames of the runs it serves, each with its track position.
    pub frames: Vec<(f64, Handle<FrameOutput>)>,
    /// Modes kept.
    pub modes: usize,
    /// Modal damping ratio.
    pub damping: f64,
    /// The first scenario served (label, messages at its fields, estimate).
    pub first: Arc<ir::Scenario>,
}

impl Stage<Exec> for TrackModesStage {
    type Output = ModalTracks;

    fn tag(&self) -> &'static str {
        "track-modes"
    }

    fn label(&self) -> String {
        format!("modes {} ({} modes)", self.first.name, self.modes)
    }

    fn span(&self) -> Span {
        self.first.span
    }

    fn inputs(&self) -> Vec<StageId> {
        let mut v = vec![self.track.id()];
        v.extend(self.frames.iter().map(|(_, f)| f.id()));
        v
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.track_ir);
        h.value(&(self.modes, self.damping));
        let positions: Vec<f64> = self.frames.iter().map(|(tp, _)| *tp).collect();
        h.value(&positions);
    }

    fn run(&self, inputs: &Outputs<'_>, ctx: &mut StageCtx) -> Result<ModalTracks, ExecError> {
        let t = &self.track_ir;
        let res = need(inputs, self.track, t.span)?;
        if res.track.seat_x.is_empty() {
            return Err(ExecError::at(
                t.span,
                "empty_track",
                format!("track `{}` has no seats", t.name),
                "declare `seats` or a stiffness source",
            ));
        }
        // Group the runs by where they place the region; each group's track covers all its runs.
        let mut groups: Vec<(f64, (f64, f64))> = Vec::new();
        for (tp, fh) in &self.frames {
            let f = need(inputs, *fh, self.first.span)?.frame;
            match groups.iter_mut().find(|g| g.0.to_bits() == tp.to_bits()) {
                Some(g) => g.1 = (g.1 .0.min(f.track_range.0), g.1 .1.max(f.track_range.1)),
                None => groups.push((*tp, f.track_range)),
            }
        }
        let params = ModalTrackParams {
            n_modes: Some(self.modes),
            damping_ratio: self.damping,
            ..ModalTrackParams::default()
        };
        ctx.settings(format!("track_modes.{}", t.name), &params);
        let mut out = ModalTracks::default();
        for (tp, range) in groups {
            let built = build(
                t,
                Some(&self.first),
                res,
                tp,
                range,
                params,
                self.first.span,
            )?;
            out.tracks.push(Arc::new(built));
        }
        Ok(out)
    }

    fn estimate(&self, env: &Env) -> Estimate {
        estimate::track_modes(
            &self.label(),
            &self.first,
            &self.track_ir,
            estimate::benkelman_rows(&self.track_ir, env),
        )
    }
}

/// Embeds the track's region at `tp` in a uniform track over `range` and condenses it.
fn build(
    t: &ir::Track,
    sc: Option<&ir::Scenario>,
    res: &TrackOutput,
    tp: f64,
    range: (f64, f64),
    params: ModalTrackParams,
    span: Span,
) -> Result<BuiltTrack, ExecError> {
    let what = format!("modal track of `{}`", t.name);
    let spacing = spacing_of(t);
    let layout = TrackLayout {
        region: Some(res.track.clone()),
        region_offset: tp,
        rail: fem_rail(&t.rail),
        uniform_support: seat_template(t),
        spacing,
        overhang: t.overhang.unwrap_or(DEFAULT_OVERHANG),
    };
    let long = embed_region(&layout, range.0, range.1)
        .map_err(|e| fields::modal_error(sc, t, e, t.span, &what))?;
    let (modal, stats) = ModalTrack::build(&long, &res.mesh, &params)
        .map_err(|e| fields::modal_error(sc, t, e, span, &what))?;
    crate::exec::check_finite(
        &modal.frequencies_hz,
        "track modes",
        "the frequencies",
        span,
    )?;
    let report = modal.report(SHAPES_SHOWN);
    let (first, last) = (
        res.track.seat_x.first().copied().unwrap_or(0.0),
        res.track.seat_x.last().copied().unwrap_or(0.0),
    );
    Ok(BuiltTrack {
        track: t.name.clone(),
        track_position: tp,
        range: (
            long.seat_x.first().copied().unwrap_or(range.0),
            long.seat_x.last().copied().unwrap_or(range.1),
        ),
        region: (tp + first, tp + last),
        seats: long.seat_x.len(),
        spacing,
        params,
        stats,
        frequencies_hz: modal.frequencies_hz.clone(),
        critical_speed: modal.critical_speed.map(|c| c.speed),
        critical_seat_x: modal
            .critical_speed
            .and_then(|c| long.seat_x.get(c.seat).copied()),
        shapes: report.shapes,
        seat_x: report.seat_x,
        model: Arc::new(TrackModel::Modal(modal)),
    })
}

/// The warning for a scenario that asks for more track modes than its modal track has.
pub(crate) fn fewer_modes(sc: &ir::Scenario, asked: usize, b: &BuiltTrack) -> Diagnostic {
    let kept = b.stats.n_modes;
    Diagnostic::warning(
        "clamped",
        format!(
            "scenario `{}` asks for {asked} track modes, but the modal track of `{}` has only \
             {kept} ({} seats over {:.1} … {:.1} m, one mode per seat); {kept} are used",
            sc.name, b.track, b.seats, b.range.0, b.range.1
        ),
    )
    .with_label(sc.span_of("track_modes"), format!("{kept} modes are used"))
    .with_help(format!(
        "write `track_modes = {kept}` (or fewer) so the scenario says what is computed"
    ))
}
