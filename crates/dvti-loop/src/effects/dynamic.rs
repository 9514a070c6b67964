//! Dynamic candidates, for a measured (or co-simulated) wheel-load time series: a wheel flat
//! (periodic impact per wheel revolution, V/(π·D)), discrete support (sleeper passing, V/a),
//! a dipped joint or local irregularity, and a stiffness transition.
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

use crate::error::{check_positive, param, LoopError, LoopResult};
use serde::{Deserialize, Serialize};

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

/// Settings of the dipped-joint candidate (a [`RailDip`] fitted by position, length and
/// depth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DippedJointSettings {
    /// Largest depth searched (m).
    pub max_depth: f64,
    /// Dip lengths of the grid search (m), each > 0; the best is refined between its
    /// neighbours.
    pub lengths: Vec<f64>,
    /// Start positions per length screened around the position of the largest residual
    /// (all from one run per length: its response shifted in time).
    pub position_grid: usize,
    /// Golden-section steps of the depth search.
    pub depth_steps: usize,
    /// Duration of the contiguous time blocks of the held-out error (s): blocks are dealt to
    /// the folds in turn. A single local event lies inside one of a few long blocks, whose
    /// held-out prediction would then come from data without it; blocks shorter than the
    /// event (but longer than the noise correlation) let every held-out block be predicted
    /// from its neighbours.
    pub cv_block: f64,
    /// A dip is one local event: the largest windowed mean square of the residual must
    /// exceed every window farther than two longest dip lengths of travel from it by this
    /// factor. Periodic bursts (a flat's impacts, left-over model error at each of them) are
    /// then not taken for a dip.
    pub min_dominance: f64,
}

impl Default for DippedJointSettings {
    fn default() -> Self {
        DippedJointSettings {
            max_depth: 2e-3,
            // 0.3 m to 2.4 m in steps of 2^(1/12) ≈ 6 %: the load responds at the dip's
            // entry and exit, so a coarser length grid misplaces the exit transient.
            lengths: (0..=36).map(|k| 0.3 * 2f64.powf(k as f64 / 12.0)).collect(),
            position_grid: 401,
            depth_steps: 16,
            cv_block: 0.01,
            min_dominance: 4.0,
        }
    }
}

impl DippedJointSettings {
    /// Checks the settings.
    pub fn validate(&self) -> LoopResult<()> {
        check_positive("dipped_joint.max_depth", self.max_depth)?;
        check_positive("dipped_joint.cv_block", self.cv_block)?;
        check_positive("dipped_joint.min_dominance", self.min_dominance)?;
        if self.lengths.is_empty() {
            return Err(param("dipped_joint.lengths", "needs >= 1 length"));
        }
        for &l in &self.lengths {
            check_positive("dipped_joint.lengths", l)?;
        }
        if self.position_grid < 2 || self.depth_steps < 5 {
            return Err(param(
                "dipped_joint",
                "needs >= 2 positions and >= 5 depth steps",
            ));
        }
        Ok(())
    }
}

/// A wheel flat: depth, wheel radius and where on the rolling distance the flat begins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelFlat {
    /// Depth d (m).
    pub depth: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Rolling distance at which the first flat passage begins (m), in [0, 2πR).
    pub start: f64,
}

impl WheelFlat {
    /// Flat length L = √(8·R·d) (chord of depth d, d ≪ R).
    pub fn length(&self) -> f64 {
        (8.0 * self.wheel_radius * self.depth.max(0.0)).sqrt()
    }

    /// Dip of the wheel centre at rolling distance s (m).
    pub fn dip(&self, s: f64) -> f64 {
        let l = self.length();
        if l <= 0.0 {
            return 0.0;
        }
        let u = (s - self.start).rem_euclid(2.0 * std::f64::consts::PI * self.wheel_radius);
        if u < l {
            0.5 * self.depth * (1.0 - (2.0 * std::f64::consts::PI * u / l).cos())
        } else {
            0.0
        }
    }

    /// The excitation series at `speed` (m/s): sample i at rolling distance speed·i/fs.
    pub fn excitation(&self, speed: f64, sample_rate: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| self.dip(speed * i as f64 / sample_rate))
            .collect()
    }
}

/// Settings of the wheel-flat candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelFlatSettings {
    /// Largest depth searched (m).
    pub max_depth: f64,
    /// Harmonics of the revolution frequency in the detection test.
    pub harmonics: usize,
    /// Golden-section steps of the depth search.
    pub depth_steps: usize,
    /// Grid points of the flat position around the synchronous-average peak.
    pub position_grid: usize,
}

impl Default for WheelFlatSettings {
    fn default() -> Self {
        WheelFlatSettings {
            max_depth: 3e-3,
            harmonics: 8,
            depth_steps: 30,
            position_grid: 17,
        }
    }
}

/// A dynamic candidate effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum DynamicCandidate {
    /// Discrete rather than continuous support: sleeper passing at V/a.
    DiscreteSupport,
    /// A wheel flat.
    WheelFlat(WheelFlatSettings),
    /// A dipped joint or local irregularity of the rail: one local transient.
    DippedJoint(DippedJointSettings),
    /// A stiffness transition: a change of the mean wheel load along the run.
    StiffnessTransition,
}

impl DynamicCandidate {
    /// The dynamic library with default settings, in the order of `stdlib/effects.dvti`.
    pub fn library() -> Vec<DynamicCandidate> {
        vec![
            DynamicCandidate::DiscreteSupport,
            DynamicCandidate::WheelFlat(WheelFlatSettings::default()),
            DynamicCandidate::DippedJoint(DippedJointSettings::default()),
            DynamicCandidate::StiffnessTransition,
        ]
    }

    /// Stable name (the stdlib block name).
    pub fn name(&self) -> &'static str {
        match self {
            DynamicCandidate::DiscreteSupport => "discrete_support",
            DynamicCandidate::WheelFlat(_) => "wheel_flat",
            DynamicCandidate::DippedJoint(_) => "dipped_joint",
            DynamicCandidate::StiffnessTransition => "stiffness_transition",
        }
    }

    /// The structure test that points at this candidate.
    pub fn signature_test(&self) -> &'static str {
        match self {
            DynamicCandidate::DiscreteSupport => "sleeper_passing",
            DynamicCandidate::WheelFlat(_) => "wheel_revolution",
            DynamicCandidate::DippedJoint(_) => "local_transient",
            DynamicCandidate::StiffnessTransition => "level_change",
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> LoopResult<()> {
        if let DynamicCandidate::DippedJoint(s) = self {
            s.validate()?;
        }
        if let DynamicCandidate::WheelFlat(s) = self {
            check_positive("wheel_flat.max_depth", s.max_depth)?;
            if s.harmonics == 0 || s.depth_steps < 5 || s.position_grid == 0 {
                return Err(param(
                    "wheel_flat",
                    "needs >= 1 harmonic, >= 5 depth steps and >= 1 position",
                ));
            }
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
