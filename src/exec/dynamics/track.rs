//! `TrackModes` stage (Model 3's modal track): the Track stage's FEM track (calibrated,
//! stand-in or uniform seats, in its own coordinates) embedded at the scenario's
//! `track_position` in a uniform track of the declared seat template that covers every run
//! reading this stage, then condensed once to one master per seat and reduced to the
//! declared number of modes with the declared modal damping (`dvti_dyn::ModalTrack`, residual
//! flexibility on, so statics stay exact whatever the number of modes).
//!
//! Runs with the same track and modal settings share this stage (same hash); they may differ
//! in speed, geometry and length, so the track covers the union of their ranges. Runs that
//! place the region at different positions get one modal track per position.

use super::frame::{run_frame, RunFrame};
use super::vehicle::convert;
use super::{consumers, file_id, reports_of, wants, DynOutput};
use crate::diag::Diagnostic;
use crate::exec::runner::StageOutput;
use crate::exec::stiffness::{fem_rail, seat_template, StiffnessResult, DEFAULT_OVERHANG};
use crate::exec::{fields, ExecError, StageCtx};
use crate::ir;
use crate::plan::{Plan, StageKind};
use crate::report::plot::{line_plot, Axis, LinePlot, Series};
use crate::report::{Cell, Figure, Section, Table};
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
    /// Scenarios that run on this track.
    pub users: Vec<String>,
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

/// The geometry extent (first, last sample) of a simulation stage's geometry input.
pub(crate) fn profile_of<'a>(
    plan: &Plan,
    sim: usize,
    outputs: &'a [StageOutput],
) -> Option<&'a dvti_signal::Profile> {
    plan.stages[sim]
        .inputs
        .iter()
        .find_map(|&j| match (&plan.stages[j].kind, outputs.get(j)) {
            (StageKind::Geometry(_), Some(StageOutput::Profile(p))) => Some(p.as_ref()),
            _ => None,
        })
}

/// The frame of a simulation whose region starts at `region` (run coordinates).
pub(crate) fn frame_of(
    sc: &ir::Scenario,
    profile: Option<&dvti_signal::Profile>,
    region: Option<(f64, f64)>,
) -> Result<RunFrame, ExecError> {
    let v = sc.vehicle.as_ref().ok_or_else(|| {
        ExecError::at(
            sc.span,
            "missing_vehicle",
            format!("scenario `{}` simulates without a vehicle", sc.name),
            "declare `vehicle = locomotive_bobo`",
        )
    })?;
    let c = convert(v)?;
    run_frame(
        sc,
        c.wheel_extent(),
        profile.map(|p| (p.start_m, p.end_m())),
        region,
    )
}

/// Runs the stage.
pub fn run(
    plan: &Plan,
    id: usize,
    modes: usize,
    damping: f64,
    outputs: &[StageOutput],
    ctx: &mut StageCtx,
) -> Result<DynOutput, ExecError> {
    let stage = &plan.stages[id];
    let input = stage.inputs.first().copied();
    let (track_ir, res) = match input.map(|j| (&plan.stages[j].kind, outputs.get(j))) {
        Some((StageKind::Track(t), Some(StageOutput::Track(r)))) => (t, r.clone()),
        _ => {
            return Err(ExecError::at(
                stage.span,
                "internal",
                format!("stage `{}` has no track input", stage.label),
                "a track-modes stage reads the track stage before it; this is a planning bug",
            ))
        }
    };
    let users = consumers(plan, id);
    let (first, last) = match (res.track.seat_x.first(), res.track.seat_x.last()) {
        (Some(f), Some(l)) => (*f, *l),
        _ => {
            return Err(ExecError::at(
                track_ir.span,
                "empty_track",
                format!("track `{}` has no seats", track_ir.name),
                "declare `seats` or a stiffness source",
            ))
        }
    };
    // Group the runs by where they place the region; each group's track covers all its runs.
    let mut groups: Vec<(f64, (f64, f64), Vec<String>)> = Vec::new();
    for &(sim, sc) in &users {
        let tp = sc.track_position;
        let region = (tp + first, tp + last);
        let f = frame_of(sc, profile_of(plan, sim, outputs), Some(region))?;
        match groups.iter_mut().find(|g| g.0.to_bits() == tp.to_bits()) {
            Some(g) => {
                g.1 = (g.1 .0.min(f.track_range.0), g.1 .1.max(f.track_range.1));
                g.2.push(sc.name.clone());
            }
            None => groups.push((tp, f.track_range, vec![sc.name.clone()])),
        }
    }
    let params = ModalTrackParams {
        n_modes: Some(modes),
        damping_ratio: damping,
        ..ModalTrackParams::default()
    };
    ctx.settings(format!("track_modes.{}", track_ir.name), &params);
    let mut out = DynOutput::default();
    for (tp, range, names) in groups {
        let sc = users
            .iter()
            .map(|(_, s)| *s)
            .find(|s| names.contains(&s.name));
        let built = build(track_ir, sc, &res, tp, range, params, names, stage.span)?;
        if built.stats.n_modes < modes {
            for (_, sc) in users.iter().filter(|(_, s)| built.users.contains(&s.name)) {
                ctx.warn(fewer_modes(sc, modes, &built));
            }
        }
        out.tracks.push(Arc::new(built));
    }
    if wants(&reports_of(&users), ir::Report::TrackModes) && plan.runs.is_empty() {
        for (k, b) in out.tracks.iter().enumerate() {
            let id = if k == 0 {
                file_id(&track_ir.name)
            } else {
                format!("{}_{k}", file_id(&track_ir.name))
            };
            out.sections.push(section(&id, b, &users)?);
            out.data.push((
                format!("{id}_track_modes"),
                serde_json::to_value(b.as_ref()).unwrap_or(serde_json::Value::Null),
            ));
        }
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn build(
    t: &ir::Track,
    sc: Option<&ir::Scenario>,
    res: &StiffnessResult,
    tp: f64,
    range: (f64, f64),
    params: ModalTrackParams,
    users: Vec<String>,
    span: crate::syntax::Span,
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
        users,
        shapes: report.shapes,
        seat_x: report.seat_x,
        model: Arc::new(TrackModel::Modal(modal)),
    })
}

/// The warning for a scenario that asks for more track modes than its modal track has.
fn fewer_modes(sc: &ir::Scenario, asked: usize, b: &BuiltTrack) -> Diagnostic {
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

fn plot_err(span: crate::syntax::Span) -> impl Fn(crate::report::plot::PlotError) -> ExecError {
    move |e| ExecError::solver(span, "track modes figure", e)
}

/// The appendix-30 style section of one modal track.
fn section(
    id: &str,
    b: &BuiltTrack,
    users: &[(usize, &ir::Scenario)],
) -> Result<Section, ExecError> {
    let span = users.first().map(|(_, s)| s.span).unwrap_or_default();
    let f = &b.frequencies_hz;
    let (lo, hi) = (
        f.first().copied().unwrap_or(f64::NAN),
        f.last().copied().unwrap_or(f64::NAN),
    );
    let mut s = Section::new(format!("Track modes `{}` (Model 3, appendix 30)", b.track))
        .paragraph(format!(
            "The FEM track of `{}` (seats x = {:.2} … {:.2} m in run coordinates, region placed \
             at track_position = {:.1} m) embedded in a uniform track of the declared seat \
             template at {:.3} m spacing, {} seats over {:.1} … {:.1} m ({} FEM dofs). \
             Condensed to one master per seat (Guyan, {} stored condensation entries), \
             generalised eigenproblem reduced by the Cholesky factor of the condensed mass; \
             {} modes kept ({lo:.1} … {hi:.1} Hz), modal damping {:.1} %, residual \
             flexibility on (the modal track reproduces the FEM statics{}). Runs on this \
             track: {}.",
            b.track,
            b.region.0,
            b.region.1,
            b.track_position,
            b.spacing,
            b.seats,
            b.range.0,
            b.range.1,
            b.stats.n_dofs,
            b.stats.nnz_condensation,
            b.stats.n_modes,
            100.0 * b.params.damping_ratio,
            if b.stats.n_modes < b.seats {
                format!(
                    "; the {} higher modes of the condensed track, above {hi:.1} Hz, enter only \
                     through it, quasi-statically",
                    b.seats - b.stats.n_modes
                )
            } else {
                String::new()
            },
            b.users.join(", ")
        ))
        .paragraph(
            "For comparison (not a target of this model): the dissertation's condensed \
             section model (about 150 masters, one per seat of the measured section) kept every \
             mode, from 1298 Hz (mode 1) and 1436 Hz (mode 2) to about 7.5 kHz (THESIS.md). \
             The frequencies here are those of the lowest modes of the long run track.",
        );
    if let Some(cs) = b.critical_speed {
        let mut p = format!(
            "Critical speed of the softest seat (x = {:.2} m) as a Winkler beam: {:.1} m/s \
             ({:.0} km/h).",
            b.critical_seat_x.unwrap_or(f64::NAN),
            cs,
            cs * 3.6
        );
        for (_, sc) in users {
            if let Some(v) = sc.speed.filter(|v| *v >= cs) {
                p.push_str(&format!(
                    " WARNING: scenario `{}` runs at {:.1} m/s ({:.0} km/h), at or above it.",
                    sc.name,
                    v,
                    v * 3.6
                ));
            }
        }
        s = s.paragraph(p);
    }
    let mut t = Table::new(
        format!("{id}_track_modes"),
        "Eigenfrequencies of the modal track (appendix 30 layout)",
    )
    .column("mode", None)
    .column("frequency", Some("Hz"));
    for (k, fk) in f.iter().enumerate() {
        t = t.row(vec![Cell::num((k + 1) as f64, 0), Cell::num(*fk, 1)]);
    }
    s = s.table(t);
    if !b.shapes.is_empty() {
        let mut p = LinePlot::new(
            format!("First mode shapes of `{}`", b.track),
            Axis::new("x", "m"),
            Axis::plain("rail deflection at the seats (scaled to max 1)"),
        );
        for (k, shape) in b.shapes.iter().enumerate() {
            let pts = b
                .seat_x
                .iter()
                .copied()
                .zip(shape.iter().copied())
                .collect();
            p = p.with(Series::line(
                format!(
                    "mode {} ({:.1} Hz)",
                    k + 1,
                    f.get(k).copied().unwrap_or(f64::NAN)
                ),
                pts,
            ));
        }
        s = s.figure(Figure::new(
            format!("{id}_mode_shapes"),
            "Mode shapes at the seats (masters) of the first modes.",
            line_plot(&p).map_err(plot_err(span))?,
        ));
    }
    Ok(s)
}
