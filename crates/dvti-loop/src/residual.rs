//! The residual (model − measured) at every measured point, organised by load level × loaded
//! seat × offset, with per-seat error statistics and residual maps for the report.

use crate::measured::{NoiseModel, Prepared};
use serde::Serialize;

/// Residual at one measured point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResidualPoint {
    /// Loaded seat number.
    pub loaded_seat: i64,
    /// Measured seat number.
    pub measured_seat: i64,
    /// Offset in seats.
    pub offset_index: usize,
    /// Offset (m).
    pub offset: f64,
    /// Wheel load (N).
    pub wheel_load: f64,
    /// Index of the wheel load among the levels.
    pub level: usize,
    /// Measured deflection (m).
    pub measured: f64,
    /// Simulated deflection (m).
    pub simulated: f64,
    /// Model − measured (m).
    pub residual: f64,
}

/// All residuals of one model against the data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residuals {
    /// Points in input order.
    pub points: Vec<ResidualPoint>,
    /// Wheel loads (N), ascending.
    pub levels: Vec<f64>,
    /// Core seat numbers, ascending rail order.
    pub seats: Vec<i64>,
    /// Largest offset in seats.
    pub max_offset: usize,
    /// Seat spacing (m).
    pub spacing: f64,
    /// Noise sd of the measurement (m).
    pub noise_sd: f64,
}

/// Error statistics of one seat's deflection lines (all load levels).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeatError {
    /// Loaded seat number.
    pub seat: i64,
    /// Number of points.
    pub n: usize,
    /// RMS residual (m).
    pub rms: f64,
    /// Largest |residual| (m).
    pub max_abs: f64,
}

/// Residual map: `values[level][seat][offset]` (m), None where not measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResidualMap {
    /// Wheel loads (N) of the first index.
    pub levels: Vec<f64>,
    /// Loaded seat numbers of the second index.
    pub seats: Vec<i64>,
    /// Offsets (m) of the third index.
    pub offsets: Vec<f64>,
    /// The residuals.
    pub values: Vec<Vec<Vec<Option<f64>>>>,
}

/// A deflection line: measured and simulated at each offset of one seat and load level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Line {
    /// Loaded seat number.
    pub seat: i64,
    /// Wheel load (N).
    pub wheel_load: f64,
    /// Offsets (m).
    pub offsets: Vec<f64>,
    /// Measured (m).
    pub measured: Vec<f64>,
    /// Simulated (m).
    pub simulated: Vec<f64>,
}

/// RMS and max |·| of values.
pub fn rms_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut s, mut m, mut n) = (0.0, 0.0f64, 0usize);
    for x in v {
        s += x * x;
        m = m.max(x.abs());
        n += 1;
    }
    ((s / n.max(1) as f64).sqrt(), m)
}

impl Residuals {
    /// Residuals of `simulated` (m, point order) against the prepared data.
    pub fn new(prep: &Prepared, simulated: &[f64], noise: &NoiseModel) -> Residuals {
        let points = prep
            .points
            .iter()
            .zip(simulated)
            .map(|(p, &s)| ResidualPoint {
                loaded_seat: p.loaded_seat,
                measured_seat: p.measured_seat,
                offset_index: p.offset_index,
                offset: p.offset_index as f64 * prep.spacing,
                wheel_load: p.force,
                level: p.level,
                measured: p.measured,
                simulated: s,
                residual: s - p.measured,
            })
            .collect();
        Residuals {
            points,
            levels: prep.levels.clone(),
            seats: prep.core_seats.clone(),
            max_offset: prep.max_offset,
            spacing: prep.spacing,
            noise_sd: noise.sd(),
        }
    }

    /// RMS residual (m).
    pub fn rms(&self) -> f64 {
        rms_max(self.points.iter().map(|p| p.residual)).0
    }

    /// Largest |residual| (m).
    pub fn max_abs(&self) -> f64 {
        rms_max(self.points.iter().map(|p| p.residual)).1
    }

    /// Per loaded seat (ascending), over all load levels; seats without points are left out.
    pub fn per_seat(&self) -> Vec<SeatError> {
        let mut acc: std::collections::BTreeMap<i64, Vec<f64>> = Default::default();
        for p in &self.points {
            acc.entry(p.loaded_seat).or_default().push(p.residual);
        }
        acc.into_iter()
            .map(|(seat, v)| {
                let (rms, max_abs) = rms_max(v.iter().copied());
                SeatError {
                    seat,
                    n: v.len(),
                    rms,
                    max_abs,
                }
            })
            .collect()
    }

    /// RMS over the lines of the given loaded seats (m); NaN if none has points.
    pub fn rms_at(&self, seats: &[i64]) -> f64 {
        let v: Vec<f64> = self
            .points
            .iter()
            .filter(|p| seats.contains(&p.loaded_seat))
            .map(|p| p.residual)
            .collect();
        if v.is_empty() {
            f64::NAN
        } else {
            rms_max(v.into_iter()).0
        }
    }

    /// The residual map (level × seat × offset).
    pub fn map(&self) -> ResidualMap {
        let mut values =
            vec![vec![vec![None; self.max_offset + 1]; self.seats.len()]; self.levels.len()];
        for p in &self.points {
            if let Ok(s) = self.seats.binary_search(&p.loaded_seat) {
                if let Some(slot) = values
                    .get_mut(p.level)
                    .and_then(|l| l.get_mut(s))
                    .and_then(|r| r.get_mut(p.offset_index))
                {
                    *slot = Some(p.residual);
                }
            }
        }
        ResidualMap {
            levels: self.levels.clone(),
            seats: self.seats.clone(),
            offsets: (0..=self.max_offset)
                .map(|k| k as f64 * self.spacing)
                .collect(),
            values,
        }
    }

    /// Deflection lines of one seat, one per load level with points.
    pub fn lines(&self, seat: i64) -> Vec<Line> {
        let mut out = Vec::new();
        for (level, &w) in self.levels.iter().enumerate() {
            let mut pts: Vec<&ResidualPoint> = self
                .points
                .iter()
                .filter(|p| p.loaded_seat == seat && p.level == level)
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by_key(|p| p.offset_index);
            out.push(Line {
                seat,
                wheel_load: w,
                offsets: pts.iter().map(|p| p.offset).collect(),
                measured: pts.iter().map(|p| p.measured).collect(),
                simulated: pts.iter().map(|p| p.simulated).collect(),
            });
        }
        out
    }

    /// Residual sequences for the whiteness tests: along each deflection line (by offset)
    /// or along the seats (by loaded seat, for each offset and level). Each sequence holds
    /// point indices in order; a gap in the seats (unmeasured lines) splits a sequence.
    pub fn sequences(&self, along_lines: bool) -> Vec<Vec<usize>> {
        let mut groups: std::collections::BTreeMap<(usize, i64), Vec<usize>> = Default::default();
        for (i, p) in self.points.iter().enumerate() {
            let key = if along_lines {
                (p.level, p.loaded_seat)
            } else {
                (p.level, p.offset_index as i64)
            };
            groups.entry(key).or_default().push(i);
        }
        let mut out = Vec::new();
        for (_, mut idx) in groups {
            if along_lines {
                idx.sort_by_key(|&i| self.points[i].offset_index);
                out.push(idx);
            } else {
                idx.sort_by_key(|&i| self.points[i].loaded_seat);
                let mut seq: Vec<usize> = Vec::new();
                for i in idx {
                    if let Some(&last) = seq.last() {
                        let gap = self.points[i].loaded_seat - self.points[last].loaded_seat;
                        if gap != 2 && gap != -2 {
                            out.push(std::mem::take(&mut seq));
                        }
                    }
                    seq.push(i);
                }
                out.push(seq);
            }
        }
        out.retain(|s| !s.is_empty());
        out
    }
}
