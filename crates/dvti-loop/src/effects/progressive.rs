//! Progressive (stiffening) below-pad stiffness, common to all seats: tangent
//! b·(1 + β·δ/δref) (dvti-fem's progressive support law). Identifiable from the load
//! dependence (≥ 2 load levels); from one level only the bowl shape would carry it, and
//! that is confounded with the per-seat stiffness.

use super::settings::{DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec};
use super::{check_bounds, needs_levels, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, LoopResult};
use crate::measured::Prepared;
use crate::params::{FemParam, ParamSpec};
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "progressive_layer";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "beta_bounds",
        kind: K::Bounds(Dimension::None),
        // The tangent stays positive for uplift-free compression up to ~3 mm.
        default: D::Bounds(-0.3, 10.0),
        example: "-0.3 .. 10",
        doc: "bounds of β",
    },
    SettingSpec {
        name: "initial_beta",
        kind: K::Number(Dimension::None, Range::Any),
        default: D::Number(0.2),
        example: "0.2",
        doc: "β the fit starts from",
    },
    SettingSpec {
        name: "delta_ref",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(1e-3),
        example: "1 mm",
        doc: "reference deflection δref",
    },
    SettingSpec {
        name: "needs_load_levels",
        kind: K::Count { min: 1 },
        default: D::Count(2),
        example: "2",
        doc: "load levels needed",
    },
];

/// Settings of the progressive-stiffness effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProgressiveSettings {
    /// Bounds of β.
    pub beta_bounds: (f64, f64),
    /// β the fit starts from.
    pub initial_beta: f64,
    /// Reference deflection δref (m).
    pub delta_ref: f64,
    /// Load levels needed.
    pub needs_load_levels: usize,
}

impl ProgressiveSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<ProgressiveSettings> {
        Ok(ProgressiveSettings {
            beta_bounds: s.bounds("beta_bounds")?,
            initial_beta: s.number("initial_beta")?,
            delta_ref: s.number("delta_ref")?,
            needs_load_levels: s.count("needs_load_levels")?,
        })
    }
}

impl StaticEffect for ProgressiveSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("progressive.delta_ref", self.delta_ref)?;
        check_bounds(
            "progressive.beta_bounds",
            self.beta_bounds,
            self.initial_beta,
        )
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        needs_levels(
            prep,
            self.needs_load_levels,
            "with one level only the bowl shape carries it, confounded with per-seat stiffness",
        )
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        let mut model = cx.fit.model.clone();
        model.progressive = self.initial_beta;
        model.delta_ref = self.delta_ref;
        let p = ParamSpec::effect(
            cx.name,
            FemParam::Progressive,
            self.beta_bounds,
            ("beta", "1"),
        );
        Ok(Ok(vec![EffectStart {
            model,
            located: Vec::new(),
            params: vec![p],
            note: format!("β from {}", self.initial_beta),
        }]))
    }
}
