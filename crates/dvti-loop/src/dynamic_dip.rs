//! The dipped-joint candidate of the dynamic loop: a local dip of the rail ([`RailDip`]:
//! start x0, depth d, length L) fitted against a [`WheelLoadModel`] that can take a rail
//! irregularity, on top of the model chosen so far (its wheel excitation is kept).
//!
//! Search:
//! 1. Location: the residual's largest mean square over a centred 10 ms window gives the
//!    time t*; the measured wheel is then at x* = `wheel_position(t*)`.
//! 2. Screening, per declared length L: ONE run with the dip at x* − L/2 and a reference
//!    depth (a quarter of the largest depth at 1 m, scaled by L² so every length's run has
//!    the same entry curvature 2π²d/L²); the response to a dip starting k samples of travel
//!    later is taken as the same response k samples later (the track is nearly uniform
//!    along the run), its depth by linear least squares (the response of a shallow dip is
//!    nearly linear in its depth), at `position_grid` starts in
//!    [x* − 1.25·L − 0.1, x* + 0.25·L + 0.1] m (the load responds inside the dip and
//!    shortly after it). The load answers at the dip's entry and exit, so the SSE is sharp
//!    in L: the default grid steps by 2^(1/12) ≈ 6 % (a 20 % step misplaces the exit
//!    transient and a short shallow dip fitting only the entry wins).
//! 3. Refinement on the full model: Nelder–Mead on (x0, ln L), depth linearised about the
//!    screened depth, L kept in [shortest/2, longest·2].
//! 4. Depth by golden section on the full model in [0, max_depth] (the null competes), its
//!    95 % interval by profile likelihood (SSE ≤ SSE_min·(1 + 3.84/(n − 2))).
//! 5. Held-out error: short contiguous time blocks (`cv_block`) dealt to the folds in turn,
//!    start and length held, depth refitted; ΔBIC and ΔAIC with 3 parameters.
//!
//! A fit whose depth reaches `max_depth` or whose length ends at its bound is
//! `NotConverged` and never added; a failed model run makes the row `Failed` with the error.

use crate::dynamic_loop::DynamicParams;
use crate::effects::dynamic::{DippedJointSettings, RailDip, WheelLoadModel};
use crate::error::LoopError;
use crate::report::{EvidenceRow, ParamEstimate, RowStatus};
use crate::stats::{profile_bound, profile_limit};
use serde::Serialize;
use std::collections::BTreeMap;

/// The fitted rail dip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DipEstimate {
    /// The dip (start, depth, length; run coordinates, m).
    pub dip: RailDip,
    /// Profile-likelihood 95 % interval of the depth (m).
    pub depth_interval: (f64, f64),
    /// Time of the residual's largest local mean square that located it (s).
    pub located_at_time: f64,
    /// Position of the measured wheel at that time (m, run coordinates).
    pub located_at_x: f64,
}

/// Why a dip fit stopped.
pub(crate) enum DipStop {
    /// The model cannot take a rail irregularity (or has no track coordinates).
    Unsupported,
    /// A model run failed.
    Failed(LoopError),
}

impl From<LoopError> for DipStop {
    fn from(e: LoopError) -> Self {
        DipStop::Failed(e)
    }
}

type DipResult<T> = Result<T, DipStop>;

/// Samples kept in the dip cache at most (as the flat's cache).
const MAX_CACHED_SAMPLES: usize = 8_000_000;
const PHI: f64 = 0.618_033_988_749_894_9;

/// Fitting state: the model, the data, the current model's wheel excitation and prediction.
pub(crate) struct DipFitter<'a> {
    pub model: &'a dyn WheelLoadModel,
    pub measured: &'a [f64],
    pub sample_rate: f64,
    pub excitation: &'a [f64],
    pub current: &'a [f64],
    pub settings: &'a DippedJointSettings,
    pub runs: usize,
    pub reused: usize,
    cache: BTreeMap<[u64; 3], Vec<f64>>,
}

/// Golden-section minimum of `f` on [a, b]: (x, f(x), ended at an edge of the bracket).
fn golden(
    mut f: impl FnMut(f64) -> DipResult<f64>,
    a0: f64,
    b0: f64,
    steps: usize,
) -> DipResult<(f64, f64, bool)> {
    let (mut a, mut b) = (a0, b0);
    let mut c = b - PHI * (b - a);
    let mut d = a + PHI * (b - a);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    for _ in 0..steps {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - PHI * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + PHI * (b - a);
            fd = f(d)?;
        }
    }
    let (x, fx) = if fc < fd { (c, fc) } else { (d, fd) };
    let edge = (x - a0).abs().min((b0 - x).abs()) < 0.02 * (b0 - a0).abs();
    Ok((x, fx, edge))
}

impl<'a> DipFitter<'a> {
    pub fn new(
        model: &'a dyn WheelLoadModel,
        measured: &'a [f64],
        sample_rate: f64,
        excitation: &'a [f64],
        current: &'a [f64],
        settings: &'a DippedJointSettings,
    ) -> Self {
        DipFitter {
            model,
            measured,
            sample_rate,
            excitation,
            current,
            settings,
            runs: 0,
            reused: 0,
            cache: BTreeMap::new(),
        }
    }

    /// Prediction with `dip` on top of the current model (depth 0: the current model).
    fn predict(&mut self, dip: &RailDip) -> DipResult<Vec<f64>> {
        let n = self.measured.len();
        if dip.depth == 0.0 {
            return Ok(self.current.to_vec());
        }
        let key = [dip.x0.to_bits(), dip.depth.to_bits(), dip.length.to_bits()];
        if let Some(y) = self.cache.get(&key) {
            self.reused += 1;
            return Ok(y.clone());
        }
        self.runs += 1;
        let y = self
            .model
            .wheel_load_with_rail_dip(self.excitation, dip, self.sample_rate)?
            .ok_or(DipStop::Unsupported)?;
        if y.len() != n {
            return Err(LoopError::WheelLoadModel(format!(
                "returned {} samples for {n} with a rail dip",
                y.len()
            ))
            .into());
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(LoopError::WheelLoadModel(format!(
                "sample {i} of the prediction with a rail dip is not finite"
            ))
            .into());
        }
        if (self.cache.len() + 1) * n <= MAX_CACHED_SAMPLES {
            self.cache.insert(key, y.clone());
        }
        Ok(y)
    }

    fn sse(&mut self, dip: &RailDip, mask: Option<&[bool]>) -> DipResult<f64> {
        let y = self.predict(dip)?;
        Ok(y.iter()
            .zip(self.measured)
            .enumerate()
            .filter(|(i, _)| mask.is_none_or(|m| m[*i]))
            .map(|(_, (a, b))| (a - b) * (a - b))
            .sum())
    }

    /// Depth linearised about `d_ref` at (x0, L): (depth, SSE of the linear prediction).
    fn screen(&mut self, x0: f64, length: f64, d_ref: f64) -> DipResult<(f64, f64)> {
        let y = self.predict(&RailDip {
            x0,
            depth: d_ref,
            length,
        })?;
        let (mut rr, mut re) = (0.0, 0.0);
        for ((yi, ci), mi) in y.iter().zip(self.current).zip(self.measured) {
            let r = yi - ci;
            rr += r * r;
            re += r * (mi - ci);
        }
        let scale = if rr > 0.0 { re / rr } else { 0.0 };
        let d = (scale * d_ref).clamp(0.0, self.settings.max_depth);
        let k = d / d_ref;
        let sse = y
            .iter()
            .zip(self.current)
            .zip(self.measured)
            .map(|((yi, ci), mi)| {
                let e = ci + k * (yi - ci) - mi;
                e * e
            })
            .sum();
        Ok((d, sse))
    }

    /// Shift screening at length L: ONE run with the dip at `x_ref` and depth `d_ref`; the
    /// response to a dip starting k samples of travel later is taken as the same response
    /// k samples later (the track is nearly uniform along the run), its depth by linear
    /// least squares. Returns (x0, depth, SSE) of the best of `count` starts on [a, b].
    fn screen_shifts(
        &mut self,
        length: f64,
        x_ref: f64,
        d_ref: f64,
        (a, b, count): (f64, f64, usize),
        travel_per_sample: f64,
    ) -> DipResult<(f64, f64, f64)> {
        let y = self.predict(&RailDip {
            x0: x_ref,
            depth: d_ref,
            length,
        })?;
        let r: Vec<f64> = y.iter().zip(self.current).map(|(a, b)| a - b).collect();
        let e: Vec<f64> = self
            .measured
            .iter()
            .zip(self.current)
            .map(|(m, c)| m - c)
            .collect();
        let ee: f64 = e.iter().map(|v| v * v).sum();
        let n = r.len() as i64;
        let kmax = self.settings.max_depth / d_ref;
        let mut best = (x_ref, 0.0, ee);
        for j in 0..count {
            let x0 = a + (b - a) * j as f64 / (count - 1).max(1) as f64;
            let k = ((x0 - x_ref) / travel_per_sample).round() as i64;
            // r shifted by k: r_k(t) = r(t − k), zero outside.
            let (t0, t1) = (k.max(0), (n + k).min(n));
            let (mut rr, mut re) = (0.0, 0.0);
            for t in t0..t1 {
                let v = r[(t - k) as usize];
                rr += v * v;
                re += v * e[t as usize];
            }
            if rr <= 0.0 {
                continue;
            }
            let scale = (re / rr).clamp(0.0, kmax);
            let sse = ee - 2.0 * scale * re + scale * scale * rr;
            if sse < best.2 {
                best = (x_ref + k as f64 * travel_per_sample, scale * d_ref, sse);
            }
        }
        Ok(best)
    }

    /// Golden-section depth at (x0, L) on the full model; the null competes.
    fn depth(&mut self, x0: f64, length: f64, mask: Option<&[bool]>) -> DipResult<(f64, f64)> {
        let steps = self.settings.depth_steps;
        let max = self.settings.max_depth;
        let (d, e, _) = golden(
            |d| {
                self.sse(
                    &RailDip {
                        x0,
                        depth: d,
                        length,
                    },
                    mask,
                )
            },
            0.0,
            max,
            steps,
        )?;
        let e0 = self.sse(
            &RailDip {
                x0,
                depth: 0.0,
                length,
            },
            mask,
        )?;
        Ok(if e0 <= e { (0.0, e0) } else { (d, e) })
    }
}

/// Nelder–Mead minimum of `f` in 2-D from `p0` with initial steps `step`, at most `evals`
/// evaluations (stops earlier when the simplex is below 1e-3 of its initial size).
fn nelder_mead(
    f: &mut impl FnMut([f64; 2]) -> DipResult<f64>,
    p0: [f64; 2],
    step: [f64; 2],
    evals: usize,
) -> DipResult<[f64; 2]> {
    let mut v = [p0, [p0[0] + step[0], p0[1]], [p0[0], p0[1] + step[1]]];
    let mut fv = [f(v[0])?, f(v[1])?, f(v[2])?];
    let mut used = 3;
    let comb =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    while used < evals {
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&i, &j| fv[i].total_cmp(&fv[j]));
        v = [v[idx[0]], v[idx[1]], v[idx[2]]];
        fv = [fv[idx[0]], fv[idx[1]], fv[idx[2]]];
        let size = (0..2)
            .map(|k| ((v[1][k] - v[0][k]).abs().max((v[2][k] - v[0][k]).abs())) / step[k])
            .fold(0.0f64, f64::max);
        if size < 1e-3 {
            break;
        }
        let c = comb(v[0], v[1], 0.5);
        let xr = comb(c, v[2], -1.0);
        let fr = f(xr)?;
        used += 1;
        if fr < fv[0] {
            let xe = comb(c, v[2], -2.0);
            let fe = f(xe)?;
            used += 1;
            if fe < fr {
                v[2] = xe;
                fv[2] = fe;
            } else {
                v[2] = xr;
                fv[2] = fr;
            }
        } else if fr < fv[1] {
            v[2] = xr;
            fv[2] = fr;
        } else {
            let xc = if fr < fv[2] {
                comb(c, xr, 0.5)
            } else {
                comb(c, v[2], 0.5)
            };
            let fc = f(xc)?;
            used += 1;
            if fc < fv[2].min(fr) {
                v[2] = xc;
                fv[2] = fc;
            } else {
                for i in 1..3 {
                    v[i] = comb(v[0], v[i], 0.5);
                    fv[i] = f(v[i])?;
                    used += 1;
                }
            }
        }
    }
    let i = (0..3).min_by(|&i, &j| fv[i].total_cmp(&fv[j])).unwrap_or(0);
    Ok(v[i])
}

/// A fitted dip row and, if it beats the margin, the estimate and its prediction.
pub(crate) struct DipOutcome {
    pub estimate: Option<(DipEstimate, Vec<f64>)>,
}

/// Fits the dip into `row` (status, scores, parameters, verdict). `flagged`: the local-
/// transient test flags the current residual. Errors of model runs become a `Failed` row;
/// `Err(DipStop::Unsupported)` leaves the row to the caller.
pub(crate) fn fit_dip(
    fitter: &mut DipFitter<'_>,
    params: &DynamicParams,
    travel_per_sample: f64,
    flagged: bool,
    row: &mut EvidenceRow,
) -> Result<DipOutcome, DipStop> {
    match fit_inner(fitter, params, travel_per_sample, flagged, row) {
        Err(DipStop::Failed(e)) => {
            row.status = RowStatus::Failed;
            row.meets_margin = false;
            row.verdict = format!("the dip fit failed: {e}");
            Ok(DipOutcome { estimate: None })
        }
        other => other,
    }
}

fn fit_inner(
    f: &mut DipFitter<'_>,
    params: &DynamicParams,
    travel_per_sample: f64,
    flagged: bool,
    row: &mut EvidenceRow,
) -> Result<DipOutcome, DipStop> {
    let s = f.settings;
    let n = f.measured.len();
    let fs = f.sample_rate;
    let nf = n as f64;
    // Locate: largest mean square of the current residual over a centred 10 ms window.
    let w = ((0.01 * fs).round() as usize).clamp(1, n);
    let e2: Vec<f64> = f
        .current
        .iter()
        .zip(f.measured)
        .map(|(a, b)| (a - b) * (a - b))
        .collect();
    let sse0: f64 = e2.iter().sum();
    let mut acc: f64 = e2[..w].iter().sum();
    let mut best_i = (acc, 0usize);
    for i in w..n {
        acc += e2[i] - e2[i - w];
        if acc > best_i.0 {
            best_i = (acc, i + 1 - w);
        }
    }
    let t_star = (best_i.1 as f64 + 0.5 * w as f64) / fs;
    // Dominance: the largest window against every window farther than two longest dips of
    // travel (its own entry/exit and the same bogie's other wheelset stay inside).
    let longest = s.lengths.iter().copied().fold(0.0f64, f64::max);
    let excl = ((2.0 * longest / travel_per_sample).ceil() as usize).max(w);
    let mut acc2: f64 = e2[..w].iter().sum();
    let mut next = 0.0f64;
    for i in w..=n {
        let start = i - w;
        if start.abs_diff(best_i.1) > excl {
            next = next.max(acc2);
        }
        if i < n {
            acc2 += e2[i] - e2[i - w];
        }
    }
    let dominance = if next > 0.0 {
        best_i.0 / next
    } else {
        f64::INFINITY
    };
    let x_star = f.model.wheel_position(t_star).ok_or(DipStop::Unsupported)?;
    if !x_star.is_finite() {
        return Err(LoopError::WheelLoadModel(format!(
            "the wheel position at t = {t_star} s is not finite"
        ))
        .into());
    }
    // Screening: per length one run, every start by shifting its response.
    let mut lengths = s.lengths.clone();
    lengths.sort_by(f64::total_cmp);
    lengths.dedup();
    // Reference depth: a quarter of the largest depth at 1 m, scaled by L² below (equal
    // entry curvature 2π²d/L², so the short dips' runs stay in the same load range).
    let d_ref0 = 0.25 * s.max_depth;
    let h = travel_per_sample;
    let mut best = (0usize, x_star, 0.0, f64::INFINITY); // (length index, x0, depth, sse)
    for (li, &l) in lengths.iter().enumerate() {
        let range = (
            x_star - 1.25 * l - 0.1,
            x_star + 0.25 * l + 0.1,
            s.position_grid,
        );
        let d_ref = d_ref0 * (l * l).min(1.0);
        let (x0, d, e) = f.screen_shifts(l, x_star - 0.5 * l, d_ref, range, h)?;
        if e < best.3 {
            best = (li, x0, d, e);
        }
    }
    let (li, x_grid, d_lin, _) = best;
    let d_ref = if d_lin > 1e-3 * s.max_depth {
        d_lin
    } else {
        d_ref0 * (lengths[li] * lengths[li]).min(1.0)
    };
    // Refinement on the full model (depth linearised about d_ref): Nelder–Mead on
    // (x0, ln L), L kept inside [shortest/2, longest·2].
    let (u_lo, u_hi) = (
        (0.5 * lengths[0]).ln(),
        (2.0 * lengths[lengths.len() - 1]).ln(),
    );
    let mut cost = |p: [f64; 2]| -> DipResult<f64> {
        let u = p[1].clamp(u_lo, u_hi);
        f.screen(p[0], u.exp(), d_ref).map(|v| v.1)
    };
    let u0 = lengths[li].ln();
    let p = nelder_mead(&mut cost, [x_grid, u0], [0.05, 0.15], 60)?;
    let u = p[1].clamp(u_lo, u_hi);
    let x0 = p[0];
    let length = u.exp();
    let edge_l = (u - u_lo).abs() < 0.01 || (u_hi - u).abs() < 0.01;
    let edge_x = (x0 - x_star).abs() > 1.5 * lengths[lengths.len() - 1] + 0.5;
    // Depth on the full model, then its interval.
    let (depth, sse1) = f.depth(x0, length, None)?;
    let dip = RailDip { x0, depth, length };
    let limit = profile_limit(sse1, n);
    let mut bound = |toward: f64| -> DipResult<f64> {
        profile_bound(depth, toward, limit, 16, |d| {
            f.sse(&RailDip { depth: d, ..dip }, None)
        })
    };
    let lower = bound(0.0)?;
    let upper = bound(s.max_depth)?;
    // Held-out error: short blocks dealt to the folds in turn (start, length held).
    let block = ((s.cv_block * fs).round() as usize).max(1);
    let fold: Vec<usize> = (0..n).map(|i| (i / block) % params.folds).collect();
    let mut cv_sse = 0.0;
    for g in 0..params.folds {
        let train: Vec<bool> = fold.iter().map(|&h| h != g).collect();
        let (d, _) = f.depth(x0, length, Some(&train))?;
        let y = f.predict(&RailDip { depth: d, ..dip })?;
        cv_sse += y
            .iter()
            .zip(f.measured)
            .zip(&train)
            .filter(|(_, t)| !**t)
            .map(|((a, b), _)| (a - b) * (a - b))
            .sum::<f64>();
    }
    let cv_ms = cv_sse / nf;
    let reduction = 1.0 - cv_ms / (sse0 / nf).max(f64::MIN_POSITIVE);
    let ratio = (sse1 / sse0.max(f64::MIN_POSITIVE)).max(1e-300).ln();
    let dbic = nf * ratio + 3.0 * nf.ln();
    let daic = nf * ratio + 6.0;
    let at_depth_bound = depth >= s.max_depth;
    let not_converged = at_depth_bound || edge_x || edge_l;
    row.status = if not_converged {
        RowStatus::NotConverged
    } else {
        RowStatus::Fitted
    };
    row.rms = Some((sse1 / nf).sqrt());
    row.cv_rms = Some(cv_ms.sqrt());
    row.cv_reduction = Some(reduction);
    row.delta_bic = Some(dbic);
    row.delta_aic = Some(daic);
    row.effective_params = Some(3.0);
    let fixed = |name: &str, unit: &str, v: f64, at_bound: bool| ParamEstimate {
        name: name.into(),
        unit: unit.into(),
        value: v,
        lower: v,
        upper: v,
        at_bound,
        seat: None,
    };
    row.parameters = vec![
        fixed("x0", "m", x0, edge_x),
        ParamEstimate {
            name: "depth".into(),
            unit: "mm".into(),
            value: depth * 1e3,
            lower: lower * 1e3,
            upper: upper * 1e3,
            at_bound: depth <= 0.0 || at_depth_bound,
            seat: None,
        },
        fixed("length", "m", length, edge_l),
    ];
    let dominant = dominance >= s.min_dominance;
    row.meets_margin = flagged
        && dominant
        && !not_converged
        && reduction >= params.min_cv_reduction
        && dbic <= params.max_delta_bic
        && depth > 0.0;
    let why_not = if not_converged {
        format!(
            " (not converged: {})",
            [
                (at_depth_bound, "depth at its largest value"),
                (edge_x, "start at the edge of its bracket"),
                (edge_l, "length at the edge of its bracket"),
            ]
            .iter()
            .filter(|(b, _)| *b)
            .map(|(_, t)| *t)
            .collect::<Vec<_>>()
            .join(", ")
        )
    } else if !flagged {
        " (no local transient flagged)".into()
    } else if !dominant {
        format!(
            " (not one local event: the largest burst is only {dominance:.1}× the next one more \
             than {:.1} m of travel away; {:.1}× required)",
            excl as f64 * travel_per_sample,
            s.min_dominance
        )
    } else {
        String::new()
    };
    row.verdict = format!(
        "{}: x0 {x0:.3} m, depth {:.3} mm [{:.3}, {:.3}], length {length:.3} m, held-out mean square {:+.1} %, ΔBIC {dbic:.1}{why_not}",
        if row.meets_margin { "beats the margin" } else { "not justified" },
        depth * 1e3,
        lower * 1e3,
        upper * 1e3,
        -100.0 * reduction,
    );
    let estimate = if row.meets_margin {
        let y = f.predict(&dip)?;
        Some((
            DipEstimate {
                dip,
                depth_interval: (lower, upper),
                located_at_time: t_star,
                located_at_x: x_star,
            },
            y,
        ))
    } else {
        None
    };
    Ok(DipOutcome { estimate })
}
