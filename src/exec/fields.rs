//! Which declared field a solver error is about, so the error points at that field's value
//! (`track.span_of("mesh.elements_per_bay")`) rather than at the whole declaration.
//!
//! The solver crates name their parameters in their own terms (`FemError::Mesh`,
//! `Param { name: "regularization" }`); the functions here translate those names into the
//! IR's field paths (see [`crate::ir::FieldSpans`]). An error that no single field causes
//! keeps the declaration's span.

use super::ExecError;
use crate::ir;
use crate::syntax::Span;
use dvti_dyn::DynError;
use dvti_fem::FemError;

/// The track field path a FEM error is about, if one field causes it.
pub fn fem_field(e: &FemError) -> Option<String> {
    Some(match e {
        FemError::Mesh(_) => "mesh.elements_per_bay".to_string(),
        FemError::Rail { field, .. } => format!("rail.{field}"),
        FemError::Param { name, .. } => match *name {
            "tolerance" => "calibration.tolerance",
            "max_iterations" => "calibration.max_iterations",
            "regularization" => "calibration.regularisation",
            "layer_area" => "ballast.area",
            "layer_thickness" => "ballast.thickness",
            _ => return None,
        }
        .to_string(),
        _ => return None,
    })
}

/// A FEM error of `track`'s model: at the field it is about (see [`fem_field`]), else at
/// `fallback` (the declaration or call that started the stage).
pub fn fem_error(track: &ir::Track, e: FemError, fallback: Span, stage: &str) -> ExecError {
    match fem_field(&e) {
        Some(path) => ExecError::solver_field(track.span_of(&path), stage, e),
        None => ExecError::solver(fallback, stage, e),
    }
}

/// The scenario field path a dynamics error is about, if one field causes it (FEM errors
/// inside it are track fields: see [`fem_field`]).
pub fn dyn_field(e: &DynError) -> Option<&'static str> {
    match e {
        DynError::StepTooCoarse { .. } => Some("time_step"),
        DynError::Param { name, .. } => match *name {
            "n_modes" => Some("track_modes"),
            "damping_ratio" => Some("modal_damping"),
            _ => None,
        },
        _ => None,
    }
}

/// A dynamics error of the modal track of `track` used by scenario `sc`: FEM errors at the
/// track's field, parameter errors at the scenario's field, the rest at `fallback`.
pub fn modal_error(
    sc: Option<&ir::Scenario>,
    track: &ir::Track,
    e: DynError,
    fallback: Span,
    stage: &str,
) -> ExecError {
    if let DynError::Fem(inner) = &e {
        if let Some(path) = fem_field(inner) {
            return ExecError::solver_field(track.span_of(&path), stage, e);
        }
    }
    match (dyn_field(&e), sc) {
        (Some(path), Some(sc)) => ExecError::solver_field(sc.span_of(path), stage, e),
        _ => ExecError::solver(fallback, stage, e),
    }
}
