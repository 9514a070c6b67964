//! The Table 33 section of a vehicle: its rigid-body modes on rigid track beside the
//! dissertation's SIMPACK values, every damped mode, and the static wheel loads.

use super::file_id;
use crate::exec::dynamics::vehicle::{convert, Converted};
use crate::exec::dynamics::{ModeRow, VehicleModesResult};
use crate::ir;
use crate::report::{Cell, Section, Table};
use dvti_dyn::DofKind;

/// A difference beyond this (relative) is called "not reproduced" in the report.
const REPRODUCED: f64 = 0.25;

/// Declared stiffness (N/m, parallel springs, `count` folded in) between a body and the
/// bodies below it, and from the bodies above it.
fn stiffness_around(v: &ir::Vehicle, body: &str) -> (f64, f64) {
    let k = |s: &ir::Suspension| {
        let per = match &s.law {
            ir::SuspensionLaw::Spring { stiffness }
            | ir::SuspensionLaw::SpringDamper { stiffness, .. }
            | ir::SuspensionLaw::SpringSeriesDamper { stiffness, .. }
            | ir::SuspensionLaw::DamperCurve { stiffness, .. } => *stiffness,
            ir::SuspensionLaw::Damper { .. } => 0.0,
        };
        per * f64::from(s.count)
    };
    let below = v
        .suspensions
        .iter()
        .filter(|s| s.upper == body)
        .map(k)
        .sum();
    let above = v
        .suspensions
        .iter()
        .filter(|s| s.lower == body)
        .map(k)
        .sum();
    (below, above)
}

/// What a Table 33 target that is far off would need, in words (bounce: single-dof estimate
/// of the stiffness below the body).
fn unreachable_note(v: &ir::Vehicle, r: &ModeRow, c: &Converted) -> Option<String> {
    let f = r.natural_hz.or(r.undamped_hz)?;
    if (f / r.dissertation_hz - 1.0).abs() <= REPRODUCED {
        return None;
    }
    let mut s = format!(
        "{}: {f:.2} Hz against Table 33's {:.2} Hz ({:+.0} %): not reproduced by the parameters as read.",
        r.motion,
        r.dissertation_hz,
        100.0 * (f / r.dissertation_hz - 1.0)
    );
    let body = c
        .vehicle
        .bodies
        .iter()
        .zip(&c.roles)
        .find(|(_, role)| **role == r.role)
        .map(|(b, _)| b)?;
    if r.kind == DofKind::Bounce {
        let (below, above) = stiffness_around(v, &body.name);
        let w = 2.0 * std::f64::consts::PI * r.dissertation_hz;
        let needed = body.mass * w * w - above;
        if below > 0.0 && needed > 0.0 {
            s.push_str(&format!(
                " A single-degree-of-freedom estimate for `{}` ({:.0} kg) needs {needed:.3e} N/m \
                 below it for {:.2} Hz, {:.1} times the {below:.3e} N/m declared (above it: \
                 {above:.3e} N/m). No reading of the per-element values (elements per wheelset \
                 or bogie, bushing in series) comes near; no hidden constant is tuned.",
                body.name,
                body.mass,
                r.dissertation_hz,
                needed / below
            ));
        }
    }
    Some(s)
}

fn opt(v: Option<f64>, decimals: u8) -> Cell {
    v.map_or(Cell::Empty, |x| Cell::num(x, decimals))
}

/// The Table 33 section.
pub fn section(v: &ir::Vehicle, r: &VehicleModesResult) -> Section {
    let id = file_id(&v.name, 'd');
    let c = convert(v).ok();
    let mut s = Section::new(format!("Vehicle modes `{}` (Table 33)", v.name)).paragraph(
        "Rigid-body modes of the vehicle on rigid track with the wheelsets held fixed. \
         Undamped: every damper removed (a series-mounted damper then carries no force). \
         Damped: first-order state space with the dampers and the series dampers' strokes; \
         natural frequency |λ|/2π and damping ratio −Re λ/|λ|. The column \"Table 33\" is the \
         dissertation's printed SIMPACK result, shown for comparison only; each of our rows is \
         the lowest mode whose dominant degree of freedom is that body and direction.",
    );
    let mut t = Table::new(
        format!("{id}_table33"),
        "Rigid-body eigenvalues beside Table 33",
    )
    .column("motion", None)
    .column("mode (dominant dof)", None)
    .column("undamped f", Some("Hz"))
    .column("damped natural f", Some("Hz"))
    .column("damping", Some("%"))
    .column("Table 33 f", Some("Hz"))
    .column("Table 33 damping", Some("%"))
    .column("difference f", Some("%"));
    for row in &r.rows {
        t = t.row(vec![
            Cell::text(&row.motion),
            row.label.as_ref().map_or(Cell::Empty, Cell::text),
            opt(row.undamped_hz, 2),
            opt(row.natural_hz, 2),
            opt(row.damping_percent, 2),
            Cell::num(row.dissertation_hz, 2),
            Cell::num(row.dissertation_damping_percent, 2),
            opt(row.difference_percent, 1),
        ]);
    }
    s = s.table(t);
    if let Some(c) = &c {
        for row in &r.rows {
            if let Some(note) = unreachable_note(v, row, c) {
                s = s.paragraph(note);
            }
        }
    }
    let mut all = Table::new(format!("{id}_modes"), "Every damped mode of the vehicle")
        .column("mode", None)
        .column("natural f", Some("Hz"))
        .column("damped f", Some("Hz"))
        .column("damping", Some("%"))
        .column("dominant share", Some("%"));
    for m in &r.modes.damped {
        all = all.row(vec![
            Cell::text(&m.label),
            Cell::num(m.frequency_hz, 2),
            Cell::num(m.damped_frequency_hz, 2),
            Cell::num(100.0 * m.damping_ratio, 2),
            Cell::num(100.0 * m.share, 0),
        ]);
    }
    let loads: Vec<String> = r
        .static_wheel_loads
        .iter()
        .map(|(n, p)| format!("{n} {:.1} kN", p / 1e3))
        .collect();
    s.table(all).paragraph(format!(
        "Static wheel loads on rigid rails from the masses: {}.",
        loads.join(", ")
    ))
}
