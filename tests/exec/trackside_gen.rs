//! The generator of the trackside examples and tests: rail-foot strain records of the Bo'Bo'
//! locomotive over a rail on a Winkler support (Zimmermann's moment line summed over the axles,
//! ε = M·z/(EI)), with noise, dropouts and a dead, a noisy and a clipped channel. Shared by
//! tests/exec/trackside.rs and examples/bench_trackside.rs (included there by path).

use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

/// UIC60 (r60e2 of stdlib/rails.dvti): E·I with I = 3038 cm⁴; rail foot 80.9 mm below the
/// neutral axis (EN 13674-1).
pub const E: f64 = 2.1e11;
pub const I: f64 = 3038e-8;
pub const FOOT: f64 = 0.0809;
/// Seat spacing, m.
const SPACING: f64 = 0.6;
/// Support modulus: 100 kN/mm per seat at 0.6 m spacing (a stiff ballasted track), N/m².
const K: f64 = 1e8 / SPACING;
/// The stdlib locomotive's axles behind the first one, m (wheelsets at ±6.45 m, ±3.45 m).
const OFFSETS: [f64; 4] = [0.0, 3.0, 9.9, 12.9];
/// Static wheel load, N.
pub const Q0: f64 = 102.5e3;

/// How a record is made.
#[derive(Clone)]
pub struct Passage {
    pub speed_kmh: f64,
    pub fs: f64,
    pub duration_s: f64,
    /// Time the first axle passes x = 0, s.
    pub t_first: f64,
    pub seed: u64,
    /// Relative sd of each axle's wheel load (the dynamic part a location's CV shows).
    pub load_sd: f64,
    /// Gauges at these positions (m), rail R, between sleepers.
    pub positions: Vec<f64>,
    /// Index of a dead, a noisy and a clipped channel.
    pub dead: Option<usize>,
    pub noisy: Option<usize>,
    pub clipped: Option<usize>,
}

impl Passage {
    /// 16 channels at midspans every other bay (1.2 m) over 18 m, 10 kHz, 160 km/h.
    pub fn array(seed: u64, speed_kmh: f64) -> Passage {
        Passage {
            speed_kmh,
            fs: 10_000.0,
            duration_s: 0.5 + (18.0 + 12.9 + 6.0) / (speed_kmh / 3.6),
            t_first: 0.25,
            seed,
            load_sd: 0.04,
            positions: (0..16).map(|i| 0.3 + 1.2 * i as f64).collect(),
            dead: Some(5),
            noisy: Some(9),
            clipped: Some(12),
        }
    }
}

/// M(ξ)/Q of the Winkler beam (Zimmermann's moment line, dvti-fem), m.
fn moment_per_load(xi: f64) -> f64 {
    let z = dvti_fem::zimmermann::zimmermann(dvti_fem::zimmermann::ZimmermannInput {
        bending_stiffness: E * I,
        spacing: SPACING,
        support_stiffness: K * SPACING,
        wheel_load: 1.0,
    })
    .expect("valid Zimmermann inputs");
    z.moment(xi)
}

/// Zimmermann's characteristic length L = (4EI·a/C)^¼, m.
pub fn characteristic_length() -> f64 {
    (4.0 * E * I / K).powf(0.25)
}

/// Gaussian draws (Box–Muller on ChaCha8).
struct Normal(ChaCha8Rng);

impl Normal {
    fn next(&mut self) -> f64 {
        let mut u = || ((self.0.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// The record and allocation texts, and each axle's wheel load (N).
pub fn generate(p: &Passage) -> (String, String, Vec<f64>) {
    let mut rng = Normal(ChaCha8Rng::seed_from_u64(p.seed));
    let loads: Vec<f64> = OFFSETS
        .iter()
        .map(|_| Q0 * (1.0 + p.load_sd * rng.next()))
        .collect();
    let v = p.speed_kmh / 3.6;
    let n = (p.duration_s * p.fs) as usize;
    let mut rec = String::from("# generated: Winkler beam under the Bo'Bo' locomotive\nt_s");
    for i in 0..p.positions.len() {
        write!(rec, ",CH{}", i + 1).unwrap();
    }
    rec.push('\n');
    for k in 0..n {
        let t = k as f64 / p.fs;
        write!(rec, "{t:.5}").unwrap();
        for (i, x) in p.positions.iter().enumerate() {
            let front = v * (t - p.t_first);
            let m: f64 = OFFSETS
                .iter()
                .zip(&loads)
                .map(|(d, q)| q * moment_per_load(x - (front - d)))
                .sum();
            let mut eps = 1e6 * m * FOOT / (E * I) + 0.8 * rng.next();
            if Some(i) == p.dead {
                eps = 0.3 * rng.next();
            }
            if Some(i) == p.noisy {
                eps += 30.0 * rng.next();
            }
            if Some(i) == p.clipped {
                eps = eps.min(120.0);
            }
            if i == 2 && k % 997 == 500 {
                rec.push(',');
                continue;
            }
            write!(rec, ",{eps:.2}").unwrap();
        }
        rec.push('\n');
    }
    let mut alloc = String::from("channel,position_m,kind,rail\n");
    for (i, x) in p.positions.iter().enumerate() {
        writeln!(alloc, "CH{},{x:.3},D,R", i + 1).unwrap();
    }
    (rec, alloc, loads)
}
