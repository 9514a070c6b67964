//! The loop stage: a `loop` block's measured data against its base model, the residual's
//! structure tests and the candidate effects fitted and chosen by evidence (dvti-loop).
//!
//! A loop is a stage of its file's graph: a loop on Benkelman deflection lines reads the
//! track's [`MeasurementStage`](crate::exec::stiffness::MeasurementStage); a loop on a
//! wheel-load series reads its scenario's geometry, run frame and modal track, the stages the
//! co-simulation is set up from, shared with the scenario's own run.

mod dynamic;
pub(crate) mod run;

pub use dynamic::{DynamicSeries, WheelLoadLoop};
pub use run::DeflectionLoop;

use super::dynamics::{FrameOutput, ModalTracks};
use super::estimate::{self, Env, Estimate};
use super::geometry::GeometryOutput;
use super::stiffness::Measurement;
use super::{Exec, ExecError, StageCtx};
use crate::ir::{ClosedLoop, LoopSubject};
use crate::plan::{data_file, Handle, Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;

/// What a loop produced.
#[derive(Debug)]
pub enum LoopOutput {
    /// A loop on Benkelman deflection lines.
    Deflection(Box<DeflectionLoop>),
    /// A loop on a wheel-load series.
    WheelLoad(Box<WheelLoadLoop>),
}

/// The stages a loop reads.
#[derive(Debug, Clone, Copy)]
pub enum LoopInputs {
    /// The track's Benkelman data (`None`: the track has no Benkelman source).
    Deflection {
        /// The measurement stage.
        measurement: Option<Handle<Measurement>>,
    },
    /// The scenario's stages the co-simulation is set up from.
    WheelLoad {
        /// Its geometry.
        geometry: Option<Handle<GeometryOutput>>,
        /// Its run frame.
        frame: Handle<FrameOutput>,
        /// Its modal tracks (flexible track).
        track_modes: Option<Handle<ModalTracks>>,
    },
}

/// The stage of one `loop` block.
pub struct LoopStage {
    /// The loop.
    pub l: ClosedLoop,
    /// What it reads.
    pub inputs: LoopInputs,
}

impl Stage<Exec> for LoopStage {
    type Output = LoopOutput;

    fn tag(&self) -> &'static str {
        "loop"
    }

    fn label(&self) -> String {
        format!("loop {}", self.l.name)
    }

    fn span(&self) -> Span {
        self.l.span
    }

    fn inputs(&self) -> Vec<StageId> {
        match self.inputs {
            LoopInputs::Deflection { measurement } => measurement.iter().map(|h| h.id()).collect(),
            LoopInputs::WheelLoad {
                geometry,
                frame,
                track_modes,
            } => {
                let mut v: Vec<StageId> = geometry.iter().map(|h| h.id()).collect();
                v.push(frame.id());
                v.extend(track_modes.iter().map(|h| h.id()));
                v
            }
        }
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.l);
    }

    fn files(&self) -> Vec<(String, String)> {
        match &self.l.subject {
            LoopSubject::WheelLoad { file, .. } => vec![data_file(file)],
            LoopSubject::Deflection { .. } => Vec::new(),
        }
    }

    fn run(&self, inputs: &Outputs<'_>, ctx: &mut StageCtx) -> Result<LoopOutput, ExecError> {
        match (&self.l.subject, self.inputs) {
            (LoopSubject::Deflection { track }, LoopInputs::Deflection { measurement }) => {
                let m = match measurement {
                    Some(h) => Some(super::need(inputs, h, self.l.span)?),
                    None => None,
                };
                run::deflection_loop(&self.l, track, m, ctx)
                    .map(|d| LoopOutput::Deflection(Box::new(d)))
            }
            (
                LoopSubject::WheelLoad {
                    scenario,
                    file,
                    wheel,
                    filtered,
                    span,
                },
                LoopInputs::WheelLoad {
                    geometry,
                    frame,
                    track_modes,
                },
            ) => {
                let base = dynamic::Base {
                    geometry: match geometry {
                        Some(h) => Some(super::need(inputs, h, self.l.span)?),
                        None => None,
                    },
                    frame: super::need(inputs, frame, self.l.span)?,
                    track_modes: match track_modes {
                        Some(h) => Some(super::need(inputs, h, self.l.span)?),
                        None => None,
                    },
                };
                let series = dynamic::Series {
                    file,
                    wheel,
                    filtered: *filtered,
                    span: *span,
                };
                dynamic::wheel_load_loop(&self.l, scenario, &series, &base, ctx)
                    .map(|d| LoopOutput::WheelLoad(Box::new(d)))
            }
            _ => Err(ExecError::at(
                self.l.span,
                "internal",
                format!(
                    "loop `{}`: its inputs do not match its subject",
                    self.l.name
                ),
                "this is a bug in dvti's stage graph",
            )),
        }
    }

    fn estimate(&self, env: &Env) -> Estimate {
        estimate::closed_loop(&self.l, env)
    }
}
