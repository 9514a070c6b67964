//! Dynamic half of the loop: a wheel-load series generated with a wheel flat, run against a
//! base model without one. The loop must find the revolution-frequency peak, add the flat,
//! estimate its depth and bring the error to the noise level; on a series without a flat it
//! must add nothing.
//!
//! The vehicle–track model is a single wheel on a Hertz spring over a one-mass track whose
//! stiffness varies at the sleeper-passing frequency (discrete support), implemented here
//! as a fast stand-in; `tests/loop/dynamic_cosim.rs` runs the same loop against dvti-dyn's
//! co-simulation (`CosimWheelLoad`).
//! Truth and fitting model share the physics but not the integration: the truth integrates
//! with RK4 at 10 substeps per sample, the fitting model with 3.

use dvti_loop::dynamic_loop::{run_dynamic_loop, run_dynamic_loop_on, BaseModel, DynamicParams};
use dvti_loop::effects::dynamic::{DynamicSetup, WheelFlat, WheelLoadModel, WheelLoadSeries};
use dvti_loop::LoopResult;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Single wheel on a Hertz spring over a one-mass track (z positive downward).
struct HertzWheel {
    /// Unsprung mass per wheel (kg).
    wheel_mass: f64,
    /// Sprung load carried by the wheel (N), constant (soft primary suspension).
    static_load: f64,
    /// Participating track mass (kg).
    track_mass: f64,
    /// Mean track stiffness under the wheel (N/m).
    track_stiffness: f64,
    /// Track damping (N·s/m).
    track_damping: f64,
    /// Relative stiffness variation between seat and mid-span (discrete support).
    modulation: f64,
    /// Speed (m/s) and sleeper spacing (m) for the modulation.
    speed: f64,
    spacing: f64,
    /// Hertz constant G (m/N^(2/3)): δ = G·P^(2/3) (THESIS.md, worn profile).
    hertz_g: f64,
    /// RK4 substeps per sample.
    substeps: usize,
}

impl HertzWheel {
    fn new(substeps: usize) -> HertzWheel {
        let r: f64 = 0.46;
        HertzWheel {
            wheel_mass: 750.0,
            static_load: 100e3,
            track_mass: 200.0,
            track_stiffness: 80e6,
            track_damping: 60e3,
            modulation: 0.1,
            speed: 20.0,
            spacing: 0.6,
            hertz_g: 3.86 * r.powf(-0.115) * 1e-8,
            substeps,
        }
    }

    fn contact(&self, delta: f64) -> f64 {
        if delta <= 0.0 {
            0.0
        } else {
            (delta / self.hertz_g).powf(1.5)
        }
    }
}

impl WheelLoadModel for HertzWheel {
    fn wheel_load(&self, x: &[f64], fs: f64) -> LoopResult<Vec<f64>> {
        let w = self.static_load;
        let k = |t: f64| {
            self.track_stiffness
                * (1.0
                    + self.modulation
                        * (2.0 * std::f64::consts::PI * self.speed * t / self.spacing).cos())
        };
        let exc = |t: f64| {
            let s = t * fs;
            let i = (s.floor() as usize).min(x.len().saturating_sub(2));
            let f = (s - i as f64).clamp(0.0, 1.0);
            x[i] * (1.0 - f) + x.get(i + 1).copied().unwrap_or(x[i]) * f
        };
        // Static equilibrium at t = 0.
        let zt0 = w / k(0.0);
        let d0 = self.hertz_g * w.powf(2.0 / 3.0);
        let mut y = [zt0 + d0 + exc(0.0), 0.0, zt0, 0.0]; // zw, vw, zt, vt
        let rhs = |t: f64, y: &[f64; 4]| -> [f64; 4] {
            let p = self.contact(y[0] - y[2] - exc(t));
            [
                y[1],
                (w - p) / self.wheel_mass,
                y[3],
                (p - k(t) * y[2] - self.track_damping * y[3]) / self.track_mass,
            ]
        };
        let dt = 1.0 / (fs * self.substeps as f64);
        let mut out = Vec::with_capacity(x.len());
        let mut t = 0.0;
        for _ in 0..x.len() {
            out.push(self.contact(y[0] - y[2] - exc(t)));
            for _ in 0..self.substeps {
                let a = rhs(t, &y);
                let add = |y: &[f64; 4], k: &[f64; 4], h: f64| {
                    [
                        y[0] + h * k[0],
                        y[1] + h * k[1],
                        y[2] + h * k[2],
                        y[3] + h * k[3],
                    ]
                };
                let b = rhs(t + 0.5 * dt, &add(&y, &a, 0.5 * dt));
                let c = rhs(t + 0.5 * dt, &add(&y, &b, 0.5 * dt));
                let d = rhs(t + dt, &add(&y, &c, dt));
                for i in 0..4 {
                    y[i] += dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
                }
                t += dt;
            }
        }
        Ok(out)
    }
}

const FS: f64 = 5000.0;
const NOISE: f64 = 1000.0; // N
const WHEEL_DIAMETER: f64 = 0.92;

fn setup() -> DynamicSetup {
    DynamicSetup {
        speed: 20.0,
        wheel_diameter: WHEEL_DIAMETER,
        sleeper_spacing: 0.6,
        vehicle_modes_hz: vec![],
    }
}

/// The "measured" series: truth model (10 substeps) with an optional flat, plus noise.
fn measured(depth: f64, seed: u64) -> WheelLoadSeries {
    let n = (2.0 * FS) as usize;
    let flat = WheelFlat {
        depth,
        wheel_radius: 0.5 * WHEEL_DIAMETER,
        start: 0.7,
    };
    let x = flat.excitation(20.0, FS, n);
    let truth = HertzWheel::new(10);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let values = truth
        .wheel_load(&x, FS)
        .unwrap()
        .into_iter()
        .map(|p| {
            let u1: f64 = rng.random::<f64>().max(1e-300);
            let u2: f64 = rng.random::<f64>();
            p + NOISE * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        })
        .collect();
    WheelLoadSeries {
        sample_rate: FS,
        values,
    }
}

/// Flat of 0.6 mm: the revolution peak (6.9 Hz) is flagged, the flat is added, its depth
/// comes back within 5 % (and inside its profile interval), the RMS falls to within 1.5×
/// the 1 kN noise. The other dynamic candidates are reported, not fitted.
#[test]
fn wheel_flat_is_found_and_sized() {
    let truth_depth = 0.6e-3;
    let m = measured(truth_depth, 7);
    let model = HertzWheel::new(3);
    let (r, stats) = run_dynamic_loop(
        &m,
        &model,
        &setup(),
        &dvti_loop::Candidate::dynamic_library(),
        &DynamicParams::default(),
    )
    .unwrap();
    let rev = r
        .structure_before
        .tests
        .iter()
        .find(|t| t.name == "wheel_revolution")
        .unwrap();
    println!("{}", rev.verdict);
    for row in &r.rows {
        println!("{:22} {:?}: {}", row.candidate, row.status, row.verdict);
    }
    println!(
        "{} | RMS {:.2} → {:.2} kN (×{:.1}), max {:.1} → {:.1} kN, {} model runs",
        r.decision,
        r.rms_before * 1e-3,
        r.rms_after * 1e-3,
        r.reduction_factor,
        r.max_before * 1e-3,
        r.max_after * 1e-3,
        stats.model_runs
    );
    assert!(rev.structured, "revolution peak must be flagged");
    let f = r.flat.as_ref().expect("flat added");
    let err = (f.flat.depth - truth_depth).abs() / truth_depth;
    assert!(
        err < 0.05,
        "depth {} mm vs {} mm",
        f.flat.depth * 1e3,
        truth_depth * 1e3
    );
    assert!(f.depth_interval.0 <= f.flat.depth && f.flat.depth <= f.depth_interval.1);
    assert!(r.rms_after < 1.5 * NOISE, "RMS after {}", r.rms_after);
    assert!(r.reduction_factor > 2.0);
    let rest: Vec<_> = r
        .rows
        .iter()
        .filter(|x| x.candidate != "wheel_flat")
        .collect();
    assert_eq!(rest.len(), 3);
    assert!(rest.iter().all(|x| !x.meets_margin));
    // This model cannot take a rail irregularity: the dipped joint stays "not applicable"
    // with the reason, as before the candidate could be fitted.
    let dip = rest.iter().find(|x| x.candidate == "dipped_joint").unwrap();
    assert_eq!(dip.status, dvti_loop::report::RowStatus::NotApplicable);
    assert!(
        dip.verdict.ends_with(
            "fitting it needs a track model with this feature (dvti-dyn co-simulation), \
             not part of the wheel-load model given"
        ),
        "{}",
        dip.verdict
    );
    assert!(r.dip.is_none());
}

/// Without a flat the loop adds nothing (and the revolution test stays quiet).
#[test]
fn no_flat_adds_nothing() {
    let m = measured(0.0, 8);
    let model = HertzWheel::new(3);
    let (r, _) = run_dynamic_loop(
        &m,
        &model,
        &setup(),
        &dvti_loop::Candidate::dynamic_library(),
        &DynamicParams::default(),
    )
    .unwrap();
    for t in &r.structure_before.tests {
        println!("{} {}", t.name, t.verdict);
    }
    println!("{}", r.decision);
    assert!(r.flat.is_none(), "{}", r.decision);
    assert!(!r
        .structure_before
        .tests
        .iter()
        .any(|t| t.name == "wheel_revolution" && t.structured));
}

/// A base prediction given by the caller (the scenario's base co-simulation) replaces the
/// loop's own base run: the same report, no base run and one model run fewer; a given
/// prediction of the wrong length is refused.
#[test]
fn a_given_base_prediction_is_not_simulated_again() {
    let m = measured(0.4e-3, 9);
    let model = HertzWheel::new(3);
    let library = dvti_loop::Candidate::dynamic_library();
    let params = DynamicParams::default();
    let (own, own_stats) = run_dynamic_loop(&m, &model, &setup(), &library, &params).unwrap();
    assert_eq!(own_stats.base_runs, 1);
    let base = model
        .wheel_load(&vec![0.0; m.values.len()], m.sample_rate)
        .unwrap();
    let given = BaseModel::with_prediction(&model, &base);
    let (r, stats) = run_dynamic_loop_on(&m, given, &setup(), &library, &params).unwrap();
    assert_eq!(r, own);
    assert_eq!(stats.base_runs, 0);
    assert_eq!(stats.model_runs + 1, own_stats.model_runs);
    let short = BaseModel::with_prediction(&model, &base[1..]);
    let e = run_dynamic_loop_on(&m, short, &setup(), &library, &params).unwrap_err();
    assert!(e.to_string().contains("the given base prediction"), "{e}");
}
