//! Wheel flat: the standard flat irregularity of depth d and length L = √(8·R·d), a cosine
//! dip of the wheel profile once per revolution (V/(π·D)). Detected by the periodogram at
//! the revolution frequency and its harmonics; fitted by a golden-section depth search at
//! positions on the wheel around the synchronous-average peak, refined by golden section;
//! interval by profile likelihood; scored by held-out error over time blocks and BIC.

use super::{DynamicCx, DynamicEffect, DynamicState};
use crate::dynamic_loop::FlatEstimate;
use crate::effects::settings::{
    DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec,
};
use crate::effects::Settings;
use crate::error::{check_positive, param, LoopResult};
use crate::report::{EvidenceRow, ParamEstimate, RowStatus};
use crate::stats::{profile_bound, profile_limit};
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "periodic_flat";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "max_depth",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(3e-3),
        example: "3 mm",
        doc: "largest depth searched",
    },
    SettingSpec {
        name: "harmonics",
        kind: K::Count { min: 1 },
        default: D::Count(8),
        example: "8",
        doc: "harmonics of V/(π·D) in the detection test",
    },
    SettingSpec {
        name: "depth_steps",
        kind: K::Count { min: 1 },
        default: D::Count(30),
        example: "30",
        doc: "golden-section steps of the depth search",
    },
    SettingSpec {
        name: "position_grid",
        kind: K::Count { min: 1 },
        default: D::Count(17),
        example: "17",
        doc: "positions of the flat on the wheel tried around the synchronous peak",
    },
];

/// A wheel flat: depth, wheel radius and where on the rolling distance the flat begins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelFlat {
    /// Depth d (m).
    pub depth: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Rolling distance at which the first flat passage begins (m), in [0, 2πR).
    pub start: f64,
}

impl WheelFlat {
    /// Flat length L = √(8·R·d) (chord of depth d, d ≪ R).
    pub fn length(&self) -> f64 {
        (8.0 * self.wheel_radius * self.depth.max(0.0)).sqrt()
    }

    /// Dip of the wheel centre at rolling distance s (m).
    pub fn dip(&self, s: f64) -> f64 {
        let l = self.length();
        if l <= 0.0 {
            return 0.0;
        }
        let u = (s - self.start).rem_euclid(2.0 * std::f64::consts::PI * self.wheel_radius);
        if u < l {
            0.5 * self.depth * (1.0 - (2.0 * std::f64::consts::PI * u / l).cos())
        } else {
            0.0
        }
    }

    /// The excitation series at `speed` (m/s): sample i at rolling distance speed·i/fs.
    pub fn excitation(&self, speed: f64, sample_rate: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| self.dip(speed * i as f64 / sample_rate))
            .collect()
    }
}

/// Settings of the wheel-flat candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelFlatSettings {
    /// Largest depth searched (m).
    pub max_depth: f64,
    /// Harmonics of the revolution frequency in the detection test.
    pub harmonics: usize,
    /// Golden-section steps of the depth search.
    pub depth_steps: usize,
    /// Grid points of the flat position around the synchronous-average peak.
    pub position_grid: usize,
}

impl Default for WheelFlatSettings {
    fn default() -> Self {
        WheelFlatSettings {
            max_depth: 3e-3,
            harmonics: 8,
            depth_steps: 30,
            position_grid: 17,
        }
    }
}

impl WheelFlatSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<WheelFlatSettings> {
        Ok(WheelFlatSettings {
            max_depth: s.number("max_depth")?,
            harmonics: s.count("harmonics")?,
            depth_steps: s.count("depth_steps")?,
            position_grid: s.count("position_grid")?,
        })
    }
}

/// The prediction with `flat` under the wheel.
fn predict(cx: &mut DynamicCx<'_>, flat: &WheelFlat) -> LoopResult<Vec<f64>> {
    let n = cx.measured.values.len();
    let x = flat.excitation(cx.setup.speed, cx.measured.sample_rate, n);
    cx.predict(&x)
}

fn sse(cx: &mut DynamicCx<'_>, flat: &WheelFlat, mask: Option<&[bool]>) -> LoopResult<f64> {
    let y = predict(cx, flat)?;
    Ok(y.iter()
        .zip(&cx.measured.values)
        .enumerate()
        .filter(|(i, _)| mask.is_none_or(|m| m[*i]))
        .map(|(_, (a, b))| (a - b) * (a - b))
        .sum())
}

/// Golden-section search of the depth in [0, max] at a fixed position.
fn best_depth(
    cx: &mut DynamicCx<'_>,
    start: f64,
    s: &WheelFlatSettings,
    mask: Option<&[bool]>,
) -> LoopResult<(f64, f64)> {
    let r = 0.5 * cx.setup.wheel_diameter;
    let flat = |d: f64| WheelFlat {
        depth: d,
        wheel_radius: r,
        start,
    };
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (0.0, s.max_depth);
    let mut c = b - phi * (b - a);
    let mut d = a + phi * (b - a);
    let (mut fc, mut fd) = (sse(cx, &flat(c), mask)?, sse(cx, &flat(d), mask)?);
    for _ in 0..s.depth_steps {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = sse(cx, &flat(c), mask)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = sse(cx, &flat(d), mask)?;
        }
    }
    let best = if fc < fd { (c, fc) } else { (d, fd) };
    // The null (no flat) competes too.
    let f0 = sse(cx, &flat(0.0), mask)?;
    Ok(if f0 <= best.1 { (0.0, f0) } else { best })
}

impl DynamicEffect for WheelFlatSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("wheel_flat.max_depth", self.max_depth)?;
        if self.harmonics == 0 || self.depth_steps < 5 || self.position_grid == 0 {
            return Err(param(
                "wheel_flat",
                "needs >= 1 harmonic, >= 5 depth steps and >= 1 position",
            ));
        }
        Ok(())
    }

    fn signature_test(&self) -> &'static str {
        "wheel_revolution"
    }

    fn harmonics(&self) -> Option<usize> {
        Some(self.harmonics)
    }

    fn pass(&self) -> Option<usize> {
        Some(0)
    }

    fn fit(
        &self,
        cx: &mut DynamicCx<'_>,
        state: &mut DynamicState,
        row: &mut EvidenceRow,
    ) -> LoopResult<()> {
        let s_peak = position_start(cx);
        fit_flat(self, cx, state, row, s_peak)
    }
}

/// Position on the wheel of the synchronous average's peak of measured − base (m).
fn position_start(cx: &DynamicCx<'_>) -> f64 {
    let setup = cx.setup;
    let fs = cx.measured.sample_rate;
    let circumference = std::f64::consts::PI * setup.wheel_diameter;
    let per_rev = fs * circumference / setup.speed;
    let bins = (per_rev.round() as usize).clamp(8, 4096);
    let mut acc = vec![(0.0, 0usize); bins];
    for (i, r) in cx.residual.iter().enumerate() {
        let phase = (i as f64 / per_rev).fract();
        let b = ((phase * bins as f64) as usize).min(bins - 1);
        acc[b].0 -= r;
        acc[b].1 += 1;
    }
    let peak = acc
        .iter()
        .enumerate()
        .map(|(b, (s, c))| (b, s / (*c).max(1) as f64))
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (b, v)| if v > a.1 { (b, v) } else { a },
        )
        .0;
    (peak as f64 + 0.5) / bins as f64 * circumference
}

fn fit_flat(
    s: &WheelFlatSettings,
    cx: &mut DynamicCx<'_>,
    state: &mut DynamicState,
    row: &mut EvidenceRow,
    s_peak: f64,
) -> LoopResult<()> {
    let circumference = std::f64::consts::PI * cx.setup.wheel_diameter;
    let r_half = 0.5 * cx.setup.wheel_diameter;
    let n = cx.measured.values.len();
    let (params, sse0) = (cx.params, cx.sse0);
    let folds = cx.folds.clone();
    let l_nom = (8.0 * r_half * s.max_depth / 3.0).sqrt();
    let grid: Vec<f64> = (0..s.position_grid)
        .map(|k| {
            let t = if s.position_grid > 1 {
                k as f64 / (s.position_grid - 1) as f64
            } else {
                0.5
            };
            (s_peak - 1.5 * l_nom + 2.0 * l_nom * t).rem_euclid(circumference)
        })
        .collect();
    let mut best = (0.0, 0.0, f64::INFINITY); // (start, depth, sse)
    for &start in &grid {
        let (d, e) = best_depth(cx, start, s, None)?;
        if e < best.2 {
            best = (start, d, e);
        }
    }
    // Refine the position by golden section (depth re-optimised inside).
    let step = 2.0 * l_nom / (s.position_grid.max(2) - 1) as f64;
    // Golden section: one new position per iteration, the other interior point kept.
    let (mut a, mut b) = (best.0 - step, best.0 + step);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut at = |x: f64, best: &mut (f64, f64, f64)| -> LoopResult<f64> {
        let pos = x.rem_euclid(circumference);
        let (d, e) = best_depth(cx, pos, s, None)?;
        if e < best.2 {
            *best = (pos, d, e);
        }
        Ok(e)
    };
    let mut c = b - phi * (b - a);
    let mut d = a + phi * (b - a);
    let mut ec = at(c, &mut best)?;
    let mut ed = at(d, &mut best)?;
    for _ in 0..12 {
        if ec < ed {
            b = d;
            d = c;
            ed = ec;
            c = b - phi * (b - a);
            ec = at(c, &mut best)?;
        } else {
            a = c;
            c = d;
            ec = ed;
            d = a + phi * (b - a);
            ed = at(d, &mut best)?;
        }
    }
    let (start, depth, sse1) = best;
    let flat = WheelFlat {
        depth,
        wheel_radius: r_half,
        start,
    };
    // Profile-likelihood interval: SSE(d) ≤ SSE_min·(1 + 3.84/(n − 2)).
    let limit = profile_limit(sse1, n);
    let mut bound = |toward: f64| -> LoopResult<f64> {
        profile_bound(depth, toward, limit, 30, |d| {
            sse(cx, &WheelFlat { depth: d, ..flat }, None)
        })
    };
    let lower = bound(0.0)?;
    let upper = bound(s.max_depth)?;
    // Held-out error over contiguous time blocks (position held, depth refitted).
    let mut cv_sse = 0.0;
    for f in 0..params.folds {
        let train: Vec<bool> = folds.iter().map(|&g| g != f).collect();
        let (d, _) = best_depth(cx, start, s, Some(&train))?;
        let y = predict(cx, &WheelFlat { depth: d, ..flat })?;
        cv_sse += y
            .iter()
            .zip(&cx.measured.values)
            .zip(&train)
            .filter(|(_, t)| !**t)
            .map(|((a, b), _)| (a - b) * (a - b))
            .sum::<f64>();
    }
    let cv_ms = cv_sse / n as f64;
    let reduction = 1.0 - cv_ms / (sse0 / n as f64).max(f64::MIN_POSITIVE);
    let nf = n as f64;
    let dbic = nf * (sse1 / sse0).max(1e-300).ln() + 2.0 * nf.ln();
    let daic = nf * (sse1 / sse0).max(1e-300).ln() + 4.0;
    row.status = RowStatus::Fitted;
    row.rms = Some((sse1 / nf).sqrt());
    row.cv_rms = Some(cv_ms.sqrt());
    row.cv_reduction = Some(reduction);
    row.delta_bic = Some(dbic);
    row.delta_aic = Some(daic);
    row.effective_params = Some(2.0);
    row.parameters = vec![
        ParamEstimate {
            name: "depth".into(),
            unit: "mm".into(),
            value: depth * 1e3,
            lower: lower * 1e3,
            upper: upper * 1e3,
            at_bound: depth <= 0.0 || depth >= s.max_depth,
            seat: None,
        },
        ParamEstimate {
            name: "start".into(),
            unit: "m".into(),
            value: start,
            lower: start,
            upper: start,
            at_bound: false,
            seat: None,
        },
    ];
    row.meets_margin = cx.flagged("wheel_revolution")
        && reduction >= params.min_cv_reduction
        && dbic <= params.max_delta_bic
        && depth > 0.0;
    row.verdict = format!(
        "{}: depth {:.3} mm [{:.3}, {:.3}], held-out mean square {:+.1} %, ΔBIC {dbic:.1}{}",
        if row.meets_margin {
            "beats the margin"
        } else {
            "not justified"
        },
        depth * 1e3,
        lower * 1e3,
        upper * 1e3,
        -100.0 * reduction,
        if cx.flagged("wheel_revolution") {
            ""
        } else {
            " (no revolution peak flagged)"
        }
    );
    if row.meets_margin {
        state.prediction = predict(cx, &flat)?;
        state.flat = Some(FlatEstimate {
            flat,
            depth_interval: (lower, upper),
            length: flat.length(),
        });
    }
    Ok(())
}
