//! The loop: fit the base model, test its residual for structure, fit every candidate on
//! top of the current model, score it by held-out error (k-fold over loaded seats) with BIC
//! as a second opinion, add the best one only if it beats the stated margin and the
//! structure tests flagged something, and repeat until nothing is justified.

use crate::effects::{Applied, Candidate, Effect};
use crate::error::{param, LoopError, LoopResult};
use crate::evaluate::Evaluator;
use crate::fit::{fit, FitOutcome, FitSettings};
use crate::measured::{NoiseModel, Prepared};
use crate::report::{
    effect_parameters, BaseCalibration, ChosenEffect, ErrorSummary, LoopReport, LoopStats, Margin,
    Round, SeatStiffness, WorstSeat,
};
use crate::residual::Residuals;
use crate::scoring::{criteria, cross_validate, evaluate_candidate, RoundCx, Scored};
use crate::structure::{test_structure, StructureParams, StructureReport};
use dvti_fem::benkelman::DeflectionData;
use dvti_fem::calibrate::least_squares::{calibrate_least_squares, LeastSquaresParams};
use dvti_fem::seat_fem::StaticModel;
use dvti_fem::CalibrationSetup;
use serde::{Deserialize, Serialize};

/// The base model: dvti-fem's calibration setup (rail, pad, boundary seats) and its
/// least-squares calibrator, whose regularisation and stiffness bounds the loop keeps.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct LoopSetup {
    /// Calibration model (the pad of its template is held fixed; the rail is Euler–Bernoulli
    /// with one element per bay, exact for seat loads and readings).
    pub calibration: CalibrationSetup,
    /// Least-squares calibrator settings.
    pub least_squares: LeastSquaresParams,
}

/// Settings of the loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopParams {
    /// Measurement noise.
    pub noise: NoiseModel,
    /// Structure tests.
    pub structure: StructureParams,
    /// Full-data fits (the regularisation is replaced by the calibration's).
    pub fit: FitSettings,
    /// Step limit of the cross-validation refits (warm-started).
    pub cv_max_iterations: usize,
    /// Folds of the cross-validation over loaded seats.
    pub folds: usize,
    /// A candidate must lower the held-out mean square by at least this fraction …
    pub min_cv_reduction: f64,
    /// … and change BIC by at most this (negative).
    pub max_delta_bic: f64,
    /// Round limit.
    pub max_rounds: usize,
}

impl Default for LoopParams {
    fn default() -> Self {
        LoopParams {
            noise: NoiseModel::default(),
            structure: StructureParams::default(),
            fit: FitSettings::default(),
            cv_max_iterations: 30,
            folds: 5,
            min_cv_reduction: 0.05,
            max_delta_bic: -10.0,
            max_rounds: 10,
        }
    }
}

impl LoopParams {
    /// Checks the settings.
    pub fn validate(&self) -> LoopResult<()> {
        self.noise.validate()?;
        self.fit.validate()?;
        if !(self.structure.significance > 0.0 && self.structure.significance < 1.0) {
            return Err(param("structure.significance", "must be in (0, 1)"));
        }
        if self.folds < 2 {
            return Err(param("folds", "must be >= 2"));
        }
        if self.cv_max_iterations == 0 || self.max_rounds == 0 {
            return Err(param("cv_max_iterations/max_rounds", "must be >= 1"));
        }
        if !(self.min_cv_reduction.is_finite() && self.min_cv_reduction < 1.0) {
            return Err(param("min_cv_reduction", "must be finite and < 1"));
        }
        if !self.max_delta_bic.is_finite() {
            return Err(param("max_delta_bic", "must be finite"));
        }
        Ok(())
    }
}

/// Runs the loop on `data` with the candidate library `candidates`.
pub fn run_loop(
    data: &DeflectionData,
    setup: &LoopSetup,
    candidates: &[Candidate],
    params: &LoopParams,
) -> LoopResult<(LoopReport, LoopStats)> {
    params.validate()?;
    for c in candidates {
        c.validate()?;
    }
    let cal = calibrate_least_squares(data, &setup.calibration, &setup.least_squares).map_err(
        |source| LoopError::Fem {
            stage: "base calibration",
            source,
        },
    )?;
    let prep = Prepared::new(data, setup.calibration.n_boundary)?;
    let cs = &setup.calibration;
    let nb = cs.n_boundary;
    let mut below = Vec::with_capacity(prep.n_seats());
    below.extend(std::iter::repeat_n(
        cs.below_pad(cal.boundary_stiffness.0),
        nb,
    ));
    below.extend(cal.seats.iter().map(|s| s.below_pad_stiffness));
    below.extend(std::iter::repeat_n(
        cs.below_pad(cal.boundary_stiffness.1),
        nb,
    ));
    let base_model = StaticModel::linear(cs.rail, prep.seat_x(), cs.template.pad.stiffness, below);
    let ln_bounds = (
        setup.least_squares.lower_bound.ln(),
        setup.least_squares.upper_bound.ln(),
    );
    let settings = FitSettings {
        regularization: setup.least_squares.regularization,
        ..params.fit.clone()
    };
    let cv_settings = FitSettings {
        max_iterations: params.cv_max_iterations,
        ..settings.clone()
    };
    let k_folds = params.folds.min(prep.n_core()).max(2);
    let folds: Vec<usize> = prep.points.iter().map(|p| p.core_load % k_folds).collect();
    let mut stats = LoopStats::default();
    let mut ev = Evaluator::new(&prep, &base_model);

    let applied0 = Applied::default();
    let base_fit = fit(
        &mut ev,
        &base_model,
        &applied0.specs(&prep, ln_bounds),
        None,
        &settings,
    )?;
    stats.add(&base_fit, false);
    let base_cv = cross_validate(
        &mut ev,
        &base_fit,
        &folds,
        k_folds,
        &cv_settings,
        &mut stats,
    )?;
    let mut current = Scored {
        applied: applied0,
        fit: base_fit.clone(),
        cv_ms: base_cv,
        located: 0,
    };
    let mut rounds = Vec::new();
    let mut chosen: Vec<(ChosenEffect, Vec<usize>)> = Vec::new();
    let mut pruned: Vec<i64> = Vec::new();
    let stopped;
    loop {
        let round = rounds.len() + 1;
        let res = Residuals::new(&prep, &current.fit.predicted, &params.noise);
        let structure = structure_of(&res, &current.fit, &params.structure);
        let model_rms = res.rms();
        if !structure.any_structured {
            stopped = format!(
                "round {round}: no structure test flagged the residual at α = {} (Holm); nothing to explain",
                params.structure.significance
            );
            rounds.push(Round {
                round,
                structure,
                model_rms,
                model_cv_rms: None,
                rows: Vec::new(),
                accepted: None,
                decision: stopped.clone(),
            });
            break;
        }
        if round > params.max_rounds {
            stopped = format!("round limit {} reached", params.max_rounds);
            rounds.push(Round {
                round,
                structure,
                model_rms,
                model_cv_rms: Some(current.cv_ms.sqrt() * 1e-3),
                rows: Vec::new(),
                accepted: None,
                decision: stopped.clone(),
            });
            break;
        }
        let (cur_bic, cur_aic) = criteria(&current.fit, current.located);
        let model_cv_rms = Some(current.cv_ms.sqrt() * 1e-3);
        let mut rows = Vec::new();
        let mut best: Option<(usize, Scored, Vec<usize>)> = None;
        for cand in candidates {
            let rx = RoundCx {
                current: &current,
                criteria: (cur_bic, cur_aic),
                prep: &prep,
                ln_bounds,
                settings: &settings,
                cv_settings: &cv_settings,
                folds: (&folds, k_folds),
                params,
            };
            let (row, scored) = evaluate_candidate(cand, &rx, &mut ev, &mut stats)?;
            if let Some((s, loc)) = scored {
                if row.meets_margin && best.as_ref().is_none_or(|b| s.cv_ms < b.1.cv_ms) {
                    best = Some((rows.len(), s, loc));
                }
            }
            rows.push(row);
        }
        let decision;
        pruned.clear();
        let accepted = match best {
            Some((i, s, loc)) => {
                let row = &rows[i];
                decision = format!(
                    "added {}: held-out mean square −{:.1} % (≥ {:.1} % required), ΔBIC {:.1} (≤ {:.1} required)",
                    row.candidate,
                    100.0 * row.cv_reduction.unwrap_or(0.0),
                    100.0 * params.min_cv_reduction,
                    row.delta_bic.unwrap_or(0.0),
                    params.max_delta_bic
                );
                chosen.push((
                    ChosenEffect {
                        candidate: row.candidate.clone(),
                        round,
                        parameters: Vec::new(),
                        locations: row.locations.clone(),
                        cv_reduction: row.cv_reduction.unwrap_or(0.0),
                        delta_bic: row.delta_bic.unwrap_or(0.0),
                        rms_before_at_locations: None,
                        rms_after_at_locations: None,
                    },
                    loc,
                ));
                let name = row.candidate.clone();
                current = s;
                // A location whose parameter went to its null value when another was added
                // is no longer an effect: drop it and refit (the model is the same; the
                // parameter count is not).
                let zero = pruned_locations(&current, candidates);
                if !zero.is_empty() {
                    let mut applied = current.applied.clone();
                    for e in &mut applied.effects {
                        let gone: Vec<usize> = e
                            .located
                            .iter()
                            .copied()
                            .filter(|j| zero.contains(j))
                            .collect();
                        e.located.retain(|j| !gone.contains(j));
                        e.params
                            .retain(|p| p.seat.is_none_or(|j| !gone.contains(&j)));
                    }
                    applied.effects.retain(|e| !e.params.is_empty());
                    let specs = applied.specs(&prep, ln_bounds);
                    let f = fit(&mut ev, &current.fit.model, &specs, None, &settings)?;
                    stats.add(&f, false);
                    let cv =
                        cross_validate(&mut ev, &f, &folds, k_folds, &cv_settings, &mut stats)?;
                    current = Scored {
                        located: applied.n_located(),
                        applied,
                        fit: f,
                        cv_ms: cv,
                    };
                    for j in &zero {
                        pruned.push(prep.seat_number(*j).unwrap_or(-1));
                    }
                    chosen
                        .retain(|(_, loc)| loc.is_empty() || loc.iter().any(|j| !zero.contains(j)));
                }
                Some(name)
            }
            None => {
                decision = "no candidate beats the margin; stop".to_string();
                None
            }
        };
        let done = accepted.is_none();
        let decision = if pruned.is_empty() {
            decision
        } else {
            format!(
                "{decision}; the gap at seat(s) {pruned:?} went to 0 and was removed (model refitted)"
            )
        };
        rounds.push(Round {
            round,
            structure,
            model_rms,
            model_cv_rms,
            rows,
            accepted,
            decision: decision.clone(),
        });
        if done {
            stopped = format!("round {round}: {decision}");
            break;
        }
    }
    stats.rounds = rounds.len();
    let search = Search {
        chosen,
        rounds,
        stopped,
    };
    let report = assemble_report(&prep, &cal, &base_fit, &current, search, params, k_folds);
    Ok((report, stats))
}

fn structure_of(res: &Residuals, f: &FitOutcome, p: &StructureParams) -> StructureReport {
    let lev = f.leverage();
    test_structure(res, f.effective_params, lev.as_ref(), p)
}

/// What the greedy search ended with: the chosen effects (each with the locations its
/// parameters belong to), its rounds, and why it stopped.
struct Search {
    chosen: Vec<(ChosenEffect, Vec<usize>)>,
    rounds: Vec<Round>,
    stopped: String,
}

fn assemble_report(
    prep: &Prepared,
    cal: &dvti_fem::Calibration,
    base_fit: &FitOutcome,
    current: &Scored,
    search: Search,
    params: &LoopParams,
    k_folds: usize,
) -> LoopReport {
    let Search {
        chosen,
        rounds,
        stopped,
    } = search;
    let before = Residuals::new(prep, &base_fit.predicted, &params.noise);
    let after = Residuals::new(prep, &current.fit.predicted, &params.noise);
    let summary = |r: &Residuals| ErrorSummary {
        rms: r.rms(),
        max_abs: r.max_abs(),
        per_seat: r.per_seat(),
    };
    let params_now = effect_parameters(&current.fit, prep);
    let owners: Vec<&str> = current
        .fit
        .specs
        .iter()
        .filter(|s| !s.kind.is_stiffness())
        .map(|s| s.owner.as_str())
        .collect();
    let chosen: Vec<ChosenEffect> = chosen
        .into_iter()
        .map(|(mut c, loc)| {
            c.parameters = params_now
                .iter()
                .zip(&owners)
                .filter(|(p, owner)| belongs(&c.candidate, p, owner, &loc, prep))
                .map(|(p, _)| p.clone())
                .collect();
            if !c.locations.is_empty() {
                c.rms_before_at_locations = Some(before.rms_at(&c.locations));
                c.rms_after_at_locations = Some(after.rms_at(&c.locations));
            }
            c
        })
        .collect();
    let mut worst: Vec<(i64, f64)> = before.per_seat().iter().map(|s| (s.seat, s.rms)).collect();
    worst.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut seats: Vec<i64> = worst.iter().take(4).map(|w| w.0).collect();
    for c in &chosen {
        for s in &c.locations {
            if !seats.contains(s) {
                seats.push(*s);
            }
        }
    }
    let worst_seats = seats
        .iter()
        .map(|&s| WorstSeat {
            seat: s,
            rms_before: before.rms_at(&[s]),
            rms_after: after.rms_at(&[s]),
            before: before.lines(s),
            after: after.lines(s),
        })
        .collect();
    let nb = prep.n_boundary;
    let stiffness = (0..prep.n_core())
        .map(|r| SeatStiffness {
            seat: prep.core_seats[r],
            before: base_fit.model.below_pad[r + nb],
            after: current.fit.model.below_pad[r + nb],
        })
        .collect();
    let final_structure = structure_of(&after, &current.fit, &params.structure);
    LoopReport {
        n_points: prep.points.len(),
        n_seats: prep.n_core(),
        load_levels: prep.levels.clone(),
        noise_sd: params.noise.sd(),
        base: BaseCalibration {
            fem_rms: cal.rms_residual,
            fem_max_abs: cal.max_abs_residual,
            fem_converged: cal.converged,
            fem_reason: cal.reason.clone(),
            loop_rms: before.rms(),
            effective_params: base_fit.effective_params,
            loop_converged: base_fit.converged,
        },
        margin: Margin {
            min_cv_reduction: params.min_cv_reduction,
            max_delta_bic: params.max_delta_bic,
            folds: k_folds,
            cv_scheme: format!(
                "{k_folds}-fold over loaded seats (rail index mod {k_folds}), every load level of a seat's lines held out together; each fold refitted from the full-data optimum, effect locations held"
            ),
            parameter_count: "effective parameters tr((JᵀJ + αR)⁻¹JᵀJ) plus one per located seat".into(),
            significance: params.structure.significance,
        },
        rounds,
        chosen,
        reduction_factor: before.rms() / after.rms().max(f64::MIN_POSITIVE),
        map_before: before.map(),
        map_after: after.map(),
        before: summary(&before),
        after: summary(&after),
        worst_seats,
        final_structure,
        stiffness,
        stopped,
        final_model: current.fit.model.clone(),
    }
}

/// Located model seats whose parameters went to their null value in the current fit.
fn pruned_locations(current: &Scored, candidates: &[Candidate]) -> Vec<usize> {
    let mut zero = Vec::new();
    for e in &current.applied.effects {
        let Some(Effect::Static(effect)) = candidates
            .iter()
            .find(|c| c.name == e.name)
            .map(|c| &c.effect)
        else {
            continue;
        };
        let (specs, values): (Vec<_>, Vec<f64>) = current
            .fit
            .specs
            .iter()
            .zip(&current.fit.values)
            .filter(|(p, _)| p.owner == e.name)
            .map(|(p, v)| (p.clone(), *v))
            .unzip();
        zero.extend(effect.pruned(&specs, &values));
    }
    zero
}

/// Whether a final parameter belongs to a chosen effect (located effects: the parameters
/// at its seats).
fn belongs(
    candidate: &str,
    p: &crate::report::ParamEstimate,
    owner: &str,
    located: &[usize],
    prep: &Prepared,
) -> bool {
    owner == candidate
        && (located.is_empty()
            || located
                .iter()
                .any(|&j| prep.seat_number(j).is_some() && prep.seat_number(j) == p.seat))
}
