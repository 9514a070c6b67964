//! Iteration history (Table 30 layout for the dissertation's procedure, RMS per iteration for
//! least squares) and error tables in the layout of Tables 27 and 31, with the dissertation's
//! printed values beside ours for its own data set (section 4, inside rail, 85 kN).

use super::calibration::CalibrationReport;
use crate::exec::stiffness::reference;
use crate::report::{Cell, Table};
use dvti_fem::calibrate::dissertation::SeatOffsetTable;

fn mm(v: f64) -> f64 {
    v * 1e3
}

/// The iteration history table(s).
pub fn history_tables(r: &CalibrationReport) -> Vec<Table> {
    let c = r.calibration;
    let id = r.id;
    let Some(det) = &c.dissertation else {
        let mut t = Table::new(format!("{id}_iterations"), "Least-squares iterations")
            .column("iteration", None)
            .column("RMS residual", Some("mm"))
            .column("max |residual|", Some("mm"))
            .column("cost", Some("mm²"))
            .column("damping λ", None);
        for h in &c.history {
            t = t.row(vec![
                Cell::num(h.iteration as f64, 0),
                Cell::num(mm(h.rms), 4),
                Cell::num(mm(h.max_abs), 3),
                Cell::num(h.cost, 6),
                Cell::text(crate::format::significant(h.lambda, 3)),
            ]);
        }
        return vec![t];
    };
    let load = r.measured.wheel_load();
    let printed: Option<(&[usize], &str)> = r
        .measured
        .reference()
        .filter(|p| p.at_load(load))
        .and_then(|p| p.table30.as_ref())
        .map(|t| (&t.changes[..], t.rail));
    let caption = match printed {
        Some((_, rail)) => format!("Number of differences > 0.01 mm between iterations (layout of Table 30; printed: {rail})"),
        None => "Number of differences > 0.01 mm between iterations (layout of Table 30)".into(),
    };
    let mut t = Table::new(format!("{id}_iterations"), caption)
        .column("between iterations", None)
        .column("differences > 0.01 mm", None)
        .column("dissertation (printed)", None)
        .column("difference", None)
        .column("RMS residual after", Some("mm"))
        .column("max |residual| after", Some("mm"));
    if let Some(h) = c.history.first() {
        t = t.row(vec![
            Cell::text("initial condition"),
            Cell::Empty,
            Cell::Empty,
            Cell::Empty,
            Cell::num(mm(h.rms), 4),
            Cell::num(mm(h.max_abs), 3),
        ]);
    }
    for (i, &n) in det.changes.iter().enumerate() {
        let p = printed.and_then(|(v, _)| v.get(i)).copied();
        let h = c.history.get(i + 1);
        t = t.row(vec![
            Cell::text(format!("{} and {}", i + 1, i)),
            Cell::num(n as f64, 0),
            p.map_or(Cell::Empty, |p| Cell::num(p as f64, 0)),
            p.map_or(Cell::Empty, |p| Cell::num(n as f64 - p as f64, 0)),
            h.map_or(Cell::Empty, |h| Cell::num(mm(h.rms), 4)),
            h.map_or(Cell::Empty, |h| Cell::num(mm(h.max_abs), 3)),
        ]);
    }
    let total = printed.map(|_| reference::TABLE30_TOTAL);
    t = t.row(vec![
        Cell::text("total compared values"),
        Cell::num(det.compared_values as f64, 0),
        total.map_or(Cell::Empty, |p| Cell::num(p as f64, 0)),
        total.map_or(Cell::Empty, |p| {
            Cell::num(det.compared_values as f64 - p as f64, 0)
        }),
        Cell::Empty,
        Cell::Empty,
    ]);
    // Beside the printed Table 30 it is one of the calibration's headline results.
    if printed.is_some() {
        t = t.headline();
    }
    vec![t]
}

/// A seat × offset table (mm, 2 decimals as printed); rows without any value are left out.
fn seat_offset_table(
    id: String,
    caption: String,
    rows: &[(i64, Vec<Option<f64>>)],
    spacing: f64,
    measured_max: Option<&dyn Fn(i64) -> Option<f64>>,
) -> Table {
    let width = rows.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
    let mut t = Table::new(id, caption).column("loaded seat", None);
    for i in 0..width {
        t = t.column(
            format!("{} m", crate::format::fixed(i as f64 * spacing, 1)),
            Some("mm"),
        );
    }
    if measured_max.is_some() {
        t = t.column("measured max. deflection", Some("mm"));
    }
    for (seat, values) in rows.iter().filter(|(_, v)| v.iter().any(Option::is_some)) {
        let mut row = vec![Cell::num(*seat as f64, 0)];
        row.extend((0..width).map(|i| {
            values
                .get(i)
                .copied()
                .flatten()
                .map_or(Cell::Empty, |v| Cell::num(mm(v), 2))
        }));
        if let Some(f) = measured_max {
            row.push(f(*seat).map_or(Cell::Empty, |v| Cell::num(mm(v), 2)));
        }
        t = t.row(row);
    }
    t
}

/// Computed / printed / difference rows for the dissertation's seats 10–20.
fn comparison<const N: usize>(
    id: String,
    caption: String,
    ours: &[(i64, Vec<Option<f64>>)],
    printed: &[(i64, [f64; N])],
    spacing: f64,
) -> Table {
    let mut t = Table::new(id, caption)
        .column("loaded seat", None)
        .column("values", None);
    for i in 0..N {
        t = t.column(
            format!("{} m", crate::format::fixed(i as f64 * spacing, 1)),
            Some("mm"),
        );
    }
    for (seat, p) in printed {
        let values = ours
            .iter()
            .find(|(s, _)| s == seat)
            .map(|(_, v)| v.clone())
            .unwrap_or_default();
        let v = |i: usize| values.get(i).copied().flatten();
        let head = |what: &str| vec![Cell::num(*seat as f64, 0), Cell::text(what)];
        let mut a = head("computed");
        a.extend((0..N).map(|i| v(i).map_or(Cell::Empty, |x| Cell::num(mm(x), 2))));
        let mut b = head("dissertation (printed)");
        b.extend(p.iter().map(|x| Cell::num(*x, 2)));
        let mut d = head("difference");
        d.extend((0..N).map(|i| v(i).map_or(Cell::Empty, |x| Cell::num(mm(x) - p[i], 3))));
        t = t.row(a).row(b).row(d);
    }
    t
}

fn rows_of(t: &SeatOffsetTable) -> Vec<(i64, Vec<Option<f64>>)> {
    t.rows.clone()
}

/// Error tables: Table 27 layout (initial, dissertation procedure only) and Table 31 layout
/// (final), plus the printed comparisons for the dissertation's data set.
pub fn error_tables(r: &CalibrationReport) -> Vec<Table> {
    let c = r.calibration;
    let id = r.id;
    let a = c.spacing;
    let maxima = r.measured.data.max_deflections();
    let measured_max = |seat: i64| maxima.iter().find(|(s, _)| *s == seat).map(|(_, d)| *d);
    let load = r.measured.wheel_load();
    let own = r
        .measured
        .reference()
        .is_some_and(|p| p.calibration_case && p.at_load(load));
    let mut out = Vec::new();
    let final_rows = match &c.dissertation {
        Some(det) => {
            let initial = rows_of(&det.initial_errors);
            out.push(seat_offset_table(
                format!("{id}_initial_errors"),
                "Errors after the initial condition, measured − simulated (layout of Table 27)"
                    .into(),
                &initial,
                a,
                Some(&measured_max),
            ));
            if own {
                out.push(
                    comparison(
                        format!("{id}_table27"),
                        "Initial errors at seats 10–20 beside Table 27 (measured − simulated)"
                            .into(),
                        &initial,
                        &reference::TABLE27.map(|(s, e, _)| (s, e)),
                        a,
                    )
                    .headline(),
                );
            }
            rows_of(&det.final_errors)
        }
        None => c.residual_map(a),
    };
    let iterations = c.stats.iterations;
    out.push(seat_offset_table(
        format!("{id}_final_errors"),
        format!(
            "Errors after iteration {iterations} ({}), measured − simulated (layout of Table 31)",
            super::calibration::status(c)
        ),
        &final_rows,
        a,
        None,
    ));
    if own {
        out.push(comparison(
            format!("{id}_table31"),
            format!(
                "Final errors at seats 10–20 ({}) beside Table 31 (dissertation, after 6 iterations)",
                super::calibration::method_name(c)
            ),
            &final_rows,
            &reference::TABLE31,
            a,
        )
        .headline());
    }
    out
}
