//! The dynamic loop against dvti-dyn's co-simulation: a wheel-load series of the Bo'Bo'
//! locomotive's leading right wheel on a modal ballasted track, generated WITH a wheel flat
//! plus seeded Gaussian noise, run against [`CosimWheelLoad`] without one.
//!
//! Truth and fitting path share the physics (vehicle, track, Hertz contact, Newmark with
//! dt = 1/fs = 62.5 µs) but are configured independently: the truth's flat is built here
//! from the formula (L = √(8·R·d), cosine dip, repeated every 2πR) as a [`WheelExcitation`]
//! sampled every millimetre of travel and run through `dvti_dyn::simulate` directly; the
//! fitting path samples its flat (`WheelFlat`) at the series' rate (1.25 mm of travel)
//! inside [`CosimWheelLoad`].
//!
//! Why the same step: the impacts of a 0.6 mm flat at 20 m/s (≈ 0.54 MN, with short
//! contact losses) are sensitive to it. Measured without noise, the fitting model at the
//! true flat differs from a truth integrated at dt/4 by 2.2 kN RMS (17 kN max) at dt,
//! 0.38 kN RMS at dt/2 and 0.10 kN RMS at dt/4 (the last is the excitation sampling
//! alone); the step convergence of the flat's peak is dvti-dyn's test
//! (`wheel_excitation::flat_peak_converges_as_the_step_is_halved`).

use crate::cosim_fixture;
use crate::loco;

use cosim_fixture::{n_samples, rails_with, run_params, DIST, FS, NOISE, SPEED, WHEEL};
use dvti_dyn::{simulate, CosimParams, ModesParams, WheelExcitation};
use dvti_loop::dynamic_loop::{run_dynamic_loop, DynamicParams, DynamicReport, DynamicStats};
use dvti_loop::effects::dynamic::{DynamicSetup, WheelLoadSeries};
use dvti_loop::effects::{registry, Candidate, SettingValue};
use dvti_loop::CosimWheelLoad;
use loco::{locomotive_bobo, LocoInterpretation, WHEEL_RADIUS};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Instant;

/// The "measured" series: the co-simulation with a flat of `depth` (0 = none) first met
/// after `first` m of travel, at dt = 1/FS, plus N(0, NOISE²).
fn measured(depth: f64, first: f64, seed: u64) -> WheelLoadSeries {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let circ = 2.0 * PI * WHEEL_RADIUS;
    let len = (8.0 * WHEEL_RADIUS * depth).sqrt();
    let step = 0.001;
    let values: Vec<f64> = (0..=(DIST / step).ceil() as usize)
        .map(|i| {
            let u = (i as f64 * step - first).rem_euclid(circ);
            if depth > 0.0 && i as f64 * step >= first && u < len {
                0.5 * depth * (1.0 - (2.0 * PI * u / len).cos())
            } else {
                0.0
            }
        })
        .collect();
    let n = n_samples();
    let params = CosimParams {
        dt: 1.0 / FS,
        record_every: 1,
        distance: (n - 1) as f64 * SPEED / FS,
        wheel_excitation: vec![WheelExcitation {
            wheel: WHEEL.into(),
            step,
            values,
        }],
        ..run_params(1.0)
    };
    let (out, _) = simulate(&v, &rails_with(None), &params).unwrap();
    let w = out.wheels.iter().find(|w| w.name == WHEEL).unwrap();
    assert_eq!(w.force.len(), n);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let values = w
        .force
        .iter()
        .map(|p| {
            let u1: f64 = rng.random::<f64>().max(1e-300);
            let u2: f64 = rng.random::<f64>();
            p + NOISE * (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
        })
        .collect();
    WheelLoadSeries {
        sample_rate: FS,
        values,
    }
}

/// The fitting model (no flat) and its setup.
fn model() -> (CosimWheelLoad, DynamicSetup) {
    let v = Arc::new(locomotive_bobo(LocoInterpretation::closest()));
    let m = CosimWheelLoad::new(v, rails_with(None), run_params(1.0 / FS), WHEEL, false).unwrap();
    let setup = m.dynamic_setup(None, &ModesParams::default()).unwrap();
    (m, setup)
}

/// The dynamic library with a coarser flat search than the default (fewer golden-section
/// steps and positions: each step is a co-simulation run) and 40 revolution harmonics
/// (to 222 Hz) in the detection test: an impact is broadband, and 20 m hold only 5.5
/// revolutions, so at 1 Hz resolution the first 8 harmonics (default) have too little
/// background between them (p = 0.04, not flagged); 40 harmonics give p < 1e-300 for the
/// flat and p = 0.58 for noise only. (160 harmonics, to 890 Hz, would flag noise only too:
/// near the ≈ 600 Hz wheel–rail contact resonance the fitting model's step differs from
/// the truth's.)
fn candidates() -> Vec<Candidate> {
    Candidate::dynamic_library()
        .into_iter()
        .map(|c| {
            if c.name != "wheel_flat" {
                return c;
            }
            registry::candidate(
                "wheel_flat",
                &[
                    ("max_depth", SettingValue::Number(1.5e-3)),
                    ("harmonics", SettingValue::Count(40)),
                    ("depth_steps", SettingValue::Count(14)),
                    ("position_grid", SettingValue::Count(9)),
                ],
            )
            .expect("wheel flat settings")
        })
        .collect()
}

fn run(m: &WheelLoadSeries) -> (DynamicReport, DynamicStats) {
    let (model, setup) = model();
    let t = Instant::now();
    let out = run_dynamic_loop(m, &model, &setup, &candidates(), &DynamicParams::default());
    let (r, stats) = out.unwrap();
    println!(
        "setup: V = {} m/s, D = {:.3} m (revolution {:.2} Hz), a = {:.2} m, modes {:.2?} Hz; \
         {} substeps per sample",
        setup.speed,
        setup.wheel_diameter,
        setup.revolution_hz(),
        setup.sleeper_spacing,
        setup.vehicle_modes_hz,
        model.learned_substeps()
    );
    for t in &r.structure_before.tests {
        println!("  before {:18} {}", t.name, t.verdict);
    }
    for row in &r.rows {
        println!("  {:22} {:?}: {}", row.candidate, row.status, row.verdict);
    }
    println!(
        "{} | RMS {:.3} → {:.3} kN (×{:.1}), max {:.2} → {:.2} kN; {} model runs, {} reused, \
         {:.1} s",
        r.decision,
        r.rms_before * 1e-3,
        r.rms_after * 1e-3,
        r.reduction_factor,
        r.max_before * 1e-3,
        r.max_after * 1e-3,
        stats.model_runs,
        stats.reused_runs,
        t.elapsed().as_secs_f64()
    );
    (r, stats)
}

/// A 0.6 mm flat: the revolution peak (V/(π·D) = 5.54 Hz) is flagged, the flat is added,
/// its depth is within ±10 % of the truth, and the RMS error falls to within 1.5× the
/// 0.5 kN noise (reported with max and the reduction factor).
#[test]
fn wheel_flat_is_found_against_the_cosimulation() {
    let truth_depth = 0.6e-3;
    let m = measured(truth_depth, 1.3, 11);
    let (r, _) = run(&m);
    let rev = r
        .structure_before
        .tests
        .iter()
        .find(|t| t.name == "wheel_revolution")
        .unwrap();
    assert!(rev.structured, "revolution peak must be flagged");
    let row = r.rows.iter().find(|x| x.candidate == "wheel_flat").unwrap();
    assert!(row.meets_margin, "{}", row.verdict);
    let f = r.flat.as_ref().expect("flat added");
    let err = (f.flat.depth - truth_depth).abs() / truth_depth;
    println!(
        "depth {:.4} mm vs truth {:.4} mm ({:+.2} %), start {:.4} m vs truth {:.4} m",
        f.flat.depth * 1e3,
        truth_depth * 1e3,
        100.0 * (f.flat.depth / truth_depth - 1.0),
        f.flat.start,
        1.3
    );
    assert!(err < 0.10, "depth error {err}");
    assert!(r.rms_after <= 1.5 * NOISE, "RMS after {}", r.rms_after);
    assert!(r.rms_before > r.rms_after && r.max_before > r.max_after);
    assert!((r.reduction_factor - r.rms_before / r.rms_after).abs() < 1e-9);
    assert!(r.reduction_factor > 2.0);
}

/// Noise only (no flat in the truth): nothing is added.
#[test]
fn noise_only_adds_nothing() {
    let m = measured(0.0, 1.3, 12);
    let (r, _) = run(&m);
    assert!(r.flat.is_none(), "{}", r.decision);
    assert!(r.rows.iter().all(|x| !x.meets_margin));
    assert!(r.rms_before < 1.5 * NOISE, "{}", r.rms_before);
}

/// The model's contract: with a declared step bound far above the contact limit it raises
/// the substeps until the contact check passes (and keeps them); it returns exactly n
/// values, bit-identical to `simulate` at dt = 1/(fs·m) recording every m-th step; the
/// setup comes from the vehicle and track; an unknown wheel names the wheels.
#[test]
fn cosim_wheel_load_contract() {
    use dvti_loop::effects::dynamic::WheelLoadModel;
    let v = Arc::new(locomotive_bobo(LocoInterpretation::closest()));
    let fs = 2000.0;
    let model =
        CosimWheelLoad::new(v.clone(), rails_with(None), run_params(1.0), WHEEL, false).unwrap();
    let n = 801; // 0.4 s, 8 m
    let x: Vec<f64> = (0..n)
        .map(|i| if (100..110).contains(&i) { 1e-4 } else { 0.0 })
        .collect();
    let y = model.wheel_load(&x, fs).unwrap();
    assert_eq!(y.len(), n);
    let m = model.learned_substeps();
    println!("{m} substeps per sample at {fs} Hz");
    assert!(m > 1);
    let direct = CosimParams {
        dt: 1.0 / (fs * m as f64),
        record_every: m,
        distance: (n - 1) as f64 * SPEED / fs,
        wheel_excitation: vec![WheelExcitation {
            wheel: WHEEL.into(),
            step: SPEED / fs,
            values: x.clone(),
        }],
        ..run_params(1.0)
    };
    let (out, _) = simulate(&v, &rails_with(None), &direct).unwrap();
    let w = out.wheels.iter().find(|w| w.name == WHEEL).unwrap();
    assert_eq!(w.force, y);
    // The raised step bound was the contact check's: m − 1 substeps are refused.
    let coarser = CosimParams {
        dt: 1.0 / (fs * (m - 1) as f64),
        record_every: m - 1,
        ..direct
    };
    assert!(simulate(&v, &rails_with(None), &coarser).is_err());
    let setup = model.dynamic_setup(None, &ModesParams::default()).unwrap();
    assert!((setup.wheel_diameter - 2.0 * WHEEL_RADIUS).abs() < 1e-12);
    assert!((setup.sleeper_spacing - 0.6).abs() < 1e-9);
    assert_eq!(setup.vehicle_modes_hz.len(), 6);
    let err = CosimWheelLoad::new(v, rails_with(None), run_params(1.0), "ws7.right", false)
        .unwrap_err()
        .to_string();
    println!("{err}");
    assert!(err.contains("ws7.right") && err.contains("ws1.right"));
}
