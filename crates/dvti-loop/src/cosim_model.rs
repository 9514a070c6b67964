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
//!
//! Rail dips ([`RailDip`], the dipped-joint candidate) are added to the irregularity profile
//! of the rail the measured wheel runs on, so every wheel on that rail passes them. With
//! `mirror_rails` only rail 0 is simulated and the other rail copies it: the dip then stands
//! for the same dip on both rails at the same position (a symmetric pair of joints). A rail
//! without a profile gets a zero profile covering every wheel over the run (step V/fs); an
//! existing profile keeps its grid if it is at least as fine as V/fs, otherwise it is
//! resampled (linearly, as `Profile::at` reads it) at V/fs over its own range.

use crate::effects::dynamic::{DynamicSetup, RailDip, WheelLoadModel};
use crate::error::{LoopError, LoopResult};
use dvti_dyn::{
    simulate, vehicle_modes, CosimOutput, CosimParams, CosimStats, DynError, ModesParams, Profile,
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
        self.run_on(&self.rails, excitation, sample_rate)
    }

    /// The rail index of the measured wheel and its wheelset's x in the vehicle frame (m).
    fn measured_wheel(&self) -> LoopResult<(usize, f64)> {
        self.wheel_radius()?;
        let contacts = self.vehicle.contacts();
        let (body, c) = contacts
            .iter()
            .find(|(_, c)| c.name == self.wheel)
            .ok_or_else(|| LoopError::WheelLoadModel(format!("no wheel '{}'", self.wheel)))?;
        let x = self.vehicle.bodies.get(*body).map_or(0.0, |b| b.x);
        Ok((c.rail, x))
    }

    /// The rails with `dip` added to the irregularity of the measured wheel's rail (see the
    /// module notes), for a run of `n` samples at `sample_rate`.
    pub fn rails_with_dip(
        &self,
        dip: &RailDip,
        sample_rate: f64,
        n: usize,
    ) -> LoopResult<Vec<RailInput>> {
        if !(dip.x0.is_finite() && dip.depth.is_finite() && dip.length.is_finite())
            || dip.length <= 0.0
        {
            return Err(LoopError::WheelLoadModel(format!(
                "rail dip x0 = {} m, depth = {} m, length = {} m: needs finite values and a length > 0",
                dip.x0, dip.depth, dip.length
            )));
        }
        let (rail, _) = self.measured_wheel()?;
        let rail = if self.params.mirror_rails { 0 } else { rail };
        let mut rails = self.rails.clone();
        let Some(target) = rails.get_mut(rail) else {
            return Err(LoopError::WheelLoadModel(format!(
                "wheel '{}' runs on rail {rail} but {} rails are given",
                self.wheel,
                self.rails.len()
            )));
        };
        let h = self.params.speed / sample_rate;
        let profile = match &target.irregularity {
            Some(p) if p.step <= h => Profile {
                x0: p.x0,
                step: p.step,
                values: p
                    .values
                    .iter()
                    .enumerate()
                    .map(|(i, v)| v + dip.at(p.x0 + i as f64 * p.step))
                    .collect(),
            },
            Some(p) => {
                let (a, b) = p.range();
                let m = ((b - a) / h).ceil() as usize + 1;
                Profile {
                    x0: a,
                    step: h,
                    values: (0..m)
                        .map(|i| {
                            let x = (a + i as f64 * h).min(b);
                            p.at(x).unwrap_or(0.0) + dip.at(x)
                        })
                        .collect(),
                }
            }
            None => {
                let bodies: Vec<f64> = self.vehicle.bodies.iter().map(|b| b.x).collect();
                let lo = bodies.iter().copied().fold(0.0f64, f64::min);
                let hi = bodies.iter().copied().fold(0.0f64, f64::max);
                let distance = n.saturating_sub(1) as f64 * h;
                let a = self.params.start + lo - 1.0;
                let b = self.params.start + distance + hi + 1.0;
                let m = ((b - a) / h).ceil() as usize + 1;
                if m > 50_000_000 {
                    return Err(LoopError::WheelLoadModel(format!(
                        "a zero rail profile over [{a:.1}, {b:.1}] m at {h} m would hold {m} samples"
                    )));
                }
                Profile {
                    x0: a,
                    step: h,
                    values: (0..m).map(|i| dip.at(a + i as f64 * h)).collect(),
                }
            }
        };
        target.irregularity = Some(profile);
        Ok(rails)
    }

    /// [`CosimWheelLoad::run`] on the given rails instead of the model's own.
    pub fn run_on(
        &self,
        rails: &[RailInput],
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
            match simulate(&self.vehicle, rails, &params) {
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
        let out = self.run(excitation, sample_rate)?.0;
        self.measured_series(out, excitation.len())
    }

    fn wheel_position(&self, time: f64) -> Option<f64> {
        let (_, x) = self.measured_wheel().ok()?;
        Some(self.params.start + x + self.params.speed * time)
    }

    fn wheel_load_with_rail_dip(
        &self,
        excitation: &[f64],
        dip: &RailDip,
        sample_rate: f64,
    ) -> LoopResult<Option<Vec<f64>>> {
        let rails = self.rails_with_dip(dip, sample_rate, excitation.len())?;
        let out = self.run_on(&rails, excitation, sample_rate)?.0;
        self.measured_series(out, excitation.len()).map(Some)
    }
}

impl CosimWheelLoad {
    /// The measured wheel's (raw or filtered) force of a run, exactly `n` samples.
    fn measured_series(&self, out: CosimOutput, n: usize) -> LoopResult<Vec<f64>> {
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
        if series.len() != n {
            return Err(LoopError::WheelLoadModel(format!(
                "the co-simulation recorded {} samples of wheel '{}' for {n} requested",
                series.len(),
                self.wheel,
            )));
        }
        Ok(series)
    }
}
