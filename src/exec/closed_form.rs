//! The closed-form stage: Zimmermann (Table 1), DB 1993 (Table 2, Table 41), the §6.4 limit
//! curve, the minimum measurement length (Table 6) and λ = V/f (Table 42).
//!
//! Every result cell comes from the solver/analytic functions. Beside each computed column
//! sits the dissertation's printed value from [`reference`] (only where the analysis has the
//! dissertation's inputs) and the difference computed − printed, written with one decimal more
//! than the print: a comparison, never a result. Numbers are rounded as the dissertation
//! prints them.

use super::{ExecError, StageCtx};
use crate::analytic::{self, Db1993 as DbInput, TrainType};
use crate::ir::{self, AnalysisKind, TrainKind};
use crate::report::plot::{line_plot, Axis, LinePlot, Series};
use crate::report::{Cell, Figure, Section, Table};
use crate::syntax::Span;
use dvti_fem::{series, zimmermann, ZimmermannInput};
use dvti_signal::{excited_wavelength, minimum_measurement_length, MinLengthParams};

/// The dissertation's printed values (THESIS.md), each citing its table. Inputs are stored
/// too, so a value is only shown beside a computation with the same inputs.
pub mod reference {
    /// Table 1 (Zimmermann, 60E2, a = 600 mm, Q = 100 kN, F = 546 000 mm²), one column.
    #[derive(Debug, Clone, Copy)]
    pub struct Table1Column {
        /// Pad stiffness, kN/mm (input).
        pub pad_kn_mm: f64,
        /// Ballast stiffness, kN/mm (input; the merged cell "125").
        pub ballast_kn_mm: f64,
        /// System stiffness C, kN/mm.
        pub c_kn_mm: f64,
        /// Maximum rail deflection y0, mm.
        pub y0_mm: f64,
        /// Maximum rail-seat load S, kN.
        pub s_kn: f64,
        /// Ballast surface pressure p, N/mm².
        pub p_n_mm2: f64,
        /// σz at the bottom of 30 cm ballast, N/mm² (not reproduced: no load spreading given).
        pub sigma_z_n_mm2: f64,
    }
    /// Table 1: soft pad, stiff pad.
    pub const TABLE1: [Table1Column; 2] = [
        Table1Column {
            pad_kn_mm: 40.0,
            ballast_kn_mm: 125.0,
            c_kn_mm: 30.3,
            y0_mm: 1.17,
            s_kn: 35.5,
            p_n_mm2: 0.13,
            sigma_z_n_mm2: 0.06,
        },
        Table1Column {
            pad_kn_mm: 500.0,
            ballast_kn_mm: 125.0,
            c_kn_mm: 100.0,
            y0_mm: 0.48,
            s_kn: 47.9,
            p_n_mm2: 0.18,
            sigma_z_n_mm2: 0.09,
        },
    ];
    /// Table 1 inputs: EI of 60E2 (E = 210 000 N/mm², I = 3038 cm⁴), N·m².
    pub const TABLE1_EI: f64 = 210.0e9 * 3038.0e-8;
    /// Table 1 inputs: sleeper spacing, m.
    pub const TABLE1_SPACING: f64 = 0.6;
    /// Table 1 inputs: static wheel load, N.
    pub const TABLE1_LOAD: f64 = 100.0e3;
    /// Table 1 inputs: B70 contact area F, m².
    pub const TABLE1_AREA: f64 = 0.546;
    /// Table 2 worked example (t = 3, passenger): (Q kN, V km/h, n, max Q kN).
    pub const TABLE2: [(f64, f64, f64, f64); 2] =
        [(105.0, 160.0, 0.10, 144.8), (105.0, 300.0, 0.10, 156.4)];
    /// Table 41 (t = 3, passenger): (XYZ, V km/h, n, φ, DLF %).
    pub const TABLE41: [(&str, f64, f64, f64, f64); 5] = [
        ("611", 300.0, 0.10, 1.632, 49.0),
        ("522", 250.0, 0.10, 1.500, 45.0),
        ("333", 160.0, 0.15, 1.263, 56.9),
        ("244", 120.0, 0.20, 1.158, 69.5),
        ("154", 80.0, 0.25, 1.053, 79.0),
    ];
    /// §6.4: the limit curve gives 1.35 at 300 km/h; DB 1993 (n = 0.10, passenger) 1.489.
    pub const LIMIT_AT_300: (f64, f64, f64) = (300.0, 1.35, 1.489);
    /// Table 6 (f = 1 Hz, 8 repeats, rounded down to 50 m): (V km/h, λ m, min length m).
    pub const TABLE6: [(f64, f64, f64); 3] = [
        (160.0, 44.4, 350.0),
        (250.0, 69.4, 550.0),
        (300.0, 83.3, 650.0),
    ];
    /// Table 42 speeds, km/h.
    pub const TABLE42_SPEEDS: [f64; 7] = [80.0, 120.0, 160.0, 200.0, 250.0, 300.0, 350.0];
    /// Table 42: (f Hz, λ m per speed). The 20 Hz, 160 km/h entry is printed 2.20 (of 2.22).
    pub const TABLE42: [(f64, [f64; 7]); 2] = [
        (4.5, [4.94, 7.41, 9.88, 12.35, 15.43, 18.52, 21.60]),
        (20.0, [1.11, 1.67, 2.20, 2.78, 3.47, 4.17, 4.86]),
    ];
}

/// Runs one closed-form analysis and returns its report sections.
pub fn run(a: &ir::Analysis, ctx: &mut StageCtx) -> Result<Vec<Section>, ExecError> {
    ctx.settings(format!("closed_form.{}", a.name), &a.kind);
    let id = file_id(&a.name);
    let section = match &a.kind {
        AnalysisKind::Zimmermann(z) => zimmermann_section(&id, z, a.span)?,
        AnalysisKind::Db1993(d) => db1993_section(&id, d)?,
        AnalysisKind::LimitCurve(l) => limit_curve_section(&id, l, a.span)?,
        AnalysisKind::MinLength(m) => min_length_section(&id, m, a.span)?,
        AnalysisKind::Wavelength(w) => wavelength_section(&id, w, a.span)?,
    };
    Ok(vec![section])
}

/// A name made file-name safe for table and figure ids.
fn file_id(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    match s.chars().next() {
        Some(c) if c.is_ascii_alphanumeric() => s,
        _ => format!("a{s}"),
    }
}

/// km/h of a speed in m/s.
fn kmh(v: f64) -> f64 {
    v * 3.6
}

/// Equal within a relative tolerance (inputs matched against the dissertation's).
fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-12)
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

fn zimmermann_section(id: &str, z: &ir::Zimmermann, span: Span) -> Result<Section, ExecError> {
    let ei = z.rail.youngs_modulus * z.rail.second_moment;
    let mut results = Vec::new();
    for case in &z.cases {
        let c = series(case.pad_stiffness, case.ballast_stiffness);
        let r = zimmermann(ZimmermannInput {
            bending_stiffness: ei,
            spacing: z.spacing,
            support_stiffness: c,
            wheel_load: z.wheel_load,
        })
        .map_err(|e| ExecError::solver(case.span, "Zimmermann", e))?;
        super::check_finite(
            &[r.length, r.max_deflection, r.max_seat_load],
            "closed_form",
            "Zimmermann results",
            case.span,
        )?;
        // The printed column applies only to the dissertation's inputs.
        let same_inputs = near(ei, reference::TABLE1_EI)
            && near(z.spacing, reference::TABLE1_SPACING)
            && near(z.wheel_load, reference::TABLE1_LOAD);
        let printed = reference::TABLE1.iter().find(|p| {
            same_inputs
                && near(case.pad_stiffness, p.pad_kn_mm * 1e6)
                && near(case.ballast_stiffness, p.ballast_kn_mm * 1e6)
        });
        results.push((case, c, r, printed));
    }
    if results.is_empty() {
        return Err(ExecError::at(
            span,
            "closed_form",
            "the Zimmermann analysis has no case",
            "add at least one `case { pad_stiffness = … }`",
        ));
    }
    let mut t = Table::new(
        id,
        "Zimmermann's beam on elastic foundation (layout of Table 1)",
    )
    .column("item", None)
    .column("symbol", None)
    .column("unit", None);
    for (case, ..) in &results {
        t = compared_columns(t, &case.label, None);
    }
    let area_matches = z
        .sleeper_area
        .is_some_and(|f| near(f, reference::TABLE1_AREA));
    type Row<'a> = (&'a str, &'a str, &'a str, u8);
    let mut rows: Vec<(Row, Vec<[Cell; 3]>)> = vec![
        (("pad stiffness", "c_pad", "kN/mm", 0), vec![]),
        (("ballast stiffness", "c_ballast", "kN/mm", 0), vec![]),
        (("system stiffness", "C", "kN/mm", 1), vec![]),
        (("characteristic length", "L", "m", 3), vec![]),
        (("maximum rail deflection", "y0", "mm", 2), vec![]),
        (("maximum rail-seat load", "S", "kN", 1), vec![]),
    ];
    for (case, c, r, printed) in &results {
        let p = |f: fn(&reference::Table1Column) -> f64| printed.map(f);
        let values = [
            (case.pad_stiffness / 1e6, p(|p| p.pad_kn_mm)),
            (case.ballast_stiffness / 1e6, p(|p| p.ballast_kn_mm)),
            (c / 1e6, p(|p| p.c_kn_mm)),
            (r.length, None),
            (r.max_deflection * 1e3, p(|p| p.y0_mm)),
            (r.max_seat_load / 1e3, p(|p| p.s_kn)),
        ];
        for ((row, cells), (v, pr)) in rows.iter_mut().zip(values) {
            cells.push(compared(v, pr, row.3));
        }
    }
    if let Some(f) = z.sleeper_area {
        let cells = results
            .iter()
            .map(|(_, _, r, printed)| {
                let pr = printed.filter(|_| area_matches).map(|p| p.p_n_mm2);
                compared(r.ballast_pressure(f / 2.0) / 1e6, pr, 2)
            })
            .collect();
        rows.push((("ballast surface pressure", "p", "N/mm²", 2), cells));
    }
    for ((item, symbol, unit, _), cells) in rows {
        let mut row = vec![Cell::text(item), Cell::text(symbol), Cell::text(unit)];
        row.extend(cells.into_iter().flatten());
        t = t.row(row);
    }
    let mut s = Section::new(format!("Zimmermann: {}", id))
        .paragraph(format!(
            "Rail `{}` (EI = {:.3} MN·m²), sleeper spacing a = {} mm, static wheel load Q = {} kN. \
             C = 1/(1/c_pad + 1/c_ballast), L = (4EI·a/C)^¼, y0 = Q·a/(2·C·L), S = Q·a/(2L){}.",
            z.rail.name,
            ei / 1e6,
            crate::report::format::trimmed(z.spacing * 1e3, 3),
            crate::report::format::trimmed(z.wheel_load / 1e3, 3),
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
    for (case, _, r, _) in &results {
        let pts = (-400..=400)
            .map(|i| {
                let x = f64::from(i) * 0.01;
                (x, r.deflection(x) * 1e3)
            })
            .collect();
        plot = plot.with(Series::line(case.label.clone(), pts));
    }
    let svg = line_plot(&plot).map_err(|e| ExecError::solver(span, "Zimmermann figure", e))?;
    Ok(s.table(t).figure(Figure::new(
        format!("{id}_deflection"),
        "Winkler deflection line w(x) = y0·e^(−|x|/L)·(cos(|x|/L) + sin(|x|/L)) per case.",
        svg,
    )))
}

fn train_type(t: TrainKind) -> TrainType {
    match t {
        TrainKind::Passenger => TrainType::Passenger,
        TrainKind::Freight => TrainType::Freight,
    }
}

fn db1993_section(id: &str, d: &ir::Db1993) -> Result<Section, ExecError> {
    let train = train_type(d.train);
    let passenger_t3 = train == TrainType::Passenger && near(d.t, 3.0);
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
    let mut cited = Vec::new();
    for case in &d.cases {
        let v = kmh(case.speed);
        let r = analytic::db1993(&DbInput {
            // Without a declared load the factors do not depend on Q; 1 N keeps the formula's domain.
            static_wheel_load_n: d.wheel_load.unwrap_or(1.0),
            speed_kmh: v,
            t: d.t,
            n: case.n,
            train,
        })
        .map_err(|e| ExecError::solver(case.span, "DB 1993", e))?;
        let t41 = reference::TABLE41
            .iter()
            .find(|p| passenger_t3 && near(v, p.1) && near(case.n, p.2));
        let t2 = reference::TABLE2.iter().find(|p| {
            passenger_t3
                && d.wheel_load.is_some_and(|q| near(q, p.0 * 1e3))
                && near(v, p.1)
                && near(case.n, p.2)
        });
        if t41.is_some() && !cited.contains(&"Table 41") {
            cited.push("Table 41");
        }
        if t2.is_some() && !cited.contains(&"Table 2") {
            cited.push("Table 2");
        }
        let mut row = vec![
            Cell::text(case.label.clone()),
            Cell::num(v, 0),
            Cell::num(d.t, 1),
            Cell::num(case.n, 2),
        ];
        row.extend(compared(r.phi, t41.map(|p| p.3), 3));
        row.extend(compared(r.dlf * 100.0, t41.map(|p| p.4), 1));
        row.push(Cell::num(r.dynamic_factor, 3));
        if let Some(q) = d.wheel_load {
            row.push(Cell::num(q / 1e3, 1));
            row.extend(compared(r.max_wheel_load_n / 1e3, t2.map(|p| p.3), 1));
        }
        t = t.row(row);
    }
    let train_text = match train {
        TrainType::Passenger => "passenger trains: φ = 1 + (V − 60)/380",
        TrainType::Freight => "freight trains: φ = 1 + (V − 60)/160",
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
    Ok(Section::new(format!("DB 1993: {id}"))
        .paragraph(format!(
            "max Q = Q·(1 + t·n·φ), DLF = t·n·φ; {train_text} for V > 60 km/h, φ = 1 below."
        ))
        .paragraph(printed)
        .table(t))
}

fn limit_curve_section(id: &str, l: &ir::LimitCurve, span: Span) -> Result<Section, ExecError> {
    let err = |e: analytic::AnalyticError| ExecError::solver(span, "§6.4 limit curve", e);
    let db = |v: f64| {
        analytic::db1993(&DbInput {
            static_wheel_load_n: 1.0,
            speed_kmh: v,
            t: analytic::T_99_7,
            n: analytic::TrackQuality::VeryGood.n(),
            train: TrainType::Passenger,
        })
    };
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
    let (v_ref, limit_ref, db_ref) = reference::LIMIT_AT_300;
    for &speed in &l.speeds {
        let v = kmh(speed);
        let r = analytic::limit_curve(l.wheel_load.unwrap_or(1.0), v).map_err(err)?;
        let d = db(v).map_err(err)?;
        let at_ref = near(v, v_ref);
        let mut row = vec![Cell::num(v, 0)];
        row.extend(compared(r.dynamic_factor, at_ref.then_some(limit_ref), 2));
        row.push(Cell::num(r.dlf * 100.0, 1));
        if l.wheel_load.is_some() {
            row.push(Cell::num(r.max_wheel_load_n / 1e3, 1));
        }
        row.extend(compared(d.dynamic_factor, at_ref.then_some(db_ref), 3));
        t = t.row(row);
    }
    // Smooth curves over the whole range of validity, 1 km/h steps.
    let (mut limit_pts, mut db_pts) = (Vec::new(), Vec::new());
    for v in (analytic::LIMIT_CURVE_MIN_KMH as i32)..=(analytic::LIMIT_CURVE_MAX_KMH as i32) {
        let v = f64::from(v);
        limit_pts.push((
            v,
            analytic::limit_curve(1.0, v).map_err(err)?.dynamic_factor,
        ));
        db_pts.push((v, db(v).map_err(err)?.dynamic_factor));
    }
    let declared: Vec<(f64, f64)> = l
        .speeds
        .iter()
        .filter_map(|&s| {
            analytic::limit_curve(1.0, kmh(s))
                .ok()
                .map(|r| (kmh(s), r.dynamic_factor))
        })
        .collect();
    let plot = LinePlot::new(
        "Limit curve (§6.4) and DB 1993, very good track, passenger",
        Axis::new("speed", "km/h"),
        Axis::plain("max Q / Q"),
    )
    .with(Series::line(
        "limit curve 1 + (V² + 128000)/625000",
        limit_pts,
    ))
    .with(Series::line("DB 1993, n = 0.10, t = 3", db_pts))
    .with(Series::markers("declared speeds", declared));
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

fn min_length_section(id: &str, m: &ir::MinLength, span: Span) -> Result<Section, ExecError> {
    let params = MinLengthParams {
        frequency_hz: m.car_body_frequency,
        repeats: f64::from(m.repeats),
        rounding_m: m.round_down_to,
    };
    let table6 = near(m.car_body_frequency, 1.0) && m.repeats == 8 && near(m.round_down_to, 50.0);
    let mut t =
        Table::new(id, "Minimum measurement length (layout of Table 6)").column("V", Some("km/h"));
    t = compared_columns(t, "λ = V/f", Some("m"));
    t = t.column("repeats·λ", Some("m"));
    t = compared_columns(t, "minimum length", Some("m"));
    for &speed in &m.speeds {
        let r = minimum_measurement_length(speed, &params)
            .map_err(|e| ExecError::solver(span, "minimum measurement length", e))?;
        let v = kmh(speed);
        let printed = reference::TABLE6.iter().find(|p| table6 && near(v, p.0));
        let mut row = vec![Cell::num(v, 0)];
        row.extend(compared(r.wavelength_m, printed.map(|p| p.1), 1));
        row.push(Cell::num(r.exact_length_m, 1));
        row.extend(compared(r.length_m, printed.map(|p| p.2), 0));
        t = t.row(row);
    }
    Ok(Section::new(format!("Minimum measurement length: {id}"))
        .paragraph(format!(
            "λ = V/f with f = {} Hz; the record must hold {} wavelengths, rounded down to {} m. \
             Printed values: dissertation Table 6 (f = 1 Hz, 8 repeats, 50 m).",
            crate::report::format::trimmed(m.car_body_frequency, 3),
            m.repeats,
            crate::report::format::trimmed(m.round_down_to, 3)
        ))
        .table(t))
}

fn wavelength_section(id: &str, w: &ir::Wavelength, span: Span) -> Result<Section, ExecError> {
    let mut t = Table::new(
        id,
        "Wavelength excited by a vehicle frequency, λ = V/f (layout of Table 42)",
    )
    .column("V", Some("km/h"));
    for &f in &w.frequencies {
        t = compared_columns(
            t,
            &format!("λ at {} Hz", crate::report::format::trimmed(f, 3)),
            Some("m"),
        );
    }
    for &speed in &w.speeds {
        let v = kmh(speed);
        let mut row = vec![Cell::num(v, 0)];
        for &f in &w.frequencies {
            let l =
                excited_wavelength(speed, f).map_err(|e| ExecError::solver(span, "λ = V/f", e))?;
            let printed =
                reference::TABLE42
                    .iter()
                    .find(|p| near(f, p.0))
                    .and_then(|(_, values)| {
                        let i = reference::TABLE42_SPEEDS.iter().position(|s| near(v, *s))?;
                        values.get(i).copied()
                    });
            row.extend(compared(l, printed, 2));
        }
        t = t.row(row);
    }
    Ok(Section::new(format!("Excited wavelength: {id}"))
        .paragraph(
            "λ = V/f. Printed values: dissertation Table 42 (4.5 and 20 Hz); its 160 km/h, 20 Hz \
             entry 2.20 is the text's rounding of 2.22.",
        )
        .table(t))
}
