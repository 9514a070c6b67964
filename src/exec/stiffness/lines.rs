//! Measured against simulated deflection lines of selected seats (style of Figures 30/31):
//! the worst-fitting and a typical seat, plus seats 10 and 12 (the dissertation's) when
//! present. The simulated line is the calibrated FEM track's static solution with the wheel
//! over the seat, sampled between the measured offsets; for the dissertation's procedure the
//! initial condition's values (measured − Table 27-style error) are drawn too.

use super::report::{method_name, plot_err, CalibrationReport};
use crate::exec::ExecError;
use crate::report::plot::{line_plot, Axis, LinePlot, Series, SeriesStyle};
use crate::report::{Cell, Figure, Section, Table};
use dvti_fem::calibrate::PointResult;
use dvti_fem::{PointLoad, StaticSolver};
use std::collections::BTreeMap;

/// Samples of the simulated line per seat spacing.
const SAMPLES_PER_BAY: usize = 8;

/// Per loaded seat: its points, RMS and max |residual|.
fn per_seat(points: &[PointResult]) -> BTreeMap<i64, (Vec<&PointResult>, f64, f64)> {
    let mut m: BTreeMap<i64, Vec<&PointResult>> = BTreeMap::new();
    for p in points {
        m.entry(p.loaded_seat).or_default().push(p);
    }
    m.into_iter()
        .map(|(s, v)| {
            let n = v.len().max(1) as f64;
            let rms = (v.iter().map(|p| p.residual * p.residual).sum::<f64>() / n).sqrt();
            let max = v.iter().map(|p| p.residual.abs()).fold(0.0, f64::max);
            (s, (v, rms, max))
        })
        .collect()
}

/// The seats to draw, with why: worst, typical (median RMS), 10 and 12.
fn selection(
    seats: &BTreeMap<i64, (Vec<&PointResult>, f64, f64)>,
) -> Vec<(i64, Vec<&'static str>)> {
    let mut chosen: BTreeMap<i64, Vec<&'static str>> = BTreeMap::new();
    let worst = seats
        .iter()
        .max_by(|a, b| a.1 .2.total_cmp(&b.1 .2).then(b.0.cmp(a.0)))
        .map(|(s, _)| *s);
    let mut by_rms: Vec<(i64, f64)> = seats
        .iter()
        .filter(|(_, v)| v.0.len() > 1)
        .map(|(s, v)| (*s, v.1))
        .collect();
    by_rms.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let typical = by_rms.get(by_rms.len() / 2).map(|(s, _)| *s);
    if let Some(s) = worst {
        chosen.entry(s).or_default().push("worst fit");
    }
    if let Some(s) = typical {
        chosen
            .entry(s)
            .or_default()
            .push("typical fit (median RMS)");
    }
    for s in [10, 12] {
        if seats.contains_key(&s) {
            chosen.entry(s).or_default().push("Figures 30/31");
        }
    }
    chosen.into_iter().collect()
}

/// The deflection-lines section.
pub fn deflection_lines_section(r: &CalibrationReport) -> Result<Section, ExecError> {
    let c = r.calibration;
    let span = r.track.span;
    let seats = per_seat(&c.points);
    let chosen = selection(&seats);
    let track = c
        .track(r.setup, 0.0)
        .map_err(|e| ExecError::solver(span, "deflection lines", e))?;
    let mut solver = StaticSolver::new(&track, &r.setup.mesh)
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
    for (seat, why) in &chosen {
        let Some((points, rms, max)) = seats.get(seat) else {
            continue;
        };
        t = t.row(vec![
            Cell::num(*seat as f64, 0),
            Cell::text(why.join(", ")),
            Cell::num(points.len() as f64, 0),
            Cell::num(rms * 1e3, 4),
            Cell::num(max * 1e3, 3),
        ]);
        let Some(cal) = c.seats.iter().find(|q| q.seat == *seat) else {
            continue;
        };
        let direction = points
            .iter()
            .find(|p| p.measured_seat != p.loaded_seat)
            .map_or(1.0, |p| {
                if p.measured_seat > p.loaded_seat {
                    1.0
                } else {
                    -1.0
                }
            });
        let force = points.first().map_or(f64::NAN, |p| p.wheel_load);
        let reach = points.iter().map(|p| p.offset).fold(c.spacing, f64::max);
        let sol = solver
            .solve(&[PointLoad { x: cal.x, force }])
            .map_err(|e| ExecError::solver(span, "deflection lines", e))?;
        let steps = (reach / c.spacing * SAMPLES_PER_BAY as f64).round() as usize;
        let simulated: Vec<(f64, f64)> = (0..=steps)
            .filter_map(|i| {
                let off = i as f64 * c.spacing / SAMPLES_PER_BAY as f64;
                solver
                    .deflection_at(&sol.u, cal.x + direction * off)
                    .map(|w| (off, w * 1e3))
            })
            .collect();
        let mut measured: Vec<(f64, f64)> = points
            .iter()
            .map(|p| (p.offset, p.measured * 1e3))
            .collect();
        measured.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut plot = LinePlot::new(
            format!("Seat {seat}: measured and simulated deflection line"),
            Axis::new("distance from the loaded seat", "m"),
            Axis::new("rail deflection", "mm"),
        )
        .with(Series::markers("measured", measured))
        .with(Series::line(
            format!("simulated, {}", super::report::status(c)),
            simulated,
        ));
        if let Some(row) = initial.and_then(|t| t.rows.iter().find(|(s, _)| s == seat)) {
            let mut first: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|p| {
                    let i = (p.offset / c.spacing).round() as usize;
                    let e = row.1.get(i).copied().flatten()?;
                    Some((p.offset, (p.measured - e) * 1e3))
                })
                .collect();
            first.sort_by(|a, b| a.0.total_cmp(&b.0));
            plot = plot.with(Series {
                style: SeriesStyle::LineAndMarkers,
                ..Series::line("simulated, initial condition", first)
            });
        }
        let svg = line_plot(&plot).map_err(plot_err(span))?;
        s = s.figure(Figure::new(
            format!("{}_line_{seat}", r.id),
            format!("Seat {seat} ({}).", why.join(", ")),
            svg,
        ));
    }
    Ok(s.table(t))
}
