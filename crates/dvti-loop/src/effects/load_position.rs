//! The load position: the wheel does not stand exactly over the loaded seat. Either one
//! longitudinal shift per deflection line (per loaded seat), regularised toward 0 by a
//! Gaussian prior of standard deviation `prior_sd` (ridge (σ/τ)², σ the declared noise), or
//! one shift common to the section (`common = true`, unregularised). dvti-fem's load
//! operator puts the wheel load at the shifted point of the rail (consistent nodal loads
//! of the bay), whose sensitivity is the adjoint contracted with the load's slope.

use super::settings::{DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec};
use super::station_offset::loaded_seats;
use super::{needs_offsets, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, param, LoopResult};
use crate::measured::Prepared;
use crate::params::{FemParam, ParamSpec};
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "wheel_position";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "common",
        kind: K::Flag,
        default: D::Flag(false),
        example: "true",
        doc: "one shift for the whole section instead of one per deflection line",
    },
    SettingSpec {
        name: "prior_sd",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(0.05),
        example: "50 mm",
        doc: "standard deviation of a line's shift (the regularisation; per-line shifts only)",
    },
    SettingSpec {
        name: "max_shift",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(0.2),
        example: "200 mm",
        doc: "largest |shift|; below half the seat spacing keeps the wheel in its bays",
    },
];

/// Settings of the load-position effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadPositionSettings {
    /// One shift for the section.
    pub common: bool,
    /// Standard deviation of a per-line shift (m).
    pub prior_sd: f64,
    /// Largest |shift| (m).
    pub max_shift: f64,
}

impl LoadPositionSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<LoadPositionSettings> {
        Ok(LoadPositionSettings {
            common: s.flag("common")?,
            prior_sd: s.number("prior_sd")?,
            max_shift: s.number("max_shift")?,
        })
    }
}

impl StaticEffect for LoadPositionSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("load_position.prior_sd", self.prior_sd)?;
        check_positive("load_position.max_shift", self.max_shift)
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        if let Some(r) = needs_offsets(prep) {
            return Some(r);
        }
        // The shifted wheel must stay on the modelled rail and within one bay of its seat.
        (self.max_shift >= 0.5 * prep.spacing).then(|| {
            format!(
                "not identifiable as set: max_shift {:.3} m must be below half the seat spacing ({:.3} m)",
                self.max_shift,
                0.5 * prep.spacing
            )
        })
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        let prep = cx.evaluator.prepared();
        let seats = loaded_seats(prep);
        let (Some(&first), Some(&last)) = (seats.first(), seats.last()) else {
            return Err(param("load_position", "the data have no load case"));
        };
        let b = (-self.max_shift, self.max_shift);
        let params: Vec<ParamSpec> = if self.common {
            vec![ParamSpec::effect(
                cx.name,
                FemParam::LoadShift { first, last },
                b,
                ("shift", "m"),
            )]
        } else {
            let ridge = (cx.noise_sd * 1e3 / self.prior_sd).powi(2);
            seats
                .iter()
                .map(|&j| {
                    ParamSpec::effect(
                        cx.name,
                        FemParam::LoadShift { first: j, last: j },
                        b,
                        ("shift", "m"),
                    )
                    .at_seat(j)
                    .with_ridge(ridge)
                })
                .collect()
        };
        Ok(Ok(vec![EffectStart {
            model: cx.fit.model.clone(),
            located: Vec::new(),
            note: if self.common {
                "one shift for the section, from 0".into()
            } else {
                format!(
                    "{} line shifts from 0, prior sd {:.0} mm",
                    params.len(),
                    self.prior_sd * 1e3
                )
            },
            params,
        }]))
    }
}
