//! Declared statistical stand-ins for unpublished per-seat stiffness (Table 37's Z series):
//! `stand_in(sd, mean, seats, seed)`.
//!
//! The declaration fixes the mean and sd of the static maximum rail deflection under the wheel
//! load, seat by seat (what a Benkelman campaign measures). The stand-in draws the per-seat
//! ballast stiffness log-normally, k_j = K0·exp(σ·z_j), with z_j standard normal from a
//! ChaCha8 generator seeded with the declared seed (standardised to sample mean 0, sd 1), and
//! solves for the two scalars: K0 so that the FEM's mean maximum deflection equals the
//! declared mean, σ so that its sample sd equals the declared sd (within [`SD_TOLERANCE`],
//! well inside the required 2 %). Log-normal keeps every stiffness positive at any sd; the
//! deflection distribution then follows from the FEM (rail bending shares each load between
//! neighbouring seats, so σ comes out larger than the deflection CV).
//!
//! Boundary seats take K0. The seats are independent draws: the declaration says nothing
//! about spatial correlation, and none is assumed.

use super::convert;
use crate::exec::ExecError;
use crate::ir;
use crate::syntax::Span;
use dvti_fem::{PointLoad, SeatSupport, StaticSolver, Track};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Relative tolerance on the simulated sd of the maximum deflection.
pub const SD_TOLERANCE: f64 = 0.005;
/// Relative tolerance on the simulated mean of the maximum deflection.
pub const MEAN_TOLERANCE: f64 = 1e-5;
/// Largest log-sd σ tried (a factor e⁴ ≈ 55 between a 1-sd soft and a 1-sd stiff seat).
pub const MAX_LOG_SD: f64 = 4.0;
/// Most seats a stand-in may draw (each evaluation solves one load case per seat).
pub const MAX_SEATS: usize = 10_000;
/// Iteration limits of the two searches.
const MAX_MEAN_STEPS: usize = 40;
const MAX_SD_STEPS: usize = 40;

/// The stand-in as declared, with its wheel load resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Declared {
    /// Mean maximum rail deflection, m.
    pub mean: f64,
    /// Sample sd of the maximum rail deflection, m.
    pub sd: f64,
    /// Number of section seats.
    pub seats: usize,
    /// ChaCha8 seed.
    pub seed: u64,
    /// Wheel load of the deflections, N.
    pub wheel_load: f64,
}

/// One drawn seat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StandInSeat {
    /// Position along the section, m (first seat at 0).
    pub x: f64,
    /// Ballast spring, N/m.
    pub ballast_stiffness: f64,
    /// Whole seat (every layer in series), N/m.
    pub total_stiffness: f64,
    /// Simulated static maximum rail deflection with the wheel over this seat, m.
    pub max_deflection: f64,
}

/// A drawn stand-in and what it achieved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StandIn {
    /// The declaration.
    pub declared: Declared,
    /// σ of ln(ballast stiffness).
    pub log_sd: f64,
    /// K0: median ballast spring, N/m (also the boundary seats').
    pub median_ballast: f64,
    /// The section's seats.
    pub seats: Vec<StandInSeat>,
    /// Achieved mean maximum deflection, m.
    pub mean: f64,
    /// Achieved sample sd (n − 1), m.
    pub sd: f64,
    /// Smallest maximum deflection, m.
    pub min: f64,
    /// Largest maximum deflection, m.
    pub max: f64,
    /// FEM evaluations (one factorisation and one solve per seat each).
    pub evaluations: usize,
}

/// `n` standard normal draws (Box–Muller on ChaCha8 output), standardised to sample mean 0
/// and sample sd 1.
pub fn standard_normals(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // 53 random bits, shifted half a step off 0 so ln(u) is finite.
    let mut uniform = || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let mut z = Vec::with_capacity(n + 1);
    while z.len() < n {
        let (u1, u2) = (uniform(), uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let t = std::f64::consts::TAU * u2;
        z.push(r * t.cos());
        z.push(r * t.sin());
    }
    z.truncate(n);
    let (mean, sd) = mean_sd(&z);
    if sd > 0.0 {
        z.iter_mut().for_each(|v| *v = (*v - mean) / sd);
    }
    z
}

/// Mean and sample sd (n − 1).
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// The static model the searches evaluate: massless seats (one spring each).
struct Model<'a> {
    solver: StaticSolver,
    template: SeatSupport,
    core_x: Vec<f64>,
    n_boundary: usize,
    z: &'a [f64],
    wheel_load: f64,
    evaluations: usize,
}

impl Model<'_> {
    fn ballast(&self, k0: f64, sigma: f64) -> Vec<f64> {
        self.z.iter().map(|z| k0 * (sigma * z).exp()).collect()
    }

    /// Maximum deflection of every section seat with the wheel over it (m).
    fn deflections(&mut self, k0: f64, sigma: f64) -> Result<Vec<f64>, dvti_fem::FemError> {
        let core = self.ballast(k0, sigma);
        let nb = self.n_boundary;
        let mut totals = vec![convert::seat_total(&self.template, k0); core.len() + 2 * nb];
        for (t, k) in totals[nb..].iter_mut().zip(&core) {
            *t = convert::seat_total(&self.template, *k);
        }
        self.solver.set_spring_stiffness(&totals)?;
        self.evaluations += 1;
        let mut w = Vec::with_capacity(core.len());
        for (j, &x) in self.core_x.iter().enumerate() {
            let sol = self.solver.solve(&[PointLoad {
                x,
                force: self.wheel_load,
            }])?;
            w.push(sol.seat_deflection.get(nb + j).copied().unwrap_or(f64::NAN));
        }
        Ok(w)
    }

    /// K0 giving the declared mean at this σ (secant on ln K0), with the deflections.
    fn fit_mean(
        &mut self,
        k_start: f64,
        sigma: f64,
        mean: f64,
    ) -> Result<(f64, Vec<f64>), dvti_fem::FemError> {
        let mut u = k_start.ln();
        let mut w = self.deflections(u.exp(), sigma)?;
        let mut f = (mean_sd(&w).0 / mean).ln();
        let mut previous: Option<(f64, f64)> = None;
        for _ in 0..MAX_MEAN_STEPS {
            if f.abs() < MEAN_TOLERANCE {
                break;
            }
            // Zimmermann: y0 ∝ C^(−3/4), so ln K0 moves by about f/0.75 (secant afterwards).
            let slope = match previous {
                Some((u0, f0)) if (u - u0).abs() > 1e-14 && (f - f0).abs() > 1e-14 => {
                    ((f - f0) / (u - u0)).min(-1e-3)
                }
                _ => -0.75,
            };
            previous = Some((u, f));
            u -= (f / slope).clamp(-3.0, 3.0);
            w = self.deflections(u.exp(), sigma)?;
            f = (mean_sd(&w).0 / mean).ln();
        }
        Ok((u.exp(), w))
    }
}

/// Whole-seat stiffness C giving maximum deflection `y0` under `q` on uniform track
/// (Zimmermann inverted): C = (Q·a/(2·y0))^{4/3}·(4EI·a)^{−1/3}.
fn zimmermann_support(ei: f64, a: f64, q: f64, y0: f64) -> f64 {
    (q * a / (2.0 * y0)).powf(4.0 / 3.0) * (4.0 * ei * a).powf(-1.0 / 3.0)
}
/// Refuses a stand-in that cannot be drawn: a mean, sd or wheel load out of range, a seat
/// count outside 2…[`MAX_SEATS`], or one that differs from the track's.
fn check_declared(track: &ir::Track, d: &Declared, span: Span) -> Result<(), ExecError> {
    let bad = |message: String, help: &str| ExecError::at(span, "stand_in", message, help);
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(d.mean) && d.sd.is_finite() && d.sd >= 0.0 && positive(d.wheel_load)) {
        return Err(bad(
            format!(
                "stand-in needs a positive mean, sd ≥ 0 and a positive wheel load (mean {} m, \
                 sd {} m, wheel load {} N)",
                d.mean, d.sd, d.wheel_load
            ),
            "e.g. `stand_in(sd = 0.07 mm, mean = 1.05 mm, seats = 75, seed = 1)`",
        ));
    }
    if !(2..=MAX_SEATS).contains(&d.seats) {
        return Err(bad(
            format!(
                "a stand-in needs 2 to {MAX_SEATS} seats (at least 2 for an sd), got {}",
                d.seats
            ),
            "declare `seats = 75` (Table 37: sd over 60–75 seats)",
        ));
    }
    if let Some(n) = track.seats.filter(|n| *n != d.seats) {
        return Err(bad(
            format!(
                "track `{}` declares {n} seats but its stand-in draws {}",
                track.name, d.seats
            ),
            "make the two seat counts equal (or leave `seats` out of the track)",
        ));
    }
    Ok(())
}

/// The ballast log-sd σ whose seats deflect with the declared sd, the median ballast K0
/// that keeps the declared mean, and the seats' deflections: a secant on
/// ln sd(σ) − ln sd_target over ln σ, bracketed, capped at [`MAX_LOG_SD`].
fn search_sigma(
    model: &mut Model<'_>,
    k_start: f64,
    d: &Declared,
    span: Span,
) -> Result<(f64, f64, Vec<f64>), ExecError> {
    let bad = |message: String, help: &str| ExecError::at(span, "stand_in", message, help);
    let fem_err = |e: dvti_fem::FemError| ExecError::solver(span, "stand-in stiffness", e);
    let cv = d.sd / d.mean;
    let (mut k0, mut w) = model.fit_mean(k_start, 0.0, d.mean).map_err(fem_err)?;
    let mut sigma = 0.0;
    if d.sd > 0.0 {
        let g = |w: &[f64]| (mean_sd(w).1 / d.sd).ln();
        let mut s = (cv / 0.5).min(MAX_LOG_SD).ln();
        (k0, w) = model.fit_mean(k0, s.exp(), d.mean).map_err(fem_err)?;
        let mut gs = g(&w);
        // Largest ln σ known to fall short, smallest known to overshoot.
        let (mut lo, mut hi): (Option<f64>, Option<f64>) = (None, None);
        let mut previous: Option<(f64, f64)> = None;
        for _ in 0..MAX_SD_STEPS {
            if gs.abs() < SD_TOLERANCE.ln_1p() {
                break;
            }
            if gs < 0.0 {
                lo = Some(s);
            } else {
                hi = Some(s);
            }
            if gs < 0.0 && s >= MAX_LOG_SD.ln() - 1e-12 {
                return Err(bad(
                    format!(
                        "the FEM cannot reach the declared sd {:.3} mm at mean {:.3} mm: the \
                         largest sd reached is {:.3} mm (ballast log-sd σ = {MAX_LOG_SD})",
                        d.sd * 1e3,
                        d.mean * 1e3,
                        mean_sd(&w).1 * 1e3
                    ),
                    "rail bending shares every load among neighbouring seats, which limits \
                     the spread of independent seats; declare a smaller sd",
                ));
            }
            let slope = match previous {
                Some((s0, g0)) if (s - s0).abs() > 1e-12 && (gs - g0).abs() > 1e-12 => {
                    (gs - g0) / (s - s0)
                }
                _ => 1.0,
            };
            previous = Some((s, gs));
            let mut next = s - gs / slope.max(1e-3);
            // Stay inside the bracket once there is one (bisect otherwise).
            if let (Some(l), Some(h)) = (lo, hi) {
                if !(next > l.min(h) && next < l.max(h)) {
                    next = 0.5 * (l + h);
                }
            }
            s = next.clamp(-20.0, MAX_LOG_SD.ln());
            (k0, w) = model.fit_mean(k0, s.exp(), d.mean).map_err(fem_err)?;
            gs = g(&w);
        }
        sigma = s.exp();
        let achieved = mean_sd(&w).1;
        if ((achieved / d.sd) - 1.0).abs() > SD_TOLERANCE {
            return Err(bad(
                format!(
                    "the stand-in search stopped at sd {:.4} mm, declared {:.4} mm",
                    achieved * 1e3,
                    d.sd * 1e3
                ),
                "try another seed or a smaller sd",
            ));
        }
    }
    Ok((k0, sigma, w))
}

/// Draws the stand-in for `track` and returns the FEM track (declared layers, drawn ballast
/// springs) with the drawn seats.
pub fn draw(track: &ir::Track, d: &Declared, span: Span) -> Result<(Track, StandIn), ExecError> {
    check_declared(track, d, span)?;
    let bad = |message: String, help: &str| ExecError::at(span, "stand_in", message, help);
    let template = convert::seat_template(track);
    let core_x = convert::core_positions(track, d.seats)?;
    let x = convert::with_boundary(&core_x, track.boundary_seats);
    let mut twin = template;
    twin.sleeper_mass = 0.0;
    twin.ballast_mass = 0.0;
    let fem = convert::fem_track(track, x.clone(), vec![twin; x.len()])?;
    let fem_err = |e: dvti_fem::FemError| ExecError::solver(span, "stand-in stiffness", e);
    let solver = StaticSolver::new(&fem, &convert::fem_mesh(&track.mesh)).map_err(fem_err)?;
    if solver.assembled().springs.len() != x.len() {
        return Err(bad(
            "the static stand-in model must have one spring per seat".into(),
            "this is an internal error; please report it",
        ));
    }
    let z = standard_normals(d.seed, d.seats);
    let mut model = Model {
        solver,
        template,
        core_x: core_x.clone(),
        n_boundary: track.boundary_seats,
        z: &z,
        wheel_load: d.wheel_load,
        evaluations: 0,
    };

    // Start K0 from Zimmermann's inverse of the mean (pad and fixed layers subtracted).
    let a = (core_x.last().copied().unwrap_or(0.0) - core_x[0]) / (d.seats - 1) as f64;
    let c = zimmermann_support(fem.rail.bending_stiffness(), a, d.wheel_load, d.mean);
    let fixed_compliance = 1.0 / convert::seat_total(&template, f64::INFINITY);
    let k_start = match 1.0 / c - fixed_compliance {
        rest if rest > 0.0 => 1.0 / rest,
        _ => {
            return Err(bad(
                format!(
                    "mean deflection {:.3} mm is out of reach: the pad and the fixed layers \
                     alone deflect more under {:.1} kN",
                    d.mean * 1e3,
                    d.wheel_load / 1e3
                ),
                "declare a larger mean deflection or stiffer pad/layers",
            ))
        }
    };

    let (k0, sigma, w) = search_sigma(&mut model, k_start, d, span)?;
    let ballast = model.ballast(k0, sigma);
    let (mean, sd) = mean_sd(&w);
    let seats: Vec<StandInSeat> = core_x
        .iter()
        .zip(&ballast)
        .zip(&w)
        .map(|((&x, &k), &y)| StandInSeat {
            x,
            ballast_stiffness: k,
            total_stiffness: convert::seat_total(&template, k),
            max_deflection: y,
        })
        .collect();
    let mut check = vec![k0, sigma, mean, sd];
    check.extend(&w);
    crate::exec::check_finite(&check, "stiffness", "the stand-in", span)?;
    // The track for later stages: the declared seat (masses, dampers) with the drawn ballast.
    let seat = |k: f64| {
        let mut s = template;
        s.ballast.stiffness = k;
        s
    };
    let nb = track.boundary_seats;
    let mut supports = vec![seat(k0); nb];
    supports.extend(ballast.iter().map(|&k| seat(k)));
    supports.extend(std::iter::repeat_n(seat(k0), nb));
    let out = convert::fem_track(track, x, supports)?;
    let stand_in = StandIn {
        declared: d.clone(),
        log_sd: sigma,
        median_ballast: k0,
        min: w.iter().copied().fold(f64::INFINITY, f64::min),
        max: w.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        seats,
        mean,
        sd,
        evaluations: model.evaluations,
    };
    Ok((out, stand_in))
}
