//! Runs one `loop` block: reads the measurement, sets up the base model from the track's
//! declaration, calls [`dvti_loop::run_loop`] and turns its report into sections.

use super::report::static_loop_sections;
use crate::exec::stiffness::benkelman::Measured;
use crate::exec::stiffness::{self, file_id};
use crate::exec::{ExecError, Outcome, StageCtx};
use crate::ir::{ClosedLoop, LoopSubject};
use crate::report::Section;
use dvti_loop::structure::StructureParams;
use dvti_loop::{Candidate, LoopError, LoopParams, LoopSetup, NoiseModel};

/// Runs `l` and returns its sections, data sets (`data/<loop>_loop.json`: the whole
/// [`LoopReport`] and the work counters) and what it used.
pub fn run_closed_loop(l: &ClosedLoop) -> Result<Outcome, ExecError> {
    match &l.subject {
        LoopSubject::Deflection { track } => deflection_loop(l, track),
        LoopSubject::WheelLoad {
            scenario,
            file,
            wheel,
            filtered,
            span,
        } => super::dynamic::wheel_load_loop(l, scenario, file, wheel, *filtered, *span),
    }
}

/// The loop on Benkelman deflection lines.
fn deflection_loop(l: &ClosedLoop, track: &crate::ir::Track) -> Result<Outcome, ExecError> {
    let mut ctx = StageCtx::default();
    let Some((measured, calibration, least_squares, note)) = stiffness::loop_base(track, &mut ctx)?
    else {
        return Err(ExecError::at(
            l.span,
            "loop",
            format!("loop `{}` has no measured deflection lines", l.name),
            "give the measurement: `measured = benkelman(\"lines.csv\", wheel_load = 85 kN)`",
        ));
    };
    if let Some(w) = folds_warning(l, measured.data.n_rail_seats()) {
        ctx.warn(w);
    }
    let candidates: Vec<Candidate> = l.candidates.iter().map(|e| e.candidate.clone()).collect();
    let params = LoopParams {
        noise: NoiseModel {
            resolution: l.resolution,
            extra_sd: l.extra_noise,
        },
        structure: StructureParams {
            significance: l.significance,
            ..StructureParams::default()
        },
        folds: l.folds,
        min_cv_reduction: l.min_cv_reduction,
        max_delta_bic: l.max_delta_bic,
        max_rounds: l.max_rounds,
        ..LoopParams::default()
    };
    ctx.settings(format!("loop.{}", l.name), &params);
    ctx.settings(format!("loop.{}.candidates", l.name), &l.candidates);
    let setup = LoopSetup {
        calibration,
        least_squares,
    };
    let t0 = std::time::Instant::now();
    let (report, stats) = dvti_loop::run_loop(&measured.data, &setup, &candidates, &params)
        .map_err(|e| loop_error(e, l, &measured))?;
    let wall = t0.elapsed();
    for (what, v) in [
        ("RMS error before", report.before.rms),
        ("RMS error after", report.after.rms),
    ] {
        if !v.is_finite() {
            return Err(ExecError::at(
                l.span,
                "non_finite",
                format!("loop `{}`: the {what} is not finite", l.name),
                "the fitted model produced NaN or infinity; check the track's values",
            ));
        }
    }
    let id = file_id(&l.name);
    let mut head = Section::new(format!("Loop `{}`", l.name)).paragraph(format!(
        "Measured: `{}` ({} points). Base model: track `{}`. {note} Candidates: {}. \
         Work: {} rounds, {} full fits, {} cross-validation fits, {} LM steps ({} rejected), \
         {} factorisations.",
        measured.name,
        report.n_points,
        track.name,
        l.candidates
            .iter()
            .map(|e| format!("`{}`", e.name))
            .collect::<Vec<_>>()
            .join(", "),
        stats.rounds,
        stats.fits,
        stats.cv_fits,
        stats.lm_iterations,
        stats.lm_rejected,
        stats.factorizations,
    ));
    if report.chosen.is_empty() {
        head = head
            .paragraph("No candidate effect is justified by the evidence: the base model stands.");
    }
    let mut sections = vec![head];
    sections.extend(static_loop_sections(&id, &report, l.span)?);
    let data = serde_json::json!({ "report": report, "stats": stats });
    Ok(Outcome {
        sections,
        data: vec![(format!("{id}_loop"), data)],
        ctx,
        timing: vec![(format!("loop {}", l.name), wall)],
    })
}

/// The warning for a deflection loop with more folds than the section has seats: the
/// cross-validation deals the loaded seats to at most one fold per seat (at least two).
pub(crate) fn folds_warning(l: &ClosedLoop, seats: usize) -> Option<crate::diag::Diagnostic> {
    let used = l.folds.min(seats).max(2);
    (used < l.folds).then(|| {
        crate::diag::Diagnostic::warning(
            "clamped",
            format!(
                "loop `{}` asks for {} folds, but its section has {seats} seats to deal to \
                 them; {used} folds are used",
                l.name, l.folds
            ),
        )
        .with_label(l.span_of("folds"), format!("{used} folds are used"))
        .with_help(format!("write `folds = {used}` or fewer"))
    })
}

/// A loop error at the loop's declaration; FEM point errors go to the file row.
fn loop_error(e: LoopError, l: &ClosedLoop, measured: &Measured) -> ExecError {
    match e {
        LoopError::Fem { stage, source } => measured.fem_error(source, l.span, stage),
        LoopError::Param { .. } => ExecError::at(
            l.span,
            "loop",
            format!("loop `{}`: {e}", l.name),
            "a setting of the loop or of one of its effects is out of range; the message says which",
        ),
        other => ExecError::solver(l.span, &format!("loop `{}`", l.name), other),
    }
}
