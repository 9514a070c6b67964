//! A factor on the rail's bending stiffness E·I (the rail elements of dvti-fem's seat model).

use super::settings::{DefaultValue as D, Dimension, SettingKind as K, SettingSpec};
use super::{check_bounds, needs_offsets, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, LoopResult};
use crate::measured::Prepared;
use crate::params::{Display, FemParam, ParamSpec};
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "bending_factor";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[SettingSpec {
    name: "bounds",
    kind: K::Bounds(Dimension::None),
    default: D::Bounds(0.2, 5.0),
    example: "0.2 .. 5",
    doc: "bounds of the factor",
}];

/// Settings of the bending-factor effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BendingSettings {
    /// Bounds of the factor.
    pub bounds: (f64, f64),
}

impl BendingSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<BendingSettings> {
        Ok(BendingSettings {
            bounds: s.bounds("bounds")?,
        })
    }
}

impl StaticEffect for BendingSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("bending.lower", self.bounds.0)?;
        check_bounds("bending.bounds", self.bounds, 1.0)
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        needs_offsets(prep)
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        let p = ParamSpec::effect(
            cx.name,
            FemParam::EiLn,
            (self.bounds.0.ln(), self.bounds.1.ln()),
            ("ei_factor", "1"),
        )
        .shown(Display::Exp);
        Ok(Ok(vec![EffectStart {
            model: cx.fit.model.clone(),
            located: Vec::new(),
            params: vec![p],
            note: "factor from 1".into(),
        }]))
    }
}
