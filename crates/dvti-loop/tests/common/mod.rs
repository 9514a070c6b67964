//! Test support: a "truth" generator that is separate from the fitting path. It builds its
//! own track with dvti-fem's model structs (4 elements per bay, its own boundary length and
//! stiffness), solves it with dvti-fem's `StaticSolver` (or a dense copy of dvti-fem's
//! assembled K), implements each effect itself (a hanging sleeper that also carries no
//! tension, a progressive *pad* with a secant law, shear springs added to K, a Benkelman
//! foot read by dvti-fem's interpolation), adds Gaussian noise from a declared seed, rounds
//! to 0.01 mm and writes FORMATS.md §1 CSV text. A tiny CSV parser reads it back.
#![allow(dead_code)]
// Index arithmetic over seats, load cases and dofs reads clearer with explicit indices.
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::{assemble, Mesh, PointLoad, Rail, SeatSupport, SpringDamper, StaticSolver, Track};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Directory of the real data.
pub const DATA_DIR: &str = "/work/shared/data";

/// Noise of the generated files besides rounding (m).
pub const EXTRA_NOISE: f64 = 0.004e-3;

/// Effects the truth can carry (its own implementation of each).
#[derive(Debug, Clone, PartialEq)]
pub enum TruthEffect {
    /// No effect.
    None,
    /// Hanging sleepers: (core index, gap m). No force until the rail has moved down by the
    /// gap, and no tension either.
    Voids(Vec<(usize, f64)>),
    /// Shear springs (N/m) between neighbouring sleepers.
    Shear(f64),
    /// Progressive pad, secant law k(δ) = k0·(1 + β·δ/δref), δref = 1 mm; (k0 N/m, β).
    ProgressivePad(f64, f64),
    /// Benkelman foot at `distance` (m, along the lines) with `weight`.
    Instrument { weight: f64, distance: f64 },
    /// A zero offset (m) of every reading of the lines loaded at each core seat.
    StationOffsets(Vec<f64>),
    /// The wheel load of the lines loaded at each core seat stands this far (m, along x)
    /// from the seat.
    LoadShifts(Vec<f64>),
}

/// `n` Gaussian values of standard deviation `sd`, each limited to ±`limit` (seeded).
pub fn gaussian(n: usize, sd: f64, limit: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (sd * normal(&mut rng)).clamp(-limit, limit))
        .collect()
}

/// Configuration of a generated file.
#[derive(Debug, Clone)]
pub struct Truth {
    /// Core seats.
    pub n_seats: usize,
    /// Seat numbers start here and step by 2.
    pub first_seat: i64,
    /// Lines run toward lower seat numbers (field side) or higher (inside).
    pub toward_lower: bool,
    /// Offsets per line: 0..=max_offset.
    pub max_offset: usize,
    /// Wheel loads (N).
    pub loads: Vec<f64>,
    /// Mean below-pad (ballast) stiffness (N/m) and log-sd of the seat-to-seat scatter.
    pub ballast_mean: f64,
    /// Log-sd of the scatter.
    pub ballast_log_sd: f64,
    /// Pad stiffness (N/m) (linear pad).
    pub pad: f64,
    /// Effect.
    pub effect: TruthEffect,
    /// Noise seed.
    pub seed: u64,
}

impl Truth {
    /// A 75-seat section like the real files at the given loads.
    pub fn section(loads: Vec<f64>, effect: TruthEffect, seed: u64) -> Truth {
        Truth {
            n_seats: 75,
            first_seat: 1,
            toward_lower: true,
            max_offset: 8,
            loads,
            ballast_mean: 42e6,
            ballast_log_sd: 0.15,
            pad: 500e6,
            effect,
            seed,
        }
    }
}

/// Boundary seats of the truth (more than the fit's 10) and their ballast stiffness.
const TRUTH_BOUNDARY: usize = 15;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Per-seat ballast stiffness: smooth trend plus log-normal scatter (seeded).
pub fn ballast(t: &Truth) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed ^ 0x0BA1_1A57);
    (0..t.n_seats)
        .map(|i| {
            let trend = 0.1 * (i as f64 / 11.0).sin();
            t.ballast_mean * (trend + t.ballast_log_sd * normal(&mut rng)).exp()
        })
        .collect()
}

/// The truth's noise-free deflection (m) for a load at core index `l` read at core index `m`,
/// for every (l, m, load) requested: returns values[load][l][m] for |l − m| ≤ max_offset.
fn solve_truth(t: &Truth) -> Vec<Vec<Vec<f64>>> {
    let kb = ballast(t);
    let with_mass = matches!(t.effect, TruthEffect::Shear(_));
    let seat = |k: f64| SeatSupport {
        pad: SpringDamper::spring(t.pad),
        sleeper_mass: if with_mass { 150.0 } else { 0.0 },
        under_sleeper_pad: None,
        ballast: SpringDamper::spring(k),
        ballast_mass: 0.0,
        sub_ballast_mat: None,
        subgrade: None,
    };
    let core: Vec<SeatSupport> = kb.iter().map(|&k| seat(k)).collect();
    let track = Track::with_boundary_seats(
        Rail::r60e2(),
        0.6,
        core,
        TRUTH_BOUNDARY,
        seat(t.ballast_mean * 1.1),
        0.3,
    )
    .unwrap();
    let mesh = Mesh::default();
    let nb = TRUTH_BOUNDARY;
    let n = t.n_seats;
    let mut out = vec![vec![vec![0.0; n]; n]; t.loads.len()];
    match &t.effect {
        TruthEffect::Shear(ks) => {
            let a = assemble(&track, &mesh).unwrap();
            let mut k = a.k.to_dense();
            let sleepers: Vec<usize> = a.dofs.sleeper.iter().map(|d| d.unwrap()).collect();
            for w in sleepers.windows(2) {
                let (i, j) = (w[0], w[1]);
                k[(i, i)] += ks;
                k[(j, j)] += ks;
                k[(i, j)] -= ks;
                k[(j, i)] -= ks;
            }
            let llt = k.llt(Side::Lower).unwrap();
            let seat_w: Vec<usize> = a.dofs.seat_node.iter().map(|&s| a.dofs.node_w[s]).collect();
            let mut rhs = Mat::<f64>::zeros(a.dofs.n_dofs, n);
            for l in 0..n {
                rhs[(seat_w[l + nb], l)] = 1.0;
            }
            let x = llt.solve(&rhs);
            for (q, &f) in t.loads.iter().enumerate() {
                for l in 0..n {
                    for m in 0..n {
                        out[q][l][m] = f * x[(seat_w[m + nb], l)];
                    }
                }
            }
        }
        TruthEffect::Voids(voids) => {
            let mut solver = StaticSolver::new(&track, &mesh).unwrap();
            let springs: Vec<f64> = solver
                .assembled()
                .springs
                .iter()
                .map(|s| s.stiffness)
                .collect();
            let dofs = solver.assembled().dofs.clone();
            let seat_w: Vec<usize> = dofs.seat_node.iter().map(|&s| dofs.node_w[s]).collect();
            for (q, &f) in t.loads.iter().enumerate() {
                for l in 0..n {
                    // Active set: a hanging seat is in contact when w > gap.
                    let mut contact: Vec<bool> = vec![false; voids.len()];
                    let mut u = Vec::new();
                    for _ in 0..50 {
                        let mut k = springs.clone();
                        let mut load = solver
                            .load_vector(&[PointLoad {
                                x: track.seat_x[l + nb],
                                force: f,
                            }])
                            .unwrap();
                        for ((j, g), &c) in voids.iter().zip(&contact) {
                            let s = j + nb;
                            if c {
                                // F = k(w − g): K gets k, the load gets +k·g.
                                load[seat_w[s]] += springs[s] * g;
                            } else {
                                k[s] = 1.0; // no support (1 N/m keeps K regular)
                            }
                        }
                        solver.set_spring_stiffness(&k).unwrap();
                        let mut rhs = Mat::<f64>::zeros(load.len(), 1);
                        for (i, v) in load.iter().enumerate() {
                            rhs[(i, 0)] = *v;
                        }
                        let x = solver.solve_columns(rhs).unwrap();
                        u = (0..x.nrows()).map(|i| x[(i, 0)]).collect::<Vec<f64>>();
                        let new: Vec<bool> =
                            voids.iter().map(|(j, g)| u[seat_w[j + nb]] > *g).collect();
                        if new == contact {
                            break;
                        }
                        contact = new;
                    }
                    for m in 0..n {
                        out[q][l][m] = u[seat_w[m + nb]];
                    }
                }
            }
        }
        TruthEffect::ProgressivePad(k0, beta) => {
            // Massless seat: pad (secant law) in series with the linear ballast; a fixed
            // point on the secant seat stiffness.
            let mut solver = StaticSolver::new(&track, &mesh).unwrap();
            let dofs = solver.assembled().dofs.clone();
            let seat_w: Vec<usize> = dofs.seat_node.iter().map(|&s| dofs.node_w[s]).collect();
            let ns = track.seat_x.len();
            let kb_all: Vec<f64> = track.supports.iter().map(|s| s.ballast.stiffness).collect();
            let dref = 1e-3;
            // Total seat deflection for a seat force F.
            let total = |fz: f64, kb: f64| {
                let dp = if fz <= 0.0 {
                    fz / k0
                } else {
                    let a = beta / dref;
                    (-1.0 + (1.0 + 4.0 * a * fz / k0).sqrt()) / (2.0 * a)
                };
                dp + fz / kb
            };
            for (q, &f) in t.loads.iter().enumerate() {
                for l in 0..n {
                    let mut secant: Vec<f64> = kb_all
                        .iter()
                        .map(|kb| 1.0 / (1.0 / k0 + 1.0 / kb))
                        .collect();
                    let mut w = vec![0.0; ns];
                    for _ in 0..500 {
                        solver.set_spring_stiffness(&secant).unwrap();
                        let sol = solver
                            .solve(&[PointLoad {
                                x: track.seat_x[l + nb],
                                force: f,
                            }])
                            .unwrap();
                        let change = sol
                            .seat_deflection
                            .iter()
                            .zip(&w)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f64::max);
                        w = sol.seat_deflection.clone();
                        // Seat force from the deflection: invert total(F) = w by bisection.
                        for s in 0..ns {
                            if w[s] <= 0.0 {
                                secant[s] = 1.0 / (1.0 / k0 + 1.0 / kb_all[s]);
                                continue;
                            }
                            let (mut lo, mut hi) = (0.0, 2.0 * w[s] * k0.max(kb_all[s]));
                            for _ in 0..100 {
                                let mid = 0.5 * (lo + hi);
                                if total(mid, kb_all[s]) < w[s] {
                                    lo = mid
                                } else {
                                    hi = mid
                                }
                            }
                            secant[s] = 0.5 * (lo + hi) / w[s];
                        }
                        if change < 1e-14 {
                            break;
                        }
                    }
                    let _ = &seat_w;
                    for m in 0..n {
                        out[q][l][m] = w[m + nb];
                    }
                }
            }
        }
        TruthEffect::None
        | TruthEffect::Instrument { .. }
        | TruthEffect::StationOffsets(_)
        | TruthEffect::LoadShifts(_) => {
            let mut solver = StaticSolver::new(&track, &mesh).unwrap();
            let dir = if t.toward_lower { -1.0 } else { 1.0 };
            for (q, &f) in t.loads.iter().enumerate() {
                for l in 0..n {
                    // The point load anywhere on the truth's finer mesh (its own shape
                    // functions), the offset added to the reading.
                    let (shift, zero) = match &t.effect {
                        TruthEffect::LoadShifts(s) => (s[l], 0.0),
                        TruthEffect::StationOffsets(o) => (0.0, o[l]),
                        _ => (0.0, 0.0),
                    };
                    let sol = solver
                        .solve(&[PointLoad {
                            x: track.seat_x[l + nb] + shift,
                            force: f,
                        }])
                        .unwrap();
                    for m in 0..n {
                        let w = sol.seat_deflection[m + nb];
                        out[q][l][m] = match &t.effect {
                            TruthEffect::Instrument { weight, distance } => {
                                let xf = track.seat_x[m + nb] + dir * distance;
                                w - weight * solver.deflection_at(&sol.u, xf).unwrap_or(0.0)
                            }
                            _ => w + zero,
                        };
                    }
                }
            }
        }
    }
    out
}

/// The generated file as CSV text (FORMATS.md §1; `wheel_load_kn` when several loads).
pub fn csv_text(t: &Truth) -> String {
    let values = solve_truth(t);
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed);
    let several = t.loads.len() > 1;
    let mut s = String::from("# generated by the dvti-loop truth generator (test data)\n");
    s.push_str(&format!(
        "# noise sd {} mm + rounding to 0.01 mm\n",
        EXTRA_NOISE * 1e3
    ));
    s.push_str("loaded_seat,measured_seat,offset_m,deflection_mm");
    if several {
        s.push_str(",wheel_load_kn");
    }
    s.push('\n');
    for (q, &f) in t.loads.iter().enumerate() {
        for l in 0..t.n_seats {
            for k in 0..=t.max_offset {
                let m = if t.toward_lower {
                    l.checked_sub(k)
                } else {
                    Some(l + k)
                };
                let Some(m) = m.filter(|&m| m < t.n_seats) else {
                    continue;
                };
                let w = values[q][l][m] + EXTRA_NOISE * normal(&mut rng);
                let mm = (w * 1e5).round() / 100.0;
                let seat = |i: usize| t.first_seat + 2 * i as i64;
                s.push_str(&format!(
                    "{},{},{:.1},{:.2}",
                    seat(l),
                    seat(m),
                    0.6 * k as f64,
                    mm
                ));
                if several {
                    s.push_str(&format!(",{:.1}", f * 1e-3));
                }
                s.push('\n');
            }
        }
    }
    s
}

/// Tiny CSV parser of FORMATS.md §1 text (the real reader is in the root crate); the wheel
/// load comes from the fifth column or `default_load` (N).
pub fn parse(text: &str, default_load: f64) -> DeflectionData {
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines.next().unwrap().split(',').map(|h| h.trim()).collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (ls, ms, off, def) = (
        col("loaded_seat").unwrap(),
        col("measured_seat").unwrap(),
        col("offset_m").unwrap(),
        col("deflection_mm").unwrap(),
    );
    let wl = col("wheel_load_kn");
    let points = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').map(|x| x.trim()).collect();
            DeflectionPoint {
                loaded_seat: f[ls].parse().unwrap(),
                measured_seat: f[ms].parse().unwrap(),
                offset: f[off].parse().unwrap(),
                deflection: f[def].parse::<f64>().unwrap() * 1e-3,
                wheel_load: wl.map_or(default_load, |c| f[c].parse::<f64>().unwrap() * 1e3),
            }
        })
        .collect();
    DeflectionData::new(points, 0.6).unwrap()
}

/// A real file with its wheel load (N).
pub fn real(name: &str, load: f64) -> DeflectionData {
    let text = std::fs::read_to_string(format!("{DATA_DIR}/{name}")).unwrap();
    parse(&text, load)
}
