//! Starting points of each candidate on top of the current model: where to put a void (score
//! test over the seats), where the instrument foot may stand (profile over d), and initial
//! values of the global effects.

use super::{Applied, Candidate, InstrumentSettings, VoidSettings};
use crate::dense::cholesky_solve;
use crate::error::LoopResult;
use crate::evaluate::Evaluator;
use crate::fit::FitOutcome;
use crate::model::Instrument;
use crate::params::ParamKind;
use serde::Serialize;

/// One starting point of a candidate fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Start {
    /// The effects of the model to fit (current ones plus the candidate's).
    pub applied: Applied,
    /// Starting model.
    pub model: crate::model::StaticModel,
    /// Model seats this start locates the effect at (voids).
    pub located: Vec<usize>,
    /// How the start was found.
    pub note: String,
}

/// Starting points of `candidate` on top of `current` (fitted as `fit`), or the reason
/// there are none (already in the model, not applicable).
pub fn propose(
    candidate: &Candidate,
    current: &Applied,
    fit: &FitOutcome,
    evaluator: &mut Evaluator<'_>,
) -> LoopResult<Result<Vec<Start>, String>> {
    let already = || Ok(Err("already in the model".to_string()));
    match candidate {
        Candidate::VoidedSleeper(s) => void_starts(s, current, fit, evaluator).map(Ok),
        Candidate::Progressive(s) => {
            if current.progressive.is_some() {
                return already();
            }
            let mut applied = current.clone();
            applied.progressive = Some(s.beta_bounds);
            let mut model = fit.model.clone();
            model.progressive = s.initial_beta;
            model.delta_ref = s.delta_ref;
            Ok(Ok(vec![Start {
                applied,
                model,
                located: Vec::new(),
                note: format!("β from {}", s.initial_beta),
            }]))
        }
        Candidate::ShearCoupling(s) => {
            if current.shear.is_some() {
                return already();
            }
            let mut applied = current.clone();
            applied.shear = Some((s.bounds.0.ln(), s.bounds.1.ln()));
            Ok(Ok(s
                .initial
                .iter()
                .map(|&k| {
                    let mut model = fit.model.clone();
                    model.shear = k;
                    Start {
                        applied: applied.clone(),
                        model,
                        located: Vec::new(),
                        note: format!("k_s from {:.0} MN/m", k * 1e-6),
                    }
                })
                .collect()))
        }
        Candidate::BendingFactor(s) => {
            if current.bending.is_some() {
                return already();
            }
            let mut applied = current.clone();
            applied.bending = Some((s.bounds.0.ln(), s.bounds.1.ln()));
            Ok(Ok(vec![Start {
                applied,
                model: fit.model.clone(),
                located: Vec::new(),
                note: "factor from 1".into(),
            }]))
        }
        Candidate::InstrumentReference(s) => {
            if current.instrument.is_some() {
                return already();
            }
            instrument_starts(s, current, fit, evaluator).map(Ok)
        }
        Candidate::Dynamic(_) => Ok(Err(
            "not applicable to deflection lines (needs a wheel-load time series)".into(),
        )),
    }
}

/// Score test of a small gap at every core seat without one: the gradient of the cost in
/// the gap (one-sided at g = 0) against its information after projecting out the current
/// parameters; the `screen_seats` best seats become starts.
fn void_starts(
    s: &VoidSettings,
    current: &Applied,
    fit: &FitOutcome,
    evaluator: &mut Evaluator<'_>,
) -> LoopResult<Vec<Start>> {
    let prep = evaluator.prepared().clone();
    let nb = prep.n_boundary;
    let seats: Vec<usize> = (nb..nb + prep.n_core())
        .filter(|j| !current.gaps.contains(j))
        .collect();
    let mut kinds: Vec<ParamKind> = fit.specs.iter().map(|p| p.kind).collect();
    let npc = kinds.len();
    kinds.extend(seats.iter().map(|&j| ParamKind::GapMm(j)));
    let np = kinds.len();
    let e = evaluator.evaluate(&fit.model, &kinds, true)?;
    let r: Vec<f64> = e
        .predicted
        .iter()
        .zip(&prep.points)
        .map(|(s, p)| (s - p.measured) * 1e3)
        .collect();
    let n = r.len();
    let mut scored: Vec<(f64, usize)> = Vec::new();
    for (c, &j) in seats.iter().enumerate() {
        let col: Vec<f64> = (0..n).map(|i| e.jacobian[i * np + npc + c]).collect();
        let score: f64 = col.iter().zip(&r).map(|(a, b)| a * b).sum();
        if score >= 0.0 {
            continue; // a gap would not lower the cost here
        }
        let norm2: f64 = col.iter().map(|v| v * v).sum();
        let info = match &fit.information {
            Some((free, l)) => {
                let v: Vec<f64> = free
                    .iter()
                    .map(|&q| (0..n).map(|i| e.jacobian[i * np + q] * col[i]).sum())
                    .collect();
                let x = cholesky_solve(l, free.len(), &v);
                norm2 - v.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>()
            }
            None => norm2,
        };
        if info > 1e-12 * norm2 && info > 0.0 {
            scored.push((score * score / info, j));
        }
    }
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let sigma2 = (r.iter().map(|v| v * v).sum::<f64>() / n.max(1) as f64).max(1e-30);
    let lowest = prep.levels.first().copied().unwrap_or(0.0);
    let mut starts = Vec::new();
    for &(stat, j) in scored.iter().take(s.screen_seats) {
        let mut applied = current.clone();
        applied.gaps.push(j);
        applied.gap_max_mm = s.max_gap * 1e3;
        let seat = prep.seat_number(j).unwrap_or(-1);
        // Deflection under the seat at the lowest load (measured, else the mean maximum).
        let max_at = |pred: &dyn Fn(&crate::measured::MappedPoint) -> bool| {
            let v: Vec<f64> = prep
                .points
                .iter()
                .filter(|p| pred(p))
                .map(|p| p.measured)
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let delta0 = max_at(&|p| p.load == j && p.read == j && p.force == lowest)
            .or_else(|| max_at(&|p| p.load == p.read && p.force == lowest))
            .unwrap_or(s.initial_gap)
            .max(s.initial_gap);
        // The base fit has made a voided seat soft; the deep-gap starts give it the stiffness
        // of its neighbours instead (two basins: soft seat + small gap, normal seat + gap).
        let lo = j.saturating_sub(3).max(nb);
        let hi = (j + 3).min(nb + prep.n_core() - 1);
        let mut neighbours: Vec<f64> = (lo..=hi)
            .filter(|&i| i != j)
            .map(|i| fit.model.below_pad[i])
            .collect();
        neighbours.sort_by(f64::total_cmp);
        let b_typical = neighbours
            .get(neighbours.len() / 2)
            .copied()
            .unwrap_or(fit.model.below_pad[j]);
        for (g0, b0) in [
            (s.initial_gap, fit.model.below_pad[j]),
            ((0.35 * delta0).min(0.9 * s.max_gap), b_typical),
            ((0.7 * delta0).min(0.9 * s.max_gap), b_typical),
        ] {
            let mut model = fit.model.clone();
            model.gap[j] = g0;
            model.below_pad[j] = b0.max(fit.model.below_pad[j]);
            starts.push(Start {
                applied: applied.clone(),
                model,
                located: vec![j],
                note: format!(
                    "seat {seat} (score χ² {:.1}), gap from {:.2} mm",
                    stat / sigma2,
                    g0 * 1e3
                ),
            });
        }
    }
    Ok(starts)
}

/// Profile of the cost over the foot distance d with the current stiffness held and the
/// weight solved in closed form; its `starts` lowest local minima become starts.
fn instrument_starts(
    s: &InstrumentSettings,
    current: &Applied,
    fit: &FitOutcome,
    evaluator: &mut Evaluator<'_>,
) -> LoopResult<Vec<Start>> {
    let prep = evaluator.prepared().clone();
    let measured = prep.measured();
    let p0 = &fit.predicted;
    let steps = (s.max_distance / s.distance_step).floor() as i64;
    let mut profile: Vec<(f64, f64, f64)> = Vec::new(); // (d, weight, ss)
    for k in -steps..=steps {
        let d = k as f64 * s.distance_step;
        let mut m = fit.model.clone();
        m.instrument = Some(Instrument {
            weight: 1.0,
            distance: d,
            direction: prep.direction,
        });
        let pred = evaluator.evaluate(&m, &[], false)?.predicted;
        let (mut sfr, mut sff) = (0.0, 0.0);
        for ((a, b), y) in p0.iter().zip(&pred).zip(&measured) {
            let foot = a - b;
            sfr += foot * (a - y);
            sff += foot * foot;
        }
        let c = if sff > 0.0 { sfr / sff } else { 0.0 };
        let c = c.clamp(s.weight_bounds.0, s.weight_bounds.1);
        let ss: f64 = p0
            .iter()
            .zip(&pred)
            .zip(&measured)
            .map(|((a, b), y)| {
                let r = a - c * (a - b) - y;
                r * r
            })
            .sum();
        profile.push((d, c, ss));
    }
    let mut minima: Vec<(f64, f64, f64)> = (0..profile.len())
        .filter(|&i| {
            let ss = profile[i].2;
            (i == 0 || profile[i - 1].2 > ss) && (i + 1 == profile.len() || profile[i + 1].2 >= ss)
        })
        .map(|i| profile[i])
        .collect();
    minima.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.total_cmp(&b.0)));
    let mut applied = current.clone();
    applied.instrument = Some((s.weight_bounds, s.max_distance));
    Ok(minima
        .iter()
        .take(s.starts)
        .map(|&(d, c, _)| {
            let mut model = fit.model.clone();
            // A zero weight leaves d without gradient: start slightly inside.
            let span = s.weight_bounds.1 - s.weight_bounds.0;
            let w = c.clamp(s.weight_bounds.0 + 0.05 * span, s.weight_bounds.1);
            model.instrument = Some(Instrument {
                weight: w,
                distance: d,
                direction: prep.direction,
            });
            Start {
                applied: applied.clone(),
                model,
                located: Vec::new(),
                note: format!("profile minimum d = {d:+.2} m, weight {c:.2}"),
            }
        })
        .collect())
}
