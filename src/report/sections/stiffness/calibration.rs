//! Report sections of the stiffness stages: the calibration summary, flagged seats, the
//! calibrated seats (table → `tables/<id>_seats.csv`, figure along the section), the residual
//! map, and the sections of uniform tracks and stand-ins. Iteration and error tables are in
//! [`super::tables`], deflection lines in [`super::lines`].

use crate::exec::stiffness::benkelman::Measured;
use crate::exec::ExecError;
use crate::ir;
use crate::report::plot::{heat_map, line_plot, Axis, HeatMap, LinePlot, Series, SeriesStyle};
use crate::report::{Cell, Figure, Section, Table};
use crate::syntax::Span;
use dvti_fem::calibrate::Bound;
use dvti_fem::{CalibratedLayer, Calibration, CalibrationSetup};

/// What a calibration report is made from.
pub struct CalibrationReport<'a> {
    /// Id prefix of tables and figures.
    pub id: &'a str,
    /// The IR track.
    pub track: &'a ir::Track,
    /// The data.
    pub measured: &'a Measured,
    /// The calibration model.
    pub setup: &'a CalibrationSetup,
    /// The result.
    pub calibration: &'a Calibration,
    /// A note on defaults used, if any.
    pub note: Option<&'a str>,
}

/// A plot error as a stage error at the track.
pub fn plot_err(span: Span) -> impl Fn(crate::report::plot::PlotError) -> ExecError {
    move |e| ExecError::solver(span, "stiffness report figure", e)
}

/// kN/mm of N/m.
pub fn kn_mm(k: f64) -> f64 {
    k / 1e6
}

/// The method in words.
pub fn method_name(c: &Calibration) -> &'static str {
    match c.method {
        dvti_fem::calibrate::Method::Dissertation => "dissertation procedure (§5.2.3)",
        dvti_fem::calibrate::Method::LeastSquares => "least squares (Levenberg–Marquardt)",
    }
}

fn layer_name(l: CalibratedLayer) -> &'static str {
    match l {
        CalibratedLayer::Ballast => "ballast spring (fixed layers in series)",
        CalibratedLayer::BelowPad => "everything below the pad",
    }
}

/// Title suffix and status text of a result.
pub fn status(c: &Calibration) -> &'static str {
    if c.converged {
        "converged"
    } else {
        "best iterate, not converged"
    }
}

/// The calibration section: summary, flags, seats, stiffness figure, residual map, history
/// and error tables.
pub fn calibration_section(r: &CalibrationReport) -> Result<Section, ExecError> {
    let c = r.calibration;
    let title = if c.converged {
        format!("Calibration: {} ({})", r.measured.name, method_name(c))
    } else {
        format!(
            "Calibration: {} ({}), BEST ITERATE, NOT CONVERGED",
            r.measured.name,
            method_name(c)
        )
    };
    let mut s = Section::new(title).paragraph(format!(
        "Track `{}`: {} section seats calibrated against {} ({} readings), {} boundary seats \
         at each end with assumed values, rail `{}`, pad {} kN/mm; calibrated parameter: {}.",
        r.track.name,
        c.seats.len(),
        r.measured.name,
        c.points.len(),
        c.n_boundary,
        r.track.rail.name,
        crate::format::trimmed(kn_mm(c.pad_stiffness), 3),
        layer_name(c.layer)
    ));
    if let Some(note) = r.note {
        s = s.paragraph(note);
    }
    if !c.converged {
        s = s.paragraph(format!(
            "Best iterate, not converged: {}. Every value below belongs to the best iterate \
             found (lowest residual), not to a converged fit.",
            c.reason
        ));
    }
    let flagged = c.flagged_seats();
    s = s.paragraph(if flagged.is_empty() {
        "No seat reached a stiffness bound.".to_string()
    } else {
        let list: Vec<String> = flagged.iter().map(i64::to_string).collect();
        format!(
            "Seats at a stiffness bound, likely measurement errors: {}.",
            list.join(", ")
        )
    });
    s = s.table(summary_table(r));
    s = s.table(seats_table(r));
    s = s.figure(stiffness_figure(r)?);
    s = s.figure(residual_map(r)?);
    for t in super::tables::history_tables(r) {
        s = s.table(t);
    }
    for t in super::tables::error_tables(r) {
        s = s.table(t);
    }
    Ok(s)
}

fn summary_table(r: &CalibrationReport) -> Table {
    let c = r.calibration;
    let text = |q: &str, v: String| vec![Cell::text(q), Cell::text(v), Cell::Empty];
    let num =
        |q: &str, v: f64, d: u8, unit: &str| vec![Cell::text(q), Cell::num(v, d), Cell::text(unit)];
    let loads = r.measured.wheel_loads();
    let mut t = Table::new(format!("{}_summary", r.id), "Calibration summary")
        .column("quantity", None)
        .column("value", None)
        .column("unit", None)
        .row(text("method", method_name(c).into()))
        .row(text("data file", r.measured.name.clone()));
    t = match loads.as_slice() {
        [q] => t.row(num("wheel load", q / 1e3, 1, "kN")),
        _ => t.row(text("wheel loads", format!("{} levels", loads.len()))),
    };
    let initial = c.history.first().map_or(f64::NAN, |h| h.rms);
    t.row(text("calibrated parameter", layer_name(c.layer).into()))
        .row(num("section seats", c.seats.len() as f64, 0, ""))
        .row(num("boundary seats per end", c.n_boundary as f64, 0, ""))
        .row(num("readings", c.points.len() as f64, 0, ""))
        .row(num("initial RMS residual", initial * 1e3, 4, "mm"))
        .row(num("RMS residual", c.rms_residual * 1e3, 4, "mm"))
        .row(num("max |residual|", c.max_abs_residual * 1e3, 3, "mm"))
        .row(num("iterations", c.stats.iterations as f64, 0, ""))
        .row(num("rejected steps", c.stats.rejected as f64, 0, ""))
        .row(text("status", status(c).into()))
        .row(text("stop reason", c.reason.clone()))
        .row(num(
            "seats at a bound",
            c.flagged_seats().len() as f64,
            0,
            "",
        ))
        .row(num(
            "factorisations of K",
            c.stats.factorizations as f64,
            0,
            "",
        ))
}

/// The calibrated values of every track seat, boundary seats included (for the modal stage).
fn seats_table(r: &CalibrationReport) -> Table {
    let c = r.calibration;
    let setup = r.setup;
    let mut t = Table::new(
        format!("{}_seats", r.id),
        "Calibrated seats along the track (boundary seats, section, boundary seats)",
    )
    .column("role", None)
    .column("seat", None)
    .column("x", Some("m"))
    .column("calibrated layer", Some("kN/mm"))
    .column("below pad", Some("kN/mm"))
    .column("whole seat", Some("kN/mm"))
    .column("implied modulus", Some("N/mm²"))
    .column("flag", None);
    let row = |role: &str, seat: Cell, x: f64, k: f64, flag: &str| {
        vec![
            Cell::text(role),
            seat,
            Cell::num(x, 2),
            Cell::num(kn_mm(k), 3),
            Cell::num(kn_mm(setup.below_pad(k)), 3),
            Cell::num(kn_mm(setup.seat_total(k)), 3),
            Cell::num(setup.implied_modulus(k) / 1e6, 2),
            Cell::text(flag),
        ]
    };
    let nb = c.n_boundary;
    let last_x = c.seats.last().map_or(0.0, |s| s.x);
    for i in (1..=nb).rev() {
        t = t.row(row(
            "boundary",
            Cell::Empty,
            -(i as f64) * c.spacing,
            c.boundary_stiffness.0,
            "",
        ));
    }
    for s in &c.seats {
        let flag = match s.at_bound {
            Some(Bound::Lower) => "lower bound: likely measurement error",
            Some(Bound::Upper) => "upper bound: likely measurement error",
            None => "",
        };
        t = t.row(row(
            "section",
            Cell::num(s.seat as f64, 0),
            s.x,
            s.layer_stiffness,
            flag,
        ));
    }
    for i in 1..=nb {
        t = t.row(row(
            "boundary",
            Cell::Empty,
            last_x + i as f64 * c.spacing,
            c.boundary_stiffness.1,
            "",
        ));
    }
    t
}

fn stiffness_figure(r: &CalibrationReport) -> Result<Figure, ExecError> {
    let c = r.calibration;
    let total: Vec<(f64, f64)> = c
        .seats
        .iter()
        .map(|s| (s.x, kn_mm(s.total_stiffness)))
        .collect();
    let layer: Vec<(f64, f64)> = c
        .seats
        .iter()
        .map(|s| (s.x, kn_mm(s.layer_stiffness)))
        .collect();
    let flagged: Vec<(f64, f64)> = c
        .seats
        .iter()
        .filter(|s| s.at_bound.is_some())
        .map(|s| (s.x, kn_mm(s.layer_stiffness)))
        .collect();
    let mut p = LinePlot::new(
        format!("Calibrated stiffness along {}", r.measured.name),
        Axis::new("position along the section", "m"),
        Axis::new("stiffness", "kN/mm"),
    )
    .with(Series {
        style: SeriesStyle::LineAndMarkers,
        ..Series::line("whole seat", total)
    })
    .with(Series {
        style: SeriesStyle::LineAndMarkers,
        ..Series::line("calibrated layer", layer)
    });
    if !flagged.is_empty() {
        p = p.with(Series::markers(
            "at a bound (likely measurement error)",
            flagged,
        ));
    }
    let svg = line_plot(&p).map_err(plot_err(r.track.span))?;
    Ok(Figure::new(
        format!("{}_stiffness", r.id),
        format!(
            "Per-seat stiffness after calibration ({}); a change of the support (e.g. the \
             section-4 sub-ballast mat) shows as a step.",
            method_name(c)
        ),
        svg,
    ))
}

fn residual_map(r: &CalibrationReport) -> Result<Figure, ExecError> {
    let c = r.calibration;
    let rows = c.residual_map(c.spacing);
    let width = rows.first().map_or(0, |(_, v)| v.len());
    let x: Vec<f64> = rows.iter().map(|(s, _)| *s as f64).collect();
    let y: Vec<f64> = (0..width).map(|i| i as f64 * c.spacing).collect();
    let values: Vec<Vec<Option<f64>>> = (0..width)
        .map(|j| {
            rows.iter()
                .map(|(_, v)| v.get(j).copied().flatten().map(|e| e * 1e3))
                .collect()
        })
        .collect();
    let map = HeatMap::new(
        format!("Residuals, measured − simulated, {}", r.measured.name),
        Axis::plain("loaded seat"),
        Axis::new("offset from the loaded seat", "m"),
        Axis::new("residual", "mm"),
        x,
        y,
        values,
    );
    let svg = heat_map(&map).map_err(plot_err(r.track.span))?;
    Ok(Figure::new(
        format!("{}_residuals", r.id),
        "Residual map (seat × offset), measured − simulated as in Tables 27/31; grey: not \
         measured.",
        svg,
    ))
}

/// The section of a track without a stiffness source.
pub fn uniform_section(id: &str, track: &ir::Track, t: &dvti_fem::Track) -> Section {
    let seat = t.supports.first().map_or(f64::NAN, |s| s.total_stiffness());
    Section::new(format!("Track: {}", track.name))
        .paragraph(format!(
            "No stiffness source: all {} seats ({} section seats, {} boundary seats at each \
             end) as declared, whole-seat static stiffness {} kN/mm.",
            t.n_seats(),
            t.n_seats().saturating_sub(2 * track.boundary_seats),
            track.boundary_seats,
            crate::format::trimmed(kn_mm(seat), 3)
        ))
        .table(
            Table::new(format!("{id}_track"), "Declared seat")
                .column("layer", None)
                .column("stiffness", Some("kN/mm"))
                .row(vec![
                    Cell::text("pad"),
                    Cell::num(kn_mm(track.pad.stiffness), 3),
                ])
                .row(vec![
                    Cell::text("ballast"),
                    Cell::num(kn_mm(track.ballast.stiffness), 3),
                ])
                .row(vec![Cell::text("whole seat"), Cell::num(kn_mm(seat), 3)]),
        )
}

/// The section of a drawn stand-in: declared against achieved, the seats and a figure.
pub fn stand_in_section(
    id: &str,
    track: &ir::Track,
    s: &crate::exec::stiffness::StandIn,
    span: Span,
) -> Result<Section, ExecError> {
    let d = &s.declared;
    let mm = |v: f64| v * 1e3;
    let stats = Table::new(
        format!("{id}_stand_in"),
        "Stand-in: declared against simulated maximum deflection",
    )
    .column("quantity", None)
    .column("declared", Some("mm"))
    .column("simulated", Some("mm"))
    .row(vec![
        Cell::text("mean"),
        Cell::num(mm(d.mean), 3),
        Cell::num(mm(s.mean), 3),
    ])
    .row(vec![
        Cell::text("sd"),
        Cell::num(mm(d.sd), 3),
        Cell::num(mm(s.sd), 3),
    ])
    .row(vec![
        Cell::text("min"),
        Cell::Empty,
        Cell::num(mm(s.min), 3),
    ])
    .row(vec![
        Cell::text("max"),
        Cell::Empty,
        Cell::num(mm(s.max), 3),
    ]);
    let mut seats = Table::new(format!("{id}_seats"), "Stand-in seats of the section")
        .column("seat", None)
        .column("x", Some("m"))
        .column("ballast", Some("kN/mm"))
        .column("whole seat", Some("kN/mm"))
        .column("max deflection", Some("mm"));
    for (i, seat) in s.seats.iter().enumerate() {
        seats = seats.row(vec![
            Cell::num((i + 1) as f64, 0),
            Cell::num(seat.x, 2),
            Cell::num(kn_mm(seat.ballast_stiffness), 3),
            Cell::num(kn_mm(seat.total_stiffness), 3),
            Cell::num(mm(seat.max_deflection), 3),
        ]);
    }
    let p = LinePlot::new(
        format!("Stand-in stiffness of {}", track.name),
        Axis::new("position along the section", "m"),
        Axis::new("stiffness", "kN/mm"),
    )
    .with(Series::line(
        "whole seat",
        s.seats
            .iter()
            .map(|q| (q.x, kn_mm(q.total_stiffness)))
            .collect(),
    ))
    .with(Series::line(
        "ballast",
        s.seats
            .iter()
            .map(|q| (q.x, kn_mm(q.ballast_stiffness)))
            .collect(),
    ));
    let w = LinePlot::new(
        format!("Stand-in maximum deflection of {}", track.name),
        Axis::new("position along the section", "m"),
        Axis::new("maximum rail deflection", "mm"),
    )
    .with(Series {
        style: SeriesStyle::LineAndMarkers,
        ..Series::line(
            "simulated",
            s.seats
                .iter()
                .map(|q| (q.x, mm(q.max_deflection)))
                .collect(),
        )
    });
    Ok(Section::new(format!("Stand-in stiffness: {}", track.name))
        .paragraph(format!(
            "DECLARED STAND-IN, not measured data: {} seats whose static maximum deflection \
             under {} kN has mean {} mm and sd {} mm. Ballast springs drawn log-normally \
             (ChaCha8, seed {}), median {} kN/mm, log-sd σ = {}; boundary seats at the median. \
             {} FEM evaluations.",
            d.seats,
            crate::format::trimmed(d.wheel_load / 1e3, 3),
            crate::format::trimmed(mm(d.mean), 4),
            crate::format::trimmed(mm(d.sd), 4),
            d.seed,
            crate::format::fixed(kn_mm(s.median_ballast), 2),
            crate::format::fixed(s.log_sd, 4),
            s.evaluations
        ))
        .table(stats)
        .table(seats)
        .figure(Figure::new(
            format!("{id}_stiffness"),
            "Drawn per-seat stiffness.",
            line_plot(&p).map_err(plot_err(span))?,
        ))
        .figure(Figure::new(
            format!("{id}_max_deflection"),
            "Simulated static maximum deflection, wheel over each seat.",
            line_plot(&w).map_err(plot_err(span))?,
        )))
}
