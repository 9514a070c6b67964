//! The stiffness stages (the dissertation's Model 1): an IR [`ir::Track`] becomes a
//! [`dvti_fem::Track`] with per-seat support stiffness.
//!
//! Where the per-seat stiffness comes from:
//! - no stiffness source: every seat as declared (uniform track);
//! - `benkelman(file, wheel_load)`: the [`MeasurementStage`] reads the deflection lines
//!   ([`crate::data::read_benkelman`]) and sets up the calibration model; the [`TrackStage`]
//!   fits one stiffness per seat with the selected calibrator (`dissertation` or
//!   `least_squares`, default least squares) and draws the simulated deflection lines the
//!   report compares with the measured ones ([`lines`]);
//! - `stand_in(sd, mean, seats, seed)`: a declared statistical stand-in for unpublished data
//!   (Table 37's Z series): per-seat ballast stiffness drawn from a seeded ChaCha8 generator
//!   and scaled until the static maximum deflection under the wheel load has the declared mean
//!   and sd ([`stand_in`]).
//!
//! Layout of every track built here: `boundary_seats` seats at each end around the measured
//! (or declared) section, whose first seat sits at x = 0.

pub mod benkelman;
mod convert;
pub mod lines;
pub mod reference;
pub mod stand_in;

pub use convert::{fem_mesh, fem_rail, seat_template, DEFAULT_OVERHANG};
pub use lines::DeflectionLine;
pub use stand_in::StandIn;

use super::estimate::{self, Env, Estimate};
use super::{need, Exec, ExecError, StageCtx};
use crate::ir::{self, StiffnessKind};
use crate::plan::{data_file, Handle, Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_fem::calibrate::dissertation::{calibrate_dissertation_observed, DissertationParams};
use dvti_fem::calibrate::least_squares::{calibrate_least_squares_observed, LeastSquaresParams};
use dvti_fem::calibrate::CalibrationProgress;
use dvti_fem::{CalibratedLayer, Calibration, CalibrationSetup};

/// A Benkelman file read for a track: the measured lines and the calibration model.
#[derive(Debug)]
pub struct Measurement {
    /// The data.
    pub measured: benkelman::Measured,
    /// The calibration model (track layout, seats, template).
    pub setup: CalibrationSetup,
}

/// What a calibrated track adds to its FEM track.
#[derive(Debug)]
pub struct CalibratedTrack {
    /// The calibration.
    pub calibration: Calibration,
    /// A note on defaults used, if any.
    pub note: Option<String>,
    /// Measured against simulated lines of the seats the report draws, or the solver's
    /// reason why they could not be drawn.
    pub lines: Result<Vec<DeflectionLine>, String>,
}

/// How the track's stiffness was obtained.
#[derive(Debug)]
pub enum TrackSource {
    /// Every seat as declared.
    Uniform,
    /// A drawn stand-in.
    StandIn(StandIn),
    /// Calibrated against a Benkelman file.
    Calibrated(Box<CalibratedTrack>),
}

/// The output of a [`TrackStage`].
#[derive(Debug)]
pub struct TrackOutput {
    /// The track with per-seat stiffness, ready for the modal stage.
    pub track: dvti_fem::Track,
    /// The declared FEM mesh.
    pub mesh: dvti_fem::Mesh,
    /// Where the stiffness came from.
    pub source: TrackSource,
}

impl TrackOutput {
    /// The calibration, for a Benkelman source.
    pub fn calibration(&self) -> Option<&Calibration> {
        match &self.source {
            TrackSource::Calibrated(c) => Some(&c.calibration),
            _ => None,
        }
    }

    /// The drawn stand-in, for a `stand_in` source.
    pub fn stand_in(&self) -> Option<&StandIn> {
        match &self.source {
            TrackSource::StandIn(s) => Some(s),
            _ => None,
        }
    }
}

/// A track's stages run directly (tests, `dvti check`): its measurement, if it has a
/// Benkelman source, and its output.
#[derive(Debug)]
pub struct TrackRun {
    /// The measurement stage's output.
    pub measurement: Option<Measurement>,
    /// The track stage's output.
    pub output: TrackOutput,
}

/// The Benkelman file of a track, if it has one.
pub fn benkelman_file(track: &ir::Track) -> Option<(&ir::DataFile, Option<f64>, Span)> {
    match &track.stiffness {
        Some(ir::StiffnessSource {
            kind: StiffnessKind::Benkelman { file, wheel_load },
            span,
            ..
        }) => Some((file, *wheel_load, *span)),
        _ => None,
    }
}

/// Reads a track's Benkelman file and sets up its calibration model.
pub fn measure(track: &ir::Track, ctx: &mut StageCtx) -> Result<Option<Measurement>, ExecError> {
    let Some((file, declared, _)) = benkelman_file(track) else {
        return Ok(None);
    };
    let measured = benkelman::read(file, declared, track, ctx)?;
    let setup = convert::calibration_setup(track, &measured)?;
    Ok(Some(Measurement { measured, setup }))
}

/// The stage that reads a track's Benkelman file (shared by the track's calibration and by
/// the loops on its deflection lines).
pub struct MeasurementStage {
    /// The track the data calibrate (its section, spacing and fields label the errors).
    pub track: ir::Track,
    /// The file and its hash.
    file: (String, String),
}

impl MeasurementStage {
    /// The measurement stage of `track`, if it has a Benkelman source.
    pub fn of(track: &ir::Track) -> Option<Self> {
        benkelman_file(track).map(|(f, _, _)| MeasurementStage {
            track: track.clone(),
            file: data_file(f),
        })
    }
}

impl Stage<Exec> for MeasurementStage {
    type Output = Measurement;

    fn tag(&self) -> &'static str {
        "benkelman"
    }

    fn label(&self) -> String {
        format!("benkelman {}", self.track.name)
    }

    fn span(&self) -> Span {
        benkelman_file(&self.track).map_or(self.track.span, |(_, _, s)| s)
    }

    fn inputs(&self) -> Vec<StageId> {
        Vec::new()
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.track);
    }

    fn files(&self) -> Vec<(String, String)> {
        vec![self.file.clone()]
    }

    fn run(&self, _: &Outputs<'_>, ctx: &mut StageCtx) -> Result<Measurement, ExecError> {
        measure(&self.track, ctx)?.ok_or_else(|| {
            ExecError::at(
                self.track.span,
                "internal",
                format!("track `{}` has no Benkelman source", self.track.name),
                "a measurement stage is planned only for Benkelman sources; this is a bug",
            )
        })
    }

    fn estimate(&self, _: &Env) -> Estimate {
        // Counted with the track and loop stages that read it (their memory per reading).
        estimate::nothing(&self.label(), self.span())
    }
}

/// The FEM track of a section (Model 1).
pub struct TrackStage {
    /// The track.
    pub track: ir::Track,
    /// The scenario's static wheel load, N, when a stand-in without its own reads it (it is
    /// part of the key only then).
    wheel_load: Option<f64>,
    /// The measurement, for a Benkelman source.
    pub measurement: Option<Handle<Measurement>>,
}

impl TrackStage {
    /// The track stage of `track` in a scenario with static wheel load `wheel_load` (N).
    pub fn new(
        track: &ir::Track,
        wheel_load: Option<f64>,
        measurement: Option<Handle<Measurement>>,
    ) -> Self {
        let reads_load = matches!(
            track.stiffness.as_ref().map(|s| &s.kind),
            Some(StiffnessKind::StandIn {
                wheel_load: None,
                ..
            })
        );
        TrackStage {
            track: track.clone(),
            wheel_load: wheel_load.filter(|_| reads_load),
            measurement,
        }
    }
}

impl Stage<Exec> for TrackStage {
    type Output = TrackOutput;

    fn tag(&self) -> &'static str {
        "fem-track"
    }

    fn label(&self) -> String {
        format!("track {}", self.track.name)
    }

    fn span(&self) -> Span {
        self.track.span
    }

    fn inputs(&self) -> Vec<StageId> {
        self.measurement.iter().map(|h| h.id()).collect()
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.track);
        h.value(&self.wheel_load);
    }

    fn run(&self, inputs: &Outputs<'_>, ctx: &mut StageCtx) -> Result<TrackOutput, ExecError> {
        let m = match self.measurement {
            Some(h) => Some(need(inputs, h, self.track.span)?),
            None => None,
        };
        build(&self.track, self.wheel_load, m, ctx)
    }

    fn estimate(&self, env: &Env) -> Estimate {
        estimate::track(&self.track, estimate::benkelman_rows(&self.track, env))
    }

    fn encode(&self, out: &TrackOutput) -> Option<Vec<u8>> {
        crate::exec::stored::encode_track(out)
    }

    fn decode(&self, bytes: &[u8]) -> Option<TrackOutput> {
        crate::exec::stored::decode_track(bytes)
    }
}

/// The track for the dynamics stage: calibrated (Benkelman source), drawn (stand-in) or
/// uniform (no source), with the calibration when there is one. `wheel_load` (N) is the
/// scenario's static wheel load, used by a stand-in that declares none.
pub fn calibrated_track(
    track: &ir::Track,
    wheel_load: Option<f64>,
    ctx: &mut StageCtx,
) -> Result<(dvti_fem::Track, Option<Calibration>), ExecError> {
    let out = run(track, wheel_load, ctx)?.output;
    Ok(match out.source {
        TrackSource::Calibrated(c) => (out.track, Some(c.calibration)),
        _ => (out.track, None),
    })
}

/// Runs a track's stages (its measurement, then the track) without a graph.
pub fn run(
    track: &ir::Track,
    wheel_load: Option<f64>,
    ctx: &mut StageCtx,
) -> Result<TrackRun, ExecError> {
    let measurement = measure(track, ctx)?;
    let output = build(track, wheel_load, measurement.as_ref(), ctx)?;
    Ok(TrackRun {
        measurement,
        output,
    })
}

fn build(
    track: &ir::Track,
    wheel_load: Option<f64>,
    measurement: Option<&Measurement>,
    ctx: &mut StageCtx,
) -> Result<TrackOutput, ExecError> {
    let mesh = fem_mesh(&track.mesh);
    let Some(source) = &track.stiffness else {
        return Ok(TrackOutput {
            track: convert::uniform_track(track)?,
            mesh,
            source: TrackSource::Uniform,
        });
    };
    match &source.kind {
        StiffnessKind::Benkelman { .. } => {
            let Some(m) = measurement else {
                return Err(ExecError::at(
                    source.span,
                    "internal",
                    format!(
                        "track `{}` was calibrated without its measurement",
                        track.name
                    ),
                    "this is a bug in dvti's stage graph",
                ));
            };
            let (calibration, note) = calibrate(track, &m.measured, &m.setup, source.span, ctx)?;
            let overhang = track.overhang.unwrap_or(DEFAULT_OVERHANG);
            let t = calibration
                .track(&m.setup, overhang)
                .map_err(|e| super::fields::fem_error(track, e, track.span, "calibrated track"))?;
            let lines = lines::simulated(&calibration, &m.setup);
            Ok(TrackOutput {
                track: t,
                mesh,
                source: TrackSource::Calibrated(Box::new(CalibratedTrack {
                    calibration,
                    note,
                    lines,
                })),
            })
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
            Ok(TrackOutput {
                track: t,
                mesh,
                source: TrackSource::StandIn(s),
            })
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
            crate::format::significant(p.rms * 1e3, 3)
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

/// What the loop needs of a track with a Benkelman source besides its measurement: the
/// least-squares calibrator's settings (the track's, or the FEM crate's defaults when it
/// declares the dissertation procedure or nothing) and a note saying which.
pub fn loop_base(track: &ir::Track, ctx: &mut StageCtx) -> (LeastSquaresParams, String) {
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
    (params, note)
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
