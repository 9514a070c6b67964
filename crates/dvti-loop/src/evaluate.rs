//! The prepared measurement on dvti-fem's static seat model: the load cases and readings of
//! [`Prepared`] handed to [`dvti_fem::seat_fem::Evaluator`], its errors in the loop's terms.

use crate::error::{LoopError, LoopResult};
use crate::measured::Prepared;
use dvti_fem::seat_fem::{self, FemParam, LoadCase, StaticModel};
use dvti_fem::FemError;

pub use dvti_fem::seat_fem::Evaluation;

/// Evaluates models on one prepared data set (warm starts of the nonlinear states kept).
#[derive(Debug, Clone)]
pub struct Evaluator<'a> {
    prep: &'a Prepared,
    fem: seat_fem::Evaluator,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `prep` with the geometry of `template` (seat layout and rail).
    pub fn new(prep: &'a Prepared, template: &StaticModel) -> Evaluator<'a> {
        let cases = prep
            .cases
            .iter()
            .map(|c| LoadCase {
                load: c.load,
                force: c.force,
                seat_number: c.loaded_seat,
                points: c.points.clone(),
            })
            .collect();
        let reads = prep.points.iter().map(|p| p.read).collect();
        Evaluator {
            prep,
            fem: seat_fem::Evaluator::new(cases, reads, template),
        }
    }

    /// The prepared data.
    pub fn prepared(&self) -> &'a Prepared {
        self.prep
    }

    /// The FEM's geometry (element matrices).
    pub fn geometry(&self) -> &seat_fem::Geometry {
        self.fem.geometry()
    }

    /// Readings of every point, and the Jacobian for `params` when `jacobian` is set.
    pub fn evaluate(
        &mut self,
        model: &StaticModel,
        params: &[FemParam],
        jacobian: bool,
    ) -> LoopResult<Evaluation> {
        self.fem
            .evaluate(model, params, jacobian)
            .map_err(fem_error)
    }
}

/// The FEM's errors as the loop has always named them.
pub(crate) fn fem_error(e: FemError) -> LoopError {
    match e {
        FemError::NotPositiveDefinite { stage, row } => {
            LoopError::NotPositiveDefinite { stage, dof: row }
        }
        FemError::NewtonFailed {
            seat,
            force_kn,
            iterations,
            residual,
        } => LoopError::NewtonFailed {
            seat,
            force_kn,
            iterations,
            residual,
        },
        FemError::Param { name, what } => LoopError::Param { name, what },
        FemError::NonFinite(what) => LoopError::NonFinite(what),
        source => LoopError::Fem {
            stage: "static seat model",
            source,
        },
    }
}
