//! Per-wheel excitation (a wheel defect rolling with the wheel): no excitation and a zero
//! one are bit-identical; a rail dip met only by the leading wheelset equals the same dip
//! given as that wheel's excitation (dynamic, quasi-static and the initial equilibrium); a
//! wheel flat gives impacts repeating every wheel circumference πD and a higher peak; the
//! peak converges as the step is halved; bad names are diagnostics.

use crate::common;

use common::*;
use dvti_dyn::{
    simulate, CosimParams, DynError, ModalTrack, ModalTrackParams, Profile, RailInput, RunKind,
    TrackModel, WheelExcitation,
};
use dvti_fem::{Mesh, Rail, SeatSupport, SpringDamper, Track};
use std::f64::consts::PI;
use std::sync::Arc;

const SPEED: f64 = 20.0;
/// Leading wheelset's position in the vehicle frame (m).
const LEAD: f64 = HALF_BOGIE_BASE + HALF_AXLE_BASE;

fn rigid(irregularity: Option<Profile>) -> Vec<RailInput> {
    vec![RailInput {
        track: Arc::new(TrackModel::Rigid),
        offset: 0.0,
        irregularity,
    }]
}

/// Ballasted track of the co-simulation tests (declared values): pad 500 MN/m + 50 kN·s/m,
/// half sleeper 150 kg, ballast 100 MN/m + 60 kN·s/m, seats every 0.6 m from `from` over
/// `length` m; condensed to a modal track with every seat mode (5 % damping).
fn modal_track(from: f64, length: f64) -> Arc<TrackModel> {
    let seat = SeatSupport {
        pad: SpringDamper {
            stiffness: 500e6,
            damping: 5e4,
        },
        sleeper_mass: 150.0,
        under_sleeper_pad: None,
        ballast: SpringDamper {
            stiffness: 100e6,
            damping: 6e4,
        },
        ballast_mass: 0.0,
        sub_ballast_mat: None,
        subgrade: None,
    };
    let n = (length / 0.6).ceil() as usize + 1;
    let mut t = Track::uniform(Rail::r60e2(), seat, 0.6, n, 0.0).unwrap();
    for x in &mut t.seat_x {
        *x += from;
    }
    let m = ModalTrack::build(&t, &Mesh::default(), &ModalTrackParams::default())
        .unwrap()
        .0;
    Arc::new(TrackModel::Modal(m))
}

fn params(distance: f64, dt: f64) -> CosimParams {
    CosimParams {
        speed: SPEED,
        start: 0.0,
        distance,
        dt,
        mirror_rails: true,
        filter_wheel_force: false,
        ..Default::default()
    }
}

/// Cosine dip of `depth` and `length` starting at `u0`, at u (m).
fn cosine_dip(u: f64, u0: f64, length: f64, depth: f64) -> f64 {
    let v = u - u0;
    if v > 0.0 && v < length {
        0.5 * depth * (1.0 - (2.0 * PI * v / length).cos())
    } else {
        0.0
    }
}

/// A wheel flat of depth d on a wheel of radius R (L = √(8·R·d)), first met after
/// `first` m of travel, repeated every 2πR: sampled every `step` m over `distance` m.
fn flat(wheel: &str, depth: f64, first: f64, step: f64, distance: f64) -> WheelExcitation {
    let len = (8.0 * WHEEL_RADIUS * depth).sqrt();
    let circ = 2.0 * PI * WHEEL_RADIUS;
    let n = (distance / step).ceil() as usize + 1;
    WheelExcitation {
        wheel: wheel.into(),
        step,
        values: (0..n)
            .map(|i| {
                let u = (i as f64 * step - first).rem_euclid(circ);
                cosine_dip(u, 0.0, len, depth)
            })
            .collect(),
    }
}

/// No excitation, an empty list entry and an all-zero excitation give bit-identical
/// outputs, dynamic and quasi-static.
#[test]
fn zero_or_empty_excitation_is_bit_identical_to_none() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let profile = Profile {
        x0: -LEAD - 1.0,
        step: 0.01,
        values: (0..2000).map(|i| 2e-4 * (0.05 * i as f64).sin()).collect(),
    };
    let rails = rigid(Some(profile));
    for kind in [RunKind::Dynamic, RunKind::QuasiStatic { step: 0.05 }] {
        let base = CosimParams {
            kind,
            ..params(3.0, 5e-5)
        };
        let (a, sa) = simulate(&v, &rails, &base).unwrap();
        for exc in [
            WheelExcitation {
                wheel: "ws1.right".into(),
                step: 0.01,
                values: vec![],
            },
            WheelExcitation {
                wheel: "ws3.right".into(),
                step: 0.003,
                values: vec![0.0; 2000],
            },
        ] {
            let p = CosimParams {
                wheel_excitation: vec![exc],
                ..base.clone()
            };
            let (b, sb) = simulate(&v, &rails, &p).unwrap();
            assert!(a == b, "{kind:?}: outputs differ");
            assert_eq!(sa, sb);
            let bits = |o: &dvti_dyn::CosimOutput| -> Vec<u64> {
                o.wheels
                    .iter()
                    .flat_map(|w| w.force.iter().map(|f| f.to_bits()))
                    .collect()
            };
            assert_eq!(bits(&a), bits(&b));
        }
    }
}

/// A 0.03 mm × 0.4 m dip of the right rail placed so that only the leading wheelset reaches
/// it during the run equals the same dip given as ws1.right's excitation (indexed by
/// travelled distance u = x − start − x_ws1). Both rails are simulated (no mirroring), so
/// even the quasi-static run shifts load between the right and left wheel of the rigid
/// wheelset. Both are sampled at the same points, so the forces agree to rounding (1e-9
/// relative); with the dip under the wheel at t = 0 the initial equilibrium sees it too.
#[test]
fn wheel_excitation_equals_a_rail_dip_met_by_that_wheel_only() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (depth, len, step) = (3e-5, 0.4, 0.001);
    for (u0, kind) in [
        (0.5, RunKind::Dynamic),
        (-0.1, RunKind::Dynamic),
        (0.5, RunKind::QuasiStatic { step: 0.01 }),
        (-0.1, RunKind::QuasiStatic { step: 0.01 }),
    ] {
        let dist = 2.0; // the second wheelset (3 m behind) never reaches the dip
        let x_from = -LEAD - 1.0;
        let n = ((dist + 2.0 * LEAD + 2.0) / step) as usize;
        let rail_dip = Profile {
            x0: x_from,
            step,
            values: (0..n)
                .map(|i| cosine_dip(x_from + i as f64 * step, LEAD + u0, len, depth))
                .collect(),
        };
        let exc = WheelExcitation {
            wheel: "ws1.right".into(),
            step,
            values: (0..=(dist / step) as usize)
                .map(|i| cosine_dip(i as f64 * step, u0, len, depth))
                .collect(),
        };
        let base = CosimParams {
            kind,
            mirror_rails: false,
            ..params(dist, 5e-5)
        };
        let mut two = rigid(Some(rail_dip));
        two.extend(rigid(None));
        let (a, _) = simulate(&v, &two, &base).unwrap();
        let (b, _) = simulate(
            &v,
            &[rigid(None), rigid(None)].concat(),
            &CosimParams {
                wheel_excitation: vec![exc],
                ..base.clone()
            },
        )
        .unwrap();
        let mut worst = 0.0f64;
        for (wa, wb) in a.wheels.iter().zip(&b.wheels) {
            for (fa, fb) in wa.force.iter().zip(&wb.force) {
                worst = worst.max((fa - fb).abs());
            }
        }
        let peak = a.wheels[0].force.iter().fold(0.0f64, |m, f| m.max(*f));
        let low = a.wheels[0]
            .force
            .iter()
            .fold(f64::INFINITY, |m, f| m.min(*f));
        println!(
            "{kind:?}, dip from u = {u0} m: ws1.right {:.2} … {:.2} kN, largest difference {worst:.2e} N",
            low / 1e3,
            peak / 1e3
        );
        assert!(worst < 1e-9 * peak, "{worst}");
        // The dip is felt (quasi-statically as a right→left load shift).
        assert!(peak - low > 1e3, "{}", peak - low);
    }
}

/// Peaks of `f` above `threshold`: index of the maximum of each run above it.
fn peaks(f: &[f64], threshold: f64) -> Vec<usize> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < f.len() {
        if f[i] > threshold {
            let mut best = i;
            while i < f.len() && f[i] > threshold {
                if f[i] > f[best] {
                    best = i;
                }
                i += 1;
            }
            out.push(best);
        }
        i += 1;
    }
    out
}

/// The modal track under a `dist` m run of the loco from x = 0 (wheels 6.45 m either side).
fn track_for(dist: f64) -> Arc<TrackModel> {
    modal_track(-LEAD - 3.0, dist + 2.0 * LEAD + 6.0)
}

/// A 0.6 mm flat (L = √(8·R·d) = 52.5 mm) on ws1.right at 20 m/s on the modal ballasted
/// track: impacts repeat every πD = 3.613 m of travel (the peak spacing matches within one
/// sample spacing V·dt = 0.5 mm), the first impact lies on the flat, the other bogie's
/// wheels feel far less, and the peak is far above the run without the flat. (ws2, 3 m
/// behind on the same bogie, does lose contact at each impact: the rail wave of a ≈ 0.6 MN
/// impact unloads it.)
#[test]
fn flat_impacts_repeat_at_the_wheel_circumference() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (dist, dt) = (12.0, 2.5e-5);
    let circ = 2.0 * PI * WHEEL_RADIUS;
    let track = track_for(dist);
    let rails = vec![RailInput {
        track,
        offset: 0.0,
        irregularity: None,
    }];
    let p0 = params(dist, dt);
    let (none, _) = simulate(&v, &rails, &p0).unwrap();
    let p = CosimParams {
        wheel_excitation: vec![flat("ws1.right", 0.6e-3, 0.8, 0.001, dist)],
        ..p0
    };
    let (out, stats) = simulate(&v, &rails, &p).unwrap();
    let w = &out.wheels[0];
    assert_eq!(w.name, "ws1.right");
    let stat = w.static_load;
    let peak = w.force.iter().fold(0.0f64, |m, f| m.max(*f));
    let peak_none = none.wheels[0].force.iter().fold(0.0f64, |m, f| m.max(*f));
    let idx = peaks(&w.force, stat + 0.5 * (peak - stat));
    let xs: Vec<f64> = idx.iter().map(|&i| out.position[i]).collect();
    let spacing: Vec<f64> = xs.windows(2).map(|p| p[1] - p[0]).collect();
    let sample = SPEED * dt;
    println!(
        "static {:.1} kN, peak {:.1} kN (without flat {:.1} kN); impacts at {xs:.4?} m, \
         spacing {spacing:.4?} m vs πD = {circ:.4} m; {} wheel-steps without contact; \
         contact {:.0} Hz",
        stat / 1e3,
        peak / 1e3,
        peak_none / 1e3,
        stats.wheel_steps_without_contact,
        out.contact_frequency_hz
    );
    assert_eq!(idx.len(), 4, "four passes of the flat in 12 m from 0.8 m");
    for s in &spacing {
        assert!((s - circ).abs() <= sample + 1e-12, "spacing {s} vs {circ}");
    }
    assert!(peak > 1.5 * peak_none, "{peak} vs {peak_none}");
    // The first impact lies on the first pass of the flat (travel 0.8 m to 0.8 m + L; the
    // record position is the vehicle reference, which travels with the wheel).
    let len = (8.0 * WHEEL_RADIUS * 0.6e-3).sqrt();
    assert!(xs[0] > 0.8 && xs[0] < 0.8 + len + 0.01, "{}", xs[0]);
    // Wheels of the other bogie (9.9 m behind) feel the impacts far less than ws1.
    for name in ["ws3.right", "ws4.right"] {
        let w3 = out.wheels.iter().find(|w| w.name == name).unwrap();
        let p3 = w3.force.iter().fold(0.0f64, |m, f| m.max(*f));
        assert!(p3 - stat < 0.2 * (peak - stat), "{name}: {p3}");
    }
    // The mirrored twin copies its wheelset's force.
    let twin = out.wheels.iter().find(|w| w.name == "ws1.left").unwrap();
    assert_eq!(twin.force, w.force);
}

/// The impact peak of the 0.6 mm flat on the modal track converges as dt halves
/// (successive differences fall) and the last difference is below 1 % of the peak.
#[test]
fn flat_peak_converges_as_the_step_is_halved() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let dist = 1.5;
    let rails = vec![RailInput {
        track: track_for(dist),
        offset: 0.0,
        irregularity: None,
    }];
    let mut pk = Vec::new();
    for dt in [1e-4, 5e-5, 2.5e-5, 1.25e-5] {
        let p = CosimParams {
            wheel_excitation: vec![flat("ws1.right", 0.6e-3, 0.5, 0.0005, dist)],
            ..params(dist, dt)
        };
        let (out, _) = simulate(&v, &rails, &p).unwrap();
        let peak = out.wheels[0].force.iter().fold(0.0f64, |m, f| m.max(*f));
        println!("dt = {dt:.3e} s: peak {:.3} kN", peak / 1e3);
        pk.push(peak);
    }
    let d: Vec<f64> = pk.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    println!("successive differences (N): {d:.1?}");
    assert!(d[1] < d[0] && d[2] < d[1], "{d:?}");
    assert!(d[2] < 1e-2 * pk[3], "{}", d[2] / pk[3]);
}

/// An unknown wheel is an error listing the wheels; the mirrored twin names the wheel to
/// use; a bad step or a NaN is refused.
#[test]
fn bad_excitations_are_diagnostics() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let run = |e: WheelExcitation, mirror: bool| {
        simulate(
            &v,
            &[
                RailInput {
                    track: Arc::new(TrackModel::Rigid),
                    offset: 0.0,
                    irregularity: None,
                },
                RailInput {
                    track: Arc::new(TrackModel::Rigid),
                    offset: 0.0,
                    irregularity: None,
                },
            ],
            &CosimParams {
                wheel_excitation: vec![e],
                mirror_rails: mirror,
                ..params(0.5, 5e-5)
            },
        )
    };
    let e = |wheel: &str, step: f64, values: Vec<f64>| WheelExcitation {
        wheel: wheel.into(),
        step,
        values,
    };
    let msg = run(e("ws9.right", 0.01, vec![0.0; 3]), true)
        .unwrap_err()
        .to_string();
    println!("{msg}");
    assert!(msg.contains("ws9.right") && msg.contains("ws1.right") && msg.contains("ws4.left"));
    let msg = run(e("ws2.left", 0.01, vec![0.0; 3]), true)
        .unwrap_err()
        .to_string();
    println!("{msg}");
    assert!(msg.contains("'ws2.right'"), "{msg}");
    // Without mirroring the left wheel is simulated and takes it.
    assert!(run(e("ws2.left", 0.01, vec![1e-4; 3]), false).is_ok());
    for bad in [
        e("ws1.right", 0.0, vec![0.0; 3]),
        e("ws1.right", f64::NAN, vec![0.0; 3]),
        e("ws1.right", 0.01, vec![0.0, f64::INFINITY]),
    ] {
        let err = run(bad, true).unwrap_err();
        println!("{err}");
        assert!(matches!(err, DynError::Input { .. }), "{err:?}");
    }
}
