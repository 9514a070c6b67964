//! Output collection and contact-loss tracking.

use super::context::RunContext;
use super::stepper::VehicleState;
use super::{dot, Active, ContactLoss, CosimOutput, CosimParams, CosimStats, Warning};
use super::{AccelerationHistory, DeflectionHistory, WheelHistory};
use crate::track_dyn::RailState;
use crate::vehicle::Vehicle;

/// Collects the outputs and contact-loss events.
pub(crate) struct Recorder {
    pub(crate) time: Vec<f64>,
    pub(crate) position: Vec<f64>,
    wheels: Vec<WheelHistory>,
    /// For each output wheel, the active contact it copies.
    wheel_source: Vec<usize>,
    active_names: Vec<String>,
    active_offsets: Vec<f64>,
    deflection: Vec<DeflectionHistory>,
    accel: Vec<AccelerationHistory>,
    accel_rows: usize,
    loss_start: Vec<Option<(f64, f64)>>,
    losses: Vec<ContactLoss>,
    energy: Option<Vec<f64>>,
}

impl Recorder {
    pub(crate) fn new(
        vehicle: &Vehicle,
        contacts: &[(usize, &crate::vehicle::Contact)],
        actives: &[Active],
        params: &CosimParams,
        static_load: Vec<f64>,
    ) -> Recorder {
        let mut wheels = Vec::new();
        let mut wheel_source = Vec::new();
        for (i, (bi, c)) in contacts.iter().enumerate() {
            if let Some(src) = actives.iter().position(|a| a.members.contains(&i)) {
                wheels.push(WheelHistory {
                    name: c.name.clone(),
                    rail: c.rail,
                    x_offset: vehicle.bodies[*bi].x,
                    static_load: static_load[src],
                    force: Vec::new(),
                    filtered: None,
                });
                wheel_source.push(src);
            }
        }
        Recorder {
            time: Vec::new(),
            position: Vec::new(),
            wheels,
            wheel_source,
            active_names: actives.iter().map(|a| a.name.clone()).collect(),
            active_offsets: actives.iter().map(|a| a.x_offset).collect(),
            deflection: params
                .rail_deflection_at
                .iter()
                .map(|r| DeflectionHistory {
                    rail: r.rail,
                    x: r.x,
                    deflection: Vec::new(),
                })
                .collect(),
            accel: params
                .body_acceleration_at
                .iter()
                .map(|b| AccelerationHistory {
                    body: vehicle.bodies[b.body].name.clone(),
                    dx: b.dx,
                    acceleration: Vec::new(),
                })
                .collect(),
            accel_rows: params.body_acceleration_at.len(),
            loss_start: vec![None; actives.len()],
            losses: Vec::new(),
            energy: params.record_energy.then(Vec::new),
        }
    }

    /// Records one output sample: time `t`, reference position `s`, the contact forces and
    /// accelerations of `st`, the rail deflections of the tracks and the energy if asked for.
    pub(crate) fn record(
        &mut self,
        (t, s): (f64, f64),
        st: &VehicleState,
        states: &[Option<RailState>],
        ctx: &RunContext<'_>,
        energy: Option<f64>,
    ) {
        let (p, acc, rails, body_rows) = (&st.p, &st.a, ctx.rails, &ctx.body_rows);
        if let (Some(list), Some(e)) = (self.energy.as_mut(), energy) {
            list.push(e);
        }
        self.time.push(t);
        self.position.push(s);
        for (w, &src) in self.wheels.iter_mut().zip(&self.wheel_source) {
            w.force.push(p[src]);
        }
        for dh in &mut self.deflection {
            let value = states
                .get(dh.rail)
                .and_then(|s| s.as_ref())
                .and_then(|st| st.deflection(dh.x - rails[dh.rail].offset))
                .unwrap_or(f64::NAN);
            dh.deflection.push(value);
        }
        for (ah, row) in self.accel.iter_mut().zip(body_rows).take(self.accel_rows) {
            ah.acceleration.push(dot(row, acc));
        }
    }

    pub(crate) fn contact_tracking(
        &mut self,
        p: &[f64],
        t: f64,
        s: f64,
        threshold: f64,
        stats: &mut CosimStats,
    ) {
        for c in 0..p.len() {
            let x = s + self.active_offsets[c];
            if p[c] <= 0.0 {
                stats.wheel_steps_without_contact += 1;
                if self.loss_start[c].is_none() {
                    self.loss_start[c] = Some((t, x));
                }
            } else if let Some((t0, x0)) = self.loss_start[c].take() {
                if t - t0 >= threshold {
                    self.losses.push(ContactLoss {
                        wheel: self.active_names[c].clone(),
                        start_x: x0,
                        end_x: x,
                        duration: t - t0,
                    });
                }
            }
        }
    }

    pub(crate) fn close_losses(&mut self, t: f64, s: f64, threshold: f64) {
        for c in 0..self.loss_start.len() {
            if let Some((t0, x0)) = self.loss_start[c].take() {
                if t - t0 >= threshold {
                    self.losses.push(ContactLoss {
                        wheel: self.active_names[c].clone(),
                        start_x: x0,
                        end_x: s + self.active_offsets[c],
                        duration: t - t0,
                    });
                }
            }
        }
    }

    pub(crate) fn finish(
        self,
        sample_rate_hz: f64,
        contact_frequency_hz: f64,
        max_step: f64,
        critical_speed: Vec<Option<f64>>,
        warnings: Vec<Warning>,
    ) -> CosimOutput {
        CosimOutput {
            time: self.time,
            position: self.position,
            sample_rate_hz,
            wheels: self.wheels,
            rail_deflection: self.deflection,
            body_acceleration: self.accel,
            contact_losses: self.losses,
            warnings,
            contact_frequency_hz,
            max_step,
            critical_speed,
            energy: self.energy,
        }
    }
}
