//! Per-wheel excitations (wheel defects rolling with the wheel) mapped onto the wheels that
//! are solved for.

use super::{Active, CosimParams, WheelExcitation};
use crate::error::{DynError, DynResult};
use crate::vehicle::Vehicle;

/// For each active wheel, the excitations that act on it (indices into
/// `params.wheel_excitation`). Errors name an unknown wheel (listing the wheels) or a
/// mirrored twin (naming the simulated wheel of its wheelset).
pub(crate) fn excitations_by_active(
    vehicle: &Vehicle,
    actives: &[Active],
    params: &CosimParams,
) -> DynResult<Vec<Vec<usize>>> {
    let contacts = vehicle.contacts();
    let mut by_active = vec![Vec::new(); actives.len()];
    for (ei, e) in params.wheel_excitation.iter().enumerate() {
        let Some(ci) = contacts.iter().position(|(_, c)| c.name == e.wheel) else {
            let names: Vec<&str> = contacts.iter().map(|(_, c)| c.name.as_str()).collect();
            return Err(DynError::Input {
                input: format!("wheel excitation of '{}'", e.wheel),
                what: format!(
                    "no wheel of that name; the vehicle's wheels are {}",
                    names.join(", ")
                ),
            });
        };
        let Some(ai) = actives.iter().position(|a| a.members.contains(&ci)) else {
            return Err(DynError::Input {
                input: format!("wheel excitation of '{}'", e.wheel),
                what: "the wheel is not simulated".into(),
            });
        };
        if actives[ai].members.first() != Some(&ci) {
            return Err(DynError::Input {
                input: format!("wheel excitation of '{}'", e.wheel),
                what: format!(
                    "with mirror_rails only rail 0 is simulated and '{}' copies the force of '{}'; \
                     put the excitation on '{}' (it then stands for both wheels of the wheelset)",
                    e.wheel, actives[ai].name, actives[ai].name
                ),
            });
        }
        by_active[ai].push(ei);
    }
    Ok(by_active)
}

/// Sum of the excitations `list` after `travelled` m; exactly `base` when the list is empty
/// (a run without excitations stays bit-identical).
pub(crate) fn add_excitation(
    base: f64,
    list: &[usize],
    all: &[WheelExcitation],
    travelled: f64,
) -> f64 {
    list.iter()
        .fold(base, |acc, &ei| acc + all[ei].at(travelled))
}
