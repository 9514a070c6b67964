//! Closed forms of a constant load moving on an infinite Euler–Bernoulli beam on a Winkler
//! foundation (THESIS.md "Analytic moving-load check"), and the critical speed of a
//! discretely supported track derived from its FEM assembly.
//!
//! v_cr = (4·k·EI/m²)^{1/4}, β = (k/(4·EI))^{1/4}, α = v/v_cr, undamped deflection under the
//! load w₀ = P·β/(2k·√(1 − α²)) (k in N/m², m in kg/m).

use crate::error::{param, positive, DynError, DynResult};
use crate::track_dyn::{Newmark, RailState, TrackModel};
use dvti_fem::Assembled;
use serde::Serialize;

/// An Euler–Bernoulli beam on a Winkler foundation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WinklerBeam {
    /// Bending stiffness EI (N·m²).
    pub ei: f64,
    /// Mass per length (kg/m).
    pub mass_per_length: f64,
    /// Foundation modulus k (N/m per m of beam = N/m²).
    pub foundation: f64,
}

impl WinklerBeam {
    /// Checks the values.
    pub fn validate(&self) -> DynResult<()> {
        for (name, v) in [
            ("ei", self.ei),
            ("mass_per_length", self.mass_per_length),
            ("foundation", self.foundation),
        ] {
            if !positive(v) {
                return Err(param(name, format!("{v} must be finite and > 0")));
            }
        }
        Ok(())
    }

    /// Critical speed v_cr = (4kEI/m²)^{1/4} (m/s).
    pub fn critical_speed(&self) -> f64 {
        (4.0 * self.foundation * self.ei / (self.mass_per_length * self.mass_per_length)).powf(0.25)
    }

    /// β = (k/4EI)^{1/4} (1/m).
    pub fn beta(&self) -> f64 {
        (self.foundation / (4.0 * self.ei)).powf(0.25)
    }

    /// Undamped steady deflection under a load `p` (N) moving at `speed` (m/s), or an error
    /// at or above the critical speed.
    pub fn deflection_under_load(&self, p: f64, speed: f64) -> DynResult<f64> {
        self.validate()?;
        let alpha = speed / self.critical_speed();
        if !(alpha.is_finite() && (0.0..1.0).contains(&alpha.abs())) {
            return Err(param(
                "speed",
                format!(
                    "{speed} m/s is at or above the critical speed {:.2} m/s",
                    self.critical_speed()
                ),
            ));
        }
        Ok(p * self.beta() / (2.0 * self.foundation * (1.0 - alpha * alpha).sqrt()))
    }

    /// Static deflection line w(x) = P·β/(2k)·e^{−β|x|}(cos β|x| + sin β|x|) (m).
    pub fn static_deflection(&self, p: f64, x: f64) -> f64 {
        let b = self.beta();
        let bx = b * x.abs();
        p * b / (2.0 * self.foundation) * (-bx).exp() * (bx.cos() + bx.sin())
    }
}

/// The critical speed of a discretely supported track, as the Winkler critical speed of its
/// softest seat: k = (series stiffness of the seat's support chain)/(seat spacing), EI and
/// the rail mass from the rail elements, plus the sleeper and ballast masses smeared over the
/// spacing (they move with the rail at the low frequencies of the critical-speed wave, so the
/// estimate is the lower, conservative one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriticalSpeed {
    /// Critical speed (m/s).
    pub speed: f64,
    /// Index of the softest seat.
    pub seat: usize,
    /// The equivalent beam of that seat.
    pub beam: WinklerBeam,
}

impl CriticalSpeed {
    /// From an FEM assembly.
    pub fn from_assembled(a: &Assembled) -> DynResult<CriticalSpeed> {
        let dofs = &a.dofs;
        let n_seats = dofs.seat_node.len();
        if n_seats < 2 || a.elements.is_empty() {
            return Err(DynError::Track(
                "needs at least 2 seats and one rail element".into(),
            ));
        }
        let el = &a.elements[0];
        let seat_x: Vec<f64> = dofs.seat_node.iter().map(|&s| dofs.node_x[s]).collect();
        // Mass on every non-rail dof of each seat (sleeper, ballast) from M's diagonal.
        let diag = |d: usize| -> f64 {
            let rows = a.m.symbolic().row_idx_of_col_raw(d);
            rows.iter()
                .position(|&r| r == d)
                .map(|p| a.m.val_of_col(d)[p])
                .unwrap_or(0.0)
        };
        let mut best: Option<CriticalSpeed> = None;
        for seat in 0..n_seats {
            let compliance: f64 = a
                .springs
                .iter()
                .filter(|s| s.seat == seat)
                .map(|s| 1.0 / s.stiffness)
                .sum();
            if compliance.is_nan() || compliance <= 0.0 {
                continue;
            }
            let spacing = if seat == 0 {
                seat_x[1] - seat_x[0]
            } else if seat == n_seats - 1 {
                seat_x[seat] - seat_x[seat - 1]
            } else {
                0.5 * (seat_x[seat + 1] - seat_x[seat - 1])
            };
            let extra: f64 = [dofs.sleeper[seat], dofs.ballast[seat]]
                .into_iter()
                .flatten()
                .map(diag)
                .sum();
            let beam = WinklerBeam {
                ei: el.ei,
                mass_per_length: el.rho_a + extra / spacing,
                foundation: 1.0 / compliance / spacing,
            };
            let speed = beam.critical_speed();
            if best.is_none_or(|b| speed < b.speed) {
                best = Some(CriticalSpeed { speed, seat, beam });
            }
        }
        best.ok_or_else(|| DynError::Track("no supported seat".into()))
    }
}

/// A constant force moving along the rail.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MovingLoad {
    /// Track coordinate at t = 0 (m).
    pub x0: f64,
    /// Force (N, + down).
    pub force: f64,
}

/// Parameters of [`simulate_moving_loads`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MovingLoadParams {
    /// Speed (m/s).
    pub speed: f64,
    /// Time step (s).
    pub dt: f64,
    /// Duration (s).
    pub duration: f64,
    /// The loads grow from 0 with a raised-cosine ramp over this time (s), so that the track
    /// follows the moving steady state without a start transient (0 = applied at once).
    pub ramp_time: f64,
}

impl MovingLoadParams {
    /// Checks the values.
    pub fn validate(&self) -> DynResult<()> {
        for (name, v) in [
            ("speed", self.speed),
            ("dt", self.dt),
            ("duration", self.duration),
        ] {
            if !v.is_finite() || v < 0.0 || (name != "speed" && v == 0.0) {
                return Err(param(name, format!("{v} must be finite and > 0")));
            }
        }
        if !(self.ramp_time.is_finite() && self.ramp_time >= 0.0) {
            return Err(param("ramp_time", "must be finite and >= 0"));
        }
        Ok(())
    }
}

/// Output of [`simulate_moving_loads`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MovingLoadOutput {
    /// Time (s).
    pub time: Vec<f64>,
    /// Rail deflection under each load (m), `[load][step]`.
    pub under_load: Vec<Vec<f64>>,
}

/// Moves constant forces over a track model (modal or FEM) with the co-simulation's Newmark
/// integrator (average acceleration); records the rail deflection under each force.
pub fn simulate_moving_loads(
    track: &TrackModel,
    loads: &[MovingLoad],
    params: &MovingLoadParams,
) -> DynResult<MovingLoadOutput> {
    params.validate()?;
    if loads.is_empty()
        || loads
            .iter()
            .any(|l| !(l.x0.is_finite() && l.force.is_finite()))
    {
        return Err(param(
            "loads",
            "need at least one load with finite position and force",
        ));
    }
    let mut state = RailState::new(track)?;
    let nm = Newmark::new(params.dt, 0.25, 0.5);
    let xs0: Vec<f64> = loads.iter().map(|l| l.x0).collect();
    let ramp = |t: f64| -> f64 {
        if params.ramp_time <= 0.0 || t >= params.ramp_time {
            1.0
        } else {
            0.5 * (1.0 - (std::f64::consts::PI * t / params.ramp_time).cos())
        }
    };
    let p0: Vec<f64> = loads.iter().map(|l| l.force * ramp(0.0)).collect();
    state.set_static(&xs0, &p0)?;
    state.set_step(nm)?;
    let n_steps = (params.duration / params.dt).ceil() as usize;
    let nl = loads.len();
    let mut out = MovingLoadOutput {
        time: Vec::with_capacity(n_steps + 1),
        under_load: vec![Vec::with_capacity(n_steps + 1); nl],
    };
    let mut w_free = vec![0.0; nl];
    let mut g = vec![0.0; nl * nl];
    for k in 0..=n_steps {
        let t = k as f64 * params.dt;
        let xs: Vec<f64> = loads.iter().map(|l| l.x0 + params.speed * t).collect();
        if k > 0 {
            state.predict(&xs, &mut w_free, &mut g)?;
            let p: Vec<f64> = loads.iter().map(|l| l.force * ramp(t)).collect();
            state.commit(&p)?;
        }
        out.time.push(t);
        for (i, x) in xs.iter().enumerate() {
            let w = state.deflection(*x).ok_or_else(|| {
                DynError::Track(format!("load {i} at x = {x:.3} m left the track"))
            })?;
            if !w.is_finite() {
                return Err(DynError::NonFinite {
                    stage: "moving-load integration",
                    what: format!("deflection under load {i} at t = {t:.6} s"),
                });
            }
            out.under_load[i].push(w);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// α = 0 gives the static Winkler value Pβ/2k; the deflection grows as 1/√(1−α²);
    /// the static line integrates to P/k (force balance ∫k·w dx = P) within 1e-6.
    #[test]
    fn winkler_closed_forms() {
        let b = WinklerBeam {
            ei: 6.4e6,
            mass_per_length: 60.0,
            foundation: 1.0e8 / 0.6,
        };
        let p = 1.0e5;
        let w0 = b.deflection_under_load(p, 0.0).unwrap();
        assert!((w0 - p * b.beta() / (2.0 * b.foundation)).abs() < 1e-15);
        let v = 0.6 * b.critical_speed();
        let w = b.deflection_under_load(p, v).unwrap();
        assert!((w / w0 - 1.25).abs() < 1e-12);
        let n = 200_000;
        let l = 30.0;
        let dx = 2.0 * l / n as f64;
        let integral: f64 = (0..n)
            .map(|i| b.static_deflection(p, -l + (i as f64 + 0.5) * dx) * dx)
            .sum();
        assert!((integral * b.foundation / p - 1.0).abs() < 1e-6);
        assert!(b.deflection_under_load(p, b.critical_speed()).is_err());
        // v_cr = (4·1.6667e8·6.4e6/3600)^¼ = (1.18519e12)^¼ = 1043.39 m/s.
        assert!(
            (b.critical_speed() - 1043.39).abs() < 0.01,
            "{}",
            b.critical_speed()
        );
    }
}
