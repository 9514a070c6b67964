//! The loop on a wheel-load time series: residual of the base model (no flat), structure
//! tests at the physical frequencies, the wheel-flat candidate fitted (depth, position) and
//! scored by held-out error over time blocks and BIC, and the error before and after.
//! A dipped joint (a local rail dip, [`crate::dynamic_dip`]) is fitted when the model can
//! take a rail irregularity ([`WheelLoadModel::wheel_load_with_rail_dip`], e.g. the
//! co-simulation), after every other candidate and on top of the model chosen so far
//! (greedy: the dip must beat the margin against the base or the base with the flat);
//! otherwise its row says that the model lacks the feature. Discrete support and stiffness
//! transitions are detected (their test is in the evidence table) but need a track model
//! with those features to be fitted; their rows say so.

use crate::dynamic_dip::{fit_dip, DipEstimate, DipFitter, DipStop};
use crate::effects::dynamic::{
    DynamicCandidate, DynamicSetup, WheelFlat, WheelFlatSettings, WheelLoadModel, WheelLoadSeries,
};
use crate::error::{param, LoopResult};
use crate::report::{EvidenceRow, ParamEstimate, RowStatus};
use crate::spectral::spectral_structure;
use crate::stats::{profile_bound, profile_limit};
use crate::structure::{StructureParams, StructureReport};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Settings of the dynamic loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicParams {
    /// Structure tests (significance).
    pub structure: StructureParams,
    /// Contiguous time blocks of the cross-validation.
    pub folds: usize,
    /// Required relative reduction of the held-out mean square.
    pub min_cv_reduction: f64,
    /// Required ΔBIC (≤).
    pub max_delta_bic: f64,
}

impl Default for DynamicParams {
    fn default() -> Self {
        DynamicParams {
            structure: StructureParams::default(),
            folds: 5,
            min_cv_reduction: 0.05,
            max_delta_bic: -10.0,
        }
    }
}

/// The fitted flat.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlatEstimate {
    /// The flat (depth, radius, position).
    pub flat: WheelFlat,
    /// Profile-likelihood 95 % interval of the depth (m).
    pub depth_interval: (f64, f64),
    /// Flat length √(8·R·d) (m).
    pub length: f64,
}

/// What the dynamic loop found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicReport {
    /// Samples.
    pub n_samples: usize,
    /// Sample rate (Hz).
    pub sample_rate: f64,
    /// Wheel revolution frequency (Hz).
    pub revolution_hz: f64,
    /// Sleeper passing frequency (Hz).
    pub sleeper_passing_hz: f64,
    /// Structure of the base residual.
    pub structure_before: StructureReport,
    /// Evidence table.
    pub rows: Vec<EvidenceRow>,
    /// The flat, if the evidence justified it.
    pub flat: Option<FlatEstimate>,
    /// The rail dip (dipped joint), if the evidence justified it on top of the flat (if any).
    pub dip: Option<DipEstimate>,
    /// RMS error before (N).
    pub rms_before: f64,
    /// Max |error| before (N).
    pub max_before: f64,
    /// RMS error after (N).
    pub rms_after: f64,
    /// Max |error| after (N).
    pub max_after: f64,
    /// RMS before / after.
    pub reduction_factor: f64,
    /// Structure of the final residual.
    pub structure_after: StructureReport,
    /// The decision.
    pub decision: String,
}

/// Work counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct DynamicStats {
    /// Runs of the wheel-load model.
    pub model_runs: usize,
    /// Predictions answered from earlier runs with a bit-identical excitation (the no-flat
    /// run shared by every position, the depths the held-out refits share with the full
    /// fit).
    pub reused_runs: usize,
}

/// Samples kept in the prediction cache at most (keys and series: 16 bytes each, 128 MB);
/// beyond it runs are not stored.
const MAX_CACHED_SAMPLES: usize = 8_000_000;

struct Fitter<'a> {
    model: &'a dyn WheelLoadModel,
    measured: &'a WheelLoadSeries,
    setup: &'a DynamicSetup,
    runs: usize,
    reused: usize,
    /// Model output by the bits of its excitation: the model is a deterministic function
    /// of the excitation, so equal bits give the equal series (an ordered map keeps the
    /// work independent of hashing).
    cache: BTreeMap<Vec<u64>, Vec<f64>>,
}

impl Fitter<'_> {
    fn predict(&mut self, flat: &WheelFlat) -> LoopResult<Vec<f64>> {
        let n = self.measured.values.len();
        let x = flat.excitation(self.setup.speed, self.measured.sample_rate, n);
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        if let Some(y) = self.cache.get(&key) {
            self.reused += 1;
            return Ok(y.clone());
        }
        self.runs += 1;
        let y = self.model.wheel_load(&x, self.measured.sample_rate)?;
        if y.len() != n {
            return Err(crate::error::LoopError::WheelLoadModel(format!(
                "returned {} samples for {n}",
                y.len()
            )));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(crate::error::LoopError::WheelLoadModel(format!(
                "sample {i} of the prediction is not finite"
            )));
        }
        if (self.cache.len() + 1) * n <= MAX_CACHED_SAMPLES {
            self.cache.insert(key, y.clone());
        }
        Ok(y)
    }

    fn sse(&mut self, flat: &WheelFlat, mask: Option<&[bool]>) -> LoopResult<f64> {
        let y = self.predict(flat)?;
        Ok(y.iter()
            .zip(&self.measured.values)
            .enumerate()
            .filter(|(i, _)| mask.is_none_or(|m| m[*i]))
            .map(|(_, (a, b))| (a - b) * (a - b))
            .sum())
    }

    /// Golden-section search of the depth in [0, max] at a fixed position.
    fn depth(
        &mut self,
        start: f64,
        s: &WheelFlatSettings,
        mask: Option<&[bool]>,
    ) -> LoopResult<(f64, f64)> {
        let r = 0.5 * self.setup.wheel_diameter;
        let flat = |d: f64| WheelFlat {
            depth: d,
            wheel_radius: r,
            start,
        };
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let (mut a, mut b) = (0.0, s.max_depth);
        let mut c = b - phi * (b - a);
        let mut d = a + phi * (b - a);
        let (mut fc, mut fd) = (self.sse(&flat(c), mask)?, self.sse(&flat(d), mask)?);
        for _ in 0..s.depth_steps {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - phi * (b - a);
                fc = self.sse(&flat(c), mask)?;
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + phi * (b - a);
                fd = self.sse(&flat(d), mask)?;
            }
        }
        let best = if fc < fd { (c, fc) } else { (d, fd) };
        // The null (no flat) competes too.
        let f0 = self.sse(&flat(0.0), mask)?;
        Ok(if f0 <= best.1 { (0.0, f0) } else { best })
    }
}

/// Runs the dynamic loop: `base` is the vehicle–track model without any candidate effect.
pub fn run_dynamic_loop(
    measured: &WheelLoadSeries,
    base: &dyn WheelLoadModel,
    setup: &DynamicSetup,
    candidates: &[DynamicCandidate],
    params: &DynamicParams,
) -> LoopResult<(DynamicReport, DynamicStats)> {
    measured.validate()?;
    setup.validate()?;
    for c in candidates {
        c.validate()?;
    }
    if params.folds < 2 {
        return Err(param("folds", "must be >= 2"));
    }
    let n = measured.values.len();
    let fs = measured.sample_rate;
    let mut fitter = Fitter {
        model: base,
        measured,
        setup,
        runs: 0,
        reused: 0,
        cache: BTreeMap::new(),
    };
    let r_half = 0.5 * setup.wheel_diameter;
    let none = WheelFlat {
        depth: 0.0,
        wheel_radius: r_half,
        start: 0.0,
    };
    let base_pred = fitter.predict(&none)?;
    let residual: Vec<f64> = base_pred
        .iter()
        .zip(&measured.values)
        .map(|(a, b)| a - b)
        .collect();
    let harmonics = candidates
        .iter()
        .find_map(|c| match c {
            DynamicCandidate::WheelFlat(s) => Some(s.harmonics),
            _ => None,
        })
        .unwrap_or(8);
    let before = spectral_structure(&residual, fs, setup, harmonics, &params.structure)?;
    let (rms_before, max_before) = crate::residual::rms_max(residual.iter().copied());
    let sse0 = rms_before * rms_before * n as f64;
    let folds: Vec<usize> = (0..n).map(|i| i * params.folds / n).collect();
    let mut rows = Vec::new();
    let mut flat_est = None;
    let mut after_pred = base_pred.clone();
    let flagged = |name: &str| before.tests.iter().any(|t| t.name == name && t.structured);
    // Dipped-joint rows (index, settings), fitted after the others on top of their choice.
    let mut dip_rows = Vec::new();
    for cand in candidates {
        let test = before
            .tests
            .iter()
            .find(|t| t.name == cand.signature_test());
        let mut row = EvidenceRow {
            candidate: cand.name().into(),
            status: RowStatus::NotApplicable,
            note: test.map_or(String::new(), |t| t.verdict.clone()),
            rms: None,
            cv_rms: None,
            cv_reduction: None,
            delta_bic: None,
            delta_aic: None,
            effective_params: None,
            parameters: Vec::new(),
            locations: Vec::new(),
            meets_margin: false,
            verdict: String::new(),
        };
        if let DynamicCandidate::DippedJoint(s) = cand {
            dip_rows.push((rows.len(), s));
        }
        let DynamicCandidate::WheelFlat(s) = cand else {
            row.verdict = format!(
                "{}; fitting it needs a track model with this feature (dvti-dyn co-simulation), not part of the wheel-load model given",
                if flagged(cand.signature_test()) { "signature DETECTED" } else { "signature not detected" }
            );
            rows.push(row);
            continue;
        };
        // Position on the wheel from the synchronous average of measured − base.
        let circumference = std::f64::consts::PI * setup.wheel_diameter;
        let per_rev = fs * circumference / setup.speed;
        let bins = (per_rev.round() as usize).clamp(8, 4096);
        let mut acc = vec![(0.0, 0usize); bins];
        for (i, r) in residual.iter().enumerate() {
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
        let s_peak = (peak as f64 + 0.5) / bins as f64 * circumference;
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
            let (d, e) = fitter.depth(start, s, None)?;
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
            let (d, e) = fitter.depth(pos, s, None)?;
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
                fitter.sse(&WheelFlat { depth: d, ..flat }, None)
            })
        };
        let lower = bound(0.0)?;
        let upper = bound(s.max_depth)?;
        // Held-out error over contiguous time blocks (position held, depth refitted).
        let mut cv_sse = 0.0;
        for f in 0..params.folds {
            let train: Vec<bool> = folds.iter().map(|&g| g != f).collect();
            let (d, _) = fitter.depth(start, s, Some(&train))?;
            let y = fitter.predict(&WheelFlat { depth: d, ..flat })?;
            cv_sse += y
                .iter()
                .zip(&measured.values)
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
        row.meets_margin = flagged("wheel_revolution")
            && reduction >= params.min_cv_reduction
            && dbic <= params.max_delta_bic
            && depth > 0.0;
        row.verdict =
            format!(
            "{}: depth {:.3} mm [{:.3}, {:.3}], held-out mean square {:+.1} %, ΔBIC {dbic:.1}{}",
            if row.meets_margin { "beats the margin" } else { "not justified" },
            depth * 1e3,
            lower * 1e3,
            upper * 1e3,
            -100.0 * reduction,
            if flagged("wheel_revolution") { "" } else { " (no revolution peak flagged)" }
        );
        if row.meets_margin {
            after_pred = fitter.predict(&flat)?;
            flat_est = Some(FlatEstimate {
                flat,
                depth_interval: (lower, upper),
                length: flat.length(),
            });
        }
        rows.push(row);
    }
    let mut dip_est: Option<DipEstimate> = None;
    let (mut dip_runs, mut dip_reused) = (0, 0);
    for (ri, s) in dip_rows {
        if dip_est.is_some() {
            rows[ri].status = RowStatus::AlreadyInModel;
            rows[ri].verdict = "a rail dip is already in the model (one per run)".into();
            continue;
        }
        let excitation = match &flat_est {
            Some(f) => f.flat.excitation(setup.speed, fs, n),
            None => vec![0.0; n],
        };
        let current_flagged = if flat_est.is_some() {
            let r: Vec<f64> = after_pred
                .iter()
                .zip(&measured.values)
                .map(|(a, b)| a - b)
                .collect();
            spectral_structure(&r, fs, setup, harmonics, &params.structure)?
                .tests
                .iter()
                .any(|t| t.name == "local_transient" && t.structured)
        } else {
            flagged("local_transient")
        };
        let mut df = DipFitter::new(base, &measured.values, fs, &excitation, &after_pred, s);
        let mut row = rows[ri].clone();
        let out = fit_dip(&mut df, params, setup.speed / fs, current_flagged, &mut row);
        dip_runs += df.runs;
        dip_reused += df.reused;
        match out {
            Ok(o) => {
                if flat_est.is_some() {
                    row.verdict = format!("{} (on top of the wheel flat)", row.verdict);
                }
                rows[ri] = row;
                if let Some((e, y)) = o.estimate {
                    after_pred = y;
                    dip_est = Some(e);
                }
            }
            // The model cannot take a rail dip: the row stays as written above.
            Err(DipStop::Unsupported) => {}
            Err(DipStop::Failed(e)) => return Err(e),
        }
    }
    let res_after: Vec<f64> = after_pred
        .iter()
        .zip(&measured.values)
        .map(|(a, b)| a - b)
        .collect();
    let (rms_after, max_after) = crate::residual::rms_max(res_after.iter().copied());
    let after = spectral_structure(&res_after, fs, setup, harmonics, &params.structure)?;
    let mut decision = match &flat_est {
        Some(f) => format!(
            "added wheel_flat: depth {:.3} mm (95 % [{:.3}, {:.3}] mm), length {:.1} mm",
            f.flat.depth * 1e3,
            f.depth_interval.0 * 1e3,
            f.depth_interval.1 * 1e3,
            f.length * 1e3
        ),
        None => "no candidate justified".into(),
    };
    if let Some(d) = &dip_est {
        let text = format!(
            "added dipped_joint: x0 {:.3} m, depth {:.3} mm (95 % [{:.3}, {:.3}] mm), length {:.3} m",
            d.dip.x0,
            d.dip.depth * 1e3,
            d.depth_interval.0 * 1e3,
            d.depth_interval.1 * 1e3,
            d.dip.length
        );
        decision = if flat_est.is_some() {
            format!("{decision}; {text} on top of it")
        } else {
            text
        };
    }
    Ok((
        DynamicReport {
            n_samples: n,
            sample_rate: fs,
            revolution_hz: setup.revolution_hz(),
            sleeper_passing_hz: setup.sleeper_passing_hz(),
            structure_before: before,
            rows,
            flat: flat_est,
            dip: dip_est,
            rms_before,
            max_before,
            rms_after,
            max_after,
            reduction_factor: rms_before / rms_after.max(f64::MIN_POSITIVE),
            structure_after: after,
            decision,
        },
        DynamicStats {
            model_runs: fitter.runs + dip_runs,
            reused_runs: fitter.reused + dip_reused,
        },
    ))
}

/// The structure tests of a residual series (re-exported for callers that only detect).
pub fn detect(
    residual: &[f64],
    sample_rate: f64,
    setup: &DynamicSetup,
    params: &StructureParams,
) -> LoopResult<StructureReport> {
    setup.validate()?;
    spectral_structure(
        residual,
        sample_rate,
        setup,
        WheelFlatSettings::default().harmonics,
        params,
    )
}
