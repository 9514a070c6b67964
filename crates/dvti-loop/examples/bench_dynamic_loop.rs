//! Benchmark of the dynamic loop against dvti-dyn's co-simulation (issue 6): the Bo'Bo'
//! locomotive's leading right wheel at 20 m/s over 20 m of modal ballasted track (66 seat
//! modes), wheel-load series at 16 kHz, a 0.6 mm flat plus 0.5 kN noise in the data; one
//! `run_dynamic_loop` with the full dynamic library (flat search: 14 golden-section depth
//! steps, 9 positions, 40 revolution harmonics). Prints the wall time, the model runs and
//! the time per co-simulation run. Run with
//! `cargo run --release -p dvti-loop --example bench_dynamic_loop`.
//!
//! The data come from the same co-simulation with the flat given as a wheel excitation (a
//! benchmark measures time; `tests/loop/dynamic_cosim.rs` checks the result).

#[path = "../tests/cosim_fixture/mod.rs"]
mod cosim_fixture;
#[path = "../../dvti-dyn/tests/common/mod.rs"]
mod loco;

use cosim_fixture::{ballasted_modal_track, n_samples, run_params, DIST, FS, NOISE, SPEED, WHEEL};
use dvti_dyn::{simulate, CosimParams, ModesParams, RailInput, TrackModel, WheelExcitation};
use dvti_loop::dynamic_loop::{run_dynamic_loop, DynamicParams};
use dvti_loop::effects::dynamic::WheelLoadSeries;
use dvti_loop::effects::{registry, Candidate, SettingValue};
use dvti_loop::CosimWheelLoad;
use loco::{locomotive_bobo, LocoInterpretation, WHEEL_RADIUS};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let t0 = Instant::now();
    let modal = ballasted_modal_track();
    let t_modal = t0.elapsed().as_secs_f64();
    let n_modes = modal.n_modes();
    let rails = vec![RailInput {
        track: Arc::new(TrackModel::Modal(modal)),
        offset: 0.0,
        irregularity: None,
    }];
    let vehicle = Arc::new(locomotive_bobo(LocoInterpretation::closest()));
    let params = run_params(1.0 / FS);

    // Data: 0.6 mm flat after 1.3 m of travel, plus noise.
    let n = n_samples();
    let (depth, first, step) = (0.6e-3, 1.3, 0.001);
    let (circ, len) = (2.0 * PI * WHEEL_RADIUS, (8.0 * WHEEL_RADIUS * depth).sqrt());
    let values = (0..=(DIST / step).ceil() as usize)
        .map(|i| {
            let u = (i as f64 * step - first).rem_euclid(circ);
            if i as f64 * step >= first && u < len {
                0.5 * depth * (1.0 - (2.0 * PI * u / len).cos())
            } else {
                0.0
            }
        })
        .collect();
    let truth = CosimParams {
        distance: (n - 1) as f64 * SPEED / FS,
        wheel_excitation: vec![WheelExcitation {
            wheel: WHEEL.into(),
            step,
            values,
        }],
        ..params.clone()
    };
    let (out, _) = simulate(&vehicle, &rails, &truth).expect("truth run");
    let force = &out
        .wheels
        .iter()
        .find(|w| w.name == WHEEL)
        .expect("wheel")
        .force;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let measured = WheelLoadSeries {
        sample_rate: FS,
        values: force
            .iter()
            .map(|p| {
                let u1: f64 = rng.random::<f64>().max(1e-300);
                let u2: f64 = rng.random::<f64>();
                p + NOISE * (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
            })
            .collect(),
    };

    let model = CosimWheelLoad::new(vehicle, rails, params, WHEEL, false).expect("model");
    let setup = model
        .dynamic_setup(None, &ModesParams::default())
        .expect("setup");
    let candidates: Vec<Candidate> = Candidate::dynamic_library()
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
        .collect();
    let t1 = Instant::now();
    let (r, stats) = run_dynamic_loop(
        &measured,
        &model,
        &setup,
        &candidates,
        &DynamicParams::default(),
    )
    .expect("dynamic loop");
    let secs = t1.elapsed().as_secs_f64();
    println!(
        "modal track: {n_modes} modes, built in {t_modal:.2} s; series {n} samples at {FS} Hz \
         ({} substeps per sample)",
        model.learned_substeps()
    );
    println!(
        "{} | RMS {:.3} → {:.3} kN (×{:.1}), max {:.2} → {:.2} kN",
        r.decision,
        r.rms_before * 1e-3,
        r.rms_after * 1e-3,
        r.reduction_factor,
        r.max_before * 1e-3,
        r.max_after * 1e-3
    );
    println!(
        "dynamic loop with co-simulation: {secs:.2} s wall, {} co-simulation runs ({} reused), \
         {:.1} ms per run",
        stats.model_runs,
        stats.reused_runs,
        1e3 * secs / stats.model_runs.max(1) as f64
    );
}
