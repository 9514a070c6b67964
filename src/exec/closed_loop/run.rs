//! Runs a `loop` on Benkelman deflection lines: the track's measurement and calibration
//! model, the least-squares settings of its base model, and [`dvti_loop::run_loop`].

use crate::exec::stiffness::benkelman::Measured;
use crate::exec::stiffness::{self, Measurement};
use crate::exec::{ExecError, StageCtx};
use crate::ir::ClosedLoop;
use dvti_loop::structure::StructureParams;
use dvti_loop::{Candidate, LoopError, LoopParams, LoopReport, LoopSetup, LoopStats, NoiseModel};

/// What a loop on deflection lines found.
#[derive(Debug)]
pub struct DeflectionLoop {
    /// The measured file's name.
    pub measured: String,
    /// How the base model is fitted, in words.
    pub note: String,
    /// The loop's report (candidates named as declared).
    pub report: LoopReport,
    /// Its work counters.
    pub stats: LoopStats,
}

/// The loop on Benkelman deflection lines.
pub(super) fn deflection_loop(
    l: &ClosedLoop,
    track: &crate::ir::Track,
    measurement: Option<&Measurement>,
    ctx: &mut StageCtx,
) -> Result<DeflectionLoop, ExecError> {
    let Some(m) = measurement else {
        return Err(ExecError::at(
            l.span,
            "loop",
            format!("loop `{}` has no measured deflection lines", l.name),
            "give the measurement: `measured = benkelman(\"lines.csv\", wheel_load = 85 kN)`",
        ));
    };
    let (least_squares, note) = stiffness::loop_base(track, ctx);
    let measured = &m.measured;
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
        calibration: m.setup.clone(),
        least_squares,
    };
    let (report, stats) = dvti_loop::run_loop(&measured.data, &setup, &candidates, &params)
        .map_err(|e| loop_error(e, l, measured))?;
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
    Ok(DeflectionLoop {
        measured: measured.name.clone(),
        note,
        report,
        stats,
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
