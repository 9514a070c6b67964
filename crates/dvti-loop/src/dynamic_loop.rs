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

use crate::dynamic_dip::DipEstimate;
use crate::effects::dynamic::{
    DynamicCx, DynamicEffect, DynamicSetup, DynamicState, WheelFlat, WheelFlatSettings,
    WheelLoadModel, WheelLoadSeries,
};
use crate::effects::{Candidate, Effect};
use crate::error::{param, LoopResult};
use crate::report::{EvidenceRow, RowStatus};
use crate::spectral::spectral_structure;
use crate::structure::{StructureParams, StructureReport};
use serde::{Deserialize, Serialize};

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
    /// Prediction of the base model (N), computed once.
    #[serde(skip)]
    pub base_prediction: Vec<f64>,
    /// Prediction of the final model (N): the base with every effect the loop added.
    #[serde(skip)]
    pub final_prediction: Vec<f64>,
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
    /// Runs of the base model itself (no wheel excitation, no rail dip): 1.
    pub base_runs: usize,
}

/// Runs the dynamic loop: `base` is the vehicle–track model without any candidate effect;
/// the static candidates among `candidates` are not applicable and left out. The base
/// prediction is computed once and returned with the final one in the report.
pub fn run_dynamic_loop(
    measured: &WheelLoadSeries,
    base: &dyn WheelLoadModel,
    setup: &DynamicSetup,
    candidates: &[Candidate],
    params: &DynamicParams,
) -> LoopResult<(DynamicReport, DynamicStats)> {
    run_dynamic_loop_on(measured, BaseModel::new(base), setup, candidates, params)
}

/// The base model of a dynamic loop, and its prediction when the caller has it already.
#[derive(Clone, Copy)]
pub struct BaseModel<'a> {
    /// The wheel-load model without any candidate effect.
    pub model: &'a dyn WheelLoadModel,
    /// Its wheel load without wheel excitation or rail dip (N), one value per measured
    /// sample, when the caller has simulated it already (e.g. the base co-simulation of the
    /// scenario); the loop then never runs the base itself.
    pub prediction: Option<&'a [f64]>,
}

impl<'a> BaseModel<'a> {
    /// A base model whose prediction the loop computes (once).
    pub fn new(model: &'a dyn WheelLoadModel) -> BaseModel<'a> {
        BaseModel {
            model,
            prediction: None,
        }
    }

    /// A base model with its prediction already known.
    pub fn with_prediction(model: &'a dyn WheelLoadModel, prediction: &'a [f64]) -> Self {
        BaseModel {
            model,
            prediction: Some(prediction),
        }
    }
}

/// [`run_dynamic_loop`] on a base model whose prediction may be given: with
/// `base.prediction` the loop uses it as the base run (its stats then count 0 base runs).
pub fn run_dynamic_loop_on(
    measured: &WheelLoadSeries,
    base: BaseModel<'_>,
    setup: &DynamicSetup,
    candidates: &[Candidate],
    params: &DynamicParams,
) -> LoopResult<(DynamicReport, DynamicStats)> {
    measured.validate()?;
    setup.validate()?;
    let effects: Vec<(&Candidate, &dyn DynamicEffect)> = candidates
        .iter()
        .filter_map(|c| match &c.effect {
            Effect::Dynamic(e) => Some((c, e.as_ref())),
            Effect::Static(_) => None,
        })
        .collect();
    for (c, _) in &effects {
        c.validate()?;
    }
    if params.folds < 2 {
        return Err(param("folds", "must be >= 2"));
    }
    let n = measured.values.len();
    let fs = measured.sample_rate;
    let harmonics = effects.iter().find_map(|(_, e)| e.harmonics()).unwrap_or(8);
    // The base prediction, once: every later zero excitation is answered from the cache.
    let mut cx = DynamicCx::new(base.model, measured, setup, params);
    if let Some(known) = base.prediction {
        cx.seed(&vec![0.0; n], known)?;
    }
    let base_pred = cx.predict(&vec![0.0; n])?;
    let residual: Vec<f64> = base_pred
        .iter()
        .zip(&measured.values)
        .map(|(a, b)| a - b)
        .collect();
    let before = spectral_structure(&residual, fs, setup, harmonics, &params.structure)?;
    let (rms_before, max_before) = crate::residual::rms_max(residual.iter().copied());
    cx.before = before.clone();
    cx.harmonics = harmonics;
    cx.sse0 = rms_before * rms_before * n as f64;
    cx.folds = (0..n).map(|i| i * params.folds / n).collect();
    cx.residual = residual;
    let mut state = DynamicState {
        flat: None,
        dip: None,
        prediction: base_pred.clone(),
    };
    let mut rows: Vec<EvidenceRow> = effects
        .iter()
        .map(|(c, e)| detection_row(c, *e, &before))
        .collect();
    for pass in 0..2 {
        for (row, (_, e)) in rows.iter_mut().zip(&effects) {
            if e.pass() == Some(pass) {
                e.fit(&mut cx, &mut state, row)?;
            }
        }
    }
    let res_after: Vec<f64> = state
        .prediction
        .iter()
        .zip(&measured.values)
        .map(|(a, b)| a - b)
        .collect();
    let (rms_after, max_after) = crate::residual::rms_max(res_after.iter().copied());
    let after = spectral_structure(&res_after, fs, setup, harmonics, &params.structure)?;
    let stats = DynamicStats {
        model_runs: cx.runs,
        reused_runs: cx.reused,
        base_runs: cx.base_runs,
    };
    let decision = decision(&state);
    Ok((
        DynamicReport {
            n_samples: n,
            sample_rate: fs,
            revolution_hz: setup.revolution_hz(),
            sleeper_passing_hz: setup.sleeper_passing_hz(),
            structure_before: before,
            rows,
            flat: state.flat,
            dip: state.dip,
            rms_before,
            max_before,
            rms_after,
            max_after,
            reduction_factor: rms_before / rms_after.max(f64::MIN_POSITIVE),
            structure_after: after,
            decision,
            base_prediction: base_pred,
            final_prediction: state.prediction,
        },
        stats,
    ))
}

/// The row of an effect before it is fitted: its test's verdict, and for an effect the
/// loop does not fit, whether its signature was detected.
fn detection_row(c: &Candidate, e: &dyn DynamicEffect, before: &StructureReport) -> EvidenceRow {
    let test = before.tests.iter().find(|t| t.name == e.signature_test());
    let flagged = test.is_some_and(|t| t.structured);
    let mut row = EvidenceRow {
        candidate: c.name.clone(),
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
    if e.pass() != Some(0) {
        row.verdict = format!(
            "{}; fitting it needs a track model with this feature (dvti-dyn co-simulation), not part of the wheel-load model given",
            if flagged { "signature DETECTED" } else { "signature not detected" }
        );
    }
    row
}

/// The sentence saying what the loop added.
fn decision(state: &DynamicState) -> String {
    let mut decision = match &state.flat {
        Some(f) => format!(
            "added wheel_flat: depth {:.3} mm (95 % [{:.3}, {:.3}] mm), length {:.1} mm",
            f.flat.depth * 1e3,
            f.depth_interval.0 * 1e3,
            f.depth_interval.1 * 1e3,
            f.length * 1e3
        ),
        None => "no candidate justified".into(),
    };
    if let Some(d) = &state.dip {
        let text = format!(
            "added dipped_joint: x0 {:.3} m, depth {:.3} mm (95 % [{:.3}, {:.3}] mm), length {:.3} m",
            d.dip.x0,
            d.dip.depth * 1e3,
            d.depth_interval.0 * 1e3,
            d.depth_interval.1 * 1e3,
            d.dip.length
        );
        decision = if state.flat.is_some() {
            format!("{decision}; {text} on top of it")
        } else {
            text
        };
    }
    decision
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
