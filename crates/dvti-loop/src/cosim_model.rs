//! dvti-dyn's vehicle–track co-simulation as the loop's [`WheelLoadModel`]: the excitation
//! series becomes a wheel excitation (a defect rolling with one wheel) and the model returns
//! that wheel's recorded contact force.
//!
//! For a requested sample rate fs the run uses dt = 1/(fs·m) and records every m-th step,
//! so that record i lies at t = i/fs. m ≥ 1 is the smallest integer with dt ≤ `params.dt`
//! (an upper bound the caller declares) that also passes the co-simulation's contact-step
//! check: when the check refuses the step, m is raised to fit the admissible step it names
//! and kept for later calls. A series of n samples needs n − 1 intervals: distance =
//! (n − 1)·V/fs, and the run records exactly n values (any other count is an error, never
//! padded).

use crate::effects::dynamic::{DynamicSetup, WheelLoadModel};
use crate::error::{LoopError, LoopResult};
use dvti_dyn::{
    simulate, vehicle_modes, CosimOutput, CosimParams, CosimStats, DynError, ModesParams,
    RailInput, TrackModel, Vehicle, WheelExcitation,
};
use std::sync::{Arc, Mutex};

/// The co-simulation behind a wheel-load series of one wheel.
#[derive(Debug)]
pub struct CosimWheelLoad {
    /// The vehicle.
    pub vehicle: Arc<Vehicle>,
    /// Rails (track models, offsets, rail irregularities) as for [`dvti_dyn::simulate`].
    pub rails: Vec<RailInput>,
    /// Run parameters: speed, start, `dt` as the largest step allowed, contact and Newton
    /// settings, mirroring, further wheel excitations (kept). `distance`, `record_every` and
    /// `filter_wheel_force` are set per call.
    pub params: CosimParams,
    /// The wheel whose load is measured (a name of `Vehicle::contacts()`; with
    /// `mirror_rails` a rail-0 wheel).
    pub wheel: String,
    /// Return the EN 14363 20 Hz filtered force instead of the raw contact force.
    pub filtered: bool,
    /// Substeps per sample of the finest run so far (raised by the contact-step check; only
    /// ever grows, so later calls start from an admissible step).
    substeps: Mutex<usize>,
}

impl Clone for CosimWheelLoad {
    fn clone(&self) -> Self {
        CosimWheelLoad {
            vehicle: self.vehicle.clone(),
            rails: self.rails.clone(),
            params: self.params.clone(),
            wheel: self.wheel.clone(),
            filtered: self.filtered,
            substeps: Mutex::new(self.learned_substeps()),
        }
    }
}

fn dyn_err(stage: &'static str) -> impl Fn(DynError) -> LoopError {
    move |source| LoopError::Dynamics { stage, source }
}

impl CosimWheelLoad {
    /// The model of `wheel`'s load; checks the vehicle, the parameters and the wheel name.
    pub fn new(
        vehicle: Arc<Vehicle>,
        rails: Vec<RailInput>,
        params: CosimParams,
        wheel: &str,
        filtered: bool,
    ) -> LoopResult<CosimWheelLoad> {
        vehicle
            .validate()
            .map_err(dyn_err("wheel-load model: vehicle"))?;
        params
            .validate()
            .map_err(dyn_err("wheel-load model: parameters"))?;
        let model = CosimWheelLoad {
            vehicle,
            rails,
            params,
            wheel: wheel.to_string(),
            filtered,
            substeps: Mutex::new(1),
        };
        model.wheel_radius()?;
        Ok(model)
    }

    /// Rolling radius of the measured wheel (m); an unknown name lists the wheels.
    pub fn wheel_radius(&self) -> LoopResult<f64> {
        let contacts = self.vehicle.contacts();
        contacts
            .iter()
            .find(|(_, c)| c.name == self.wheel)
            .map(|(_, c)| c.wheel_radius)
            .ok_or_else(|| {
                let names: Vec<&str> = contacts.iter().map(|(_, c)| c.name.as_str()).collect();
                LoopError::WheelLoadModel(format!(
                    "no wheel '{}'; the vehicle's wheels are {}",
                    self.wheel,
                    names.join(", ")
                ))
            })
    }

    /// The [`DynamicSetup`] of the run: speed from the parameters, the measured wheel's
    /// diameter, the sleeper spacing (given, or the median seat spacing of the modal track
    /// under the wheel) and the vehicle's undamped modes on `modes`' support.
    pub fn dynamic_setup(
        &self,
        sleeper_spacing: Option<f64>,
        modes: &ModesParams,
    ) -> LoopResult<DynamicSetup> {
        let radius = self.wheel_radius()?;
        let rail = self
            .vehicle
            .contacts()
            .iter()
            .find(|(_, c)| c.name == self.wheel)
            .map(|(_, c)| c.rail)
            .unwrap_or(0);
        let spacing = match sleeper_spacing {
            Some(a) => a,
            None => match self.rails.get(rail).map(|r| r.track.as_ref()) {
                Some(TrackModel::Modal(m)) if m.seat_x.len() >= 2 => {
                    let mut d: Vec<f64> = m.seat_x.windows(2).map(|w| w[1] - w[0]).collect();
                    d.sort_by(f64::total_cmp);
                    d[d.len() / 2]
                }
                _ => {
                    return Err(LoopError::WheelLoadModel(format!(
                        "the sleeper spacing cannot be read from the track of rail {rail} \
                         (only a modal track lists its seats); give it"
                    )))
                }
            },
        };
        let (vm, _) = vehicle_modes(&self.vehicle, modes).map_err(dyn_err("vehicle modes"))?;
        let setup = DynamicSetup {
            speed: self.params.speed,
            wheel_diameter: 2.0 * radius,
            sleeper_spacing: spacing,
            vehicle_modes_hz: vm.undamped.iter().map(|m| m.frequency_hz).collect(),
        };
        setup.validate()?;
        Ok(setup)
    }

    /// Substeps per sample of the finest run so far (1 before the first run).
    pub fn learned_substeps(&self) -> usize {
        self.substeps.lock().map(|m| *m).unwrap_or(1)
    }

    /// Runs the co-simulation with `excitation` (m, + down, one value per sample at
    /// `sample_rate` Hz) under the measured wheel; returns the whole output.
    pub fn run(
        &self,
        excitation: &[f64],
        sample_rate: f64,
    ) -> LoopResult<(CosimOutput, CosimStats)> {
        let n = excitation.len();
        if !(sample_rate.is_finite() && sample_rate > 0.0) || n < 2 {
            return Err(LoopError::WheelLoadModel(format!(
                "needs a sample rate > 0 and >= 2 samples (got {sample_rate} Hz, {n} samples)"
            )));
        }
        let speed = self.params.speed;
        // Smallest m with dt = 1/(fs·m) ≤ params.dt (the 1e-9 absorbs rounding of exact ratios).
        let from_dt = (1.0 / (sample_rate * self.params.dt) - 1e-9)
            .ceil()
            .max(1.0);
        if !(from_dt.is_finite() && from_dt < 1e7) {
            return Err(LoopError::WheelLoadModel(format!(
                "{from_dt} substeps per sample at {sample_rate} Hz with dt <= {} s",
                self.params.dt
            )));
        }
        let mut m = (from_dt as usize).max(self.learned_substeps());
        let mut params = self.params.clone();
        params.distance = (n - 1) as f64 * speed / sample_rate;
        params.filter_wheel_force = self.filtered;
        params.wheel_excitation.push(WheelExcitation {
            wheel: self.wheel.clone(),
            step: speed / sample_rate,
            values: excitation.to_vec(),
        });
        for _ in 0..4 {
            params.dt = 1.0 / (sample_rate * m as f64);
            params.record_every = m;
            match simulate(&self.vehicle, &self.rails, &params) {
                Err(DynError::StepTooCoarse { max_step, .. }) => {
                    let need = (1.0 / (sample_rate * max_step)).ceil() as usize;
                    m = need.max(m + 1);
                    if let Ok(mut s) = self.substeps.lock() {
                        *s = (*s).max(m);
                    }
                }
                other => {
                    if other.is_ok() {
                        if let Ok(mut s) = self.substeps.lock() {
                            *s = (*s).max(m);
                        }
                    }
                    return other.map_err(dyn_err("co-simulation (wheel-load model)"));
                }
            }
        }
        Err(LoopError::WheelLoadModel(format!(
            "the contact-step check still refuses {m} substeps per sample at {sample_rate} Hz"
        )))
    }
}

impl WheelLoadModel for CosimWheelLoad {
    fn wheel_load(&self, excitation: &[f64], sample_rate: f64) -> LoopResult<Vec<f64>> {
        let (out, _) = self.run(excitation, sample_rate)?;
        let w = out
            .wheels
            .into_iter()
            .find(|w| w.name == self.wheel)
            .ok_or_else(|| {
                LoopError::WheelLoadModel(format!("wheel '{}' is not recorded", self.wheel))
            })?;
        let series = if self.filtered {
            w.filtered.ok_or_else(|| {
                LoopError::WheelLoadModel(format!(
                    "no filtered force of wheel '{}' (record too short)",
                    self.wheel
                ))
            })?
        } else {
            w.force
        };
        if series.len() != excitation.len() {
            return Err(LoopError::WheelLoadModel(format!(
                "the co-simulation recorded {} samples of wheel '{}' for {} requested",
                series.len(),
                self.wheel,
                excitation.len()
            )));
        }
        Ok(series)
    }
}
