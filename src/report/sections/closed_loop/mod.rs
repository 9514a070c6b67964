//! The report of a `loop`: what was measured, the base model and the candidates, then the
//! static ([`static_loop_sections`]) or dynamic ([`dynamic_loop_sections`]) loop's sections:
//! errors before and after, the evidence table, the chosen effects with intervals and
//! locations, residual maps and the worst seats' lines.

mod dynamic;
mod static_loop;
mod tables;

pub use crate::exec::closed_loop::DynamicSeries;
pub use dynamic::dynamic_loop_sections;
pub use static_loop::static_loop_sections;

use super::{file_id, Part};
use crate::exec::closed_loop::{DeflectionLoop, LoopOutput, WheelLoadLoop};
use crate::exec::ExecError;
use crate::format::trimmed;
use crate::ir::{ClosedLoop, LoopSubject};
use crate::report::Section;

/// The sections and data set (`data/<loop>_loop.json`: the whole report and the work
/// counters) of a loop.
pub fn part(l: &ClosedLoop, out: &LoopOutput) -> Result<Part, ExecError> {
    let id = file_id(&l.name, 't');
    let (sections, data) = match (out, &l.subject) {
        (LoopOutput::Deflection(d), LoopSubject::Deflection { track }) => (
            deflection_sections(l, &id, &track.name, d)?,
            serde_json::json!({ "report": d.report, "stats": d.stats }),
        ),
        (LoopOutput::WheelLoad(w), LoopSubject::WheelLoad { scenario, .. }) => (
            wheel_load_sections(l, &id, &scenario.name, w)?,
            serde_json::json!({ "report": w.report, "stats": w.stats }),
        ),
        _ => {
            return Err(ExecError::at(
                l.span,
                "internal",
                format!("loop `{}`: the output is of another kind", l.name),
                "this is a bug in dvti's report assembly",
            ))
        }
    };
    Ok(Part {
        sections,
        data: vec![(format!("{id}_loop"), data)],
        ..Part::default()
    })
}

fn candidates(l: &ClosedLoop) -> String {
    l.candidates
        .iter()
        .map(|e| format!("`{}`", e.name))
        .collect::<Vec<_>>()
        .join(", ")
}

fn deflection_sections(
    l: &ClosedLoop,
    id: &str,
    track: &str,
    d: &DeflectionLoop,
) -> Result<Vec<Section>, ExecError> {
    let (report, stats) = (&d.report, &d.stats);
    let mut head = Section::new(format!("Loop `{}`", l.name)).paragraph(format!(
        "Measured: `{}` ({} points). Base model: track `{}`. {} Candidates: {}. \
         Work: {} rounds, {} full fits, {} cross-validation fits, {} LM steps ({} rejected), \
         {} factorisations.",
        d.measured,
        report.n_points,
        track,
        d.note,
        candidates(l),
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
    sections.extend(static_loop_sections(id, report, l.span)?);
    Ok(sections)
}

fn wheel_load_sections(
    l: &ClosedLoop,
    id: &str,
    scenario: &str,
    w: &WheelLoadLoop,
) -> Result<Vec<Section>, ExecError> {
    let mut head = Section::new(format!("Loop `{}`", l.name)).paragraph(format!(
        "Measured: `{}`, column `{}` ({} samples at {} Hz). Base model: scenario `{}` \
         (its vehicle, track and irregularity; {} co-simulation runs, {} reused). \
         Candidates: {}.",
        w.file,
        w.column,
        w.series.measured.len(),
        trimmed(w.series.sample_rate, 3),
        scenario,
        w.stats.model_runs,
        w.stats.reused_runs,
        candidates(l),
    ));
    if !w.skipped.is_empty() {
        head = head.paragraph(format!(
            "Not applicable to a wheel-load series (static deflection-line effects): {}.",
            w.skipped.join(", ")
        ));
    }
    let mut sections = vec![head];
    sections.extend(dynamic_loop_sections(id, &w.report, &w.series, l.span)?);
    Ok(sections)
}
