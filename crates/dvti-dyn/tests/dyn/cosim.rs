//! Co-simulation validation: constant wheel load on perfect uniform track, convergence of the
//! wheel-load peak over an isolated dip, modal vs full-FEM track, momentum balance, contact
//! loss, the step check and the critical-speed warning.

use crate::common;

use common::*;
use dvti_dyn::{
    simulate, CosimParams, DynError, FemDamping, FemTrack, FemTrackParams, ModalTrack,
    ModalTrackParams, Profile, RailInput, RailPointRequest, RunKind, TrackModel, Warning, GRAVITY,
};
use dvti_fem::{assemble, Mesh, PointLoad, Rail, SeatSupport, SpringDamper, StaticSolver, Track};

use std::sync::Arc;

const V160: f64 = 160.0 / 3.6;

/// Ballasted seat of the tests (declared values): pad 500 MN/m + 50 kN·s/m, half sleeper
/// 150 kg, ballast 100 MN/m + 60 kN·s/m.
fn seat() -> SeatSupport {
    SeatSupport {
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
    }
}

/// Uniform track with seats every 0.6 m from x = `from` covering `length` m.
fn uniform_track(from: f64, length: f64) -> Track {
    let n = (length / 0.6).ceil() as usize + 1;
    let mut t = Track::uniform(Rail::r60e2(), seat(), 0.6, n, 0.0).unwrap();
    for x in &mut t.seat_x {
        *x += from;
    }
    t
}

fn modal(track: &Track, params: ModalTrackParams) -> TrackModel {
    TrackModel::Modal(
        ModalTrack::build(track, &Mesh::default(), &params)
            .unwrap()
            .0,
    )
}

/// The loco's wheels run from x_ref − 6.45 to x_ref + 6.45 m.
const HALF_LENGTH: f64 = HALF_BOGIE_BASE + HALF_AXLE_BASE;

fn rail(track: TrackModel, irregularity: Option<Profile>) -> Vec<RailInput> {
    vec![RailInput {
        track: Arc::new(track),
        offset: 0.0,
        irregularity,
    }]
}

fn base_params(start: f64, distance: f64) -> CosimParams {
    CosimParams {
        speed: V160,
        start,
        distance,
        dt: 5e-5,
        mirror_rails: true,
        ..Default::default()
    }
}

/// Perfect, uniform track: after a 10 m lead-in the 20 Hz filtered wheel load stays at the
/// static wheel load within 0.1 % (the brief's tolerance). The static wheel load itself is
/// the vehicle's weight share, 83 600·9.81/8 = 102 515 N, within 1e-9 (statically
/// determinate vehicle). Raw force varies at the sleeper-passing frequency V/a = 74 Hz; its
/// amplitude is printed.
#[test]
fn perfect_uniform_track_gives_the_static_wheel_load() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (20.0, 60.0);
    let track = uniform_track(start - HALF_LENGTH - 20.0, dist + 2.0 * HALF_LENGTH + 40.0);
    let rails = rail(modal(&track, ModalTrackParams::default()), None);
    let (out, stats) = simulate(&v, &rails, &base_params(start, dist)).unwrap();
    println!(
        "{stats:?}; contact {:.0} Hz, max step {:.2e} s",
        out.contact_frequency_hz, out.max_step
    );
    let expect = 83_600.0 * GRAVITY / 8.0;
    for w in &out.wheels {
        assert!(
            (w.static_load - expect).abs() < 1e-9 * expect,
            "{}: {}",
            w.name,
            w.static_load
        );
        let f = w.filtered.as_ref().unwrap();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut rlo, mut rhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for ((x, fv), rv) in out.position.iter().zip(f).zip(&w.force) {
            if *x >= start + 10.0 && *x <= start + dist - 5.0 {
                lo = lo.min(*fv);
                hi = hi.max(*fv);
                rlo = rlo.min(*rv);
                rhi = rhi.max(*rv);
            }
        }
        let dev = (hi - expect).abs().max((lo - expect).abs()) / expect;
        println!(
            "{}: filtered within {:.4} % of static; raw {:.2} … {:.2} kN",
            w.name,
            100.0 * dev,
            rlo / 1e3,
            rhi / 1e3
        );
        assert!(dev < 1e-3, "{}: {dev}", w.name);
    }
    assert!(out.contact_losses.is_empty());
    assert!(out.warnings.is_empty());
}

/// A cosine dip of `depth` (m, downward) and `length` (m) starting at `x0`, sampled every
/// millimetre over [from, to].
fn dip(from: f64, to: f64, x0: f64, length: f64, depth: f64) -> Profile {
    let step = 0.001;
    let n = ((to - from) / step).ceil() as usize + 1;
    let values = (0..n)
        .map(|i| {
            let x = from + i as f64 * step;
            if x > x0 && x < x0 + length {
                0.5 * depth * (1.0 - (2.0 * std::f64::consts::PI * (x - x0) / length).cos())
            } else {
                0.0
            }
        })
        .collect();
    Profile {
        x0: from,
        step,
        values,
    }
}

/// An isolated 1 mm × 1 m dip under the leading wheelset at 160 km/h on the modal track:
/// the raw wheel-load peak converges as the step is halved (successive differences fall,
/// by ≈ 4 for a second-order scheme) and the last difference is below 0.2 % of the peak.
#[test]
fn dip_peak_converges_as_the_step_is_halved() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (10.0, 6.0);
    let front = start + HALF_LENGTH;
    let track = uniform_track(start - HALF_LENGTH - 15.0, dist + 2.0 * HALF_LENGTH + 30.0);
    let model = modal(&track, ModalTrackParams::default());
    let profile = dip(
        start - HALF_LENGTH - 1.0,
        start + dist + HALF_LENGTH + 1.0,
        front + 2.0,
        1.0,
        1e-3,
    );
    let rails = rail(model, Some(profile));
    let mut peaks = Vec::new();
    for dt in [8e-5, 4e-5, 2e-5, 1e-5] {
        let (out, _) = simulate(
            &v,
            &rails,
            &CosimParams {
                dt,
                ..base_params(start, dist)
            },
        )
        .unwrap();
        let w = &out.wheels[0];
        let raw = w.force.iter().fold(0.0f64, |m, f| m.max(*f));
        let filt = w
            .filtered
            .as_ref()
            .unwrap()
            .iter()
            .fold(0.0f64, |m, f| m.max(*f));
        println!(
            "dt = {dt:.0e}: raw peak {:.3} kN, filtered peak {:.3} kN",
            raw / 1e3,
            filt / 1e3
        );
        peaks.push(raw);
    }
    let d: Vec<f64> = peaks.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    println!("successive differences (N): {d:?}");
    assert!(d[1] < d[0] && d[2] < d[1], "{d:?}");
    assert!(d[2] / peaks[3] < 2e-3, "{}", d[2] / peaks[3]);
    // The dip excites the wheel: the peak is well above static.
    assert!(peaks[3] > 1.1 * 102.5e3);
}

/// Modal track vs direct integration of the full FEM track (same Rayleigh damping, which
/// is exact for both), over a 1 mm × 1 m dip met 7 m into a 14 m run: the raw wheel force
/// and the rail deflection at a seat approach the full-FEM result as modes are added; the
/// 20 Hz filtered force is compared away from the record ends (filtfilt edge effects span
/// ≈ 0.1 s). Guyan condensation is a dynamic approximation (sleepers and the rail between
/// seats follow the seats quasi-statically), so "all modes" keeps a small difference; the
/// tolerances: filtered force within 1 % of the static load; raw force within 15 % (the raw
/// peak holds the wheel–rail contact resonance, ≈ 0.6 kHz on the condensed track whose seat
/// masters carry the sleeper mass, ≈ 2 kHz on the full FEM track where the wheel meets one
/// rail element first), rail deflection within 5 %.
#[test]
fn modal_track_converges_to_full_fem_as_modes_grow() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (10.0, 14.0);
    let from = start - HALF_LENGTH - 8.0;
    let track = uniform_track(from, dist + 2.0 * HALF_LENGTH + 16.0);
    let n_seats = track.n_seats();
    let rayleigh = (40.0, 1.2e-5);
    let mesh = Mesh::default();
    let fem = TrackModel::Fem(
        FemTrack::new(
            assemble(&track, &mesh).unwrap(),
            FemTrackParams {
                damping: FemDamping::Rayleigh(rayleigh.0, rayleigh.1),
                ..Default::default()
            },
        )
        .unwrap(),
    );
    let profile = dip(from, from + 60.0, start + HALF_LENGTH + 7.0, 1.0, 1e-3);
    let seat_x = track.seat_x[n_seats / 2];
    // The full FEM track's apparent mass under a wheel is one rail element (9 kg), so its
    // contact frequency is ≈ 2.2 kHz and the step must be below 4.5e-5 s.
    let params = CosimParams {
        rail_deflection_at: vec![RailPointRequest { rail: 0, x: seat_x }],
        dt: 2e-5,
        ..base_params(start, dist)
    };
    let (reference, _) = simulate(&v, &rail(fem, Some(profile.clone())), &params).unwrap();
    let static_load = reference.wheels[0].static_load;
    let interior: Vec<bool> = reference
        .position
        .iter()
        .map(|&x| x > start + 4.5 && x < start + dist - 4.5)
        .collect();
    let ref_f = reference.wheels[0].filtered.clone().unwrap();
    let ref_raw = reference.wheels[0].force.clone();
    let ref_w = reference.rail_deflection[0].deflection.clone();
    let w_scale = ref_w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let max_diff = |a: &[f64], b: &[f64], mask: Option<&[bool]>| {
        a.iter()
            .zip(b)
            .enumerate()
            .filter(|(k, _)| mask.is_none_or(|m| m[*k]))
            .fold(0.0f64, |acc, (_, (x, y))| acc.max((x - y).abs()))
    };
    let mut errors = Vec::new();
    for n in [5, 15, n_seats] {
        let m = modal(
            &track,
            ModalTrackParams {
                n_modes: Some(n),
                rayleigh: Some(rayleigh),
                ..Default::default()
            },
        );
        let (out, _) = simulate(&v, &rail(m, Some(profile.clone())), &params).unwrap();
        let w0 = &out.wheels[0];
        let ef = max_diff(w0.filtered.as_ref().unwrap(), &ref_f, Some(&interior)) / static_load;
        let er = max_diff(&w0.force, &ref_raw, None) / static_load;
        let ew = max_diff(&out.rail_deflection[0].deflection, &ref_w, None) / w_scale;
        println!(
            "{n:3} modes: filtered force {:.3} %, raw force {:.2} % of static; seat deflection {:.2} %",
            100.0 * ef,
            100.0 * er,
            100.0 * ew
        );
        errors.push((ef, er, ew));
    }
    let (first, last) = (errors[0], errors[2]);
    assert!(last.1 < first.1 && last.2 < first.2, "{errors:?}");
    assert!(
        last.0 < 0.01 && last.1 < 0.15 && last.2 < 0.05,
        "{errors:?}"
    );
}

/// Energy sanity: without any damper, on a rigid rail, the total mechanical energy after an
/// isolated dip stays constant (average acceleration conserves quadratic energy exactly; the
/// trapezoidal treatment of the Hertz law adds a bounded O(dt²) error): variation below
/// 1e-3 of the energy exchanged over the dip.
/// Momentum sanity on a flexible track with dampers: the mean total wheel force over a long
/// run equals the vehicle weight within 0.5 % (the residual is the change of the vertical
/// momentum, bounded by M·|v|/T).
#[test]
fn energy_and_momentum_sanity() {
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    v.elements
        .retain(|e| !matches!(e.law, dvti_dyn::ElementLaw::SeriesSpringDamper { .. }));
    let (start, dist) = (10.0, 20.0);
    let profile = dip(
        start - HALF_LENGTH - 1.0,
        start + dist + HALF_LENGTH + 1.0,
        start + HALF_LENGTH + 1.0,
        1.0,
        1e-3,
    );
    let params = CosimParams {
        record_energy: true,
        ..base_params(start, dist)
    };
    let (out, _) = simulate(&v, &rail(TrackModel::Rigid, Some(profile)), &params).unwrap();
    let e = out.energy.as_ref().unwrap();
    // After the last wheelset has left the dip: rear wheelset at −6.45 m passes x0+1 at
    // reference x = start + 2·6.45 + 2.
    let after = out
        .position
        .iter()
        .position(|&x| x > start + 2.0 * HALF_LENGTH + 2.5)
        .unwrap();
    let tail = &e[after..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let exchanged = (e[after] - e[0]).abs();
    println!(
        "energy gained over the dip {exchanged:.3} J, variation afterwards {:.3e} J",
        hi - lo
    );
    assert!(exchanged > 1.0);
    assert!((hi - lo) < 1e-3 * exchanged, "{} vs {exchanged}", hi - lo);

    // Momentum: loco with dampers on a flexible track over a wavy rail.
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (15.0, 120.0);
    let from = start - HALF_LENGTH - 10.0;
    let track = uniform_track(from, dist + 2.0 * HALF_LENGTH + 20.0);
    let step = 0.01;
    let n = ((dist + 2.0 * HALF_LENGTH + 20.0) / step) as usize;
    let values = (0..n)
        .map(|i| {
            let x = i as f64 * step;
            0.8e-3 * (2.0 * std::f64::consts::PI * x / 23.0).sin()
                + 0.4e-3 * (2.0 * std::f64::consts::PI * x / 4.3).sin()
        })
        .collect();
    let wavy = Profile {
        x0: from,
        step,
        values,
    };
    let (out, _) = simulate(
        &v,
        &rail(modal(&track, ModalTrackParams::default()), Some(wavy)),
        &base_params(start, dist),
    )
    .unwrap();
    let weight = v.total_mass() * GRAVITY;
    let steps = out.time.len();
    let mean_total: f64 = (0..steps)
        .map(|k| out.wheels.iter().map(|w| w.force[k]).sum::<f64>())
        .sum::<f64>()
        / steps as f64;
    let err = mean_total / weight - 1.0;
    let spread = out.wheels[0]
        .force
        .iter()
        .fold(0.0f64, |m, f| m.max((f - out.wheels[0].static_load).abs()));
    println!(
        "mean total wheel force / weight − 1 = {:.3e}; largest wheel-force deviation {:.1} kN",
        err,
        spread / 1e3
    );
    assert!(err.abs() < 5e-3, "{err}");
    assert!(spread > 5e3, "the wavy rail must excite the vehicle");
}

/// Contact loss: a 6 mm × 0.5 m dip at 300 km/h on a rigid rail lifts the wheels off; the
/// loss is reported with the wheel name and a position in the dip; the integration goes on.
#[test]
fn contact_loss_is_reported_where_it_happens() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (10.0, 4.0);
    let x0 = start + HALF_LENGTH + 1.0;
    let profile = dip(
        start - HALF_LENGTH - 1.0,
        start + dist + HALF_LENGTH + 1.0,
        x0,
        0.5,
        6e-3,
    );
    let params = CosimParams {
        speed: 300.0 / 3.6,
        contact_loss_threshold: 1e-4,
        ..base_params(start, dist)
    };
    let (out, stats) = simulate(&v, &rail(TrackModel::Rigid, Some(profile)), &params).unwrap();
    println!("{:?}", out.contact_losses);
    assert!(stats.wheel_steps_without_contact > 0);
    let first = out
        .contact_losses
        .iter()
        .find(|l| l.wheel == "ws1.right")
        .expect("ws1 loses contact");
    assert!(
        first.start_x > x0 - 0.1 && first.start_x < x0 + 1.0,
        "{first:?}"
    );
    assert!(first.end_x > first.start_x && first.duration >= 1e-4);
}

/// A step that does not resolve the contact is a diagnostic naming the contact frequency
/// and the largest admissible step; a NaN in the input or the vehicle is a diagnostic naming
/// the input or body.
#[test]
fn bad_steps_and_non_finite_inputs_are_diagnostics() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let params = CosimParams {
        dt: 1e-3,
        ..base_params(0.0, 1.0)
    };
    match simulate(&v, &rail(TrackModel::Rigid, None), &params) {
        Err(DynError::StepTooCoarse {
            contact_frequency,
            max_step,
            wheel,
            ..
        }) => {
            println!("rigid rail: contact frequency {contact_frequency:.1} Hz, max step {max_step:.2e} s ({wheel})");
            // Wheelset of 1500 kg on 2 wheels, k_H ≈ 1.71 GN/m at 102.5 kN:
            // √(1.707e9/750)/2π = 240 Hz.
            assert!((contact_frequency - 240.1).abs() < 1.0);
            assert!((max_step - 1.0 / (10.0 * contact_frequency)).abs() < 1e-12);
        }
        other => panic!("expected StepTooCoarse, got {other:?}"),
    }
    let mut bad = Profile {
        x0: -10.0,
        step: 0.01,
        values: vec![0.0; 2000],
    };
    bad.values[100] = f64::NAN;
    let e = simulate(
        &v,
        &rail(TrackModel::Rigid, Some(bad)),
        &base_params(0.0, 1.0),
    )
    .unwrap_err();
    assert!(
        matches!(e, DynError::Input { ref what, .. } if what.contains("sample 100")),
        "{e}"
    );
    let mut v2 = v.clone();
    v2.bodies[1].mass = f64::NAN;
    let e = simulate(&v2, &rail(TrackModel::Rigid, None), &base_params(0.0, 1.0)).unwrap_err();
    assert!(
        matches!(e, DynError::Body { ref body, .. } if body == "bogie 1"),
        "{e}"
    );
    // A wheel leaving the track model is an input error naming the wheel.
    let track = uniform_track(-10.0, 20.0);
    let e = simulate(
        &v,
        &rail(modal(&track, ModalTrackParams::default()), None),
        &base_params(0.0, 10.0),
    )
    .unwrap_err();
    assert!(
        matches!(e, DynError::Input { ref what, .. } if what.contains("ws1")),
        "{e}"
    );
}

/// At or above the track's critical speed the output carries a warning stating it. Soft
/// track (seats 0.3 MN/m every 0.6 m, massless): v_cr = (4kEI/m²)^¼ = 243.6 m/s.
#[test]
fn critical_speed_warning() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let n = 120;
    let mut track = Track::uniform(
        Rail::r60e2(),
        SeatSupport::two_springs(0.6e6, 0.6e6),
        0.6,
        n,
        0.0,
    )
    .unwrap();
    for x in &mut track.seat_x {
        *x -= 30.0;
    }
    let model = modal(&track, ModalTrackParams::default());
    let params = CosimParams {
        speed: 250.0,
        dt: 2e-5,
        ..base_params(0.0, 0.5)
    };
    let (out, _) = simulate(&v, &rail(model, None), &params).unwrap();
    match out.warnings.first() {
        Some(Warning::CriticalSpeed {
            critical_speed,
            speed,
            ..
        }) => {
            println!("warning: {speed} m/s ≥ critical {critical_speed:.1} m/s");
            assert!((critical_speed - 243.6).abs() < 0.5);
        }
        other => panic!("expected a critical-speed warning, got {other:?}"),
    }
    assert_eq!(
        out.critical_speed[0].map(|c| (c * 10.0).round() / 10.0),
        Some(243.6)
    );
}

/// Model 3 quasi-static run: at each position the rail deflection at a seat equals the FEM
/// static deflection under the four wheel loads of that rail within 1e-6 (the stored static
/// flexibility ends where it has decayed by e⁻¹⁶ ≈ 1e-7), and on a level rail the wheel
/// loads are the static ones.
#[test]
fn quasi_static_run_matches_fem_statics() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (0.0, 6.0);
    let mut track = uniform_track(-20.0, 46.0);
    for (i, s) in track.supports.iter_mut().enumerate() {
        if (30..40).contains(&i) {
            s.ballast.stiffness *= 0.5;
        }
    }
    let model = modal(
        &track,
        ModalTrackParams {
            n_modes: Some(40),
            ..Default::default()
        },
    );
    let seat_x = track.seat_x[35];
    let params = CosimParams {
        speed: 1.0,
        kind: RunKind::QuasiStatic { step: 0.25 },
        rail_deflection_at: vec![RailPointRequest { rail: 0, x: seat_x }],
        filter_wheel_force: false,
        ..base_params(start, dist)
    };
    let (out, stats) = simulate(&v, &rail(model, None), &params).unwrap();
    assert_eq!(stats.steps, 24);
    let mut fem = StaticSolver::new(&track, &Mesh::default()).unwrap();
    for (k, s) in out.position.iter().enumerate() {
        let loads: Vec<PointLoad> = v
            .bodies
            .iter()
            .filter(|b| !b.contacts.is_empty())
            .map(|b| {
                let w = out
                    .wheels
                    .iter()
                    .find(|w| w.rail == 0 && (w.x_offset - b.x).abs() < 1e-12)
                    .unwrap();
                PointLoad {
                    x: s + b.x,
                    force: w.force[k],
                }
            })
            .collect();
        let sol = fem.solve(&loads).unwrap();
        let expect = fem.deflection_at(&sol.u, seat_x).unwrap();
        let got = out.rail_deflection[0].deflection[k];
        assert!(
            (got - expect).abs() < 1e-6 * expect.abs().max(1e-4),
            "x = {s}: {got} vs {expect}"
        );
        for w in &out.wheels {
            assert!((w.force[k] / w.static_load - 1.0).abs() < 1e-9);
        }
    }
}

fn wavy(from: f64, length: f64, phase: f64) -> Profile {
    let step = 0.01;
    let n = (length / step) as usize;
    let values = (0..n)
        .map(|i| {
            let x = i as f64 * step;
            0.8e-3 * (2.0 * std::f64::consts::PI * x / 11.0 + phase).sin()
                + 0.3e-3 * (2.0 * std::f64::consts::PI * x / 2.7).sin()
        })
        .collect();
    Profile {
        x0: from,
        step,
        values,
    }
}

/// A linear damper given as a two-point force–velocity table runs through the full
/// (q, P) Newton path and must reproduce the linear damper's run (within 1 N); a truly
/// nonlinear table (bilinear, 70 % softer above 2 mm/s, a blow-off valve) runs and changes
/// the response: with less damping above the knee the car-body acceleration sd grows by
/// more than 2 % (the secondary dampers give only ≈ 0.8 % of critical damping, so their law
/// moves the response by a few percent).
#[test]
fn damper_table_path_matches_linear_damper() {
    use dvti_dyn::ElementLaw;
    let base = locomotive_bobo(LocoInterpretation::closest());
    let with = |law: &dyn Fn(f64) -> ElementLaw| {
        let mut v = base.clone();
        for e in &mut v.elements {
            if let ElementLaw::SeriesSpringDamper { damping, .. } = e.law {
                e.law = law(damping);
            }
        }
        v
    };
    let linear = with(&|c| ElementLaw::Damper { damping: c });
    let table = with(&|c| ElementLaw::DamperTable {
        velocity: vec![-1.0, 0.0, 1.0],
        force: vec![-c, 0.0, c],
    });
    let bilinear = with(&|c| ElementLaw::DamperTable {
        velocity: vec![-1.0, -0.002, 0.0, 0.002, 1.0],
        force: vec![
            -0.002 * c - 0.3 * c * 0.998,
            -0.002 * c,
            0.0,
            0.002 * c,
            0.002 * c + 0.3 * c * 0.998,
        ],
    });
    // A 2 mm, 22 m wave: 2.0 Hz at 160 km/h, between car-body pitch and bounce, where the
    // secondary dampers decide the amplitude.
    let (start, dist) = (10.0, 60.0);
    let from = start - HALF_LENGTH - 1.0;
    let step = 0.01;
    let n = ((dist + 2.0 * HALF_LENGTH + 2.0) / step) as usize;
    let values = (0..n)
        .map(|i| 2e-3 * (2.0 * std::f64::consts::PI * i as f64 * step / 22.0).sin())
        .collect();
    let profile = Profile {
        x0: from,
        step,
        values,
    };
    let params = base_params(start, dist).with_body_centres(&base);
    let (a, _) = simulate(
        &linear,
        &rail(TrackModel::Rigid, Some(profile.clone())),
        &params,
    )
    .unwrap();
    let (b, sb) = simulate(
        &table,
        &rail(TrackModel::Rigid, Some(profile.clone())),
        &params,
    )
    .unwrap();
    let (c, _) = simulate(&bilinear, &rail(TrackModel::Rigid, Some(profile)), &params).unwrap();
    let diff = a.wheels[0]
        .force
        .iter()
        .zip(&b.wheels[0].force)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    println!(
        "table vs linear damper: max force difference {diff:.3e} N ({} Newton iterations)",
        sb.newton_iterations
    );
    assert!(diff < 1.0, "{diff}");
    let sd = |w: &[f64]| {
        let m = w.iter().sum::<f64>() / w.len() as f64;
        (w.iter().map(|x| (x - m).powi(2)).sum::<f64>() / w.len() as f64).sqrt()
    };
    let (fa, fc) = (
        sd(a.wheels[0].filtered.as_ref().unwrap()),
        sd(c.wheels[0].filtered.as_ref().unwrap()),
    );
    let (sa, sc) = (
        sd(&a.body_acceleration[0].acceleration),
        sd(&c.body_acceleration[0].acceleration),
    );
    println!("filtered wheel force sd: linear {fa:.1} N, bilinear {fc:.1} N; car body acceleration sd: {sa:.4} vs {sc:.4} m/s²");
    assert_eq!(a.body_acceleration[0].body, "car body");
    assert!(c.wheels[0].force.iter().all(|f| f.is_finite()));
    assert!(sc > 1.02 * sa, "{sa} vs {sc}");
}

/// Roll: the locomotive with roll on two identical rails with identical irregularity gives
/// the mirrored run (roll stays unexcited by symmetry): wheel forces within 1 N. With
/// different left and right irregularity, left and right wheels differ.
#[test]
fn roll_model_on_two_rails() {
    let flat = locomotive_bobo(LocoInterpretation::closest());
    let rolling = locomotive_bobo_roll(LocoInterpretation::closest());
    let (start, dist) = (10.0, 20.0);
    let from = start - HALF_LENGTH - 1.0;
    let len = dist + 2.0 * HALF_LENGTH + 2.0;
    let params = base_params(start, dist);
    let (mirrored, _) = simulate(
        &flat,
        &rail(TrackModel::Rigid, Some(wavy(from, len, 0.0))),
        &params,
    )
    .unwrap();
    let two = |left_phase: f64| {
        vec![
            RailInput {
                track: Arc::new(TrackModel::Rigid),
                offset: 0.0,
                irregularity: Some(wavy(from, len, 0.0)),
            },
            RailInput {
                track: Arc::new(TrackModel::Rigid),
                offset: 0.0,
                irregularity: Some(wavy(from, len, left_phase)),
            },
        ]
    };
    let p2 = CosimParams {
        mirror_rails: false,
        ..params.clone()
    };
    let (both, _) = simulate(&rolling, &two(0.0), &p2).unwrap();
    for (a, b) in mirrored.wheels.iter().zip(&both.wheels) {
        assert_eq!(a.name, b.name);
        let d = a
            .force
            .iter()
            .zip(&b.force)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(d < 1.0, "{}: {d}", a.name);
    }
    let (asym, _) = simulate(&rolling, &two(1.5), &p2).unwrap();
    let right = &asym.wheels[0];
    let left = &asym.wheels[1];
    let d = right
        .force
        .iter()
        .zip(&left.force)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    println!(
        "asymmetric rails: max right–left difference {:.1} kN",
        d / 1e3
    );
    assert!(d > 1e3);
}

/// Same inputs → bit-identical outputs (modal build and run twice); the shared track model
/// and the outputs can cross threads (a rayon sweep shares one condensed track).
#[test]
fn determinism_and_thread_safety() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<TrackModel>();
    assert_send_sync::<RailInput>();
    assert_send_sync::<dvti_dyn::CosimOutput>();
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (10.0, 5.0);
    let run = || {
        let track = uniform_track(start - HALF_LENGTH - 8.0, dist + 2.0 * HALF_LENGTH + 16.0);
        let profile = wavy(
            start - HALF_LENGTH - 1.0,
            dist + 2.0 * HALF_LENGTH + 2.0,
            0.3,
        );
        let rails = rail(modal(&track, ModalTrackParams::default()), Some(profile));
        simulate(&v, &rails, &base_params(start, dist)).unwrap().0
    };
    let (a, b) = (run(), run());
    assert!(a == b, "two identical runs differ");
    let fa: Vec<u64> = a.wheels[0].force.iter().map(|f| f.to_bits()).collect();
    let fb: Vec<u64> = b.wheels[0].force.iter().map(|f| f.to_bits()).collect();
    assert_eq!(fa, fb);
}

/// A stiffness region embedded in uniform track (perfect geometry, "Y = 0"): passing ten
/// seats of 40 % ballast stiffness excites the wheel load there (filtered deviation above
/// 0.5 % of static within the region), while far from it the load stays static (below
/// 0.05 %).
#[test]
fn embedded_soft_region_excites_the_wheel_load_only_there() {
    use dvti_dyn::{embed_region, TrackLayout};
    let v = locomotive_bobo(LocoInterpretation::closest());
    let (start, dist) = (0.0, 60.0);
    let mut soft = seat();
    soft.ballast.stiffness *= 0.4;
    let region = Track::uniform(Rail::r60e2(), soft, 0.6, 10, 0.0).unwrap();
    let layout = TrackLayout {
        region: Some(region),
        region_offset: 35.0,
        rail: Rail::r60e2(),
        uniform_support: seat(),
        spacing: 0.6,
        overhang: 0.0,
    };
    let track = embed_region(
        &layout,
        start - HALF_LENGTH - 10.0,
        start + dist + HALF_LENGTH + 10.0,
    )
    .unwrap();
    let (out, _) = simulate(
        &v,
        &rail(modal(&track, ModalTrackParams::default()), None),
        &base_params(start, dist),
    )
    .unwrap();
    let w = &out.wheels[0];
    let f = w.filtered.as_ref().unwrap();
    let dev = |lo: f64, hi: f64| {
        out.position
            .iter()
            .zip(f)
            .filter(|(s, _)| **s + w.x_offset >= lo && **s + w.x_offset <= hi)
            .fold(0.0f64, |m, (_, v)| m.max((v / w.static_load - 1.0).abs()))
    };
    let inside = dev(34.0, 42.0);
    let far = dev(15.0, 25.0);
    println!(
        "filtered deviation: in the soft region {:.3} %, far before it {:.4} %",
        100.0 * inside,
        100.0 * far
    );
    assert!(inside > 5e-3, "{inside}");
    assert!(far < 5e-4, "{far}");
}
