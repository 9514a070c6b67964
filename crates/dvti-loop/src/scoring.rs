//! Scoring one candidate: fit it from each of its starts (short scouting fits when there
//! are several, the best one to the end), cross-validate it over loaded seats, and compare
//! it with the current model by held-out error and information criteria.

use crate::effects::{Applied, Candidate, Effect, EffectStart, ProposeCx};
use crate::error::LoopResult;
use crate::evaluate::Evaluator;
use crate::fit::{fit, FitOutcome, FitSettings};
use crate::measured::Prepared;
use crate::report::{effect_parameters, EvidenceRow, LoopStats, RowStatus};
use crate::select::LoopParams;

/// LM steps of each scouting fit when a candidate has several starts.
const SCOUT_ITERATIONS: usize = 12;

/// A fitted model with its cross-validation.
#[derive(Debug, Clone)]
pub(crate) struct Scored {
    pub applied: Applied,
    pub fit: FitOutcome,
    pub cv_ms: f64,
    /// Located seats (model indices) for the parameter count.
    pub located: usize,
}

/// Information criteria (n·ln(RSS/n) + k·penalty), k = p_eff + located seats.
pub(crate) fn criteria(fit: &FitOutcome, located: usize) -> (f64, f64) {
    let n = fit.n_fitted as f64;
    let k = fit.effective_params + located as f64;
    let base = n * (fit.rss / n).max(1e-300).ln();
    (base + k * n.ln(), base + 2.0 * k)
}

/// Held-out mean square (mm²) of k-fold cross-validation over loaded seats, each fold
/// refitted from the full-data optimum.
pub(crate) fn cross_validate(
    ev: &mut Evaluator<'_>,
    full: &FitOutcome,
    folds: &[usize],
    k: usize,
    settings: &FitSettings,
    stats: &mut LoopStats,
) -> LoopResult<f64> {
    let measured = ev.prepared().measured();
    let mut sse = 0.0;
    let mut n = 0usize;
    for f in 0..k {
        let train: Vec<bool> = folds.iter().map(|&g| g != f).collect();
        if train.iter().all(|t| *t) {
            continue;
        }
        let out = fit(ev, &full.model, &full.specs, Some(&train), settings)?;
        stats.add(&out, true);
        for (i, t) in train.iter().enumerate() {
            if !t {
                sse += ((out.predicted[i] - measured[i]) * 1e3).powi(2);
                n += 1;
            }
        }
    }
    Ok(sse / n.max(1) as f64)
}

/// A scored candidate model and the model seats it located.
pub(crate) type ScoredLocated = (Scored, Vec<usize>);

/// What every candidate of one round is scored against: the current model with its
/// criteria, the data, the fit settings (full and cross-validation), the folds and the
/// margin.
pub(crate) struct RoundCx<'r> {
    pub current: &'r Scored,
    /// (BIC, AIC) of the current model.
    pub criteria: (f64, f64),
    pub prep: &'r Prepared,
    pub ln_bounds: (f64, f64),
    pub settings: &'r FitSettings,
    pub cv_settings: &'r FitSettings,
    /// Fold of each point and the number of folds.
    pub folds: (&'r [usize], usize),
    pub params: &'r LoopParams,
}

/// Fits, cross-validates and scores one candidate; the row, and the scored model if it was
/// fitted and converged.
pub(crate) fn evaluate_candidate(
    cand: &Candidate,
    rx: &RoundCx<'_>,
    ev: &mut Evaluator<'_>,
    stats: &mut LoopStats,
) -> LoopResult<(EvidenceRow, Option<ScoredLocated>)> {
    let RoundCx {
        current,
        criteria: (cur_bic, cur_aic),
        prep,
        ln_bounds,
        settings,
        cv_settings,
        folds: (folds, k_folds),
        params,
    } = *rx;
    let mut row = EvidenceRow {
        candidate: cand.name.clone(),
        status: RowStatus::Fitted,
        note: String::new(),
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
    let effect = match &cand.effect {
        Effect::Static(e) => e.clone(),
        Effect::Dynamic(_) => {
            let reason = "not applicable: a dynamic effect needs a wheel-load time series, not deflection lines".to_string();
            row.status = RowStatus::NotApplicable;
            row.verdict = reason.clone();
            row.note = reason;
            return Ok((row, None));
        }
    };
    if let Some(reason) = effect.not_identifiable(prep) {
        row.status = RowStatus::NotIdentifiable;
        row.verdict = reason.clone();
        row.note = reason;
        return Ok((row, None));
    }
    let proposed = if current.applied.contains(&cand.name) && !effect.repeatable() {
        Err("already in the model".to_string())
    } else {
        effect.propose(&mut ProposeCx {
            applied: &current.applied,
            fit: &current.fit,
            evaluator: ev,
            name: &cand.name,
            noise_sd: params.noise.sd(),
        })?
    };
    let starts: Vec<(Applied, EffectStart)> = match proposed {
        Err(reason) => {
            row.status = if reason.starts_with("already") {
                RowStatus::AlreadyInModel
            } else {
                RowStatus::NotApplicable
            };
            row.verdict = reason.clone();
            row.note = reason;
            return Ok((row, None));
        }
        Ok(s) if s.is_empty() => {
            row.status = RowStatus::NoStart;
            row.note = "screening found no location where the effect lowers the cost".into();
            row.verdict = row.note.clone();
            return Ok((row, None));
        }
        Ok(s) => s
            .into_iter()
            .map(|st| (current.applied.with(&cand.name, cand.slot, &st), st))
            .collect(),
    };
    // Several starts: each gets a short scouting fit, the best one is fitted to the end.
    let scout = FitSettings {
        max_iterations: SCOUT_ITERATIONS.min(settings.max_iterations),
        ..settings.clone()
    };
    let several = starts.len() > 1;
    let mut best: Option<(FitOutcome, (Applied, EffectStart))> = None;
    let mut errors = Vec::new();
    for s in starts {
        let specs = s.0.specs(prep, ln_bounds);
        match fit(
            ev,
            &s.1.model,
            &specs,
            None,
            if several { &scout } else { settings },
        ) {
            Ok(f) => {
                stats.add(&f, false);
                if best.as_ref().is_none_or(|(b, _)| f.cost < b.cost) {
                    best = Some((f, s));
                }
            }
            Err(e) => errors.push(format!("{}: {e}", s.1.note)),
        }
    }
    if several {
        if let Some((b, s)) = best.take() {
            match fit(ev, &b.model, &b.specs, None, settings) {
                Ok(f) => {
                    stats.add(&f, false);
                    best = Some((f, s));
                }
                Err(e) => errors.push(format!("{}: {e}", s.1.note)),
            }
        }
    }
    let Some((f, (applied, start))) = best else {
        row.status = RowStatus::Failed;
        row.note = errors.join("; ");
        row.verdict = format!("model could not be evaluated: {}", row.note);
        return Ok((row, None));
    };
    row.note = start.note.clone();
    row.rms = Some((f.rss / f.n_fitted as f64).sqrt() * 1e-3);
    row.parameters = effect_parameters(&f, prep);
    row.locations = start
        .located
        .iter()
        .filter_map(|&j| prep.seat_number(j))
        .collect();
    let n_located = applied.n_located();
    row.effective_params = Some(f.effective_params + n_located as f64);
    let (bic, aic) = criteria(&f, n_located);
    row.delta_bic = Some(bic - cur_bic);
    row.delta_aic = Some(aic - cur_aic);
    if !f.converged {
        row.status = RowStatus::NotConverged;
        row.verdict = format!("fit did not converge ({}); not eligible", f.reason);
        return Ok((row, None));
    }
    let cv_ms = match cross_validate(ev, &f, folds, k_folds, cv_settings, stats) {
        Ok(v) => v,
        Err(e) => {
            row.status = RowStatus::Failed;
            row.verdict = format!("cross-validation failed: {e}");
            return Ok((row, None));
        }
    };
    let reduction = 1.0 - cv_ms / current.cv_ms;
    row.cv_rms = Some(cv_ms.sqrt() * 1e-3);
    row.cv_reduction = Some(reduction);
    let dbic = bic - cur_bic;
    row.meets_margin = reduction >= params.min_cv_reduction && dbic <= params.max_delta_bic;
    row.verdict = format!(
        "{}: held-out mean square {:+.1} %, ΔBIC {dbic:.1}",
        if row.meets_margin {
            "beats the margin"
        } else {
            "not justified"
        },
        -100.0 * reduction
    );
    Ok((
        row,
        Some((
            Scored {
                applied,
                fit: f,
                cv_ms,
                located: n_located,
            },
            start.located,
        )),
    ))
}
