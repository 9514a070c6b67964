//! The stiffness stage (the dissertation's Model 1): an IR [`ir::Track`] becomes a
//! [`dvti_fem::Track`] with per-seat support stiffness, and a report.
//!
//! Where the per-seat stiffness comes from:
//! - no stiffness source: every seat as declared (uniform track);
//! - `benkelman(file, wheel_load)`: the measured deflection lines are read
//!   ([`crate::data::read_benkelman`]), and the selected calibrator (`dissertation` or
//!   `least_squares`, default least squares) fits one stiffness per seat;
//! - `stand_in(sd, mean, seats, seed)`: a declared statistical stand-in for unpublished data
//!   (Table 37's Z series): per-seat ballast stiffness drawn from a seeded ChaCha8 generator
//!   and scaled until the static maximum deflection under the wheel load has the declared mean
//!   and sd ([`stand_in`]).
//!
//! [`calibrated_track`] gives the dynamics stage its track; [`run`] also builds the report
//! sections (Table 17 statistics, deflection lines, per-seat stiffness, residual map, the
//! calibrated seats as a table, iteration history, Tables 27/30/31 layouts).
//!
//! Layout of every track built here: `boundary_seats` seats at each end around the measured
//! (or declared) section, whose first seat sits at x = 0.

pub mod benkelman;
mod convert;
mod lines;
pub mod reference;
mod report;
pub mod stand_in;
mod statistics;
mod tables;

pub use convert::{fem_mesh, fem_rail, seat_template, DEFAULT_OVERHANG};
pub use report::file_id;
pub use stand_in::StandIn;

use super::{ExecError, StageCtx};
use crate::ir::{self, Report, StiffnessKind};
use crate::report::Section;
use dvti_fem::calibrate::dissertation::{calibrate_dissertation_observed, DissertationParams};
use dvti_fem::calibrate::least_squares::{calibrate_least_squares_observed, LeastSquaresParams};
use dvti_fem::calibrate::CalibrationProgress;
use dvti_fem::{CalibratedLayer, Calibration, CalibrationSetup};

/// Everything the stiffness stage produced for one track.
#[derive(Debug)]
pub struct StiffnessResult {
    /// The track with per-seat stiffness, ready for the modal stage.
    pub track: dvti_fem::Track,
    /// The declared FEM mesh.
    pub mesh: dvti_fem::Mesh,
    /// The calibration, for a Benkelman source.
    pub calibration: Option<Calibration>,
    /// The drawn stand-in, for a `stand_in` source.
    pub stand_in: Option<StandIn>,
    /// Report sections in order.
    pub sections: Vec<Section>,
    /// JSON data sets (`data/<name>.json`): the calibration or stand-in.
    pub data: Vec<(String, serde_json::Value)>,
}

/// How the track's stiffness was obtained (internal: shared by [`run`] and
/// [`calibrated_track`]).
enum Built {
    Uniform(dvti_fem::Track),
    Calibrated(Box<Calibrated>),
    StandIn(dvti_fem::Track, StandIn),
}

/// A calibrated track with what the report needs.
struct Calibrated {
    track: dvti_fem::Track,
    measured: benkelman::Measured,
    setup: CalibrationSetup,
    calibration: Calibration,
    note: Option<String>,
}

/// The track for the dynamics stage: calibrated (Benkelman source), drawn (stand-in) or
/// uniform (no source), with the calibration when there is one. `wheel_load` (N) is the
/// scenario's static wheel load, used by a stand-in that declares none.
pub fn calibrated_track(
    track: &ir::Track,
    wheel_load: Option<f64>,
    ctx: &mut StageCtx,
) -> Result<(dvti_fem::Track, Option<Calibration>), ExecError> {
    Ok(match build(track, wheel_load, ctx)? {
        Built::Uniform(t) | Built::StandIn(t, _) => (t, None),
        Built::Calibrated(c) => (c.track, Some(c.calibration)),
    })
}

/// Runs the stage and builds its report sections. `reports` selects the parts
/// (`benkelman_statistics`, `calibration`, `deflection_lines`); empty means all.
pub fn run(
    track: &ir::Track,
    wheel_load: Option<f64>,
    reports: &[Report],
    ctx: &mut StageCtx,
) -> Result<StiffnessResult, ExecError> {
    let mesh = fem_mesh(&track.mesh);
    let id = report::file_id(&track.name);
    let wants = |r: Report| reports.is_empty() || reports.contains(&r);
    match build(track, wheel_load, ctx)? {
        Built::Uniform(t) => Ok(StiffnessResult {
            sections: vec![report::uniform_section(&id, track, &t)],
            track: t,
            mesh,
            calibration: None,
            stand_in: None,
            data: Vec::new(),
        }),
        Built::StandIn(t, s) => Ok(StiffnessResult {
            sections: vec![report::stand_in_section(&id, track, &s, track.span)?],
            data: vec![(format!("{id}_stand_in"), to_json(&s))],
            track: t,
            mesh,
            calibration: None,
            stand_in: Some(s),
        }),
        Built::Calibrated(c) => {
            let Calibrated {
                track: t,
                measured,
                setup,
                calibration,
                note,
            } = *c;
            let mut sections = Vec::new();
            if wants(Report::BenkelmanStatistics) {
                sections.push(statistics::table17_section(&id, &measured)?);
            }
            let ctx_report = report::CalibrationReport {
                id: &id,
                track,
                measured: &measured,
                setup: &setup,
                calibration: &calibration,
                note: note.as_deref(),
            };
            if wants(Report::Calibration) {
                sections.push(report::calibration_section(&ctx_report)?);
            }
            if wants(Report::DeflectionLines) {
                sections.push(report::deflection_lines_section(&ctx_report)?);
            }
            Ok(StiffnessResult {
                data: vec![(format!("{id}_calibration"), to_json(&calibration))],
                track: t,
                mesh,
                calibration: Some(calibration),
                stand_in: None,
                sections,
            })
        }
    }
}

fn to_json<T: serde::Serialize>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

fn build(
    track: &ir::Track,
    wheel_load: Option<f64>,
    ctx: &mut StageCtx,
) -> Result<Built, ExecError> {
    let Some(source) = &track.stiffness else {
        return convert::uniform_track(track).map(Built::Uniform);
    };
    match &source.kind {
        StiffnessKind::Benkelman {
            file,
            wheel_load: declared,
        } => {
            let measured = benkelman::read(file, *declared, track, ctx)?;
            let setup = convert::calibration_setup(track, &measured)?;
            let (calibration, note) = calibrate(track, &measured, &setup, source.span, ctx)?;
            let overhang = track.overhang.unwrap_or(DEFAULT_OVERHANG);
            let t = calibration
                .track(&setup, overhang)
                .map_err(|e| super::fields::fem_error(track, e, track.span, "calibrated track"))?;
            Ok(Built::Calibrated(Box::new(Calibrated {
                track: t,
                measured,
                setup,
                calibration,
                note,
            })))
        }
        StiffnessKind::StandIn {
            sd,
            mean,
            seats,
            seed,
            wheel_load: declared,
        } => {
            let q = declared.or(wheel_load).ok_or_else(|| {
                ExecError::at(
                    source.span,
                    "stand_in",
                    format!(
                        "stand-in stiffness of track `{}` has no wheel load to refer its \
                         deflections to",
                        track.name
                    ),
                    "declare `wheel_load = … kN` in the stand_in(…) call or the scenario",
                )
            })?;
            ctx.seed(format!("stiffness.{}.stand_in", track.name), *seed);
            let declared = stand_in::Declared {
                mean: *mean,
                sd: *sd,
                seats: *seats,
                seed: *seed,
                wheel_load: q,
            };
            ctx.settings(format!("stiffness.{}.stand_in", track.name), &declared);
            let (t, s) = stand_in::draw(track, &declared, source.span)?;
            Ok(Built::StandIn(t, s))
        }
    }
}

/// Runs the calibrator the track selects (least squares by default).
fn calibrate(
    track: &ir::Track,
    measured: &benkelman::Measured,
    setup: &CalibrationSetup,
    span: crate::syntax::Span,
    ctx: &mut StageCtx,
) -> Result<(Calibration, Option<String>), ExecError> {
    let name = format!("stiffness.{}.calibration", track.name);
    let mut note = None;
    let progress = ctx.progress.clone();
    let mut observe = |p: CalibrationProgress| {
        progress.set_total(p.max_steps as u64);
        progress.set_position(p.step as u64);
        progress.set_message(format!(
            "calibration steps, RMS residual {} mm",
            crate::report::format::significant(p.rms * 1e3, 3)
        ));
    };
    let result = match &track.calibration {
        Some(ir::Calibration::Dissertation {
            tolerance,
            max_iterations,
        }) => {
            let params = DissertationParams {
                tolerance: *tolerance,
                max_iterations: *max_iterations,
                ..DissertationParams::default()
            };
            ctx.settings(name, &params);
            calibrate_dissertation_observed(&measured.data, setup, &params, &mut observe)
        }
        other => {
            let mut params = LeastSquaresParams::default();
            if let Some(ir::Calibration::LeastSquares {
                regularisation,
                max_iterations,
                ..
            }) = other
            {
                params.regularization = *regularisation;
                params.max_iterations = *max_iterations;
            } else {
                note = Some(
                    "No calibration method is declared: least squares with the FEM crate's \
                     defaults."
                        .to_string(),
                );
            }
            ctx.settings(name, &params);
            calibrate_least_squares_observed(&measured.data, setup, &params, &mut observe)
        }
    };
    let calibration = result.map_err(|e| measured.fem_error(e, span, "calibration"))?;
    let k: Vec<f64> = calibration
        .seats
        .iter()
        .map(|s| s.layer_stiffness)
        .collect();
    super::check_finite(&k, "stiffness", "the calibrated seat stiffness", span)?;
    let rms: Vec<f64> = calibration.history.iter().map(|h| h.rms).collect();
    super::check_finite(&rms, "stiffness", "the calibration's RMS residuals", span)?;
    super::check_finite(
        &[calibration.rms_residual, calibration.max_abs_residual],
        "stiffness",
        "the calibration's residuals",
        span,
    )?;
    let at_bound = calibration.flagged_seats();
    if !at_bound.is_empty() {
        ctx.warn(seats_at_bound(track, &at_bound, calibration.seats.len()));
    }
    Ok((calibration, note))
}

/// The warning for seats the calibrator stopped at a stiffness bound: their stiffness is the
/// bound, not a value the data determine.
fn seats_at_bound(track: &ir::Track, seats: &[i64], of: usize) -> crate::diag::Diagnostic {
    let list: Vec<String> = seats.iter().map(i64::to_string).collect();
    crate::diag::Diagnostic::warning(
        "clamped",
        format!(
            "the calibration of track `{}` stopped {} of {of} seats at a stiffness bound \
             (seats {}): their stiffness is the bound, not a value the data determine",
            track.name,
            seats.len(),
            list.join(", ")
        ),
    )
    .with_label(track.span_of("stiffness"), "these readings")
    .with_help(
        "check the readings of these seats (a bound usually means a measurement error), or \
             remove them",
    )
}

/// What the loop needs of a track with a Benkelman source: the measured lines, the
/// calibration model, and the least-squares calibrator's settings (the track's, or the FEM
/// crate's defaults when it declares the dissertation procedure or nothing; the note says
/// which). `None` when the track has no Benkelman source.
pub fn loop_base(
    track: &ir::Track,
    ctx: &mut StageCtx,
) -> Result<
    Option<(
        benkelman::Measured,
        CalibrationSetup,
        LeastSquaresParams,
        String,
    )>,
    ExecError,
> {
    let Some(StiffnessKind::Benkelman { file, wheel_load }) =
        track.stiffness.as_ref().map(|s| &s.kind)
    else {
        return Ok(None);
    };
    let measured = benkelman::read(file, *wheel_load, track, ctx)?;
    let setup = convert::calibration_setup(track, &measured)?;
    let mut params = LeastSquaresParams::default();
    let note = match &track.calibration {
        Some(ir::Calibration::LeastSquares {
            regularisation,
            max_iterations,
            ..
        }) => {
            params.regularization = *regularisation;
            params.max_iterations = *max_iterations;
            format!(
                "Base model: least squares as declared for track `{}`.",
                track.name
            )
        }
        Some(ir::Calibration::Dissertation { .. }) => format!(
            "Track `{}` declares the dissertation procedure; the loop fits its base model by \
             least squares (FEM crate defaults), which it refits jointly with every candidate.",
            track.name
        ),
        None => format!(
            "Track `{}` declares no calibration: least squares with the FEM crate's defaults.",
            track.name
        ),
    };
    ctx.settings(format!("loop.{}.base_calibration", track.name), &params);
    Ok(Some((measured, setup, params, note)))
}

/// The calibrated layer the IR selects.
fn calibrated_layer(c: &Option<ir::Calibration>) -> CalibratedLayer {
    match c {
        Some(ir::Calibration::LeastSquares {
            parameter: ir::CalibratedParameter::Support,
            ..
        }) => CalibratedLayer::BelowPad,
        _ => CalibratedLayer::Ballast,
    }
}
