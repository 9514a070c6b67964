//! Voided / hanging sleeper: a gap g ≥ 0 under the sleeper of one seat (the below-pad layer
//! carries no load until the sleeper has moved down by g; dvti-fem's gap support law).
//! Located by seat: seats are screened by a score test of a small gap and the best
//! `screen_seats` are fitted; each accepted round adds one voided seat.

use super::settings::{DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec};
use super::{needs_levels, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, param, LoopResult};
use crate::measured::{MappedPoint, Prepared};
use crate::params::{FemParam, ParamSpec};
use dvti_fem::linalg::cholesky_solve;
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "support_gap";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "max_gap",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(3e-3),
        example: "3 mm",
        doc: "largest gap",
    },
    SettingSpec {
        name: "initial_gap",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(0.1e-3),
        example: "0.1 mm",
        doc: "gap the fit starts from",
    },
    SettingSpec {
        name: "screen_seats",
        kind: K::Count { min: 1 },
        default: D::Count(3),
        example: "3",
        doc: "seats fitted after the score-test screening",
    },
    SettingSpec {
        name: "needs_load_levels",
        kind: K::Count { min: 1 },
        default: D::Count(2),
        example: "2",
        doc: "load levels needed: a gap is a load dependence",
    },
];

/// Settings of the voided-sleeper effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VoidSettings {
    /// Largest gap (m).
    pub max_gap: f64,
    /// Gap the fit starts from (m).
    pub initial_gap: f64,
    /// Seats fitted after screening.
    pub screen_seats: usize,
    /// Load levels needed: a gap is a load dependence; with one level it is confounded with
    /// a soft seat.
    pub needs_load_levels: usize,
}

impl VoidSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<VoidSettings> {
        Ok(VoidSettings {
            max_gap: s.number("max_gap")?,
            initial_gap: s.number("initial_gap")?,
            screen_seats: s.count("screen_seats")?,
            needs_load_levels: s.count("needs_load_levels")?,
        })
    }
}

impl StaticEffect for VoidSettings {
    fn validate(&self) -> LoopResult<()> {
        check_positive("void.max_gap", self.max_gap)?;
        if !(self.initial_gap > 0.0 && self.initial_gap < self.max_gap) {
            return Err(param("void.initial_gap", "must be in (0, max_gap)"));
        }
        if self.screen_seats == 0 {
            return Err(param("void.screen_seats", "must be >= 1"));
        }
        Ok(())
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        needs_levels(
            prep,
            self.needs_load_levels,
            "a gap is a load dependence; at one level it is a soft seat",
        )
    }

    fn repeatable(&self) -> bool {
        true
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        void_starts(self, cx).map(Ok)
    }

    fn pruned(&self, params: &[ParamSpec], values: &[f64]) -> Vec<usize> {
        params
            .iter()
            .zip(values)
            .filter_map(|(p, &v)| match p.kind {
                FemParam::GapMm(j) if v <= 1e-9 => Some(j),
                _ => None,
            })
            .collect()
    }
}

/// Score test of a small gap at every core seat without one: the gradient of the cost in
/// the gap (one-sided at g = 0) against its information after projecting out the current
/// parameters; the `screen_seats` best seats become starts.
fn void_starts(s: &VoidSettings, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Vec<EffectStart>> {
    let prep = cx.evaluator.prepared();
    let fit = cx.fit;
    let nb = prep.n_boundary;
    let current = cx.applied.located_of(cx.name);
    let seats: Vec<usize> = (nb..nb + prep.n_core())
        .filter(|j| !current.contains(j))
        .collect();
    let mut kinds: Vec<FemParam> = fit.specs.iter().map(|p| p.kind).collect();
    let npc = kinds.len();
    kinds.extend(seats.iter().map(|&j| FemParam::GapMm(j)));
    let np = kinds.len();
    let e = cx.evaluator.evaluate(&fit.model, &kinds, true)?;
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
    let mut starts = Vec::new();
    for &(stat, j) in scored.iter().take(s.screen_seats) {
        starts.extend(seat_starts(s, cx, j, stat / sigma2));
    }
    Ok(starts)
}

/// The three starts at seat j (a small gap on the fitted soft seat, and two deep gaps on a
/// seat as stiff as its neighbours).
fn seat_starts(s: &VoidSettings, cx: &ProposeCx<'_, '_>, j: usize, chi2: f64) -> Vec<EffectStart> {
    let prep = cx.evaluator.prepared();
    let fit = cx.fit;
    let nb = prep.n_boundary;
    let lowest = prep.levels.first().copied().unwrap_or(0.0);
    let seat = prep.seat_number(j).unwrap_or(-1);
    let param = ParamSpec::effect(
        cx.name,
        FemParam::GapMm(j),
        (0.0, s.max_gap * 1e3),
        ("gap", "mm"),
    )
    .at_seat(j);
    // Deflection under the seat at the lowest load (measured, else the mean maximum).
    let max_at = |pred: &dyn Fn(&MappedPoint) -> bool| {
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
    [
        (s.initial_gap, fit.model.below_pad[j]),
        ((0.35 * delta0).min(0.9 * s.max_gap), b_typical),
        ((0.7 * delta0).min(0.9 * s.max_gap), b_typical),
    ]
    .into_iter()
    .map(|(g0, b0)| {
        let mut model = fit.model.clone();
        model.gap[j] = g0;
        model.below_pad[j] = b0.max(fit.model.below_pad[j]);
        EffectStart {
            model,
            located: vec![j],
            params: vec![param.clone()],
            note: format!(
                "seat {seat} (score χ² {chi2:.1}), gap from {:.2} mm",
                g0 * 1e3
            ),
        }
    })
    .collect()
}
