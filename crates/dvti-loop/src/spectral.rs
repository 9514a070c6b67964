//! Structure tests for a residual time series (model − measured wheel load): periodogram
//! peaks at the frequencies physical effects produce, tested against the local background,
//! Fisher's g over all frequencies, a local-transient test and a level-change test. Same
//! output and Holm correction as the static tests ([`crate::structure`]).
//!
//! - `fisher_g`: largest periodogram ordinate over their sum; P ≈ m·(1 − g)^(m−1).
//! - `sleeper_passing` (V/a), `wheel_revolution` (V/(π·D)), `vehicle_mode_i`: at each of the
//!   first harmonics the two bins around h·f, each divided by the local background (median
//!   of the neighbouring bins / ln 2, i.e. the mean of an exponential); under white-ish noise
//!   the sum is Gamma(2H, 1).
//! - `local_transient`: the largest windowed mean square against a robust (MAD) noise level,
//!   χ² per window, Bonferroni over windows.
//! - `level_change`: CUSUM of block means (blocks absorb the short-range correlation),
//!   Kolmogorov tail.

use crate::effects::dynamic::DynamicSetup;
use crate::error::{LoopError, LoopResult};
use crate::stats::{chi2_sf, gamma_q, mad_sd, median};
use crate::structure::{finish, Raw, StructureParams, StructureReport};
use dvti_signal::{periodogram, Detrend};

/// Background half-window (bins) of the targeted peak tests.
const BACKGROUND_BINS: usize = 25;

/// Runs the time-series structure tests on `residual` sampled at `sample_rate`.
pub fn spectral_structure(
    residual: &[f64],
    sample_rate: f64,
    setup: &DynamicSetup,
    harmonics: usize,
    params: &StructureParams,
) -> LoopResult<StructureReport> {
    let spec =
        periodogram(residual, sample_rate, Detrend::Mean).map_err(|e| LoopError::Series {
            name: "residual".into(),
            what: e.to_string(),
        })?;
    let p = &spec.density;
    let df = spec.resolution;
    let mut raws = vec![fisher_g(p, df)];
    let targets: Vec<(&'static str, &'static str, f64, usize)> = vec![
        (
            "sleeper_passing",
            "is there a peak at the sleeper-passing frequency V/a?",
            setup.sleeper_passing_hz(),
            3,
        ),
        (
            "wheel_revolution",
            "is there a peak at the wheel-revolution frequency V/(π·D) and its harmonics?",
            setup.revolution_hz(),
            harmonics.max(1),
        ),
    ];
    for (name, question, f, h) in targets {
        raws.push(peak_test(name, question, p, df, f, h));
    }
    for &f in &setup.vehicle_modes_hz {
        raws.push(peak_test(
            "vehicle_mode",
            "is there a peak at a declared vehicle mode?",
            p,
            df,
            f,
            1,
        ));
    }
    raws.push(local_transient(residual, sample_rate));
    raws.push(level_change(residual));
    let rms = (residual.iter().map(|v| v * v).sum::<f64>() / residual.len().max(1) as f64).sqrt();
    Ok(finish(raws, params.significance, rms, mad_sd(residual)))
}

fn fisher_g(p: &[f64], df: f64) -> Raw {
    // Interior ordinates only (no DC, no Nyquist).
    let inner: Vec<f64> = p
        .iter()
        .skip(1)
        .take(p.len().saturating_sub(2))
        .copied()
        .collect();
    let m = inner.len() as f64;
    let sum: f64 = inner.iter().sum();
    let (k, max) = inner
        .iter()
        .enumerate()
        .fold((0, 0.0f64), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
    let g = if sum > 0.0 { max / sum } else { 0.0 };
    let pval = if m > 1.0 {
        (m * (1.0 - g).max(0.0).powf(m - 1.0)).min(1.0)
    } else {
        1.0
    };
    Raw {
        name: "fisher_g",
        question: "is there any periodic component at all?",
        statistic: g,
        dof: Some(m),
        p: pval,
        text: format!(
            "g = {g:.4} at {:.2} Hz over {m:.0} ordinates",
            (k + 1) as f64 * df
        ),
        locations: vec![(k + 1) as f64 * df],
    }
}

fn peak_test(
    name: &'static str,
    question: &'static str,
    p: &[f64],
    df: f64,
    f0: f64,
    harmonics: usize,
) -> Raw {
    let nb = p.len();
    let mut sum = 0.0;
    let mut terms = 0usize;
    let mut best = (0.0f64, 0.0f64);
    let near_harmonic = |j: usize| {
        let f = j as f64 * df;
        let h = (f / f0).round();
        h >= 1.0 && (f - h * f0).abs() <= 2.5 * df
    };
    for h in 1..=harmonics {
        let f = h as f64 * f0;
        let k = (f / df).floor() as usize;
        if k < 1 || k + 1 >= nb.saturating_sub(1) {
            break;
        }
        let lo = k.saturating_sub(BACKGROUND_BINS).max(1);
        let hi = (k + 1 + BACKGROUND_BINS).min(nb - 2);
        let bg: Vec<f64> = (lo..=hi)
            .filter(|&j| !near_harmonic(j))
            .map(|j| p[j])
            .collect();
        if bg.len() < 5 {
            continue;
        }
        let level = median(&bg) / std::f64::consts::LN_2;
        if level.is_nan() || level <= 0.0 {
            continue;
        }
        for j in [k, k + 1] {
            let r = p[j] / level;
            sum += r;
            terms += 1;
            if r > best.0 {
                best = (r, j as f64 * df);
            }
        }
    }
    let pval = if terms > 0 {
        gamma_q(terms as f64, sum)
    } else {
        1.0
    };
    Raw {
        name,
        question,
        statistic: sum,
        dof: Some(terms as f64),
        p: pval,
        text: format!(
            "{:.2} Hz × {} harmonics: power {sum:.1} × background over {terms} bins (strongest {:.1}× at {:.2} Hz)",
            f0,
            terms / 2,
            best.0,
            best.1
        ),
        locations: vec![f0],
    }
}

fn local_transient(r: &[f64], fs: f64) -> Raw {
    let w = ((0.02 * fs).round() as usize).clamp(8, r.len().max(8));
    let sd = mad_sd(r);
    let mut best = (0.0f64, 0usize);
    let mut windows = 0usize;
    let mut start = 0usize;
    while start + w <= r.len() {
        let t: f64 = r[start..start + w].iter().map(|v| v * v).sum::<f64>() / (sd * sd).max(1e-300);
        if t > best.0 {
            best = (t, start);
        }
        windows += 1;
        start += w / 2;
    }
    let p = if windows > 0 && sd > 0.0 {
        (windows as f64 * chi2_sf(best.0, w as f64)).min(1.0)
    } else {
        1.0
    };
    Raw {
        name: "local_transient",
        question: "is there a local burst (joint, local irregularity, impact)?",
        statistic: best.0,
        dof: Some(w as f64),
        p,
        text: format!(
            "largest window χ² {:.0} on {w} samples at t = {:.3} s (robust sd {:.3} kN)",
            best.0,
            best.1 as f64 / fs,
            sd * 1e-3
        ),
        locations: vec![best.1 as f64 / fs],
    }
}

fn level_change(r: &[f64]) -> Raw {
    let blocks = 40usize.min(r.len() / 4).max(2);
    let size = r.len() / blocks;
    let means: Vec<f64> = (0..blocks)
        .map(|b| r[b * size..(b + 1) * size].iter().sum::<f64>() / size.max(1) as f64)
        .collect();
    let m = means.iter().sum::<f64>() / blocks as f64;
    let sd = (means.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (blocks - 1) as f64).sqrt();
    let mut s = 0.0;
    let mut best = (0.0f64, 0usize);
    for (b, v) in means.iter().enumerate() {
        s += v - m;
        if s.abs() > best.0 {
            best = (s.abs(), b);
        }
    }
    let x = if sd > 0.0 {
        best.0 / (sd * (blocks as f64).sqrt())
    } else {
        0.0
    };
    // Kolmogorov tail P(K ≥ x) = 2·Σ (−1)^(j−1)·e^(−2j²x²).
    let p = if x > 0.0 {
        (2.0 * (1..=100)
            .map(|j: i32| (-1f64).powi(j - 1) * (-2.0 * (j * j) as f64 * x * x).exp())
            .sum::<f64>())
        .clamp(0.0, 1.0)
    } else {
        1.0
    };
    Raw {
        name: "level_change",
        question: "does the mean wheel load step along the run (stiffness transition)?",
        statistic: x,
        dof: Some(blocks as f64),
        p,
        text: format!(
            "CUSUM of {blocks} block means: {x:.2} (largest after block {})",
            best.1
        ),
        locations: vec![best.1 as f64 * size as f64],
    }
}
