//! Wheel defects declared in a scenario (`wheel_defects = [flat(…)]`) → the per-wheel
//! excitations of the co-simulation ([`dvti_dyn::cosim::WheelExcitation`]).
//!
//! A flat of depth d on a wheel of rolling radius R is the chord of that depth: length
//! L = √(8·R·d) (d ≪ R). While the flat passes the contact, the wheel centre follows the
//! cosine dip z(u) = d/2·(1 − cos(2πu/L)), 0 ≤ u ≤ L, once per revolution 2πR of rolling
//! distance (the standard flat irregularity, e.g. Newton & Clark 1979; Nielsen 2003). The dip
//! is sampled at L/32 or 1 mm, whichever is finer, over the whole run.

use crate::exec::ExecError;
use crate::ir;
use dvti_dyn::cosim::WheelExcitation;
use dvti_dyn::vehicle::Vehicle;
use std::f64::consts::PI;

/// Sample spacing of a flat's dip: at most 1 mm and at least 32 samples over the flat.
fn sample_step(length: f64) -> f64 {
    (length / 32.0).min(1e-3)
}

/// The wheel-centre dip of a flat after `s` m of rolling (m, + down).
pub fn flat_dip(depth: f64, radius: f64, start: f64, s: f64) -> f64 {
    let l = (8.0 * radius * depth).sqrt();
    if l.is_nan() || l <= 0.0 {
        return 0.0;
    }
    let u = (s - start).rem_euclid(2.0 * PI * radius);
    if u < l {
        0.5 * depth * (1.0 - (2.0 * PI * u / l).cos())
    } else {
        0.0
    }
}

/// The excitations of every declared flat over `distance` m of travel. `mirrored`: only the
/// rail-0 wheels are simulated (each stands for its wheelset), so a flat must name one.
pub fn wheel_excitations(
    defects: &[ir::WheelFlat],
    vehicle: &Vehicle,
    mirrored: bool,
    distance: f64,
) -> Result<Vec<WheelExcitation>, ExecError> {
    let contacts = vehicle.contacts();
    let names = || {
        contacts
            .iter()
            .filter(|(_, c)| !mirrored || c.rail == 0)
            .map(|(_, c)| format!("\"{}\"", c.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = Vec::with_capacity(defects.len());
    for d in defects {
        let Some((_, c)) = contacts.iter().find(|(_, c)| c.name == d.wheel) else {
            return Err(ExecError::at(
                d.span,
                "unknown_wheel",
                format!("the vehicle has no wheel \"{}\"", d.wheel),
                format!("the simulated wheels are {}", names()),
            ));
        };
        if mirrored && c.rail != 0 {
            return Err(ExecError::at(
                d.span,
                "mirrored_wheel",
                format!(
                    "wheel \"{}\" runs on the mirrored rail: the symmetric model simulates rail 0 \
                     only",
                    d.wheel
                ),
                format!(
                    "put the flat on the rail-0 wheel of its wheelset (one of {}); it then stands \
                     for both wheels of that wheelset",
                    names()
                ),
            ));
        }
        let r = c.wheel_radius;
        let length = (8.0 * r * d.depth).sqrt();
        if !(length.is_finite() && length < 2.0 * PI * r) {
            return Err(ExecError::at(
                d.span,
                "out_of_range",
                format!(
                    "a flat {:.2} mm deep on a wheel of radius {:.3} m is longer than the wheel's \
                     circumference",
                    d.depth * 1e3,
                    r
                ),
                "a flat's depth is a fraction of a millimetre to a few millimetres",
            ));
        }
        let step = sample_step(length);
        let n = (distance / step).ceil() as usize + 2;
        let values = (0..n)
            .map(|i| flat_dip(d.depth, r, d.start, i as f64 * step))
            .collect();
        out.push(WheelExcitation {
            wheel: d.wheel.clone(),
            step,
            values,
        });
    }
    Ok(out)
}
