//! The report of a track (Model 1): Table 17 statistics of its Benkelman data, the
//! calibration (summary, per-seat stiffness, residual map, iteration history, Tables 27/30/31
//! layouts) and the measured against simulated deflection lines; or the declared seat of a
//! uniform track, or the drawn stand-in.

mod calibration;
mod lines;
mod statistics;
mod tables;

use super::{file_id, to_json, wants, Part};
use crate::exec::stiffness::{Measurement, TrackOutput, TrackRun, TrackSource};
use crate::exec::ExecError;
use crate::ir::{self, Report};
use calibration::CalibrationReport;

/// The sections and data of a track. `reports` selects the parts of a calibrated track
/// (`benkelman_statistics`, `calibration`, `deflection_lines`; empty means all); a uniform
/// track and a stand-in always show theirs.
pub fn part(
    track: &ir::Track,
    measurement: Option<&Measurement>,
    out: &TrackOutput,
    reports: &[Report],
) -> Result<Part, ExecError> {
    let id = file_id(&track.name, 't');
    let mut part = Part::default();
    match (&out.source, measurement) {
        (TrackSource::Uniform, _) => {
            part.sections
                .push(calibration::uniform_section(&id, track, &out.track));
        }
        (TrackSource::StandIn(s), _) => {
            part.sections
                .push(calibration::stand_in_section(&id, track, s, track.span)?);
            part.data.push((format!("{id}_stand_in"), to_json(s)));
        }
        (TrackSource::Calibrated(c), Some(m)) => {
            if wants(reports, Report::BenkelmanStatistics) {
                part.sections
                    .push(statistics::table17_section(&id, &m.measured)?);
            }
            let r = CalibrationReport {
                id: &id,
                track,
                measured: &m.measured,
                setup: &m.setup,
                calibration: &c.calibration,
                note: c.note.as_deref(),
            };
            if wants(reports, Report::Calibration) {
                part.sections.push(calibration::calibration_section(&r)?);
            }
            if wants(reports, Report::DeflectionLines) {
                part.sections
                    .push(lines::deflection_lines_section(&r, &c.lines)?);
            }
            part.data
                .push((format!("{id}_calibration"), to_json(&c.calibration)));
        }
        (TrackSource::Calibrated(_), None) => {
            return Err(ExecError::at(
                track.span,
                "internal",
                format!("track `{}`: calibrated without its measurement", track.name),
                "this is a bug in dvti's report assembly",
            ))
        }
    }
    Ok(part)
}

/// [`part`] of a track run directly ([`crate::exec::stiffness::run`]).
pub fn of_run(track: &ir::Track, r: &TrackRun, reports: &[Report]) -> Result<Part, ExecError> {
    part(track, r.measurement.as_ref(), &r.output, reports)
}
