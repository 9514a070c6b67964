//! `VehicleModes` stage: the vehicle's rigid-body modes on rigid track (wheelsets held
//! fixed), undamped and damped, beside the dissertation's Table 33.

use super::vehicle::{convert, vehicle_error, Converted, Role};
use super::{file_id, reports_of, vehicle_users, wants, DynOutput};
use crate::exec::{ExecError, StageCtx};
use crate::ir;
use crate::plan::Plan;
use crate::report::{Cell, Section, Table};
use dvti_dyn::{vehicle_modes, DofKind, ModesParams, ModesStats, VehicleModes};
use serde::Serialize;
use std::sync::Arc;

/// One row of the dissertation's Table 33 (SIMPACK, rigid track).
struct Table33 {
    motion: &'static str,
    role: Role,
    kind: DofKind,
    frequency_hz: f64,
    damping_percent: f64,
}

/// Table 33 of the dissertation, as printed ("yaw" β is pitch about the lateral axis in its
/// direction table, Table 25).
const TABLE33: [Table33; 4] = [
    Table33 {
        motion: "car body bounce",
        role: Role::CarBody,
        kind: DofKind::Bounce,
        frequency_hz: 2.36,
        damping_percent: 3.22,
    },
    Table33 {
        motion: "car body pitch (\"yaw\" β)",
        role: Role::CarBody,
        kind: DofKind::Pitch,
        frequency_hz: 1.65,
        damping_percent: 2.87,
    },
    Table33 {
        motion: "bogie frame bounce",
        role: Role::Bogie,
        kind: DofKind::Bounce,
        frequency_hz: 20.38,
        damping_percent: 4.94,
    },
    Table33 {
        motion: "bogie frame pitch (\"yaw\" β)",
        role: Role::Bogie,
        kind: DofKind::Pitch,
        frequency_hz: 4.57,
        damping_percent: 2.84,
    },
];

/// A difference beyond this (relative) is called "not reproduced" in the report.
const REPRODUCED: f64 = 0.25;

/// One Table 33 motion: ours beside the dissertation's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeRow {
    /// Motion as in Table 33.
    pub motion: String,
    /// Role of the body.
    pub role: Role,
    /// Direction.
    pub kind: DofKind,
    /// Label of the matched mode (dominant dof).
    pub label: Option<String>,
    /// Undamped frequency of the lowest mode of that body role and direction, Hz.
    pub undamped_hz: Option<f64>,
    /// Natural frequency |λ|/2π of the matching damped mode, Hz.
    pub natural_hz: Option<f64>,
    /// Its damping ratio, %.
    pub damping_percent: Option<f64>,
    /// Table 33's frequency, Hz.
    pub dissertation_hz: f64,
    /// Table 33's damping, %.
    pub dissertation_damping_percent: f64,
    /// (natural − dissertation)/dissertation, %.
    pub difference_percent: Option<f64>,
}

/// The stage's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleModesResult {
    /// Vehicle name.
    pub vehicle: String,
    /// Every mode.
    pub modes: VehicleModes,
    /// Problem size.
    pub stats: ModesStats,
    /// The Table 33 comparison.
    pub rows: Vec<ModeRow>,
    /// Static wheel loads on rigid rails, N, per wheel.
    pub static_wheel_loads: Vec<(String, f64)>,
}

impl VehicleModesResult {
    /// Frequencies to mark on spectra: the natural frequency of each Table 33 motion found.
    pub fn markers(&self) -> Vec<(f64, String)> {
        self.rows
            .iter()
            .filter_map(|r| {
                let f = r.natural_hz.or(r.undamped_hz)?;
                let short = r.motion.split(" (").next().unwrap_or(&r.motion);
                Some((f, format!("{short} {f:.2} Hz")))
            })
            .collect()
    }
}

/// Lowest mode (ascending lists) whose dominant dof is a `role` body moving in `kind`.
fn pick<'a, T>(
    modes: &'a [T],
    c: &Converted,
    role: Role,
    kind: DofKind,
    body_kind: impl Fn(&T) -> (&str, DofKind),
) -> Option<&'a T> {
    modes.iter().find(|m| {
        let (body, k) = body_kind(m);
        k == kind
            && c.vehicle
                .bodies
                .iter()
                .position(|b| b.name == body)
                .is_some_and(|i| c.roles[i] == role)
    })
}

/// Computes the modes of a converted vehicle and the Table 33 rows.
pub fn compute(v: &ir::Vehicle, c: &Converted) -> Result<VehicleModesResult, ExecError> {
    let params = ModesParams::default();
    let (modes, stats) = vehicle_modes(&c.vehicle, &params).map_err(|e| vehicle_error(v, e))?;
    let loads = dvti_dyn::static_wheel_loads_rigid(&c.vehicle).map_err(|e| vehicle_error(v, e))?;
    let names = c
        .vehicle
        .contacts()
        .into_iter()
        .map(|(_, w)| w.name.clone());
    let rows = TABLE33
        .iter()
        .map(|t| {
            let u = pick(&modes.undamped, c, t.role, t.kind, |m| {
                (m.body.as_str(), m.kind)
            });
            let d = pick(&modes.damped, c, t.role, t.kind, |m| {
                (m.body.as_str(), m.kind)
            });
            let natural = d.map(|m| m.frequency_hz);
            ModeRow {
                motion: t.motion.to_string(),
                role: t.role,
                kind: t.kind,
                label: d.map(|m| m.label.clone()).or(u.map(|m| m.label.clone())),
                undamped_hz: u.map(|m| m.frequency_hz),
                natural_hz: natural,
                damping_percent: d.map(|m| 100.0 * m.damping_ratio),
                dissertation_hz: t.frequency_hz,
                dissertation_damping_percent: t.damping_percent,
                difference_percent: natural
                    .or(u.map(|m| m.frequency_hz))
                    .map(|f| 100.0 * (f / t.frequency_hz - 1.0)),
            }
        })
        .collect();
    for m in &modes.damped {
        crate::exec::check_finite(
            &[m.frequency_hz, m.damping_ratio],
            "vehicle modes",
            &format!("mode `{}`", m.label),
            v.span,
        )?;
    }
    Ok(VehicleModesResult {
        vehicle: v.name.clone(),
        modes,
        stats,
        rows,
        static_wheel_loads: names.zip(loads).collect(),
    })
}

/// Runs the stage.
pub fn run(plan: &Plan, v: &ir::Vehicle, ctx: &mut StageCtx) -> Result<DynOutput, ExecError> {
    let c = convert(v)?;
    ctx.settings(format!("vehicle_modes.{}", v.name), &ModesParams::default());
    let r = compute(v, &c)?;
    let users = vehicle_users(plan, v);
    let reports = reports_of(&users);
    let mut out = DynOutput::default();
    if wants(&reports, ir::Report::VehicleModes) && plan.runs.is_empty() {
        out.sections.push(section(v, &r));
        out.data.push((
            format!("{}_vehicle_modes", file_id(&v.name)),
            serde_json::to_value(&r).unwrap_or(serde_json::Value::Null),
        ));
    }
    out.vehicle_modes = Some(Arc::new(r));
    Ok(out)
}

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
fn section(v: &ir::Vehicle, r: &VehicleModesResult) -> Section {
    let id = file_id(&v.name);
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
