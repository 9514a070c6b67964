//! The closed-form tables in the dissertation's layouts: Zimmermann (Table 1), DB 1993
//! (Tables 2 and 41), the §6.4 limit curve, the minimum measurement length (Table 6) and
//! λ = V/f (Table 42).
//!
//! Beside each computed column sits the dissertation's printed value (where the analysis has
//! its inputs) and the difference computed − printed, written with one decimal more than the
//! print. Numbers are rounded as the dissertation prints them.

use super::file_id;
use crate::exec::closed_form::{reference, ZimmermannCase};
use crate::exec::closed_form::{ClosedFormOutput, Db1993Case, LimitCurveRow, MinLengthRow};
use crate::exec::ExecError;
use crate::format::trimmed;
use crate::ir::{self, AnalysisKind};
use crate::report::plot::{line_plot, Axis, LinePlot, Series};
use crate::report::{Cell, Figure, Section, Table};
use crate::syntax::Span;

/// The section of one analysis.
pub fn sections(a: &ir::Analysis, out: &ClosedFormOutput) -> Result<Vec<Section>, ExecError> {
    let id = file_id(&a.name, 'a');
    let section = match (&a.kind, out) {
        (AnalysisKind::Zimmermann(z), ClosedFormOutput::Zimmermann { .. }) => {
            zimmermann_section(&id, z, out, a.span)?
        }
        (AnalysisKind::Db1993(d), ClosedFormOutput::Db1993 { cases, cited }) => {
            db1993_section(&id, d, cases, cited)
        }
        (AnalysisKind::LimitCurve(l), ClosedFormOutput::LimitCurve { .. }) => {
            limit_curve_section(&id, l, out, a.span)?
        }
        (AnalysisKind::MinLength(m), ClosedFormOutput::MinLength { rows }) => {
            min_length_section(&id, m, rows)
        }
        (AnalysisKind::Wavelength(w), ClosedFormOutput::Wavelength { rows }) => {
            wavelength_section(&id, w, rows)
        }
        _ => {
            return Err(ExecError::at(
                a.span,
                "internal",
                format!("analysis `{}`: the output is of another kind", a.name),
                "this is a bug in dvti's report dispatch",
            ))
        }
    };
    Ok(vec![section])
}

/// The computed cell, the printed cell and their difference (one decimal more than printed).
fn compared(value: f64, printed: Option<f64>, decimals: u8) -> [Cell; 3] {
    match printed {
        Some(p) => [
            Cell::num(value, decimals),
            Cell::num(p, decimals),
            Cell::num(value - p, decimals + 1),
        ],
        None => [Cell::num(value, decimals), Cell::Empty, Cell::Empty],
    }
}

/// Adds the three columns of a compared quantity.
fn compared_columns(t: Table, name: &str, unit: Option<&str>) -> Table {
    t.column(name, unit)
        .column(format!("{name} dissertation (printed)"), unit)
        .column(format!("{name} difference"), unit)
}

fn zimmermann_table(
    id: &str,
    cases: &[ZimmermannCase],
    area_matches: bool,
    with_pressure: bool,
) -> Table {
    let mut t = Table::new(
        id,
        "Zimmermann's beam on elastic foundation (layout of Table 1)",
    )
    .column("item", None)
    .column("symbol", None)
    .column("unit", None);
    for case in cases {
        t = compared_columns(t, &case.label, None);
    }
    type Row<'a> = (&'a str, &'a str, &'a str, u8);
    let mut rows: Vec<(Row, Vec<[Cell; 3]>)> = vec![
        (("pad stiffness", "c_pad", "kN/mm", 0), vec![]),
        (("ballast stiffness", "c_ballast", "kN/mm", 0), vec![]),
        (("system stiffness", "C", "kN/mm", 1), vec![]),
        (("characteristic length", "L", "m", 3), vec![]),
        (("maximum rail deflection", "y0", "mm", 2), vec![]),
        (("maximum rail-seat load", "S", "kN", 1), vec![]),
    ];
    for case in cases {
        let r = &case.result;
        let p = |f: fn(&reference::Table1Column) -> f64| case.printed.as_ref().map(f);
        let values = [
            (case.pad_stiffness / 1e6, p(|p| p.pad_kn_mm)),
            (case.ballast_stiffness / 1e6, p(|p| p.ballast_kn_mm)),
            (case.system_stiffness / 1e6, p(|p| p.c_kn_mm)),
            (r.length, None),
            (r.max_deflection * 1e3, p(|p| p.y0_mm)),
            (r.max_seat_load / 1e3, p(|p| p.s_kn)),
        ];
        for ((row, cells), (v, pr)) in rows.iter_mut().zip(values) {
            cells.push(compared(v, pr, row.3));
        }
    }
    if with_pressure {
        let cells = cases
            .iter()
            .map(|c| {
                let pr = c.printed.filter(|_| area_matches).map(|p| p.p_n_mm2);
                compared(c.pressure.unwrap_or(f64::NAN) / 1e6, pr, 2)
            })
            .collect();
        rows.push((("ballast surface pressure", "p", "N/mm²", 2), cells));
    }
    for ((item, symbol, unit, _), cells) in rows {
        let mut row = vec![Cell::text(item), Cell::text(symbol), Cell::text(unit)];
        row.extend(cells.into_iter().flatten());
        t = t.row(row);
    }
    t
}

fn zimmermann_section(
    id: &str,
    z: &ir::Zimmermann,
    out: &ClosedFormOutput,
    span: Span,
) -> Result<Section, ExecError> {
    let ClosedFormOutput::Zimmermann {
        bending_stiffness: ei,
        area_matches,
        cases,
    } = out
    else {
        return Ok(Section::new(format!("Zimmermann: {id}")));
    };
    let t = zimmermann_table(id, cases, *area_matches, z.sleeper_area.is_some());
    let mut s = Section::new(format!("Zimmermann: {}", id))
        .paragraph(format!(
            "Rail `{}` (EI = {:.3} MN·m²), sleeper spacing a = {} mm, static wheel load Q = {} kN. \
             C = 1/(1/c_pad + 1/c_ballast), L = (4EI·a/C)^¼, y0 = Q·a/(2·C·L), S = Q·a/(2L){}.",
            z.rail.name,
            ei / 1e6,
            trimmed(z.spacing * 1e3, 3),
            trimmed(z.wheel_load / 1e3, 3),
            if z.sleeper_area.is_some() { ", p = S/(F/2)" } else { "" }
        ))
        .paragraph(
            "Printed values: dissertation Table 1, shown only for columns with its inputs. The \
             table prints S truncated (35.58 → 35.5, 47.96 → 47.9), hence differences below \
             0.1 kN.",
        )
        .paragraph(
            "σz at the bottom of 30 cm ballast (Table 1: 0.06 / 0.09 N/mm²) is left out: it needs \
             a load-spreading assumption that the dissertation does not state (it names only \
             \"half space theory\"), the scenario declares none, and dvti does not fit one to \
             the two printed numbers.",
        );
    if z.sleeper_area.is_none() {
        s = s
            .paragraph("No sleeper contact area F is declared, so the pressure row p is left out.");
    }
    let mut plot = LinePlot::new(
        "Zimmermann deflection lines (style of Figure 3)",
        Axis::new("distance from the load", "m"),
        Axis::new("rail deflection (positive downward)", "mm"),
    );
    for case in cases {
        plot = plot.with(Series::line(case.label.clone(), case.line.clone()));
    }
    let svg = line_plot(&plot).map_err(|e| ExecError::solver(span, "Zimmermann figure", e))?;
    Ok(s.table(t).figure(Figure::new(
        format!("{id}_deflection"),
        "Winkler deflection line w(x) = y0·e^(−|x|/L)·(cos(|x|/L) + sin(|x|/L)) per case.",
        svg,
    )))
}

fn db1993_section(id: &str, d: &ir::Db1993, cases: &[Db1993Case], cited: &[&str]) -> Section {
    let mut t = Table::new(
        id,
        "DB 1993 maximum wheel load max Q = Q·(1 + t·n·φ) (layout of Tables 2 and 41)",
    )
    .column("case", None)
    .column("V", Some("km/h"))
    .column("t", None)
    .column("n", None);
    t = compared_columns(t, "φ", None);
    t = compared_columns(t, "DLF", Some("%"));
    t = t.column("1 + t·n·φ", None);
    if d.wheel_load.is_some() {
        t = t.column("Q", Some("kN"));
        t = compared_columns(t, "max Q", Some("kN"));
    }
    for case in cases {
        let r = &case.result;
        let mut row = vec![
            Cell::text(case.label.clone()),
            Cell::num(case.speed_kmh, 0),
            Cell::num(d.t, 1),
            Cell::num(case.n, 2),
        ];
        row.extend(compared(r.phi, case.table41.map(|p| p.0), 3));
        row.extend(compared(r.dlf * 100.0, case.table41.map(|p| p.1), 1));
        row.push(Cell::num(r.dynamic_factor, 3));
        if let Some(q) = d.wheel_load {
            row.push(Cell::num(q / 1e3, 1));
            row.extend(compared(r.max_wheel_load_n / 1e3, case.table2, 1));
        }
        t = t.row(row);
    }
    let train_text = match d.train {
        ir::TrainKind::Passenger => "passenger trains: φ = 1 + (V − 60)/380",
        ir::TrainKind::Freight => "freight trains: φ = 1 + (V − 60)/160",
    };
    let printed = if cited.is_empty() {
        "No case has the inputs of a dissertation table, so no printed values are shown."
            .to_string()
    } else {
        format!(
            "Printed values: dissertation {} (Table 41 prints DLF from the rounded φ, so it \
             differs from t·n·φ by up to 0.1 %-points).",
            cited.join(" and ")
        )
    };
    Section::new(format!("DB 1993: {id}"))
        .paragraph(format!(
            "max Q = Q·(1 + t·n·φ), DLF = t·n·φ; {train_text} for V > 60 km/h, φ = 1 below."
        ))
        .paragraph(printed)
        .table(t)
}

fn limit_curve_table(id: &str, l: &ir::LimitCurve, rows: &[LimitCurveRow]) -> Table {
    let mut t = Table::new(
        id,
        "Proposed limit curve of §6.4 against DB 1993 (very good track, passenger)",
    )
    .column("V", Some("km/h"));
    t = compared_columns(t, "limit curve max Q/Q", None);
    t = t.column("limit curve DLF", Some("%"));
    if l.wheel_load.is_some() {
        t = t.column("limit curve max Q", Some("kN"));
    }
    t = compared_columns(t, "DB 1993 max Q/Q", None);
    let (_, limit_ref, db_ref) = reference::LIMIT_AT_300;
    for r in rows {
        let mut row = vec![Cell::num(r.speed_kmh, 0)];
        row.extend(compared(
            r.limit.dynamic_factor,
            r.at_reference.then_some(limit_ref),
            2,
        ));
        row.push(Cell::num(r.limit.dlf * 100.0, 1));
        if l.wheel_load.is_some() {
            row.push(Cell::num(r.limit.max_wheel_load_n / 1e3, 1));
        }
        row.extend(compared(
            r.db1993.dynamic_factor,
            r.at_reference.then_some(db_ref),
            3,
        ));
        t = t.row(row);
    }
    t
}

fn limit_curve_section(
    id: &str,
    l: &ir::LimitCurve,
    out: &ClosedFormOutput,
    span: Span,
) -> Result<Section, ExecError> {
    let ClosedFormOutput::LimitCurve {
        rows,
        limit_curve,
        db1993_curve,
        declared,
    } = out
    else {
        return Ok(Section::new(format!("Limit curve: {id}")));
    };
    let t = limit_curve_table(id, l, rows);
    let plot = LinePlot::new(
        "Limit curve (§6.4) and DB 1993, very good track, passenger",
        Axis::new("speed", "km/h"),
        Axis::plain("max Q / Q"),
    )
    .with(Series::line(
        "limit curve 1 + (V² + 128000)/625000",
        limit_curve.clone(),
    ))
    .with(Series::line(
        "DB 1993, n = 0.10, t = 3",
        db1993_curve.clone(),
    ))
    .with(Series::markers("declared speeds", declared.clone()));
    let svg = line_plot(&plot).map_err(|e| ExecError::solver(span, "limit curve figure", e))?;
    Ok(Section::new(format!("Limit curve: {id}"))
        .paragraph(
            "max Q = Q·(1 + (V² + 128000)/625000), V in km/h, valid for straight track at \
             60 ≤ V ≤ 300 km/h (§6.4). Printed values: §6.4 gives 1.35 at 300 km/h and quotes \
             DB 1993 with n = 0.10 at 1.489.",
        )
        .table(t)
        .figure(Figure::new(
            format!("{id}_curve"),
            "The §6.4 limit curve lies below DB 1993 for very good track over the whole range.",
            svg,
        )))
}

fn min_length_section(id: &str, m: &ir::MinLength, rows: &[MinLengthRow]) -> Section {
    let mut t =
        Table::new(id, "Minimum measurement length (layout of Table 6)").column("V", Some("km/h"));
    t = compared_columns(t, "λ = V/f", Some("m"));
    t = t.column("repeats·λ", Some("m"));
    t = compared_columns(t, "minimum length", Some("m"));
    for r in rows {
        let mut row = vec![Cell::num(r.speed_kmh, 0)];
        row.extend(compared(r.result.wavelength_m, r.printed.map(|p| p.0), 1));
        row.push(Cell::num(r.result.exact_length_m, 1));
        row.extend(compared(r.result.length_m, r.printed.map(|p| p.1), 0));
        t = t.row(row);
    }
    Section::new(format!("Minimum measurement length: {id}"))
        .paragraph(format!(
            "λ = V/f with f = {} Hz; the record must hold {} wavelengths, rounded down to {} m. \
             Printed values: dissertation Table 6 (f = 1 Hz, 8 repeats, 50 m).",
            trimmed(m.car_body_frequency, 3),
            m.repeats,
            trimmed(m.round_down_to, 3)
        ))
        .table(t)
}

fn wavelength_section(
    id: &str,
    w: &ir::Wavelength,
    rows: &[crate::exec::closed_form::WavelengthRow],
) -> Section {
    let mut t = Table::new(
        id,
        "Wavelength excited by a vehicle frequency, λ = V/f (layout of Table 42)",
    )
    .column("V", Some("km/h"));
    for &f in &w.frequencies {
        t = compared_columns(t, &format!("λ at {} Hz", trimmed(f, 3)), Some("m"));
    }
    for (v, cells) in rows {
        let mut row = vec![Cell::num(*v, 0)];
        for (l, printed) in cells {
            row.extend(compared(*l, *printed, 2));
        }
        t = t.row(row);
    }
    Section::new(format!("Excited wavelength: {id}"))
        .paragraph(
            "λ = V/f. Printed values: dissertation Table 42 (4.5 and 20 Hz); its 160 km/h, 20 Hz \
             entry 2.20 is the text's rounding of 2.22.",
        )
        .table(t)
}
