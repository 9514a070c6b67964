//! Study summaries: the X/Y/Z sweep's runs (`DVTI_XYZ`, Table 37) gathered into the
//! dissertation's table layouts: Table 38 (DLF over X × Y, Z = 0), Table 39 (X × Z, Y = 0),
//! Table 40 (hybrid runs beside their single-excitation partners and the dissertation's
//! printed values), Table 41 (the DB 1993 formula beside our DLF), Figure 50 (DLF against
//! speed for Y = 6 with the §6.4 limit curve) and the ESD overlays of Figures 55–59.
//!
//! The DLF of a run is its leading wheel's, by the base scenario's `dlf`: max/mean − 1 of the
//! filtered wheel load over the run's evaluation window (the default, the dissertation's
//! arithmetic) or max/static − 1 (see the runs' settings); only the runs the study declares
//! exist, and a missing cell is blank.

mod figures;
mod tables;

use super::Part;
use crate::exec::dynamics::SimulationResult;
use crate::exec::{Done, ExecError, RunStages};
use crate::ir::{self, Report};
use crate::report::Section;
use serde::Serialize;
use std::sync::Arc;

/// One simulated run of the study.
#[derive(Debug, Clone)]
pub(crate) struct Run {
    /// `611`.
    code: String,
    /// X, Y, Z indices.
    x: u8,
    y: u8,
    z: u8,
    /// Speed, km/h.
    speed_kmh: f64,
    /// The post-processed simulation.
    result: Arc<SimulationResult>,
}

impl Run {
    fn dlf(&self) -> f64 {
        self.result.dlf_percent()
    }
}

/// One row of the study's data set.
#[derive(Debug, Clone, Serialize)]
struct RunRecord {
    code: String,
    x: u8,
    y: u8,
    z: u8,
    speed_kmh: f64,
    leading_wheel: String,
    max_kn: f64,
    mean_kn: f64,
    sd_kn: f64,
    cv_percent: f64,
    dlf_percent: f64,
    dlf_percentile_percent: Option<f64>,
    largest_dlf_of_all_wheels_percent: f64,
    contact_losses: usize,
    above_critical_speed: bool,
}

fn record(r: &Run) -> Option<RunRecord> {
    let w = r.result.reference()?;
    Some(RunRecord {
        code: r.code.clone(),
        x: r.x,
        y: r.y,
        z: r.z,
        speed_kmh: r.speed_kmh,
        leading_wheel: w.wheel.clone(),
        max_kn: w.max / 1e3,
        mean_kn: w.mean / 1e3,
        sd_kn: w.sd / 1e3,
        cv_percent: w.cv_percent,
        dlf_percent: w.dlf_percent,
        dlf_percentile_percent: w.dlf_percentile_percent,
        largest_dlf_of_all_wheels_percent: r
            .result
            .wheels
            .iter()
            .map(|w| w.dlf_percent)
            .fold(f64::NEG_INFINITY, f64::max),
        contact_losses: r.result.contact_losses.len(),
        above_critical_speed: r.result.above_critical_speed,
    })
}

/// The study's runs with their simulation results, in declaration order.
fn runs(
    study: &ir::Study,
    stages: &[(&ir::StudyRun, RunStages)],
    done: &Done,
) -> Result<Vec<Run>, ExecError> {
    let mut out = Vec::new();
    for (run, s) in stages {
        // Only simulated runs are the study's (a run of another model has none).
        let Some(h) = s.simulate else {
            continue;
        };
        let Some(result) = done.arc(h) else {
            return Err(ExecError::at(
                study.span,
                "internal",
                format!(
                    "study `{}`: run `{}` produced no simulation",
                    study.name, run.code
                ),
                "every study run is a simulation stage; this is a bug in the runner",
            ));
        };
        out.push(Run {
            code: run.code.clone(),
            x: run.x,
            y: run.y,
            z: run.z,
            speed_kmh: result.frame.speed * 3.6,
            result,
        });
    }
    Ok(out)
}

/// Builds the study's tables and figures from its runs' outputs.
pub fn sections(
    study: &ir::Study,
    stages: &[(&ir::StudyRun, RunStages)],
    done: &Done,
) -> Result<Part, ExecError> {
    let runs = runs(study, stages, done)?;
    let mut summary = Part::default();
    if runs.is_empty() {
        return Ok(summary);
    }
    let id = super::file_id(&study.name, 'd');
    let wants = |r: Report| study.reports.is_empty() || study.reports.contains(&r);
    let esd = wants(Report::Esd) || study.base.reports.contains(&Report::Esd);
    let mut tables_section = tables::runs_section(study, &id, &runs);
    if wants(Report::DlfTable) || wants(Report::WheelLoadStatistics) {
        // Table 40 first: it is the one beside the dissertation's printed values.
        for t in [
            tables::table40(study, &id, &runs),
            tables::table38(study, &id, &runs),
            tables::table39(study, &id, &runs),
        ]
        .into_iter()
        .flatten()
        {
            // The dissertation's layouts are the study's headline results (the summary).
            tables_section = tables_section.table(t.headline());
        }
        if let Some(t) = tables::table41(study, &id, &runs)? {
            tables_section = tables_section.table(t.headline());
        }
        if let Some(f) = figures::figure50(study, &id, &runs)? {
            tables_section = tables_section.figure(f);
        }
    }
    summary.sections.push(tables_section);
    if esd {
        let markers = study
            .base
            .vehicle
            .as_ref()
            .and_then(|v| {
                stages
                    .iter()
                    .filter(|(run, _)| run.scenario.vehicle.as_ref() == Some(v))
                    .find_map(|(_, s)| s.vehicle)
            })
            .and_then(|h| done.get(h))
            .map(|m| m.markers())
            .unwrap_or_default();
        let overlays = figures::esd_overlays(study, &id, &runs, &markers)?;
        if !overlays.is_empty() {
            let mut s = Section::new(format!(
                "Study `{}`: ESD overlays (Figures 55–59)",
                study.name
            ))
            .paragraph(
                "Filtered wheel-load ESD (periodogram, kN²/Hz, leading wheel, banded) of \
                     each hybrid run beside its geometry-only (Z = 0) and stiffness-only (Y = 0) \
                     partners, as the dissertation's Figures 55–59 (e.g. 154, 150 and 104).",
            );
            for f in overlays {
                s = s.figure(f);
            }
            summary.sections.push(s);
        }
    }
    let records: Vec<RunRecord> = runs.iter().filter_map(record).collect();
    summary.data.push((
        format!("{id}_runs"),
        serde_json::to_value(&records).unwrap_or(serde_json::Value::Null),
    ));
    Ok(summary)
}
