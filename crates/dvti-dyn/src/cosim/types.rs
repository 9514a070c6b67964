//! Inputs, parameters and outputs of the co-simulation.

use crate::contact::WheelProfile;
use crate::error::{non_negative, param, positive, DynError, DynResult};
use crate::track_dyn::TrackModel;
use crate::vehicle::{BodyKind, Vehicle};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A sampled vertical irregularity of one rail in run coordinates: `values[i]` at
/// x0 + i·step, linear in between. Positive **downward** (a dip is positive), in m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Position of the first sample (m).
    pub x0: f64,
    /// Sample spacing (m), > 0.
    pub step: f64,
    /// Irregularity (m, + down).
    pub values: Vec<f64>,
}

impl Profile {
    /// Checks the step and values; `name` goes into the error.
    pub fn validate(&self, name: &str) -> DynResult<()> {
        let err = |what: String| DynError::Input {
            input: name.to_string(),
            what,
        };
        if !(self.x0.is_finite() && positive(self.step)) {
            return Err(err(format!(
                "x0 = {} m, step = {} m: need finite x0 and step > 0",
                self.x0, self.step
            )));
        }
        if self.values.len() < 2 {
            return Err(err("needs at least 2 samples".into()));
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(err(format!("sample {i} is not finite")));
        }
        Ok(())
    }

    /// Converts a profile of dvti-signal (synthesis, reconstruction) in run coordinates.
    pub fn from_signal(p: &dvti_signal::Profile) -> Profile {
        Profile {
            x0: p.start_m,
            step: p.step_m,
            values: p.values.clone(),
        }
    }

    /// Covered range (m).
    pub fn range(&self) -> (f64, f64) {
        (
            self.x0,
            self.x0 + self.step * (self.values.len().saturating_sub(1)) as f64,
        )
    }

    /// Value at x (linear interpolation), None outside.
    pub fn at(&self, x: f64) -> Option<f64> {
        let s = (x - self.x0) / self.step;
        let n = self.values.len();
        if !(s >= -1e-9 && s <= (n - 1) as f64 + 1e-9) || n < 2 {
            return None;
        }
        let i = (s.floor().max(0.0) as usize).min(n - 2);
        let f = (s - i as f64).clamp(0.0, 1.0);
        Some(self.values[i] * (1.0 - f) + self.values[i + 1] * f)
    }
}

/// An extra vertical irregularity under ONE wheel that rolls with it (a wheel defect such
/// as a flat): indexed by the vehicle's travelled distance since `CosimParams::start`, not
/// by track position. `values[i]` at travelled distance i·step, linear in between, 0 beyond
/// the last sample (and before the first). Positive **downward** like [`Profile`] (a flat
/// lowers the wheel centre), in m. It adds to the rail irregularity under that wheel only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelExcitation {
    /// Contact name as in `Vehicle::contacts()` (e.g. "ws1.right").
    pub wheel: String,
    /// Travelled distance between samples (m), > 0.
    pub step: f64,
    /// Excitation (m, + down).
    pub values: Vec<f64>,
}

impl WheelExcitation {
    /// Checks the step and the values (the wheel name is checked by `simulate`).
    pub fn validate(&self) -> DynResult<()> {
        let err = |what: String| DynError::Input {
            input: format!("wheel excitation of '{}'", self.wheel),
            what,
        };
        if !positive(self.step) {
            return Err(err(format!("step = {} m: need finite step > 0", self.step)));
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(err(format!("sample {i} is not finite")));
        }
        Ok(())
    }

    /// Value after `travelled` m (linear interpolation; 0 outside the samples).
    pub fn at(&self, travelled: f64) -> f64 {
        let n = self.values.len();
        let s = travelled / self.step;
        if n == 0 || !(s >= 0.0 && s <= (n - 1) as f64) {
            return 0.0;
        }
        if n == 1 {
            return self.values[0];
        }
        let i = (s.floor() as usize).min(n - 2);
        let f = s - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// One rail: its track model, where it lies in run coordinates, and its irregularity.
#[derive(Debug, Clone)]
pub struct RailInput {
    /// Track model, shared (a sweep runs many speeds and geometries over one condensed
    /// track without copying it).
    pub track: Arc<TrackModel>,
    /// Run coordinate of the track model's x = 0 (m): a calibrated region whose seats are
    /// numbered from its own origin is placed by its offset.
    pub offset: f64,
    /// Vertical irregularity in run coordinates (None = perfect rail).
    pub irregularity: Option<Profile>,
}

/// A point of a body whose vertical acceleration is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyPoint {
    /// Body index.
    pub body: usize,
    /// Longitudinal offset from the body's centre (m).
    pub dx: f64,
}

/// A fixed point of a rail whose deflection is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RailPointRequest {
    /// Rail index.
    pub rail: usize,
    /// Run coordinate (m), e.g. a seat.
    pub x: f64,
}

/// Dynamic time integration or quasi-static sequence of equilibria.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum RunKind {
    /// Time integration at `speed`.
    #[default]
    Dynamic,
    /// Static equilibrium at positions `step` apart (the limit of the dissertation's 1 m/s
    /// Model 3 run without inertia); `speed` then only sets the time axis.
    QuasiStatic {
        /// Distance between positions (m).
        step: f64,
    },
}

/// Parameters of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CosimParams {
    /// Vehicle speed (m/s), > 0.
    pub speed: f64,
    /// Run coordinate of the vehicle reference (x = 0 of the vehicle frame) at t = 0 (m).
    pub start: f64,
    /// Distance run (m), > 0.
    pub distance: f64,
    /// Time step (s). Default 5e−5 s.
    pub dt: f64,
    /// Newmark β (default ¼) and γ (default ½): average acceleration.
    pub newmark_beta: f64,
    /// Newmark γ.
    pub newmark_gamma: f64,
    /// Hertz constant. Default worn profile (THESIS.md).
    pub wheel_profile: WheelProfile,
    /// Steps required per wheel–rail contact period (default 10).
    pub steps_per_contact_period: f64,
    /// Newton tolerance on the contact force (N). Default 1e−3 N.
    pub newton_tolerance: f64,
    /// Newton iteration limit per step (default 50).
    pub max_newton_iterations: usize,
    /// A wheel off the rail for longer than this (s) is reported (default 1e−3 s).
    pub contact_loss_threshold: f64,
    /// Record every n-th step (default 1). Filter before decimating: the 20 Hz filter is
    /// applied at the recorded rate.
    pub record_every: usize,
    /// Rail points whose deflection is recorded.
    pub rail_deflection_at: Vec<RailPointRequest>,
    /// Body points whose vertical acceleration is recorded (default: none; see
    /// [`CosimParams::with_body_centres`]).
    pub body_acceleration_at: Vec<BodyPoint>,
    /// Symmetric vehicle and track: only rail 0 is simulated and every wheel on another
    /// rail carries the force of its wheelset's rail-0 wheel (exact when both rails and
    /// irregularities are identical and roll is not modelled). Default false.
    pub mirror_rails: bool,
    /// Apply the EN 14363 20 Hz 4th-order Butterworth (zero phase, dvti-signal) to the wheel
    /// forces. Default true.
    pub filter_wheel_force: bool,
    /// Dynamic run or quasi-static sequence.
    pub kind: RunKind,
    /// Record the total mechanical energy (vehicle + contacts + tracks, gravity included).
    /// Default false.
    pub record_energy: bool,
    /// Per-wheel excitations (wheel defects rolling with the wheel), added to the rail
    /// irregularity under the named wheel in the initial equilibrium, the dynamic and the
    /// quasi-static run. Several on one wheel add up. With `mirror_rails` a defect must be
    /// put on the simulated (rail-0) wheel of its wheelset, and then stands for both wheels
    /// of that wheelset (the mirror is symmetric); naming the mirrored twin is an error that
    /// names the wheel to use. Default empty.
    pub wheel_excitation: Vec<WheelExcitation>,
}

impl Default for CosimParams {
    fn default() -> Self {
        CosimParams {
            speed: 160.0 / 3.6,
            start: 0.0,
            distance: 100.0,
            dt: 5e-5,
            newmark_beta: 0.25,
            newmark_gamma: 0.5,
            wheel_profile: WheelProfile::Worn,
            steps_per_contact_period: 10.0,
            newton_tolerance: 1e-3,
            max_newton_iterations: 50,
            contact_loss_threshold: 1e-3,
            record_every: 1,
            rail_deflection_at: Vec::new(),
            body_acceleration_at: Vec::new(),
            mirror_rails: false,
            filter_wheel_force: true,
            kind: RunKind::Dynamic,
            record_energy: false,
            wheel_excitation: Vec::new(),
        }
    }
}

impl CosimParams {
    /// Records the acceleration at the centre of every rigid body of `vehicle`.
    pub fn with_body_centres(mut self, vehicle: &Vehicle) -> Self {
        self.body_acceleration_at = vehicle
            .bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| b.kind == BodyKind::Rigid)
            .map(|(body, _)| BodyPoint { body, dx: 0.0 })
            .collect();
        self
    }

    /// Checks the values.
    pub fn validate(&self) -> DynResult<()> {
        for (name, v) in [
            ("speed", self.speed),
            ("distance", self.distance),
            ("dt", self.dt),
            ("steps_per_contact_period", self.steps_per_contact_period),
            ("newton_tolerance", self.newton_tolerance),
        ] {
            if !positive(v) {
                return Err(param(name, format!("{v} must be finite and > 0")));
            }
        }
        if !self.start.is_finite() {
            return Err(param("start", "must be finite"));
        }
        if !non_negative(self.contact_loss_threshold) {
            return Err(param("contact_loss_threshold", "must be finite and >= 0"));
        }
        let stable = self.newmark_gamma.is_finite()
            && self.newmark_beta.is_finite()
            && self.newmark_gamma >= 0.5
            && self.newmark_beta >= 0.25 * (0.5 + self.newmark_gamma).powi(2) - 1e-12;
        if !stable {
            return Err(param(
                "newmark",
                format!(
                    "β = {}, γ = {} is not unconditionally stable (need γ ≥ ½, β ≥ (½ + γ)²/4)",
                    self.newmark_beta, self.newmark_gamma
                ),
            ));
        }
        if self.max_newton_iterations == 0 {
            return Err(param("max_newton_iterations", "must be at least 1"));
        }
        if self.record_every == 0 {
            return Err(param("record_every", "must be at least 1"));
        }
        if let RunKind::QuasiStatic { step } = self.kind {
            if !positive(step) {
                return Err(param("quasi-static step", format!("{step} m must be > 0")));
            }
        }
        for e in &self.wheel_excitation {
            e.validate()?;
        }
        let steps = self.distance / self.speed / self.dt;
        if steps > 5.0e7 {
            return Err(param(
                "dt",
                format!("{steps:.3e} steps requested; more than 5e7 is refused"),
            ));
        }
        Ok(())
    }
}

/// Force history of one wheel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelHistory {
    /// Wheel name.
    pub name: String,
    /// Rail index.
    pub rail: usize,
    /// Longitudinal position in the vehicle frame (m).
    pub x_offset: f64,
    /// Static wheel load of the initial equilibrium (N).
    pub static_load: f64,
    /// Raw contact force (N, compression positive).
    pub force: Vec<f64>,
    /// EN 14363 20 Hz filtered force (N), when requested.
    pub filtered: Option<Vec<f64>>,
}

/// Deflection history of one rail point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeflectionHistory {
    /// Rail index.
    pub rail: usize,
    /// Run coordinate (m).
    pub x: f64,
    /// Deflection (m, + down).
    pub deflection: Vec<f64>,
}

/// Acceleration history of one body point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccelerationHistory {
    /// Body name.
    pub body: String,
    /// Offset from the body centre (m).
    pub dx: f64,
    /// Vertical acceleration (m/s², + down).
    pub acceleration: Vec<f64>,
}

/// A wheel off the rail for longer than the threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactLoss {
    /// Wheel name.
    pub wheel: String,
    /// Run coordinate of the wheel where contact was lost (m).
    pub start_x: f64,
    /// Where it was regained (or the end of the run) (m).
    pub end_x: f64,
    /// Duration (s).
    pub duration: f64,
}

/// Non-fatal findings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Warning {
    /// The speed is at or above the track's critical speed.
    CriticalSpeed {
        /// Rail index.
        rail: usize,
        /// Vehicle speed (m/s).
        speed: f64,
        /// Critical speed of the track (m/s).
        critical_speed: f64,
        /// Softest seat (index in the track model).
        seat: usize,
    },
}

/// Result of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CosimOutput {
    /// Time of each record (s).
    pub time: Vec<f64>,
    /// Run coordinate of the vehicle reference at each record (m).
    pub position: Vec<f64>,
    /// Record rate (Hz).
    pub sample_rate_hz: f64,
    /// Every wheel (mirrored wheels included).
    pub wheels: Vec<WheelHistory>,
    /// Requested rail deflections.
    pub rail_deflection: Vec<DeflectionHistory>,
    /// Requested body accelerations.
    pub body_acceleration: Vec<AccelerationHistory>,
    /// Contact losses longer than the threshold.
    pub contact_losses: Vec<ContactLoss>,
    /// Warnings (critical speed).
    pub warnings: Vec<Warning>,
    /// Highest wheel–rail contact frequency (Hz) and the largest admissible step (s).
    pub contact_frequency_hz: f64,
    /// Largest admissible step (s).
    pub max_step: f64,
    /// Critical speed of each rail's track (m/s; None for a rigid rail).
    pub critical_speed: Vec<Option<f64>>,
    /// Total mechanical energy at each record (J), when requested: ½Σm·v² + ½qᵀKq + series
    /// mounting springs + Hertz (2/5·P·δ) − gravity·q + each track's ½vᵀMv + ½uᵀKu. It is
    /// conserved without dampers on a rigid, perfect rail; on a flexible track the moving
    /// contact exchanges energy with the drive (sleeper passing), and irregularities do work.
    pub energy: Option<Vec<f64>>,
}

/// Counters of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct CosimStats {
    /// Time steps (or quasi-static positions).
    pub steps: usize,
    /// Newton iterations in total.
    pub newton_iterations: usize,
    /// Largest Newton iteration count of one step.
    pub max_newton_iterations: usize,
    /// Wheel-steps without contact.
    pub wheel_steps_without_contact: usize,
    /// Newton iterations of the initial static equilibrium.
    pub static_iterations: usize,
}
