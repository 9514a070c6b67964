//! The `sum(…)` combinator: sources added on a common grid, and the warning when the sum
//! keeps less than its sources cover.

use super::signal_error;
use crate::diag::Diagnostic;
use crate::exec::ExecError;
use crate::format::significant;
use crate::ir::Geometry;
use crate::syntax::Span;
use dvti_signal::{resample_linear, sum_profiles, Profile};

/// Relative tolerance for two steps or grid offsets to count as equal.
const GRID_TOL: f64 = 1e-9;

/// The warning for a sum whose sources reach beyond the stretch they all cover: the sum
/// keeps only that stretch.
pub(super) fn sum_cut_warning(
    parts: &[Profile],
    sum: &Profile,
    g: &Geometry,
) -> Option<Diagnostic> {
    let tol = 0.5 * sum.step_m;
    let cut: Vec<String> = parts
        .iter()
        .enumerate()
        .filter(|(_, p)| p.start_m < sum.start_m - tol || p.end_m() > sum.end_m() + tol)
        .map(|(k, p)| {
            format!(
                "source {} covers {} … {} m",
                k + 1,
                significant(p.start_m, 6),
                significant(p.end_m(), 6)
            )
        })
        .collect();
    if cut.is_empty() {
        return None;
    }
    Some(
        Diagnostic::warning(
            "clamped",
            format!(
                "the sum keeps {} … {} m, the stretch every source covers ({}); the rest \
                 is dropped",
                significant(sum.start_m, 6),
                significant(sum.end_m(), 6),
                cut.join(", ")
            ),
        )
        .with_label(g.span, "sources of different extent")
        .with_help("cut the sources to a common stretch (`cut(source, from, to)`) to say so"),
    )
}

/// Sum on a common grid. Sources on one grid are added directly; otherwise each is linearly
/// resampled onto the finest step over the common overlap (the finest step, so no source is
/// decimated and aliased). Returns the sum and whether resampling was needed.
pub(super) fn sum(parts: &[Profile], span: Span) -> Result<(Profile, bool), ExecError> {
    let Some(first) = parts.first() else {
        return Err(ExecError::at(
            span,
            "empty_sum",
            "a sum of no sources",
            "list at least one source: `sum(sources = [a, b])`",
        ));
    };
    let same_grid = parts.iter().all(|p| {
        let off = (p.start_m - first.start_m) / first.step_m;
        (p.step_m - first.step_m).abs() <= GRID_TOL * first.step_m
            && (off - off.round()).abs() <= 1e-6
    });
    let start = parts.iter().map(|p| p.start_m).fold(f64::MIN, f64::max);
    let end = parts.iter().map(|p| p.end_m()).fold(f64::MAX, f64::min);
    if end <= start {
        let ranges: Vec<String> = parts
            .iter()
            .map(|p| format!("{} … {} m", p.start_m, p.end_m()))
            .collect();
        return Err(ExecError::at(
            span,
            "no_overlap",
            format!("the summed sources do not overlap: {}", ranges.join(", ")),
            "a sum covers the stretch every source covers; cut or shift the sources so they overlap",
        ));
    }
    if same_grid {
        let refs: Vec<&Profile> = parts.iter().collect();
        let p = sum_profiles(&refs).map_err(|e| signal_error(span, "geometry `sum`", e))?;
        return Ok((p, false));
    }
    let step = parts.iter().map(|p| p.step_m).fold(f64::MAX, f64::min);
    let count = ((end - start) / step + 1e-9).floor() as usize + 1;
    let mut grids = Vec::with_capacity(parts.len());
    for p in parts {
        grids.push(
            resample_linear(p, start, step, count)
                .map_err(|e| signal_error(span, "geometry `sum` (resampling)", e))?,
        );
    }
    let refs: Vec<&Profile> = grids.iter().collect();
    let p = sum_profiles(&refs).map_err(|e| signal_error(span, "geometry `sum`", e))?;
    Ok((p, true))
}
