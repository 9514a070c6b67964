//! The raw impact of a 0.6 mm wheel flat at 80 km/h on perfect, undamped, uniform track,
//! solved with the full FEM track (rail and sleeper degrees of freedom, direct Newmark) and
//! with the Guyan-condensed modal track, against an independent full-FE simulation of the
//! same case (504 kN mean of four impacts at dt 25 µs, range 419–597 kN).
//!
//! `cargo run --release -p dvti-dyn --example impact_flat [dt]`

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use dvti_dyn::{
    simulate, CosimParams, ElementLaw, FemDamping, FemTrack, FemTrackParams, ModalTrack,
    ModalTrackParams, RailInput, TrackModel, WheelExcitation,
};
use dvti_fem::{assemble, Mesh, Rail, SeatSupport, SpringDamper, Track};
use std::f64::consts::PI;
use std::sync::Arc;

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2.5e-5);
    let track = matched_track(-12.0, 40.0);
    let fem = FemTrack::new(
        assemble(&track, &Mesh::default()).unwrap(),
        FemTrackParams {
            damping: FemDamping::None,
            ..Default::default()
        },
    )
    .unwrap();
    let modal = ModalTrack::build(
        &track,
        &Mesh::default(),
        &ModalTrackParams {
            damping_ratio: 0.0,
            ..Default::default()
        },
    )
    .unwrap()
    .0;
    for (name, t) in [
        ("full FEM", TrackModel::Fem(fem)),
        ("modal", TrackModel::Modal(modal)),
    ] {
        let t0 = std::time::Instant::now();
        let peaks = impact_peaks(Arc::new(t), dt);
        let mean = peaks.iter().sum::<f64>() / peaks.len() as f64;
        println!(
            "{name}: dt {dt:.2e} s, impacts {:.1?} kN, mean {:.1} kN ({:.2} s)",
            peaks.iter().map(|p| p / 1e3).collect::<Vec<_>>(),
            mean / 1e3,
            t0.elapsed().as_secs_f64()
        );
    }
}

/// Rail EI 6.380 MN·m², 60.03 kg/m; pad 500 kN/mm, half sleeper 150 kg, ballast 45.5 kN/mm,
/// all undamped; seats every 0.6 m.
fn matched_track(from: f64, length: f64) -> Track {
    let seat = SeatSupport {
        pad: SpringDamper {
            stiffness: 500e6,
            damping: 0.0,
        },
        sleeper_mass: 150.0,
        under_sleeper_pad: None,
        ballast: SpringDamper {
            stiffness: 45.5e6,
            damping: 0.0,
        },
        ballast_mass: 0.0,
        sub_ballast_mat: None,
        subgrade: None,
    };
    let rail = Rail {
        second_moment: 6.380e6 / 210e9,
        mass_per_length: 60.03,
        ..Rail::r60e2()
    };
    let n = (length / 0.6).ceil() as usize + 1;
    let mut t = Track::uniform(rail, seat, 0.6, n, 0.0).unwrap();
    for x in &mut t.seat_x {
        *x += from;
    }
    t
}

/// Peak raw force of ws1.right at each of four passes of the flat.
fn impact_peaks(track: Arc<TrackModel>, dt: f64) -> Vec<f64> {
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    for e in &mut v.elements {
        if let ElementLaw::SeriesSpringDamper { damping, .. } = e.law {
            e.law = ElementLaw::Damper { damping };
        }
    }
    let (first, circ) = (1.0, 2.0 * PI * WHEEL_RADIUS);
    let dist = first + 3.0 * circ + 1.0;
    let depth = 0.6e-3;
    let params = CosimParams {
        speed: 80.0 / 3.6,
        start: 0.0,
        distance: dist,
        dt,
        mirror_rails: true,
        filter_wheel_force: false,
        wheel_excitation: vec![flat("ws1.right", depth, first, 2e-4, dist)],
        ..Default::default()
    };
    let rails = vec![RailInput {
        track,
        offset: 0.0,
        irregularity: None,
    }];
    let (out, stats) = simulate(&v, &rails, &params).unwrap();
    let w = &out.wheels[0];
    println!("  static {:.2} kN; {stats:?}", w.static_load / 1e3);
    let len = (8.0 * WHEEL_RADIUS * depth).sqrt();
    (0..4)
        .map(|k| {
            let a = first + k as f64 * circ - 0.02;
            let b = a + len + 0.3;
            out.position
                .iter()
                .zip(&w.force)
                .filter(|(x, _)| **x >= a && **x <= b)
                .fold(0.0f64, |m, (_, f)| m.max(*f))
        })
        .collect()
}

/// A wheel flat of depth d (cosine, L = √(8·R·d)) first met after `first` m, every 2πR.
fn flat(wheel: &str, depth: f64, first: f64, step: f64, distance: f64) -> WheelExcitation {
    let len = (8.0 * WHEEL_RADIUS * depth).sqrt();
    let circ = 2.0 * PI * WHEEL_RADIUS;
    let n = (distance / step).ceil() as usize + 1;
    let values = (0..n)
        .map(|i| {
            let u = (i as f64 * step - first).rem_euclid(circ);
            if u < len {
                0.5 * depth * (1.0 - (2.0 * PI * u / len).cos())
            } else {
                0.0
            }
        })
        .collect();
    WheelExcitation {
        wheel: wheel.into(),
        step,
        values,
    }
}
