//! Benchmark of the loop (issue 6): 75 seats × 9 offsets × 2 wheel loads, every static
//! candidate of the library, target < 10 s. Run with
//! `cargo run --release -p dvti-loop --example bench_loop`.
//!
//! The data come from the loop's own static model (a benchmark measures time, the tests
//! check physics with an independent generator): per-seat stiffness with seeded scatter,
//! three voided sleepers, 0.004 mm noise, rounding to 0.01 mm, lines of 9 values.

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::seat_fem::StaticModel;
use dvti_fem::Rail;
use dvti_loop::effects::Candidate;
use dvti_loop::evaluate::Evaluator;
use dvti_loop::measured::{NoiseModel, Prepared};
use dvti_loop::select::{run_loop, LoopParams, LoopSetup};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

fn data(seed: u64) -> DeflectionData {
    // Skeleton of the lines (values filled below).
    let mut pts = Vec::new();
    for q in [50e3, 100e3] {
        for l in 0..75i64 {
            for k in 0..=8i64 {
                if l - k >= 0 {
                    pts.push(DeflectionPoint {
                        loaded_seat: 1 + 2 * l,
                        measured_seat: 1 + 2 * (l - k),
                        offset: 0.6 * k as f64,
                        deflection: 0.0,
                        wheel_load: q,
                    });
                }
            }
        }
    }
    let skeleton = DeflectionData::new(pts.clone(), 0.6).expect("valid skeleton");
    let prep = Prepared::new(&skeleton, 10).expect("prepared");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = || {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    };
    let n = prep.n_seats();
    let b: Vec<f64> = (0..n).map(|_| 42e6 * (0.15 * gauss()).exp()).collect();
    let mut m = StaticModel::linear(Rail::r60e2(), prep.seat_x(), 500e6, b);
    for (seat, g) in [(24usize, 0.3e-3), (48, 0.5e-3), (70, 0.2e-3)] {
        m.gap[seat] = g;
    }
    let mut ev = Evaluator::new(&prep, &m);
    let sim = ev.evaluate(&m, &[], false).expect("evaluate").predicted;
    for (p, s) in pts.iter_mut().zip(sim) {
        p.deflection = ((s + 0.004e-3 * gauss()) * 1e5).round() / 1e5;
    }
    DeflectionData::new(pts, 0.6).expect("valid data")
}

fn main() {
    let d = data(2024);
    println!(
        "loop benchmark: {} points, {} seats, {} load levels, {} candidates",
        d.points.len(),
        d.n_rail_seats(),
        d.wheel_loads().len(),
        Candidate::static_library().len()
    );
    let params = LoopParams {
        noise: NoiseModel {
            resolution: 1e-5,
            extra_sd: 0.004e-3,
        },
        ..Default::default()
    };
    let t0 = Instant::now();
    let (report, stats) = run_loop(
        &d,
        &LoopSetup::default(),
        &Candidate::static_library(),
        &params,
    )
    .expect("loop");
    let secs = t0.elapsed().as_secs_f64();
    for c in &report.chosen {
        println!("  chose {} at {:?}", c.candidate, c.locations);
    }
    println!(
        "RMS {:.4} → {:.4} mm ({} rounds, {} fits + {} CV fits, {} LM steps)",
        report.before.rms * 1e3,
        report.after.rms * 1e3,
        stats.rounds,
        stats.fits,
        stats.cv_fits,
        stats.lm_iterations + stats.lm_rejected
    );
    println!("wall time {secs:.2} s (target < 10 s)");
}
