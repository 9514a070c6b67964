//! The measurement process: every Benkelman station (one deflection line per measured seat
//! and load level, all lines of a loaded seat read from the same set-up) shares its own zero,
//! so each reading of the station carries the same offset. One offset per loaded seat,
//! regularised toward 0 by a Gaussian prior of standard deviation `prior_sd` (ridge
//! (σ/τ)² with σ the declared noise): the data see an offset only as the part of a line's
//! level that no stiffness explains. dvti-fem's reading operator adds it to the readings.

use super::settings::{DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec};
use super::{needs_offsets, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, param, LoopResult};
use crate::measured::Prepared;
use crate::params::{FemParam, ParamSpec};
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "station_zero";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "prior_sd",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(0.02e-3),
        example: "0.02 mm",
        doc: "standard deviation of a station's zero offset (the regularisation)",
    },
    SettingSpec {
        name: "max_offset",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(0.5e-3),
        example: "0.5 mm",
        doc: "largest |offset| of a station",
    },
];

/// Settings of the station-offset effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationOffsetSettings {
    /// Standard deviation of an offset (m).
    pub prior_sd: f64,
    /// Largest |offset| (m).
    pub max_offset: f64,
}

impl StationOffsetSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<StationOffsetSettings> {
        Ok(StationOffsetSettings {
            prior_sd: s.number("prior_sd")?,
            max_offset: s.number("max_offset")?,
        })
    }
}

impl StaticEffect for StationOffsetSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("station_offset.prior_sd", self.prior_sd)?;
        check_positive("station_offset.max_offset", self.max_offset)?;
        if self.prior_sd > self.max_offset {
            return Err(param(
                "station_offset.prior_sd",
                "must not exceed max_offset",
            ));
        }
        Ok(())
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        // With fewer than 3 readings per line a line's level and its loaded seat's
        // stiffness are the same thing to the data.
        needs_offsets(prep)
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        let prep = cx.evaluator.prepared();
        let ridge = (cx.noise_sd / self.prior_sd).powi(2);
        let bound = self.max_offset * 1e3;
        let params: Vec<ParamSpec> = loaded_seats(prep)
            .into_iter()
            .map(|j| {
                ParamSpec::effect(
                    cx.name,
                    FemParam::OffsetMm { first: j, last: j },
                    (-bound, bound),
                    ("offset", "mm"),
                )
                .at_seat(j)
                .with_ridge(ridge)
            })
            .collect();
        Ok(Ok(vec![EffectStart {
            model: cx.fit.model.clone(),
            located: Vec::new(),
            note: format!(
                "{} station offsets from 0, prior sd {:.3} mm",
                params.len(),
                self.prior_sd * 1e3
            ),
            params,
        }]))
    }
}

/// Model seats that carry a load case, increasing.
pub(crate) fn loaded_seats(prep: &Prepared) -> Vec<usize> {
    let mut seats: Vec<usize> = prep.cases.iter().map(|c| c.load).collect();
    seats.sort_unstable();
    seats.dedup();
    seats
}
