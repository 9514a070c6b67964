//! Benkelman deflection lines in memory, their validation and the Table 17 statistics.
//!
//! Seat numbers are the dissertation's "Z" numbers: odd on one rail, even on the other, so
//! neighbouring seats of one rail differ by 2. A point says: with the wheel on
//! `loaded_seat`, the rail over `measured_seat` (at `offset` from it) deflected by
//! `deflection`. The root crate's reader builds these from the CSV files (FORMATS.md §1) and
//! maps a point index in an error back to file:line.

use crate::error::{FemError, FemResult};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One measured deflection value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeflectionPoint {
    /// Seat under the quasi-static wheel (Z number).
    pub loaded_seat: i64,
    /// Seat whose rail deflection was read (Z number, same rail).
    pub measured_seat: i64,
    /// Distance between the two seats (m, ≥ 0).
    pub offset: f64,
    /// Rail deflection (m, positive downward).
    pub deflection: f64,
    /// Wheel load of this reading (N, > 0).
    pub wheel_load: f64,
}

/// A validated set of deflection lines of one rail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeflectionData {
    /// The points, in input order.
    pub points: Vec<DeflectionPoint>,
    /// Nominal seat spacing (m).
    pub spacing: f64,
    /// Lowest seat number that occurs (loaded or measured).
    pub first_seat: i64,
    /// Highest seat number that occurs.
    pub last_seat: i64,
}

/// Tolerance on |offset − rail distance between the seats| (m): the files round offsets to
/// 0.1 mm at most, so 1 mm catches a wrong seat but not rounding.
const OFFSET_TOLERANCE: f64 = 1e-3;

/// Largest number of rail seats a data set may span (guards allocations on bad seat numbers).
pub const MAX_RAIL_SEATS: i64 = 1_000_000;

impl DeflectionData {
    /// Validates the points (errors carry the index of the offending point): finite values,
    /// offset ≥ 0 and equal to the rail distance between the seats (seats step by 2, so
    /// |measured − loaded|/2 · spacing), all seats on one rail (same parity), positive wheel
    /// load, no duplicate (loaded, measured, wheel load).
    pub fn new(points: Vec<DeflectionPoint>, spacing: f64) -> FemResult<DeflectionData> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(FemError::Param {
                name: "spacing",
                what: format!("{spacing} m must be finite and > 0"),
            });
        }
        let first = points
            .first()
            .ok_or_else(|| FemError::DataSet("no points".into()))?;
        let parity = first.loaded_seat.rem_euclid(2);
        let mut seen: BTreeMap<(i64, i64, u64), usize> = BTreeMap::new();
        let (mut lo, mut hi) = (i64::MAX, i64::MIN);
        for (index, p) in points.iter().enumerate() {
            let err = |what: String| FemError::Data { index, what };
            for (name, v) in [
                ("offset", p.offset),
                ("deflection", p.deflection),
                ("wheel load", p.wheel_load),
            ] {
                if !v.is_finite() {
                    return Err(err(format!("{name} {v} is not finite")));
                }
            }
            if p.offset < 0.0 {
                return Err(err(format!("offset {} m is negative", p.offset)));
            }
            if p.wheel_load <= 0.0 {
                return Err(err(format!("wheel load {} N must be > 0", p.wheel_load)));
            }
            if p.loaded_seat.rem_euclid(2) != parity {
                return Err(err(format!(
                    "loaded seat {} is not on the rail of seat {} (seats of one rail step by 2)",
                    p.loaded_seat, first.loaded_seat
                )));
            }
            let gap = p
                .measured_seat
                .checked_sub(p.loaded_seat)
                .ok_or_else(|| err("seat numbers overflow".into()))?;
            if gap.rem_euclid(2) != 0 {
                return Err(err(format!(
                    "measured seat {} does not lie on the rail of loaded seat {}",
                    p.measured_seat, p.loaded_seat
                )));
            }
            let distance = gap.unsigned_abs() as f64 / 2.0 * spacing;
            if (distance - p.offset).abs() > OFFSET_TOLERANCE {
                return Err(err(format!(
                    "offset {} m does not match seats {} → {} ({} m at {} m spacing)",
                    p.offset, p.loaded_seat, p.measured_seat, distance, spacing
                )));
            }
            let key = (p.loaded_seat, p.measured_seat, p.wheel_load.to_bits());
            if let Some(prev) = seen.insert(key, index) {
                return Err(err(format!(
                    "duplicate of point {prev} (loaded seat {}, measured seat {})",
                    p.loaded_seat, p.measured_seat
                )));
            }
            lo = lo.min(p.loaded_seat).min(p.measured_seat);
            hi = hi.max(p.loaded_seat).max(p.measured_seat);
        }
        let span = hi.checked_sub(lo).map_or(i64::MAX, |d| d / 2 + 1);
        if span > MAX_RAIL_SEATS {
            return Err(FemError::DataSet(format!(
                "seat numbers {lo} … {hi} span {span} rail seats (limit {MAX_RAIL_SEATS})"
            )));
        }
        Ok(DeflectionData {
            points,
            spacing,
            first_seat: lo,
            last_seat: hi,
        })
    }

    /// Number of seats of the rail between the first and last seat number (inclusive).
    pub fn n_rail_seats(&self) -> usize {
        ((self.last_seat - self.first_seat) / 2) as usize + 1
    }

    /// 0-based rail index of a seat number (first seat = 0), or `None` if off the rail.
    pub fn rail_index(&self, seat: i64) -> Option<usize> {
        if seat < self.first_seat || seat > self.last_seat || (seat - self.first_seat) % 2 != 0 {
            return None;
        }
        Some(((seat - self.first_seat) / 2) as usize)
    }

    /// Seat number of a 0-based rail index.
    pub fn seat_number(&self, rail_index: usize) -> i64 {
        self.first_seat + 2 * rail_index as i64
    }

    /// The distinct wheel loads (N), ascending.
    pub fn wheel_loads(&self) -> Vec<f64> {
        let mut w: Vec<f64> = self.points.iter().map(|p| p.wheel_load).collect();
        w.sort_by(f64::total_cmp);
        w.dedup();
        w
    }

    /// Measured maximum deflection (offset 0) per loaded seat, ascending seat number.
    pub fn max_deflections(&self) -> Vec<(i64, f64)> {
        let mut v: Vec<(i64, f64)> = self
            .points
            .iter()
            .filter(|p| p.loaded_seat == p.measured_seat)
            .map(|p| (p.loaded_seat, p.deflection))
            .collect();
        v.sort_by_key(|(s, _)| *s);
        v
    }
}

/// Which loaded seats a statistic covers: an inclusive seat-number range minus exclusions.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct SeatFilter {
    /// Lowest included seat number (none = no lower bound).
    pub min: Option<i64>,
    /// Highest included seat number (none = no upper bound).
    pub max: Option<i64>,
    /// Seat numbers left out.
    pub exclude: Vec<i64>,
}

impl SeatFilter {
    /// Every seat.
    pub fn all() -> SeatFilter {
        SeatFilter::default()
    }

    /// Seats `min..=max`.
    pub fn range(min: i64, max: i64) -> SeatFilter {
        SeatFilter {
            min: Some(min),
            max: Some(max),
            exclude: Vec::new(),
        }
    }

    /// This filter without `seats`.
    pub fn excluding(mut self, seats: &[i64]) -> SeatFilter {
        self.exclude.extend_from_slice(seats);
        self
    }

    /// Whether `seat` is covered.
    pub fn contains(&self, seat: i64) -> bool {
        self.min.is_none_or(|m| seat >= m)
            && self.max.is_none_or(|m| seat <= m)
            && !self.exclude.contains(&seat)
    }
}

/// Table 17 statistics of the maximum (offset 0) deflections: count, max, min, mean, sample
/// standard deviation (n − 1) and coefficient of variation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Table17Stats {
    /// Number of seats.
    pub n: usize,
    /// Largest deflection (m).
    pub max: f64,
    /// Smallest deflection (m).
    pub min: f64,
    /// Mean (m).
    pub mean: f64,
    /// Sample standard deviation (m).
    pub sd: f64,
    /// Coefficient of variation sd/mean (%).
    pub cv_percent: f64,
}

/// Table 17 statistics of the offset-0 deflections of the seats `filter` covers.
pub fn table17_stats(data: &DeflectionData, filter: &SeatFilter) -> FemResult<Table17Stats> {
    let v: Vec<f64> = data
        .max_deflections()
        .into_iter()
        .filter(|(s, _)| filter.contains(*s))
        .map(|(_, d)| d)
        .collect();
    if v.len() < 2 {
        return Err(FemError::DataSet(format!(
            "{} offset-0 values selected by {filter:?}; statistics need at least 2",
            v.len()
        )));
    }
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    let sd = var.sqrt();
    Ok(Table17Stats {
        n,
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        mean,
        sd,
        cv_percent: 100.0 * sd / mean,
    })
}

/// The section-4 zones used for the mat / no-mat split (see the crate tests and report):
/// the maximum deflection steps from ≈ 2.2 mm (mat) to ≈ 1.05 mm (no mat) over three seats
/// per rail, which belong to neither population.
pub mod section4 {
    use super::SeatFilter;

    /// Field side rail, with sub-ballast mat: seats 1–13 (7 seats).
    pub fn field_mat() -> SeatFilter {
        SeatFilter::range(1, 13)
    }
    /// Field side rail, transition (1.73, 1.17, 0.84 mm): seats 15–19.
    pub const FIELD_TRANSITION: [i64; 3] = [15, 17, 19];
    /// Field side rail, without mat: seats 21–99 (40 seats).
    pub fn field_no_mat() -> SeatFilter {
        SeatFilter::range(21, 99)
    }
    /// Inside rail, with sub-ballast mat: seats 2–14 (7 seats).
    pub fn inside_mat() -> SeatFilter {
        SeatFilter::range(2, 14)
    }
    /// Inside rail, transition (1.44, 0.84, 0.74 mm): seats 16–20.
    pub const INSIDE_TRANSITION: [i64; 3] = [16, 18, 20];
    /// Inside rail, without mat: seats 22–100 (20 seats carry offset-0 values: 24, 28, …).
    pub fn inside_no_mat() -> SeatFilter {
        SeatFilter::range(22, 100)
    }
}
