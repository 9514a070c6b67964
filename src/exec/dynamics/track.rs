//! `TrackModes` stage (the dynamic track of Models 3 and 4): the Track stage's FEM track
//! (calibrated, stand-in or uniform seats, in its own coordinates) embedded at the scenario's
//! `track_position` in a uniform track of the declared seat template that covers every run
//! reading this stage. With `track_solver = modal` (default) it is condensed once to the
//! declared masters (`track_condensation`: one per seat by default) and reduced to the modes
//! the scenario asks for (by count, by frequency, or both), damped by the modal ratio or the
//! projected dampers (`dvti_dyn::ModalTrack`, residual flexibility on, so statics stay exact
//! whatever the number of modes). With `track_solver = direct` the assembled FEM track is
//! integrated as it is, dampers included (`dvti_dyn::FemTrack`).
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
    embed_region, Condensation, DynError, FemDamping, FemTrack, FemTrackParams, ModalTrack,
    ModalTrackParams, ModalTrackStats, TrackLayout, TrackModel,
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
    /// The settings it was built with.
    pub settings: TrackSettings,
    /// Damping ratio of the kept modes, lowest and highest (modal solver).
    pub mode_damping_range: Option<(f64, f64)>,
    /// With the dampers projected on the modes: the relative size of the dropped
    /// off-diagonal damping (‖offdiag Φᵀ·C·Φ‖_F / ‖Φᵀ·C·Φ‖_F).
    pub damping_projection_error: Option<f64>,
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

/// The track-dynamics settings of a run: what a TrackModes stage builds, and what runs that
/// share one must agree on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct TrackSettings {
    /// Modal or direct.
    pub solver: ir::TrackSolver,
    /// Modes kept by count; `None` when `track_modes_up_to` is written without `track_modes`
    /// (the frequency decides alone).
    pub modes: Option<usize>,
    /// Modes kept up to this frequency, Hz.
    pub up_to_hz: Option<f64>,
    /// Masters of the modal track.
    pub condensation: ir::TrackCondensation,
    /// Where the damping comes from.
    pub damping: ir::TrackDamping,
    /// The modal damping ratio (used with `damping = modal`).
    pub modal_damping: f64,
}

impl TrackSettings {
    /// The settings scenario `sc` asks for.
    pub fn of(sc: &ir::Scenario) -> TrackSettings {
        let count_written = sc.field_spans.get("track_modes").is_some();
        TrackSettings {
            solver: sc.track_solver,
            modes: (count_written || sc.track_modes_up_to.is_none()).then_some(sc.track_modes),
            up_to_hz: sc.track_modes_up_to,
            condensation: sc.track_condensation,
            damping: sc.damping_used(),
            modal_damping: sc.modal_damping,
        }
    }

    /// The modal track's parameters.
    pub fn modal_params(&self) -> ModalTrackParams {
        ModalTrackParams {
            n_modes: self.modes,
            max_frequency_hz: self.up_to_hz,
            damping_ratio: self.modal_damping,
            damping_from_dampers: self.damping == ir::TrackDamping::Dampers,
            condensation: match self.condensation {
                ir::TrackCondensation::Seats => Condensation::Seats,
                ir::TrackCondensation::SeatsAndSleepers => Condensation::SeatsAndSleepers,
                ir::TrackCondensation::None => Condensation::None,
            },
            ..ModalTrackParams::default()
        }
    }

    /// A short description for stage labels.
    fn label(&self) -> String {
        use crate::ir::schema::Symbolic;
        match (self.solver, self.modes, self.up_to_hz) {
            (ir::TrackSolver::Direct, ..) => "direct FEM".into(),
            (_, Some(n), None) => format!("{n} modes"),
            (_, None, Some(f)) => format!("modes up to {f} Hz"),
            (_, Some(n), Some(f)) => format!("{n} modes up to {f} Hz"),
            (_, None, None) => format!("all modes, {}", self.condensation.symbol()),
        }
    }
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
    /// How the track is built.
    pub settings: TrackSettings,
    /// The first scenario served (label, messages at its fields, estimate).
    pub first: Arc<ir::Scenario>,
}

impl Stage<Exec> for TrackModesStage {
    type Output = ModalTracks;

    fn tag(&self) -> &'static str {
        "track-modes"
    }

    fn label(&self) -> String {
        format!("modes {} ({})", self.first.name, self.settings.label())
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
        h.value(&self.settings);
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
        let settings = self.settings;
        ctx.settings(format!("track_modes.{}", t.name), &settings);
        let mut out = ModalTracks::default();
        for (tp, range) in groups {
            let built = build(
                t,
                Some(&self.first),
                res,
                tp,
                range,
                settings,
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

/// Embeds the track's region at `tp` in a uniform track over `range` and builds its
/// dynamic model as `settings` ask.
pub(crate) fn build(
    t: &ir::Track,
    sc: Option<&ir::Scenario>,
    res: &TrackOutput,
    tp: f64,
    range: (f64, f64),
    settings: TrackSettings,
    span: Span,
) -> Result<BuiltTrack, ExecError> {
    let what = format!("dynamic track of `{}`", t.name);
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
    let (first, last) = (
        res.track.seat_x.first().copied().unwrap_or(0.0),
        res.track.seat_x.last().copied().unwrap_or(0.0),
    );
    let mut built = BuiltTrack {
        track: t.name.clone(),
        track_position: tp,
        range: (
            long.seat_x.first().copied().unwrap_or(range.0),
            long.seat_x.last().copied().unwrap_or(range.1),
        ),
        region: (tp + first, tp + last),
        seats: long.seat_x.len(),
        spacing,
        settings,
        mode_damping_range: None,
        damping_projection_error: None,
        stats: ModalTrackStats::default(),
        frequencies_hz: Vec::new(),
        critical_speed: None,
        critical_seat_x: None,
        shapes: Vec::new(),
        seat_x: long.seat_x.clone(),
        model: Arc::new(TrackModel::Rigid),
    };
    let err = |e: DynError| fields::modal_error(sc, t, e, span, &what);
    let critical = match settings.solver {
        ir::TrackSolver::Direct => {
            let assembled =
                dvti_fem::assemble(&long, &res.mesh).map_err(|e| err(DynError::from(e)))?;
            built.stats.n_dofs = assembled.dofs.n_dofs;
            let fem = FemTrack::new(
                assembled,
                FemTrackParams {
                    damping: FemDamping::Layers,
                    ..FemTrackParams::default()
                },
            )
            .map_err(err)?;
            let cs = dvti_dyn::CriticalSpeed::from_assembled(&fem.assembled).ok();
            built.model = Arc::new(TrackModel::Fem(fem));
            cs
        }
        ir::TrackSolver::Modal => {
            let (modal, stats) =
                ModalTrack::build(&long, &res.mesh, &settings.modal_params()).map_err(err)?;
            crate::exec::check_finite(
                &modal.frequencies_hz,
                "track modes",
                "the frequencies",
                span,
            )?;
            crate::exec::check_finite(&modal.mode_damping, "track modes", "the damping", span)?;
            let report = modal.report(SHAPES_SHOWN);
            built.stats = stats;
            built.frequencies_hz = modal.frequencies_hz.clone();
            built.mode_damping_range =
                modal
                    .mode_damping
                    .iter()
                    .fold(None, |r: Option<(f64, f64)>, z| {
                        Some(r.map_or((*z, *z), |(lo, hi)| (lo.min(*z), hi.max(*z))))
                    });
            built.damping_projection_error = modal.damping_projection_error;
            built.shapes = report.shapes;
            built.seat_x = report.seat_x;
            let cs = modal.critical_speed;
            built.model = Arc::new(TrackModel::Modal(modal));
            cs
        }
    };
    built.critical_speed = critical.map(|c| c.speed);
    built.critical_seat_x = critical.and_then(|c| long.seat_x.get(c.seat).copied());
    Ok(built)
}

/// The warning for a scenario whose declared mode count exceeds what its modal track has,
/// if it does.
pub(crate) fn fewer_modes(sc: &ir::Scenario, b: &BuiltTrack) -> Option<Diagnostic> {
    let asked = b.settings.modes?;
    (b.settings.solver == ir::TrackSolver::Modal
        && b.stats.n_modes < asked
        && b.settings.up_to_hz.is_none())
    .then(|| fewer_modes_warning(sc, asked, b))
}

/// The warning for a scenario that asks for more track modes than its modal track has.
fn fewer_modes_warning(sc: &ir::Scenario, asked: usize, b: &BuiltTrack) -> Diagnostic {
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
