//! The dipped-joint candidate against dvti-dyn's co-simulation: a wheel-load series of the
//! Bo'Bo' locomotive's leading right wheel on the modal ballasted track of
//! `tests/loop/dynamic_cosim.rs` (same declared values, rebuilt here), generated WITH a local
//! dip of the rail plus seeded Gaussian noise, run against [`CosimWheelLoad`] without it.
//!
//! Truth and fitting path share the physics but are configured independently: the truth's
//! dip is written here from the formula z = d/2·(1 − cos(2π(x − x0)/L)) into the rail's
//! irregularity [`Profile`] (sampled every millimetre over the whole run of every wheel) and
//! run through `dvti_dyn::simulate` directly; the fitting path builds its own profile (step
//! V/fs = 1.25 mm) inside [`CosimWheelLoad::wheel_load_with_rail_dip`]. Every wheel of the
//! rail passes the dip (the leading wheel after 0.28 s, the fourth after 0.93 s); with
//! `mirror_rails` the dip lies on both rails.

use crate::cosim_fixture;
use crate::loco;

use cosim_fixture::{n_samples, rails_with, run_params, DIST, FS, LEAD, NOISE, SPEED, WHEEL};
use dvti_dyn::{simulate, CosimParams, ModesParams, Profile, WheelExcitation};
use dvti_loop::dynamic_loop::{run_dynamic_loop, DynamicParams, DynamicReport};
use dvti_loop::effects::dynamic::{DynamicSetup, RailDip, WheelLoadModel, WheelLoadSeries};
use dvti_loop::effects::{registry, Candidate, SettingValue};
use dvti_loop::report::RowStatus;
use dvti_loop::CosimWheelLoad;
use loco::{locomotive_bobo, LocoInterpretation, WHEEL_RADIUS};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Instant;

/// The truth's dip: start (run coordinates), depth, length.
const DIP_X0: f64 = 12.0;
const DIP_DEPTH: f64 = 0.5e-3;
const DIP_LENGTH: f64 = 1.0;

/// The "measured" series: the co-simulation with a rail dip of `dip_depth` (0 = none) and
/// a wheel flat of `flat_depth` (0 = none, first met after 1.3 m), at dt = 1/FS, plus
/// N(0, NOISE²) from `seed`.
fn measured(dip_depth: f64, flat_depth: f64, seed: u64) -> WheelLoadSeries {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let step = 0.001;
    let x_first = -LEAD - 2.0;
    let count = ((DIST + 2.0 * LEAD + 4.0) / step).ceil() as usize + 1;
    let profile = Profile {
        x0: x_first,
        step,
        values: (0..count)
            .map(|i| {
                let u = x_first + i as f64 * step - DIP_X0;
                if (0.0..=DIP_LENGTH).contains(&u) {
                    0.5 * dip_depth * (1.0 - (2.0 * PI * u / DIP_LENGTH).cos())
                } else {
                    0.0
                }
            })
            .collect(),
    };
    let circ = 2.0 * PI * WHEEL_RADIUS;
    let len = (8.0 * WHEEL_RADIUS * flat_depth).sqrt();
    let flat: Vec<f64> = (0..=(DIST / step).ceil() as usize)
        .map(|i| {
            let u = (i as f64 * step - 1.3).rem_euclid(circ);
            if flat_depth > 0.0 && i as f64 * step >= 1.3 && u < len {
                0.5 * flat_depth * (1.0 - (2.0 * PI * u / len).cos())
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
            values: flat,
        }],
        ..run_params(1.0)
    };
    let (out, _) = simulate(&v, &rails_with(Some(profile)), &params).unwrap();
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

/// The fitting model (no dip, no flat) and its setup.
fn model() -> (CosimWheelLoad, DynamicSetup) {
    let v = Arc::new(locomotive_bobo(LocoInterpretation::closest()));
    let m = CosimWheelLoad::new(v, rails_with(None), run_params(1.0 / FS), WHEEL, false).unwrap();
    let setup = m.dynamic_setup(None, &ModesParams::default()).unwrap();
    (m, setup)
}

/// The library with the coarser flat search of `tests/loop/dynamic_cosim.rs` (and its 40
/// revolution harmonics, reasons there); the dipped joint with its defaults.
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

fn run(m: &WheelLoadSeries) -> DynamicReport {
    let (model, setup) = model();
    let t = Instant::now();
    let (r, stats) =
        run_dynamic_loop(m, &model, &setup, &candidates(), &DynamicParams::default()).unwrap();
    for t in &r.structure_before.tests {
        if t.name == "local_transient" || t.name == "wheel_revolution" {
            println!("  before {:18} {}", t.name, t.verdict);
        }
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
    r
}

/// A 0.5 mm deep, 1.0 m long rail dip at x0 = 12 m: the local-transient test flags it, the
/// dipped joint is added (and no flat), x0 comes back within 0.1 m, the depth within 15 %
/// (and inside its profile interval), and the RMS error falls to within 1.5× the 0.5 kN
/// noise.
#[test]
fn rail_dip_is_found_against_the_cosimulation() {
    let m = measured(DIP_DEPTH, 0.0, 21);
    let r = run(&m);
    let lt = r
        .structure_before
        .tests
        .iter()
        .find(|t| t.name == "local_transient")
        .unwrap();
    assert!(lt.structured, "{}", lt.verdict);
    let row = r
        .rows
        .iter()
        .find(|x| x.candidate == "dipped_joint")
        .unwrap();
    assert_eq!(row.status, RowStatus::Fitted, "{}", row.verdict);
    assert!(row.meets_margin, "{}", row.verdict);
    assert_eq!(row.parameters.len(), 3);
    assert!(r.flat.is_none(), "{}", r.decision);
    let d = r.dip.as_ref().expect("dip added");
    println!(
        "x0 {:.4} m vs {DIP_X0} m, depth {:.4} mm vs {:.4} mm ({:+.2} %), [{:.4}, {:.4}] mm, \
         length {:.3} m vs {DIP_LENGTH} m; located at t = {:.4} s, x = {:.3} m",
        d.dip.x0,
        d.dip.depth * 1e3,
        DIP_DEPTH * 1e3,
        100.0 * (d.dip.depth / DIP_DEPTH - 1.0),
        d.depth_interval.0 * 1e3,
        d.depth_interval.1 * 1e3,
        d.dip.length,
        d.located_at_time,
        d.located_at_x
    );
    assert!((d.dip.x0 - DIP_X0).abs() < 0.1, "x0 {}", d.dip.x0);
    assert!(
        (d.dip.depth - DIP_DEPTH).abs() < 0.15 * DIP_DEPTH,
        "depth {}",
        d.dip.depth
    );
    assert!(d.depth_interval.0 <= d.dip.depth && d.dip.depth <= d.depth_interval.1);
    assert!(r.rms_after <= 1.5 * NOISE, "RMS after {}", r.rms_after);
    assert!(r.rms_before > r.rms_after && r.max_before > r.max_after);
    assert!(r.decision.contains("dipped_joint"), "{}", r.decision);
}

/// A wheel flat only (0.6 mm, no dip): its impacts are local transients too, so the local-
/// transient test flags the base residual, but the flat is added first and a dip fitted on
/// top of it is not justified: no dip is added.
#[test]
fn a_flat_gets_no_dip_added() {
    let m = measured(0.0, 0.6e-3, 22);
    let r = run(&m);
    assert!(r.flat.is_some(), "{}", r.decision);
    assert!(r.dip.is_none(), "{}", r.decision);
    let row = r
        .rows
        .iter()
        .find(|x| x.candidate == "dipped_joint")
        .unwrap();
    assert!(!row.meets_margin, "{}", row.verdict);
    assert!(r.rms_after <= 1.5 * NOISE, "RMS after {}", r.rms_after);
}

/// The fitting path's dip is the formula: the profile it builds for a run of n samples
/// covers every wheel (−LEAD − 1 to DIST + LEAD + 1 m) at V/fs, holds z(x) at its samples,
/// and the prediction at depth 0 equals the plain model's.
#[test]
fn rail_dip_profile_is_the_formula() {
    let (model, _) = model();
    let fs = 2000.0;
    let n = 401;
    let dip = RailDip {
        x0: 3.0,
        depth: 0.4e-3,
        length: 0.8,
    };
    let rails = model.rails_with_dip(&dip, fs, n).unwrap();
    let p = rails[0].irregularity.as_ref().unwrap();
    let (a, b) = p.range();
    let dist = (n - 1) as f64 * SPEED / fs;
    assert!(
        a <= -LEAD - 1.0 + 1e-9 && b >= dist + LEAD + 1.0 - 1e-9,
        "{a} {b}"
    );
    assert!((p.step - SPEED / fs).abs() < 1e-15);
    for (i, v) in p.values.iter().enumerate() {
        let u = p.x0 + i as f64 * p.step - dip.x0;
        let z = if (0.0..=dip.length).contains(&u) {
            0.5 * dip.depth * (1.0 - (2.0 * PI * u / dip.length).cos())
        } else {
            0.0
        };
        assert!((v - z).abs() < 1e-15, "sample {i}: {v} vs {z}");
    }
    let peak = p.values.iter().copied().fold(0.0, f64::max);
    assert!((peak - dip.depth).abs() < 1e-9, "peak {peak}");
    let x = vec![0.0; n];
    let flat = RailDip { depth: 0.0, ..dip };
    let with = model
        .wheel_load_with_rail_dip(&x, &flat, fs)
        .unwrap()
        .unwrap();
    let plain = model.wheel_load(&x, fs).unwrap();
    assert_eq!(with, plain);
    let x_wheel = model.wheel_position(0.5).unwrap();
    assert!((x_wheel - (LEAD + 0.5 * SPEED)).abs() < 1e-12, "{x_wheel}");
}
