//! Candidate model extensions ("effects"), each with few parameters, applied on top of the
//! calibrated base model and fitted jointly with the per-seat stiffness.
//!
//! Static candidates (Benkelman deflection lines): [`Candidate::VoidedSleeper`],
//! [`Candidate::Progressive`], [`Candidate::ShearCoupling`], [`Candidate::BendingFactor`],
//! [`Candidate::InstrumentReference`]. Each is nested in the base model at its null value
//! (gap 0, β = 0, shear → 0, factor 1, weight 0), so the base is always a special case.
//! Dynamic candidates (wheel-load time series) live in [`dynamic`].
//!
//! The library is declared in `stdlib/effects.dvti`; the root crate turns those blocks into
//! these values (field names match).

pub mod dynamic;
mod propose;

pub use propose::{propose, Start};

use crate::error::{check_positive, param, LoopResult};
use crate::measured::Prepared;
use crate::params::{ParamKind, ParamSpec};
use serde::{Deserialize, Serialize};

/// A voided / hanging sleeper: a gap g ≥ 0 under the sleeper of one seat (the below-pad
/// spring carries no load until the sleeper has moved down by g). Located by seat: seats are
/// screened by a score test of a small gap and the best `screen_seats` are fitted; each
/// accepted round adds one voided seat, so several seats are allowed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VoidSettings {
    /// Largest gap (m).
    pub max_gap: f64,
    /// Gap the fit starts from (m).
    pub initial_gap: f64,
    /// Seats fitted after screening.
    pub screen_seats: usize,
    /// Load levels needed: a gap is a load dependence; with one level it is confounded with
    /// a soft seat.
    pub needs_load_levels: usize,
}

impl Default for VoidSettings {
    fn default() -> Self {
        VoidSettings {
            max_gap: 3e-3,
            initial_gap: 0.1e-3,
            screen_seats: 3,
            needs_load_levels: 2,
        }
    }
}

/// Progressive (stiffening) below-pad stiffness, common to all seats: tangent
/// b·(1 + β·δ/δref). Identifiable from the load dependence (≥ 2 load levels); from one level
/// only the bowl shape would carry it, and that is confounded with the per-seat stiffness.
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

impl Default for ProgressiveSettings {
    fn default() -> Self {
        ProgressiveSettings {
            // The tangent stays positive for uplift-free compression up to ~3 mm.
            beta_bounds: (-0.3, 10.0),
            initial_beta: 0.2,
            delta_ref: 1e-3,
            needs_load_levels: 2,
        }
    }
}

/// Shear coupling between neighbouring sleepers through the ballast (Pasternak layer): a
/// spring k_s between adjacent sleeper dofs, common to the section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShearSettings {
    /// Bounds of k_s (N/m).
    pub bounds: (f64, f64),
    /// Starting values of k_s (N/m): a weak coupling, and Zhai et al.'s typical 78 MN/m
    /// (with several starts each is scouted and the best one fitted to the end).
    pub initial: Vec<f64>,
}

impl Default for ShearSettings {
    fn default() -> Self {
        ShearSettings {
            bounds: (1e5, 2e9),
            initial: vec![5e6, 78e6],
        }
    }
}

/// A factor on the rail's bending stiffness E·I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BendingSettings {
    /// Bounds of the factor.
    pub bounds: (f64, f64),
}

impl Default for BendingSettings {
    fn default() -> Self {
        BendingSettings { bounds: (0.2, 5.0) }
    }
}

/// The Benkelman instrument's reference foot inside the bowl: reading = w(x) −
/// c·w(x + d) (d signed along the line direction). d is searched on a grid (the profile over
/// d is multimodal), then refined with c jointly with the stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstrumentSettings {
    /// Bounds of the weight c.
    pub weight_bounds: (f64, f64),
    /// Largest |d| (m).
    pub max_distance: f64,
    /// Grid step of the search over d (m).
    pub distance_step: f64,
    /// Grid minima refined by the full fit.
    pub starts: usize,
}

impl Default for InstrumentSettings {
    fn default() -> Self {
        InstrumentSettings {
            weight_bounds: (0.0, 1.0),
            max_distance: 6.0,
            distance_step: 0.3,
            starts: 2,
        }
    }
}

/// One candidate effect of the library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Candidate {
    /// Voided / hanging sleeper(s).
    VoidedSleeper(VoidSettings),
    /// Progressive below-pad stiffness.
    Progressive(ProgressiveSettings),
    /// Sleeper shear coupling.
    ShearCoupling(ShearSettings),
    /// Rail bending-stiffness factor.
    BendingFactor(BendingSettings),
    /// Instrument reference inside the bowl.
    InstrumentReference(InstrumentSettings),
    /// A dynamic candidate (wheel-load time series only).
    Dynamic(dynamic::DynamicCandidate),
}

impl Candidate {
    /// The static library with default settings, in the order of `stdlib/effects.dvti`.
    pub fn static_library() -> Vec<Candidate> {
        vec![
            Candidate::VoidedSleeper(VoidSettings::default()),
            Candidate::Progressive(ProgressiveSettings::default()),
            Candidate::ShearCoupling(ShearSettings::default()),
            Candidate::BendingFactor(BendingSettings::default()),
            Candidate::InstrumentReference(InstrumentSettings::default()),
        ]
    }

    /// Stable name (the stdlib block name).
    pub fn name(&self) -> &'static str {
        match self {
            Candidate::VoidedSleeper(_) => "voided_sleeper",
            Candidate::Progressive(_) => "progressive_stiffness",
            Candidate::ShearCoupling(_) => "sleeper_shear_coupling",
            Candidate::BendingFactor(_) => "rail_bending_factor",
            Candidate::InstrumentReference(_) => "instrument_reference",
            Candidate::Dynamic(d) => d.name(),
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> LoopResult<()> {
        match self {
            Candidate::VoidedSleeper(s) => {
                check_positive("void.max_gap", s.max_gap)?;
                if !(s.initial_gap > 0.0 && s.initial_gap < s.max_gap) {
                    return Err(param("void.initial_gap", "must be in (0, max_gap)"));
                }
                if s.screen_seats == 0 {
                    return Err(param("void.screen_seats", "must be >= 1"));
                }
            }
            Candidate::Progressive(s) => {
                check_positive("progressive.delta_ref", s.delta_ref)?;
                check_bounds("progressive.beta_bounds", s.beta_bounds, s.initial_beta)?;
            }
            Candidate::ShearCoupling(s) => {
                check_positive("shear.lower", s.bounds.0)?;
                if s.initial.is_empty() {
                    return Err(param("shear.initial", "needs at least one start"));
                }
                for &k in &s.initial {
                    check_bounds("shear.bounds", s.bounds, k)?;
                }
            }
            Candidate::BendingFactor(s) => {
                check_positive("bending.lower", s.bounds.0)?;
                check_bounds("bending.bounds", s.bounds, 1.0)?;
            }
            Candidate::InstrumentReference(s) => {
                check_bounds(
                    "instrument.weight_bounds",
                    s.weight_bounds,
                    s.weight_bounds.0,
                )?;
                check_positive("instrument.max_distance", s.max_distance)?;
                check_positive("instrument.distance_step", s.distance_step)?;
                if s.max_distance / s.distance_step > 10_000.0 || s.starts == 0 {
                    return Err(param("instrument", "grid too fine or no starts"));
                }
            }
            Candidate::Dynamic(d) => d.validate()?,
        }
        Ok(())
    }

    /// Why the data cannot identify this candidate (None = identifiable).
    pub fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        let levels = prep.levels.len();
        let need = |n: usize, what: &str| {
            (levels < n).then(|| {
                format!(
                    "not identifiable: needs >= {n} load levels ({what}); the data have {levels}"
                )
            })
        };
        match self {
            Candidate::VoidedSleeper(s) => need(
                s.needs_load_levels,
                "a gap is a load dependence; at one level it is a soft seat",
            ),
            Candidate::Progressive(s) => need(
                s.needs_load_levels,
                "with one level only the bowl shape carries it, confounded with per-seat stiffness",
            ),
            Candidate::ShearCoupling(_) | Candidate::BendingFactor(_) => (prep.max_offset < 2)
                .then(|| "not identifiable: needs deflection lines with >= 3 offsets".into()),
            Candidate::InstrumentReference(_) => (prep.max_offset < 2)
                .then(|| "not identifiable: needs deflection lines with >= 3 offsets".into()),
            Candidate::Dynamic(_) => Some(
                "not applicable: a dynamic effect needs a wheel-load time series, not deflection lines"
                    .into(),
            ),
        }
    }
}

fn check_bounds(name: &'static str, b: (f64, f64), start: f64) -> LoopResult<()> {
    if !(b.0.is_finite() && b.1.is_finite() && b.0 < b.1 && start >= b.0 && start <= b.1) {
        return Err(param(
            name,
            format!("bounds {b:?} must be finite, increasing and contain {start}"),
        ));
    }
    Ok(())
}

/// The effects in a model, with their bounds (internal coordinates).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Applied {
    /// Model seats with a gap, and the gap bound (mm).
    pub gaps: Vec<usize>,
    /// Gap upper bound (mm).
    pub gap_max_mm: f64,
    /// β bounds, if the progressive law is in the model.
    pub progressive: Option<(f64, f64)>,
    /// ln k_s bounds, if shear coupling is in the model.
    pub shear: Option<(f64, f64)>,
    /// ln factor bounds, if the bending factor is in the model.
    pub bending: Option<(f64, f64)>,
    /// (weight bounds, distance bound), if the instrument reference is in the model.
    pub instrument: Option<((f64, f64), f64)>,
}

impl Applied {
    /// Parameter list: the stiffness chain (left boundary block, core seats, right block)
    /// then each effect's parameters. `ln_bounds` bounds every ln stiffness.
    pub fn specs(&self, prep: &Prepared, ln_bounds: (f64, f64)) -> Vec<ParamSpec> {
        let nb = prep.n_boundary;
        let n = prep.n_seats();
        let s = |kind| ParamSpec {
            kind,
            lower: ln_bounds.0,
            upper: ln_bounds.1,
        };
        let mut out = Vec::with_capacity(n + 8);
        if nb > 0 {
            out.push(s(ParamKind::BlockLnStiffness {
                first: 0,
                last: nb - 1,
            }));
        }
        for j in nb..nb + prep.n_core() {
            out.push(s(ParamKind::SeatLnStiffness(j)));
        }
        if nb > 0 {
            out.push(s(ParamKind::BlockLnStiffness {
                first: n - nb,
                last: n - 1,
            }));
        }
        for &j in &self.gaps {
            out.push(ParamSpec {
                kind: ParamKind::GapMm(j),
                lower: 0.0,
                upper: self.gap_max_mm,
            });
        }
        let mut push = |kind, b: Option<(f64, f64)>| {
            if let Some((lower, upper)) = b {
                out.push(ParamSpec { kind, lower, upper });
            }
        };
        push(ParamKind::Progressive, self.progressive);
        push(ParamKind::ShearLn, self.shear);
        push(ParamKind::EiLn, self.bending);
        if let Some((w, d)) = self.instrument {
            push(ParamKind::InstrumentWeight, Some(w));
            push(ParamKind::InstrumentDistance, Some((-d, d)));
        }
        out
    }

    /// Number of effect parameters.
    pub fn n_effect_params(&self) -> usize {
        self.gaps.len()
            + usize::from(self.progressive.is_some())
            + usize::from(self.shear.is_some())
            + usize::from(self.bending.is_some())
            + 2 * usize::from(self.instrument.is_some())
    }
}
