//! Candidate model extensions ("effects") as plug-ins. An effect is one module: its
//! settings table ([`settings::SettingSpec`]), its parameters with bounds, its contribution
//! to the model (static effects: local contributions to dvti-fem's seat model through
//! [`dvti_fem::seat_fem::FemParam`], whose adjoint gives the sensitivities), its starting
//! points and its identifiability rules. [`registry`] lists every effect once; the language
//! types an `effect` block from the registry entry its `physics` names, and the stdlib
//! declares one block per effect (`stdlib/effects.dvti`).
//!
//! Static effects ([`StaticEffect`]) are fitted on Benkelman deflection lines jointly with
//! the per-seat stiffness; each is nested in the base model at its null value. Dynamic
//! effects ([`dynamic::DynamicEffect`]) are fitted on a wheel-load time series.

pub mod bending;
pub mod dynamic;
pub mod instrument;
pub mod load_position;
pub mod progressive;
pub mod registry;
pub mod settings;
pub mod shear;
pub mod station_offset;
pub mod void;

pub use settings::{SettingSpec, SettingValue, Settings};

use crate::error::{param, LoopResult};
use crate::evaluate::Evaluator;
use crate::fit::FitOutcome;
use crate::measured::Prepared;
use crate::params::{FemParam, ParamSpec};
use dvti_fem::seat_fem::StaticModel;
use serde::{Serialize, Serializer};
use std::fmt::Debug;
use std::sync::Arc;

/// What a static effect is given to propose its starting points.
pub struct ProposeCx<'c, 'p> {
    /// The effects already in the model.
    pub applied: &'c Applied,
    /// The current model's fit.
    pub fit: &'c FitOutcome,
    /// The evaluator of the measurement.
    pub evaluator: &'c mut Evaluator<'p>,
    /// The candidate's declared name.
    pub name: &'c str,
    /// Standard deviation of the measurement noise (m), for regularisation by a prior.
    pub noise_sd: f64,
}

/// One starting point of a static effect on top of the current model.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectStart {
    /// Starting model (the current fit's model with the effect switched on).
    pub model: StaticModel,
    /// Model seats this start locates the effect at (counted as parameters).
    pub located: Vec<usize>,
    /// The parameters this start adds, with bounds.
    pub params: Vec<ParamSpec>,
    /// How the start was found.
    pub note: String,
}

/// A static effect (Benkelman deflection lines).
pub trait StaticEffect: Debug + Send + Sync {
    /// Checks the settings.
    fn validate(&self) -> LoopResult<()>;
    /// Why the data cannot identify this effect (None = identifiable).
    fn not_identifiable(&self, prep: &Prepared) -> Option<String>;
    /// Whether the effect may be added again while in the model (one more location per
    /// round, e.g. one more voided seat).
    fn repeatable(&self) -> bool {
        false
    }
    /// Starting points on top of the current model, or the reason there are none.
    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>>;
    /// Locations whose parameters went to the null value in a later fit (`values` of
    /// `params`, in order) and leave the model.
    fn pruned(&self, params: &[ParamSpec], values: &[f64]) -> Vec<usize> {
        let _ = (params, values);
        Vec::new()
    }
}

/// What an effect is: static or dynamic.
#[derive(Debug, Clone)]
pub enum Effect {
    /// Fitted on deflection lines.
    Static(Arc<dyn StaticEffect>),
    /// Fitted on a wheel-load series.
    Dynamic(Arc<dyn dynamic::DynamicEffect>),
}

/// One candidate of a loop: the declared name (the name in every table), the registry's
/// physics, the settings it was built from and the effect.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Declared name (the `effect` block's name).
    pub name: String,
    /// The physics (registry name).
    pub physics: &'static str,
    /// The settings (SI units).
    pub settings: Settings,
    /// The effect built from them.
    pub effect: Effect,
    /// Order of the physics in the registry (parameters are laid out in this order).
    pub slot: usize,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Candidate) -> bool {
        self.name == other.name && self.physics == other.physics && self.settings == other.settings
    }
}

impl Serialize for Candidate {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Candidate", 3)?;
        st.serialize_field("name", &self.name)?;
        st.serialize_field("physics", self.physics)?;
        st.serialize_field("settings", &self.settings)?;
        st.end()
    }
}

impl Candidate {
    /// The candidate named `name` of `physics` with `settings` (see [`registry::build`]).
    pub fn new(name: &str, physics: &str, settings: Settings) -> LoopResult<Candidate> {
        registry::build(name, physics, settings)
    }

    /// The static library with default settings, in the order of `stdlib/effects.dvti`.
    pub fn static_library() -> Vec<Candidate> {
        registry::library(registry::Kind::Static)
    }

    /// The dynamic library with default settings, in the order of `stdlib/effects.dvti`.
    pub fn dynamic_library() -> Vec<Candidate> {
        registry::library(registry::Kind::Dynamic)
    }

    /// Declared name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether it is a dynamic effect.
    pub fn is_dynamic(&self) -> bool {
        matches!(self.effect, Effect::Dynamic(_))
    }

    /// Checks the settings.
    pub fn validate(&self) -> LoopResult<()> {
        match &self.effect {
            Effect::Static(e) => e.validate(),
            Effect::Dynamic(e) => e.validate(),
        }
    }
}

/// Checks that bounds are finite, increasing and contain `start`.
pub(crate) fn check_bounds(name: &'static str, b: (f64, f64), start: f64) -> LoopResult<()> {
    if !(b.0.is_finite() && b.1.is_finite() && b.0 < b.1 && start >= b.0 && start <= b.1) {
        return Err(param(
            name,
            format!("bounds {b:?} must be finite, increasing and contain {start}"),
        ));
    }
    Ok(())
}

/// The identifiability rule "needs ≥ n load levels" with the reason.
pub(crate) fn needs_levels(prep: &Prepared, n: usize, what: &str) -> Option<String> {
    let levels = prep.levels.len();
    (levels < n).then(|| {
        format!("not identifiable: needs >= {n} load levels ({what}); the data have {levels}")
    })
}

/// The identifiability rule "needs deflection lines with ≥ 3 offsets".
pub(crate) fn needs_offsets(prep: &Prepared) -> Option<String> {
    (prep.max_offset < 2)
        .then(|| "not identifiable: needs deflection lines with >= 3 offsets".into())
}

/// One effect in the model: its declared name, registry slot, locations and parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AppliedEffect {
    /// Declared name of the candidate.
    pub name: String,
    /// Registry slot of its physics (parameter layout order).
    pub slot: usize,
    /// Located model seats (counted as parameters).
    pub located: Vec<usize>,
    /// Its parameters with bounds.
    pub params: Vec<ParamSpec>,
}

/// The effects in a model.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Applied {
    /// In registry-slot order (ties: the order they were added).
    pub effects: Vec<AppliedEffect>,
}

impl Applied {
    /// Parameter list: the stiffness chain (left boundary block, core seats, right block)
    /// then each effect's parameters. `ln_bounds` bounds every ln stiffness.
    pub fn specs(&self, prep: &Prepared, ln_bounds: (f64, f64)) -> Vec<ParamSpec> {
        let nb = prep.n_boundary;
        let n = prep.n_seats();
        let s = |kind| ParamSpec::stiffness(kind, ln_bounds);
        let mut out = Vec::with_capacity(n + 8);
        if nb > 0 {
            out.push(s(FemParam::BlockLnStiffness {
                first: 0,
                last: nb - 1,
            }));
        }
        for j in nb..nb + prep.n_core() {
            out.push(s(FemParam::SeatLnStiffness(j)));
        }
        if nb > 0 {
            out.push(s(FemParam::BlockLnStiffness {
                first: n - nb,
                last: n - 1,
            }));
        }
        for e in &self.effects {
            out.extend(e.params.iter().cloned());
        }
        out
    }

    /// Whether the candidate `name` is in the model.
    pub fn contains(&self, name: &str) -> bool {
        self.effects.iter().any(|e| e.name == name)
    }

    /// Located seats of the candidate `name`.
    pub fn located_of(&self, name: &str) -> Vec<usize> {
        self.effects
            .iter()
            .filter(|e| e.name == name)
            .flat_map(|e| e.located.iter().copied())
            .collect()
    }

    /// Located seats of every effect (each counts as a parameter).
    pub fn n_located(&self) -> usize {
        self.effects.iter().map(|e| e.located.len()).sum()
    }

    /// Number of effect parameters.
    pub fn n_effect_params(&self) -> usize {
        self.effects.iter().map(|e| e.params.len()).sum()
    }

    /// This model with `start` of candidate `name` (slot `slot`) added: to the candidate's
    /// entry if it is in the model already, else as a new entry in slot order.
    pub fn with(&self, name: &str, slot: usize, start: &EffectStart) -> Applied {
        let mut out = self.clone();
        if let Some(e) = out.effects.iter_mut().find(|e| e.name == name) {
            e.located.extend(start.located.iter().copied());
            e.params.extend(start.params.iter().cloned());
            return out;
        }
        let at = out
            .effects
            .iter()
            .position(|e| e.slot > slot)
            .unwrap_or(out.effects.len());
        out.effects.insert(
            at,
            AppliedEffect {
                name: name.to_string(),
                slot,
                located: start.located.clone(),
                params: start.params.clone(),
            },
        );
        out
    }
}
