//! Dynamic effects, for a measured (or co-simulated) wheel-load time series: a wheel flat
//! (periodic impact per wheel revolution, V/(π·D), [`wheel_flat`]), a dipped joint or local
//! irregularity ([`dipped_joint`]), and the detected-only signatures of discrete support and
//! a stiffness transition ([`detected`]). Each is a [`DynamicEffect`]; the dynamic loop
//! iterates over them in their [`DynamicEffect::pass`].
//!
//! The loop works against [`WheelLoadModel`] (excitation in, wheel-load series out), so any
//! vehicle–track model can stand behind it (dvti-dyn's co-simulation, or a single wheel on a
//! Hertz spring in the tests). The wheel flat is the standard flat irregularity: a fresh
//! flat of depth d is a chord of length L = √(8·R·d) (for d ≪ R); the wheel centre follows
//! the cosine dip z(u) = d/2·(1 − cos(2πu/L)) for 0 ≤ u ≤ L, repeated every revolution πD of
//! rolling distance. Detection: periodogram peaks of the residual at the revolution
//! frequency and its harmonics ([`crate::spectral`]); fit: depth by golden-section
//! search and the flat's position on the wheel by a grid around the synchronous-average
//! peak; interval: profile likelihood.

pub mod detected;
pub mod dipped_joint;
pub mod wheel_flat;

pub use dipped_joint::DippedJointSettings;
pub use wheel_flat::{WheelFlat, WheelFlatSettings};

use crate::dynamic_dip::DipEstimate;
use crate::dynamic_loop::{DynamicParams, FlatEstimate};
use crate::error::{check_positive, LoopError, LoopResult};
use crate::report::EvidenceRow;
use crate::structure::StructureReport;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Debug;

/// A vehicle–track model that turns a wheel–rail excitation into a wheel-load series.
pub trait WheelLoadModel {
    /// Wheel load (N, compression positive) at each sample, for the relative vertical
    /// irregularity `excitation` under the wheel (m, one value per sample at `sample_rate`
    /// Hz; positive = the contact point lies lower, as in a dip or a flat).
    fn wheel_load(&self, excitation: &[f64], sample_rate: f64) -> LoopResult<Vec<f64>>;

    /// Run coordinate (m) of the measured wheel's contact point `time` s after the first
    /// sample, or None if the model has no track coordinates (then no rail dip can be
    /// placed; the default).
    fn wheel_position(&self, time: f64) -> Option<f64> {
        let _ = time;
        None
    }

    /// Wheel load (N) with the wheel `excitation` of [`WheelLoadModel::wheel_load`] (one
    /// value per sample) AND a local dip of the rail ([`RailDip`], run coordinates) that
    /// every wheel on that rail passes. `Ok(None)`: this model cannot take a rail
    /// irregularity (the default), so the dipped-joint candidate is not applicable.
    fn wheel_load_with_rail_dip(
        &self,
        excitation: &[f64],
        dip: &RailDip,
        sample_rate: f64,
    ) -> LoopResult<Option<Vec<f64>>> {
        let _ = (excitation, dip, sample_rate);
        Ok(None)
    }
}

/// A local dip of one rail (a dipped joint or a local irregularity), positive downward:
/// z(x) = d/2·(1 − cos(2π(x − x0)/L)) for x0 ≤ x ≤ x0 + L, 0 elsewhere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RailDip {
    /// Start of the dip x0 (m, run coordinates).
    pub x0: f64,
    /// Depth d (m, + down).
    pub depth: f64,
    /// Length L (m), > 0.
    pub length: f64,
}

impl RailDip {
    /// Dip z(x) of the rail at run coordinate `x` (m).
    pub fn at(&self, x: f64) -> f64 {
        let u = x - self.x0;
        if self.length > 0.0 && (0.0..=self.length).contains(&u) {
            0.5 * self.depth * (1.0 - (2.0 * std::f64::consts::PI * u / self.length).cos())
        } else {
            0.0
        }
    }
}

/// A dynamic effect (wheel-load time series).
pub trait DynamicEffect: Debug + Send + Sync {
    /// Checks the settings.
    fn validate(&self) -> LoopResult<()>;
    /// The structure test that points at this effect.
    fn signature_test(&self) -> &'static str;
    /// Harmonics of the revolution frequency the structure tests should include (the
    /// first effect that asks sets them).
    fn harmonics(&self) -> Option<usize> {
        None
    }
    /// When it is fitted: `Some(0)` on the base model, `Some(1)` after every pass-0 effect
    /// on top of the model chosen so far, None never (detected only).
    fn pass(&self) -> Option<usize>;
    /// Fits the effect on top of `state`, fills its evidence `row` (which holds the
    /// detection verdict) and, when the effect is justified, updates `state`.
    fn fit(
        &self,
        cx: &mut DynamicCx<'_>,
        state: &mut DynamicState,
        row: &mut EvidenceRow,
    ) -> LoopResult<()> {
        let _ = (cx, state, row);
        Ok(())
    }
}

/// The model chosen so far: its features and its prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicState {
    /// The wheel flat, if chosen.
    pub flat: Option<FlatEstimate>,
    /// The rail dip, if chosen.
    pub dip: Option<DipEstimate>,
    /// Prediction of the current model (N).
    pub prediction: Vec<f64>,
}

/// Samples kept in the prediction cache at most (keys and series: 16 bytes each, 128 MB);
/// beyond it runs are not stored.
const MAX_CACHED_SAMPLES: usize = 8_000_000;

/// What a dynamic effect is fitted with: the data, the base model with a prediction cache,
/// the base residual's structure tests and the loop's settings.
pub struct DynamicCx<'a> {
    /// The wheel-load model without any effect.
    pub model: &'a dyn WheelLoadModel,
    /// The measured series.
    pub measured: &'a WheelLoadSeries,
    /// The run.
    pub setup: &'a DynamicSetup,
    /// The loop's settings.
    pub params: &'a DynamicParams,
    /// Structure tests of the base residual (set by the loop once the base has run).
    pub before: StructureReport,
    /// Harmonics of the structure tests.
    pub harmonics: usize,
    /// Base residual (base − measured).
    pub residual: Vec<f64>,
    /// SSE of the base model.
    pub sse0: f64,
    /// Fold of each sample (contiguous time blocks).
    pub folds: Vec<usize>,
    /// Model runs.
    pub runs: usize,
    /// Runs of the base model (no excitation, no dip).
    pub base_runs: usize,
    /// Predictions answered from earlier runs.
    pub reused: usize,
    /// Model output by the bits of its excitation: the model is a deterministic function
    /// of the excitation, so equal bits give the equal series (an ordered map keeps the
    /// work independent of hashing).
    cache: BTreeMap<Vec<u64>, Vec<f64>>,
}

impl<'a> DynamicCx<'a> {
    /// A context with an empty cache (residual and tests set by the loop).
    pub(crate) fn new(
        model: &'a dyn WheelLoadModel,
        measured: &'a WheelLoadSeries,
        setup: &'a DynamicSetup,
        params: &'a DynamicParams,
    ) -> DynamicCx<'a> {
        DynamicCx {
            model,
            measured,
            setup,
            params,
            before: StructureReport::default(),
            harmonics: 8,
            residual: Vec::new(),
            sse0: 0.0,
            folds: Vec::new(),
            runs: 0,
            base_runs: 0,
            reused: 0,
            cache: BTreeMap::new(),
        }
    }

    /// Whether the base residual's test `name` flagged structure.
    pub fn flagged(&self, name: &str) -> bool {
        self.before
            .tests
            .iter()
            .any(|t| t.name == name && t.structured)
    }

    /// The model's wheel load for the wheel excitation `x` (cached by its bits).
    pub fn predict(&mut self, x: &[f64]) -> LoopResult<Vec<f64>> {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        if let Some(y) = self.cache.get(&key) {
            self.reused += 1;
            return Ok(y.clone());
        }
        self.runs += 1;
        if x.iter().all(|v| *v == 0.0) {
            self.base_runs += 1;
        }
        let y = self.model.wheel_load(x, self.measured.sample_rate)?;
        self.check(&y, "")?;
        if (self.cache.len() + 1) * y.len() <= MAX_CACHED_SAMPLES {
            self.cache.insert(key, y.clone());
        }
        Ok(y)
    }

    /// Records a prediction the caller has already computed for the excitation `x` (the
    /// base run), so that the model is not run for it; checked like a model run.
    pub fn seed(&mut self, x: &[f64], y: &[f64]) -> LoopResult<()> {
        self.check(y, "the given base prediction: ")?;
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        self.cache.insert(key, y.to_vec());
        Ok(())
    }

    /// A prediction has one finite value per measured sample (`what` prefixes the message).
    fn check(&self, y: &[f64], what: &str) -> LoopResult<()> {
        let n = self.measured.values.len();
        if y.len() != n {
            return Err(LoopError::WheelLoadModel(format!(
                "{what}returned {} samples for {n}",
                y.len()
            )));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(LoopError::WheelLoadModel(format!(
                "{what}sample {i} of the prediction is not finite"
            )));
        }
        Ok(())
    }
}

/// Fewest samples a measured wheel-load series may have. The loop's spectral checks (the
/// revolution and sleeper-passing lines) and its held-out blocks need several periods of the
/// slowest line; below 64 samples neither a spectrum nor a cross-validation fold means
/// anything. The file reader applies the same bound, so both say the same.
pub const MIN_WHEEL_LOAD_SAMPLES: usize = 64;

/// A measured wheel-load series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelLoadSeries {
    /// Sample rate (Hz).
    pub sample_rate: f64,
    /// Wheel load (N).
    pub values: Vec<f64>,
}

impl WheelLoadSeries {
    /// Checks rate, length (at least [`MIN_WHEEL_LOAD_SAMPLES`]) and finiteness.
    pub fn validate(&self) -> LoopResult<()> {
        let err = |what: String| LoopError::Series {
            name: "wheel load".into(),
            what,
        };
        if !(self.sample_rate.is_finite() && self.sample_rate > 0.0) {
            return Err(err(format!("sample rate {} Hz", self.sample_rate)));
        }
        if self.values.len() < MIN_WHEEL_LOAD_SAMPLES {
            return Err(err(too_few_wheel_load_samples(self.values.len())));
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(err(format!("sample {i} is not finite")));
        }
        Ok(())
    }
}

/// The message for a wheel-load series of `n` samples, shorter than the loop accepts.
pub fn too_few_wheel_load_samples(n: usize) -> String {
    format!(
        "the wheel-load series has {n} samples; the dynamic loop needs at least \
         {MIN_WHEEL_LOAD_SAMPLES}"
    )
}

/// The run the series belongs to: what sets the physical frequencies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicSetup {
    /// Vehicle speed V (m/s).
    pub speed: f64,
    /// Wheel diameter D (m).
    pub wheel_diameter: f64,
    /// Sleeper spacing a (m).
    pub sleeper_spacing: f64,
    /// Declared vehicle modes (Hz).
    pub vehicle_modes_hz: Vec<f64>,
}

impl DynamicSetup {
    /// Checks the values.
    pub fn validate(&self) -> LoopResult<()> {
        check_positive("speed", self.speed)?;
        check_positive("wheel_diameter", self.wheel_diameter)?;
        check_positive("sleeper_spacing", self.sleeper_spacing)?;
        for &f in &self.vehicle_modes_hz {
            check_positive("vehicle mode", f)?;
        }
        Ok(())
    }

    /// Wheel revolution frequency V/(π·D) (Hz).
    pub fn revolution_hz(&self) -> f64 {
        self.speed / (std::f64::consts::PI * self.wheel_diameter)
    }

    /// Sleeper passing frequency V/a (Hz).
    pub fn sleeper_passing_hz(&self) -> f64 {
        self.speed / self.sleeper_spacing
    }
}
