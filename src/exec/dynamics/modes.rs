//! `VehicleModes` stage: the vehicle's rigid-body modes on rigid track (wheelsets held
//! fixed), undamped and damped, beside the dissertation's Table 33.

use super::vehicle::{convert, vehicle_error, Converted, Role};
use crate::exec::estimate::{self, Env, Estimate};
use crate::exec::{Exec, ExecError, StageCtx};
use crate::ir;
use crate::plan::{Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_dyn::{vehicle_modes, DofKind, ModesParams, ModesStats, VehicleModes};
use serde::{Deserialize, Serialize};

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

/// One Table 33 motion: ours beside the dissertation's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// The `VehicleModes` stage.
pub struct VehicleModesStage {
    /// The vehicle.
    pub vehicle: ir::Vehicle,
}

impl Stage<Exec> for VehicleModesStage {
    type Output = VehicleModesResult;

    fn tag(&self) -> &'static str {
        "vehicle-modes"
    }

    fn label(&self) -> String {
        format!("vehicle {}", self.vehicle.name)
    }

    fn span(&self) -> Span {
        self.vehicle.span
    }

    fn inputs(&self) -> Vec<StageId> {
        Vec::new()
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.vehicle);
    }

    fn run(&self, _: &Outputs<'_>, ctx: &mut StageCtx) -> Result<VehicleModesResult, ExecError> {
        let v = &self.vehicle;
        let c = convert(v)?;
        ctx.settings(format!("vehicle_modes.{}", v.name), &ModesParams::default());
        compute(v, &c)
    }

    fn estimate(&self, _: &Env) -> Estimate {
        estimate::small(&self.label(), self.vehicle.span)
    }

    fn encode(&self, out: &VehicleModesResult) -> Option<Vec<u8>> {
        crate::exec::stored::to_bytes(out)
    }

    fn decode(&self, bytes: &[u8]) -> Option<VehicleModesResult> {
        crate::exec::stored::from_bytes(bytes)
    }
}
