//! Where a geometry expression's profile will lie, known before it is evaluated: from the IR
//! for synthesised sources, from the positions of the files for recorded ones, and through
//! `sum`, `cut` and `ramp` with the same grid arithmetic as the evaluation. The run frame is
//! planned from it, so stages that only need the extent (the modal track's range) do not
//! depend on the profile's values: two realisations of one spectrum share one modal track.
//! The simulation checks that the evaluated profile lies exactly there.

use super::files::{read_excitation_file, read_wagon_file};
use crate::ir::{Geometry, GeometryKind};
use dvti_signal::Profile;
use serde::Serialize;

/// Relative tolerance for two steps or grid offsets to count as equal (as the evaluation's).
const GRID_TOL: f64 = 1e-9;

/// A profile's grid: first sample, step and sample count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Grid {
    /// Position of the first sample, m.
    pub start_m: f64,
    /// Sample spacing, m.
    pub step_m: f64,
    /// Number of samples.
    pub samples: usize,
}

impl Grid {
    /// The grid of a profile.
    pub fn of(p: &Profile) -> Grid {
        Grid {
            start_m: p.start_m,
            step_m: p.step_m,
            samples: p.len(),
        }
    }

    /// Position of the last sample, m, computed as [`Profile::end_m`] computes it.
    pub fn end_m(&self) -> f64 {
        self.start_m + self.step_m * self.samples.saturating_sub(1) as f64
    }

    /// (first, last) sample position, m.
    pub fn range(&self) -> (f64, f64) {
        (self.start_m, self.end_m())
    }
}

/// The grid the profile of `g` will have; `None` when its evaluation will fail (the geometry
/// stage reports why) or a file cannot be read.
pub fn extent(g: &Geometry) -> Option<Grid> {
    match &g.kind {
        GeometryKind::Psd { length, step, .. } => {
            let ok = length.is_finite() && step.is_finite() && *length > 0.0 && *step > 0.0;
            ok.then(|| Grid {
                start_m: 0.0,
                step_m: *step,
                samples: (length / step + 1e-9).floor() as usize + 1,
            })
        }
        GeometryKind::Wagon { file, .. } => {
            let (data, step) = read_wagon_file(file).ok()?;
            Some(Grid {
                start_m: *data.position_m.first()?,
                step_m: step,
                samples: data.len(),
            })
        }
        GeometryKind::Excitation { file } => {
            let (ex, step) = read_excitation_file(file).ok()?;
            Some(Grid {
                start_m: *ex.table.s_m.first()?,
                step_m: step,
                samples: ex.table.vertical_m.len(),
            })
        }
        GeometryKind::ScaleSd { source, .. } => extent(source),
        GeometryKind::Ramp { source, length } => {
            let s = extent(source)?;
            (*length <= s.end_m() - s.start_m).then_some(s)
        }
        GeometryKind::Cut { source, from, to } => cut(extent(source)?, *from, *to),
        GeometryKind::Sum(parts) => {
            let grids: Option<Vec<Grid>> = parts.iter().map(extent).collect();
            sum(&grids?)
        }
    }
}

/// The grid of `cut(source, from, to)` (dvti_signal::cut's index arithmetic).
fn cut(p: Grid, from_m: f64, to_m: f64) -> Option<Grid> {
    if !(from_m.is_finite() && to_m.is_finite() && to_m > from_m) {
        return None;
    }
    let tol = 1e-6 * p.step_m;
    if from_m < p.start_m - tol || to_m > p.end_m() + tol {
        return None;
    }
    let i0 = ((from_m - p.start_m) / p.step_m - 1e-6).ceil().max(0.0) as usize;
    let i1 = ((to_m - p.start_m) / p.step_m + 1e-6).floor() as usize;
    let i1 = i1.min(p.samples.saturating_sub(1));
    let samples = if i0 <= i1 && i1 < p.samples {
        i1 - i0 + 1
    } else {
        0
    };
    (samples >= 2).then_some(Grid {
        start_m: p.start_m + i0 as f64 * p.step_m,
        step_m: p.step_m,
        samples,
    })
}

/// The grid of a sum (the evaluation's `sum`: on a common grid the overlap, otherwise the
/// overlap resampled at the finest step).
fn sum(parts: &[Grid]) -> Option<Grid> {
    let first = parts.first()?;
    let same_grid = parts.iter().all(|p| {
        let off = (p.start_m - first.start_m) / first.step_m;
        (p.step_m - first.step_m).abs() <= GRID_TOL * first.step_m
            && (off - off.round()).abs() <= 1e-6
    });
    let start = parts.iter().map(|p| p.start_m).fold(f64::MIN, f64::max);
    let end = parts.iter().map(Grid::end_m).fold(f64::MAX, f64::min);
    if end <= start {
        return None;
    }
    if same_grid {
        // dvti_signal::sum_profiles: start and end folded from the first profile.
        let (mut s, mut e) = (first.start_m, first.end_m());
        for p in parts {
            s = s.max(p.start_m);
            e = e.min(p.end_m());
        }
        let step = first.step_m;
        return Some(Grid {
            start_m: s,
            step_m: step,
            samples: ((e - s) / step).round() as usize + 1,
        });
    }
    let step = parts.iter().map(|p| p.step_m).fold(f64::MAX, f64::min);
    Some(Grid {
        start_m: start,
        step_m: step,
        samples: ((end - start) / step + 1e-9).floor() as usize + 1,
    })
}
