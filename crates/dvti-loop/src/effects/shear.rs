//! Shear coupling between neighbouring sleepers through the ballast (Pasternak layer): a
//! coupling element k_s between adjacent sleeper dofs of dvti-fem's seat model, common to
//! the section.

use super::settings::{DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec};
use super::{check_bounds, needs_offsets, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, param, LoopResult};
use crate::measured::Prepared;
use crate::params::{Display, FemParam, ParamSpec};
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "pasternak_shear";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "bounds",
        kind: K::Bounds(Dimension::Stiffness),
        default: D::Bounds(1e5, 2e9),
        example: "0.1 MN/m .. 2000 MN/m",
        doc: "bounds of k_s",
    },
    SettingSpec {
        name: "initial",
        kind: K::List(Dimension::Stiffness, Range::Positive),
        // A weak coupling, and Zhai et al.'s typical 78 MN/m.
        default: D::List(&[5e6, 78e6]),
        example: "[5 MN/m, 78 MN/m]",
        doc: "starting values of k_s (each scouted, the best fitted to the end)",
    },
];

/// Settings of the shear-coupling effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShearSettings {
    /// Bounds of k_s (N/m).
    pub bounds: (f64, f64),
    /// Starting values of k_s (N/m).
    pub initial: Vec<f64>,
}

impl ShearSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<ShearSettings> {
        Ok(ShearSettings {
            bounds: s.bounds("bounds")?,
            initial: s.list("initial")?,
        })
    }
}

impl StaticEffect for ShearSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("shear.lower", self.bounds.0)?;
        if self.initial.is_empty() {
            return Err(param("shear.initial", "needs at least one start"));
        }
        for &k in &self.initial {
            check_bounds("shear.bounds", self.bounds, k)?;
        }
        Ok(())
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        needs_offsets(prep)
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        let p = ParamSpec::effect(
            cx.name,
            FemParam::ShearLn,
            (self.bounds.0.ln(), self.bounds.1.ln()),
            ("shear_stiffness", "MN/m"),
        )
        .shown(Display::ExpScaled(1e-6));
        Ok(Ok(self
            .initial
            .iter()
            .map(|&k| {
                let mut model = cx.fit.model.clone();
                model.shear = k;
                EffectStart {
                    model,
                    located: Vec::new(),
                    params: vec![p.clone()],
                    note: format!("k_s from {:.0} MN/m", k * 1e-6),
                }
            })
            .collect()))
    }
}
