//! The loop on a wheel-load time series: the base model is a scenario's co-simulation
//! (its vehicle, rails and run frame exactly as the `Simulate` stage sets them up), the
//! measurement a `wheel_load_series(…)` file, and the candidates the dynamic effects of the
//! library (a wheel flat is fitted; discrete support, dipped joints and stiffness transitions
//! are tested for).

use super::dynamic_report::{dynamic_loop_sections, DynamicSeries};
use crate::data::read_wheel_load;
use crate::exec::dynamics::setup::cosim_setup;
use crate::exec::dynamics::track::spacing_of;
use crate::exec::runner::run_plan;
use crate::exec::stiffness::file_id;
use crate::exec::{ExecError, Outcome, StageCtx};
use crate::ir::{ClosedLoop, DataFile, Scenario};
use crate::plan::{plan_scenario, StageKind};
use crate::report::Section;
use crate::syntax::Span;
use dvti_loop::effects::dynamic::{WheelLoadModel, WheelLoadSeries};
use dvti_loop::effects::Candidate;
use dvti_loop::structure::StructureParams;
use dvti_loop::{CosimWheelLoad, DynamicParams, LoopError};
use std::sync::Arc;

/// Runs a wheel-load loop.
pub fn wheel_load_loop(
    l: &ClosedLoop,
    sc: &Scenario,
    file: &DataFile,
    wheel: &str,
    filtered: bool,
    series_span: Span,
) -> Result<Outcome, ExecError> {
    let mut ctx = StageCtx::default();
    ctx.input(&file.written, &file.path);
    let measured = read_wheel_load(&file.path, wheel, filtered)?;

    // The base scenario's stages (geometry, modal track, and its own simulation).
    let plan = plan_scenario(sc);
    let sim_id = plan
        .stages
        .iter()
        .position(|s| matches!(s.kind, StageKind::Simulate(_)))
        .ok_or_else(|| {
            ExecError::at(
                l.span,
                "loop",
                format!("scenario `{}` has no simulation stage", sc.name),
                "use a scenario with `model = rigid` or `model = flexible`",
            )
        })?;
    let t0 = std::time::Instant::now();
    let base_run = run_plan(&plan, &[sc])?;
    ctx.merge(base_run.outcome.ctx);
    let setup = cosim_setup(&plan, sim_id, sc, &base_run.outputs)?;
    let err = |e: LoopError| loop_error(e, l, series_span);
    let model = CosimWheelLoad::new(
        Arc::new(setup.converted.vehicle.clone()),
        setup.rails.clone(),
        setup.params(setup.dt),
        wheel,
        filtered,
    )
    .map_err(err)?;
    let spacing = sc.track.as_ref().map(spacing_of);
    let dsetup = model
        .dynamic_setup(spacing, &dvti_dyn::ModesParams::default())
        .map_err(err)?;
    let candidates: Vec<Candidate> = l
        .candidates
        .iter()
        .filter(|e| e.candidate.is_dynamic())
        .map(|e| e.candidate.clone())
        .collect();
    let skipped: Vec<String> = l
        .candidates
        .iter()
        .filter(|e| !e.candidate.is_dynamic())
        .map(|e| format!("`{}`", e.name))
        .collect();
    let params = DynamicParams {
        structure: StructureParams {
            significance: l.significance,
            ..StructureParams::default()
        },
        folds: l.folds,
        min_cv_reduction: l.min_cv_reduction,
        max_delta_bic: l.max_delta_bic,
    };
    ctx.settings(format!("loop.{}", l.name), &params);
    ctx.settings(format!("loop.{}.candidates", l.name), &l.candidates);
    ctx.settings(format!("loop.{}.wheel_load_model", l.name), &model.params);
    let series = WheelLoadSeries {
        sample_rate: measured.sample_rate_hz,
        values: measured.load_n.clone(),
    };
    let (report, stats) =
        dvti_loop::run_dynamic_loop(&series, &model, &dsetup, &candidates, &params).map_err(err)?;
    let n = series.values.len();
    let base = model
        .wheel_load(&vec![0.0; n], series.sample_rate)
        .map_err(err)?;
    // The final model: the flat (if chosen) under the wheel and the dip (if chosen) in the rail.
    let excitation = match &report.flat {
        Some(f) => f.flat.excitation(dsetup.speed, series.sample_rate, n),
        None => vec![0.0; n],
    };
    let fitted = match (&report.dip, &report.flat) {
        (Some(d), _) => model
            .wheel_load_with_rail_dip(&excitation, &d.dip, series.sample_rate)
            .map_err(err)?
            .ok_or_else(|| {
                ExecError::at(
                    l.span,
                    "loop",
                    "the wheel-load model cannot take the chosen rail dip",
                    "report this: the co-simulation model supports rail dips",
                )
            })?,
        (None, Some(_)) => model
            .wheel_load(&excitation, series.sample_rate)
            .map_err(err)?,
        (None, None) => base.clone(),
    };
    let wall = t0.elapsed();
    let id = file_id(&l.name);
    let mut head = Section::new(format!("Loop `{}`", l.name)).paragraph(format!(
        "Measured: `{}`, column `{}` ({} samples at {} Hz). Base model: scenario `{}` \
         (its vehicle, track and irregularity; {} co-simulation runs, {} reused). \
         Candidates: {}.",
        measured.file,
        measured.column,
        n,
        crate::report::format::trimmed(series.sample_rate, 3),
        sc.name,
        stats.model_runs,
        stats.reused_runs,
        l.candidates
            .iter()
            .map(|e| format!("`{}`", e.name))
            .collect::<Vec<_>>()
            .join(", "),
    ));
    if !skipped.is_empty() {
        head = head.paragraph(format!(
            "Not applicable to a wheel-load series (static deflection-line effects): {}.",
            skipped.join(", ")
        ));
    }
    let mut sections = vec![head];
    let data_series = DynamicSeries {
        sample_rate: series.sample_rate,
        measured: series.values,
        base,
        fitted,
    };
    sections.extend(dynamic_loop_sections(&id, &report, &data_series, l.span)?);
    let data = serde_json::json!({ "report": report, "stats": stats });
    Ok(Outcome {
        sections,
        data: vec![(format!("{id}_loop"), data)],
        ctx,
        timing: vec![(format!("loop {}", l.name), wall)],
    })
}

/// A loop error at the loop (model problems at the measured series' call).
fn loop_error(e: LoopError, l: &ClosedLoop, series_span: Span) -> ExecError {
    match e {
        LoopError::WheelLoadModel(m) => ExecError::at(
            series_span,
            "loop",
            format!("loop `{}`: {m}", l.name),
            "name a simulated wheel of the scenario's vehicle",
        ),
        LoopError::Series { .. } => ExecError::at(
            series_span,
            "loop",
            format!("loop `{}`: {e}", l.name),
            "check the measured series",
        ),
        other => ExecError::solver(l.span, &format!("loop `{}`", l.name), other),
    }
}
