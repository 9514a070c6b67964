//! Is the residual structured? Each test gives a statistic, a p-value and a verdict at a
//! declared family-wise significance, Holm-corrected over the tests run. The tests are
//! chosen so that fitting noise does not make them fire: whiteness tests look for positive
//! dependence (a missing smooth effect), the Ljung–Box statistic subtracts the lag products
//! the fit itself induces (from the hat matrix), and the χ² test uses n − p_eff degrees of
//! freedom.
//!
//! - `noise_level`: χ² of Σr²/σ² against n − p_eff: is the RMS explained by the noise?
//! - `runs_along_lines`, `runs_along_seats`: Wald–Wolfowitz runs of residual signs, pooled
//!   over sequences; one-sided (too few runs).
//! - `ljung_box_along_lines`, `ljung_box_along_seats`: pooled Ljung–Box portmanteau of the
//!   first lags, fit-induced lag products removed.
//! - `load_dependence` (≥ 2 load levels): the residual per unit load at the same seat and
//!   offset must agree between load levels if the model's load dependence is right (a linear
//!   misfit scales with the load and cancels): weighted χ² of the differences.
//! - `offset_pattern`: t-test of the mean residual per offset over seats, Bonferroni over the
//!   offsets.
//! - `seat_localisation`: robust z-score of ln(mean square) of each seat's lines against the
//!   other seats (median / MAD), Bonferroni over seats.

use crate::fit::Leverage;
use crate::residual::Residuals;
use crate::stats::{chi2_sf, holm, mad_sd, median, normal_sf, runs_moments, t_two_sided};
use serde::{Deserialize, Serialize};

/// Settings of the structure tests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureParams {
    /// Family-wise significance α over all tests run (Holm).
    pub significance: f64,
    /// Lags of the Ljung–Box test along the seats.
    pub seat_lags: usize,
    /// Lags of the Ljung–Box test along the deflection lines.
    pub line_lags: usize,
    /// Fewest seats for the localisation test.
    pub min_seats: usize,
}

impl Default for StructureParams {
    fn default() -> Self {
        StructureParams {
            significance: 0.01,
            seat_lags: 4,
            line_lags: 2,
            min_seats: 8,
        }
    }
}

/// One test's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestOutcome {
    /// Test name (stable identifier).
    pub name: String,
    /// What it asks.
    pub question: String,
    /// Test statistic.
    pub statistic: f64,
    /// Degrees of freedom or count behind the statistic (when meaningful).
    pub dof: Option<f64>,
    /// Raw p-value.
    pub p_value: f64,
    /// Holm-adjusted p-value.
    pub adjusted_p: f64,
    /// Whether the residual is structured by this test at the family-wise significance.
    pub structured: bool,
    /// A sentence with the numbers.
    pub verdict: String,
    /// Seats (or offsets, frequencies) the test points at, most significant first.
    pub locations: Vec<f64>,
}

/// All structure tests on one residual.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct StructureReport {
    /// The tests, in a fixed order.
    pub tests: Vec<TestOutcome>,
    /// Family-wise significance.
    pub significance: f64,
    /// Correction used.
    pub correction: String,
    /// Whether any test flagged structure.
    pub any_structured: bool,
    /// RMS of the residual (m for deflection lines, N for wheel loads).
    pub rms: f64,
    /// Noise sd: the declared one for deflection lines (m); for wheel-load series the
    /// robust (MAD) sd of the residual (N).
    pub noise_sd: f64,
}

/// A raw test result before the correction.
pub(crate) struct Raw {
    pub name: &'static str,
    pub question: &'static str,
    pub statistic: f64,
    pub dof: Option<f64>,
    pub p: f64,
    pub text: String,
    pub locations: Vec<f64>,
}

/// Runs the static structure tests on residuals of a fit with `effective_params` and, if
/// available, its leverage.
pub fn test_structure(
    res: &Residuals,
    effective_params: f64,
    leverage: Option<&Leverage>,
    params: &StructureParams,
) -> StructureReport {
    let sigma = res.noise_sd;
    let r: Vec<f64> = res.points.iter().map(|p| p.residual).collect();
    let mut raws = vec![noise_level(&r, sigma, effective_params)];
    raws.push(runs(res, &r, true));
    raws.push(runs(res, &r, false));
    raws.push(ljung_box(res, &r, leverage, true, params.line_lags));
    raws.push(ljung_box(res, &r, leverage, false, params.seat_lags));
    if res.levels.len() >= 2 {
        raws.push(load_dependence(res, sigma));
    }
    raws.push(offset_pattern(res));
    if res.seats.len() >= params.min_seats {
        raws.push(seat_localisation(res));
    }
    finish(raws, params.significance, res.rms(), sigma)
}

/// Holm correction and verdicts.
pub(crate) fn finish(raws: Vec<Raw>, alpha: f64, rms: f64, sigma: f64) -> StructureReport {
    let p: Vec<f64> = raws
        .iter()
        .map(|r| if r.p.is_finite() { r.p } else { 1.0 })
        .collect();
    let adj = holm(&p);
    let tests: Vec<TestOutcome> = raws
        .into_iter()
        .zip(adj)
        .map(|(r, a)| {
            let structured = a < alpha;
            TestOutcome {
                name: r.name.to_string(),
                question: r.question.to_string(),
                statistic: r.statistic,
                dof: r.dof,
                p_value: r.p,
                adjusted_p: a,
                structured,
                verdict: format!(
                    "{}: {} (p = {:.2e}, Holm {:.2e})",
                    if structured {
                        "STRUCTURED"
                    } else {
                        "consistent with noise"
                    },
                    r.text,
                    r.p,
                    a
                ),
                locations: r.locations,
            }
        })
        .collect();
    StructureReport {
        any_structured: tests.iter().any(|t| t.structured),
        tests,
        significance: alpha,
        correction: "Holm step-down over the tests run".into(),
        rms,
        noise_sd: sigma,
    }
}

fn noise_level(r: &[f64], sigma: f64, p_eff: f64) -> Raw {
    let n = r.len() as f64;
    let ss: f64 = r.iter().map(|x| x * x).sum();
    let t = ss / (sigma * sigma);
    let dof = (n - p_eff).max(1.0);
    Raw {
        name: "noise_level",
        question: "is the RMS explained by the measurement noise?",
        statistic: t,
        dof: Some(dof),
        p: chi2_sf(t, dof),
        text: format!(
            "RMS {:.4} mm vs noise {:.4} mm (χ² {t:.0} on {dof:.0} dof)",
            (ss / n.max(1.0)).sqrt() * 1e3,
            sigma * 1e3
        ),
        locations: Vec::new(),
    }
}

fn runs(res: &Residuals, r: &[f64], along_lines: bool) -> Raw {
    let (mut total, mut mean, mut var) = (0.0, 0.0, 0.0);
    for seq in res.sequences(along_lines) {
        let signs: Vec<bool> = seq
            .iter()
            .filter(|&&i| r[i] != 0.0)
            .map(|&i| r[i] > 0.0)
            .collect();
        if signs.len() < 2 {
            continue;
        }
        let np = signs.iter().filter(|s| **s).count();
        let (e, v) = runs_moments(np, signs.len() - np);
        if v <= 0.0 {
            continue;
        }
        let count = 1 + signs.windows(2).filter(|w| w[0] != w[1]).count();
        total += count as f64;
        mean += e;
        var += v;
    }
    let z = if var > 0.0 {
        (total - mean) / var.sqrt()
    } else {
        0.0
    };
    let (name, question) = if along_lines {
        (
            "runs_along_lines",
            "do residual signs cluster along the deflection lines?",
        )
    } else {
        (
            "runs_along_seats",
            "do residual signs cluster from seat to seat?",
        )
    };
    Raw {
        name,
        question,
        statistic: z,
        dof: Some(mean),
        p: if var > 0.0 { 1.0 - normal_sf(z) } else { 1.0 },
        text: format!("{total:.0} runs, {mean:.1} expected (z = {z:.2})"),
        locations: Vec::new(),
    }
}

fn ljung_box(
    res: &Residuals,
    r: &[f64],
    leverage: Option<&Leverage>,
    along_lines: bool,
    lags: usize,
) -> Raw {
    let seqs = res.sequences(along_lines);
    let n: usize = seqs.iter().map(|s| s.len()).sum();
    let ss: f64 = seqs.iter().flatten().map(|&i| r[i] * r[i]).sum();
    let mut q = 0.0;
    let mut used = 0usize;
    let mut rho1 = 0.0;
    for h in 1..=lags {
        let (mut s, mut e0, mut count) = (0.0, 0.0, 0usize);
        for seq in &seqs {
            for w in 0..seq.len().saturating_sub(h) {
                let (a, b) = (seq[w], seq[w + h]);
                s += r[a] * r[b];
                // The fit makes residuals r = (I − H)ε: E[r_a·r_b] = σ²·(H² − 2H)_ab (a ≠ b).
                if let Some(lev) = leverage {
                    e0 += lev.get_squared(a, b) - 2.0 * lev.get(a, b);
                }
                count += 1;
            }
        }
        if count < 10 || ss <= 0.0 {
            continue;
        }
        let sigma2 = ss / n as f64;
        let rho = (s - sigma2 * e0) / ss;
        if h == 1 {
            rho1 = rho;
        }
        q += rho * rho * (n * n) as f64 / count as f64;
        used += 1;
    }
    let (name, question) = if along_lines {
        (
            "ljung_box_along_lines",
            "are residuals autocorrelated along the deflection lines?",
        )
    } else {
        (
            "ljung_box_along_seats",
            "are residuals autocorrelated from seat to seat?",
        )
    };
    Raw {
        name,
        question,
        statistic: q,
        dof: Some(used as f64),
        p: if used > 0 {
            chi2_sf(q, used as f64)
        } else {
            1.0
        },
        text: format!(
            "Q = {q:.1} on {used} lags, lag-1 autocorrelation {rho1:.3}{}",
            if leverage.is_some() {
                " (fit-induced part removed)"
            } else {
                ""
            }
        ),
        locations: Vec::new(),
    }
}

fn load_dependence(res: &Residuals, sigma: f64) -> Raw {
    // Residual per unit load at each (loaded seat, offset), one value per level.
    let mut groups: std::collections::BTreeMap<(i64, usize), Vec<(f64, f64)>> = Default::default();
    for p in &res.points {
        groups
            .entry((p.loaded_seat, p.offset_index))
            .or_default()
            .push((p.residual / p.wheel_load, p.wheel_load));
    }
    let (mut stat, mut dof) = (0.0, 0usize);
    let mut by_seat: std::collections::BTreeMap<i64, f64> = Default::default();
    for ((seat, _), g) in &groups {
        if g.len() < 2 {
            continue;
        }
        // Weights 1/var(q) = F²/σ².
        let w: Vec<f64> = g.iter().map(|(_, f)| f * f / (sigma * sigma)).collect();
        let wsum: f64 = w.iter().sum();
        let mean = g.iter().zip(&w).map(|((q, _), w)| q * w).sum::<f64>() / wsum;
        let s: f64 = g
            .iter()
            .zip(&w)
            .map(|((q, _), w)| w * (q - mean) * (q - mean))
            .sum();
        stat += s;
        dof += g.len() - 1;
        *by_seat.entry(*seat).or_default() += s;
    }
    let mut seats: Vec<(i64, f64)> = by_seat.into_iter().collect();
    seats.sort_by(|a, b| b.1.total_cmp(&a.1));
    Raw {
        name: "load_dependence",
        question: "does the residual per unit load change with the load level?",
        statistic: stat,
        dof: Some(dof as f64),
        p: if dof > 0 {
            chi2_sf(stat, dof as f64)
        } else {
            1.0
        },
        text: format!(
            "χ² {stat:.0} on {dof} dof over {} load levels",
            res.levels.len()
        ),
        locations: seats.iter().take(5).map(|(s, _)| *s as f64).collect(),
    }
}

fn offset_pattern(res: &Residuals) -> Raw {
    let mut by_offset: Vec<Vec<f64>> = vec![Vec::new(); res.max_offset + 1];
    for p in &res.points {
        if let Some(v) = by_offset.get_mut(p.offset_index) {
            v.push(p.residual);
        }
    }
    let mut best = (1.0f64, 0.0f64, 0usize, 0.0f64);
    let mut tested = 0usize;
    for (k, v) in by_offset.iter().enumerate() {
        if v.len() < 3 {
            continue;
        }
        tested += 1;
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        if sd <= 0.0 {
            continue;
        }
        let t = mean / (sd / n.sqrt());
        let p = t_two_sided(t, n - 1.0);
        if p < best.0 {
            best = (p, t, k, mean);
        }
    }
    let p = (best.0 * tested.max(1) as f64).min(1.0);
    Raw {
        name: "offset_pattern",
        question: "is there a systematic residual at some offset, averaged over seats?",
        statistic: best.1,
        dof: Some(tested as f64),
        p,
        text: format!(
            "largest |t| = {:.2} at offset {:.1} m (mean {:+.4} mm), Bonferroni over {tested} offsets",
            best.1.abs(),
            best.2 as f64 * res.spacing,
            best.3 * 1e3
        ),
        locations: vec![best.2 as f64 * res.spacing],
    }
}

fn seat_localisation(res: &Residuals) -> Raw {
    let seats = res.per_seat();
    let logs: Vec<f64> = seats
        .iter()
        .map(|s| (s.rms * s.rms).max(1e-30).ln())
        .collect();
    let (m, sd) = (median(&logs), mad_sd(&logs));
    let mut z: Vec<(i64, f64)> = seats
        .iter()
        .zip(&logs)
        .map(|(s, l)| (s.seat, if sd > 0.0 { (l - m) / sd } else { 0.0 }))
        .collect();
    z.sort_by(|a, b| b.1.total_cmp(&a.1));
    let (seat, zmax) = z.first().copied().unwrap_or((0, 0.0));
    let p = (seats.len() as f64 * normal_sf(zmax)).min(1.0);
    Raw {
        name: "seat_localisation",
        question: "do single seats stand out from the rest?",
        statistic: zmax,
        dof: Some(seats.len() as f64),
        p,
        text: format!(
            "largest robust z = {zmax:.2} at seat {seat} (RMS {:.4} mm vs median {:.4} mm)",
            seats
                .iter()
                .find(|s| s.seat == seat)
                .map_or(0.0, |s| s.rms * 1e3),
            (m / 2.0).exp() * 1e3
        ),
        locations: z
            .iter()
            .filter(|(_, v)| *v > 3.0)
            .take(10)
            .map(|(s, _)| *s as f64)
            .collect(),
    }
}
