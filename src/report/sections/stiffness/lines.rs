//! Measured against simulated deflection lines of selected seats (style of Figures 30/31):
//! the worst-fitting and a typical seat, plus seats 10 and 12 (the dissertation's) when
//! present, as the track stage drew them ([`crate::exec::stiffness::lines`]).

use super::calibration::{method_name, plot_err, CalibrationReport};
use crate::exec::stiffness::DeflectionLine;
use crate::exec::ExecError;
use crate::report::plot::{line_plot, Axis, LinePlot, Series, SeriesStyle};
use crate::report::{Cell, Figure, Section, Table};

/// The deflection-lines section.
pub fn deflection_lines_section(
    r: &CalibrationReport,
    lines: &Result<Vec<DeflectionLine>, String>,
) -> Result<Section, ExecError> {
    let c = r.calibration;
    let span = r.track.span;
    let lines = lines
        .as_ref()
        .map_err(|e| ExecError::solver(span, "deflection lines", e))?;
    let initial = c.dissertation.as_ref().map(|d| &d.initial_errors);
    let mut s = Section::new(format!("Deflection lines: {}", r.measured.name)).paragraph(format!(
        "Measured (markers) against simulated deflection lines after calibration ({}){}; \
         positive = downward, offsets in the measuring direction of the file.",
        method_name(c),
        if initial.is_some() {
            " and after the initial condition (as Figure 30)"
        } else {
            ""
        }
    ));
    let mut t = Table::new(format!("{}_lines", r.id), "Seats drawn")
        .column("loaded seat", None)
        .column("why", None)
        .column("readings", None)
        .column("RMS residual", Some("mm"))
        .column("max |residual|", Some("mm"));
    for line in lines {
        let seat = line.seat;
        t = t.row(vec![
            Cell::num(seat as f64, 0),
            Cell::text(line.why.join(", ")),
            Cell::num(line.readings as f64, 0),
            Cell::num(line.rms * 1e3, 4),
            Cell::num(line.max * 1e3, 3),
        ]);
        let Some(curves) = &line.curves else {
            continue;
        };
        let mut plot = LinePlot::new(
            format!("Seat {seat}: measured and simulated deflection line"),
            Axis::new("distance from the loaded seat", "m"),
            Axis::new("rail deflection", "mm"),
        )
        .with(Series::markers("measured", curves.measured.clone()))
        .with(Series::line(
            format!("simulated, {}", super::calibration::status(c)),
            curves.simulated.clone(),
        ));
        if let Some(first) = &curves.initial {
            plot = plot.with(Series {
                style: SeriesStyle::LineAndMarkers,
                ..Series::line("simulated, initial condition", first.clone())
            });
        }
        let svg = line_plot(&plot).map_err(plot_err(span))?;
        s = s.figure(Figure::new(
            format!("{}_line_{seat}", r.id),
            format!("Seat {seat} ({}).", line.why.join(", ")),
            svg,
        ));
    }
    Ok(s.table(t))
}
