//! Tables shared by the static and dynamic loop reports: evidence rows, structure tests,
//! parameters with their 95 % intervals, and the number formats they use.

use crate::format::{fixed, trimmed};
use crate::report::{Cell, Table};
use dvti_loop::report::{EvidenceRow, ParamEstimate, RowStatus};
use dvti_loop::structure::StructureReport;

/// mm of m.
pub(crate) fn mm(v: f64) -> f64 {
    v * 1e3
}

/// kN/mm of N/m.
pub(crate) fn kn_mm(k: f64) -> f64 {
    k * 1e-6
}

/// The status of an evidence row in words.
pub(crate) fn status_text(s: &RowStatus) -> &'static str {
    match s {
        RowStatus::Fitted => "fitted",
        RowStatus::NotIdentifiable => "not identifiable",
        RowStatus::NotApplicable => "not applicable",
        RowStatus::AlreadyInModel => "already in model",
        RowStatus::NoStart => "no start",
        RowStatus::NotConverged => "not converged",
        RowStatus::Failed => "failed",
    }
}

/// Decimals that show an interval [lo, hi]: two significant digits of its half-width, at
/// least `min` and at most 5.
pub(crate) fn interval_decimals(lo: f64, hi: f64, min: u8) -> u8 {
    let half = 0.5 * (hi - lo).abs();
    if !(half.is_finite() && half > 0.0) {
        return min;
    }
    let d = (1.0 - half.log10().floor()).clamp(0.0, 5.0) as u8;
    d.max(min)
}

/// Decimals for a parameter: its unit's usual rounding, finer when the interval is narrow.
pub(crate) fn param_decimals(p: &ParamEstimate) -> usize {
    let min = if p.unit == "MN/m" { 2 } else { 3 };
    usize::from(interval_decimals(p.lower, p.upper, min))
}

/// One parameter as `gap 0.420 mm [0.350, 0.490] @ seat 12`.
pub(crate) fn param_text(p: &ParamEstimate) -> String {
    let d = param_decimals(p);
    let unit = if p.unit == "1" || p.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", p.unit)
    };
    let interval = if p.lower == p.value && p.upper == p.value {
        " [no interval]".to_string()
    } else {
        format!(" [{}, {}]", fixed(p.lower, d), fixed(p.upper, d))
    };
    let bound = if p.at_bound { " (at bound)" } else { "" };
    let seat = p.seat.map_or(String::new(), |s| format!(" @ seat {s}"));
    format!(
        "{} {}{unit}{interval}{bound}{seat}",
        p.name,
        fixed(p.value, d)
    )
}

/// All parameters of a row, `; `-separated.
pub(crate) fn params_text(ps: &[ParamEstimate]) -> String {
    ps.iter().map(param_text).collect::<Vec<_>>().join("; ")
}

pub(crate) fn seats_text(seats: &[i64]) -> String {
    seats
        .iter()
        .map(i64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// An optional number, empty when absent.
pub(crate) fn opt(v: Option<f64>, scale: f64, decimals: u8) -> Cell {
    v.map_or(Cell::Empty, |x| Cell::num(x * scale, decimals))
}

/// A p-value in scientific notation (p-values span many decades).
pub(crate) fn p_text(p: f64) -> String {
    if p == 0.0 {
        // Below the smallest double: the tail probability underflowed.
        "< 1e-300".to_string()
    } else if p.is_finite() {
        format!("{p:.2e}")
    } else {
        fixed(p, 2)
    }
}

/// The structure tests as a table; `location_unit` names what a test's locations are.
pub(crate) fn structure_table(
    id: String,
    caption: &str,
    s: &StructureReport,
    location_unit: fn(&str) -> &'static str,
) -> Table {
    let mut t = Table::new(
        id,
        format!(
            "{caption} (family-wise α = {}, {})",
            trimmed(s.significance, 4),
            s.correction
        ),
    )
    .column("test", None)
    .column("question", None)
    .column("statistic", None)
    .column("dof / count", None)
    .column("p-value", None)
    .column("Holm p-value", None)
    .column("verdict", None)
    .column("points at", None)
    .column("detail", None);
    for x in &s.tests {
        let unit = location_unit(&x.name);
        let locs: Vec<String> = x
            .locations
            .iter()
            .map(|v| format!("{}{unit}", trimmed(*v, 3)))
            .collect();
        t = t.row(vec![
            Cell::text(x.name.clone()),
            Cell::text(x.question.clone()),
            Cell::num(x.statistic, 3),
            opt(x.dof, 1.0, 1),
            Cell::text(p_text(x.p_value)),
            Cell::text(p_text(x.adjusted_p)),
            Cell::text(if x.structured {
                "STRUCTURED"
            } else {
                "consistent with noise"
            }),
            Cell::text(locs.join(", ")),
            Cell::text(x.verdict.clone()),
        ]);
    }
    t
}

pub(crate) fn static_location_unit(name: &str) -> &'static str {
    // Offsets are in m; seat locations are seat numbers.
    if name == "offset_pattern" {
        " m"
    } else {
        ""
    }
}

/// The evidence table of one round: every candidate, whatever its status. `scale` converts
/// the row's RMS values to the table's unit (`unit`).
pub(crate) fn evidence_table(
    id: String,
    caption: String,
    rows: &[EvidenceRow],
    scale: f64,
    unit: &str,
    locations: &str,
) -> Table {
    let mut t = Table::new(id, caption)
        .column("candidate", None)
        .column("status", None)
        .column("note", None)
        .column("RMS", Some(unit))
        .column("CV RMS", Some(unit))
        .column("CV reduction", Some("%"))
        .column("ΔBIC", None)
        .column("ΔAIC", None)
        .column("effective params", None)
        .column("parameters (95 % interval)", None)
        .column(locations, None)
        .column("meets margin", None)
        .column("verdict", None);
    for r in rows {
        t = t.row(vec![
            Cell::text(r.candidate.clone()),
            Cell::text(status_text(&r.status)),
            Cell::text(r.note.clone()),
            opt(r.rms, scale, 4),
            opt(r.cv_rms, scale, 4),
            opt(r.cv_reduction, 100.0, 1),
            opt(r.delta_bic, 1.0, 1),
            opt(r.delta_aic, 1.0, 1),
            opt(r.effective_params, 1.0, 1),
            Cell::text(params_text(&r.parameters)),
            Cell::text(seats_text(&r.locations)),
            Cell::text(if r.meets_margin { "yes" } else { "no" }),
            Cell::text(r.verdict.clone()),
        ]);
    }
    t
}
