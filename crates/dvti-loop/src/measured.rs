//! Measured Benkelman deflection lines mapped onto the loop's model: seat indices, load
//! cases (one per loaded seat and wheel load), load levels, offsets in seats, the direction
//! the lines run, and the measurement noise model.

use crate::error::{check_non_negative, check_positive, LoopError, LoopResult};
use dvti_fem::benkelman::DeflectionData;
use serde::{Deserialize, Serialize};

/// The measurement noise: rounding of the values to `resolution` (uniform rounding error,
/// sd = resolution/√12) plus independent extra noise of sd `extra_sd`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Resolution the values are rounded to (m). Benkelman files: 0.01 mm.
    pub resolution: f64,
    /// Declared extra noise sd beyond the rounding (m), 0 if none is declared.
    pub extra_sd: f64,
}

impl Default for NoiseModel {
    /// 0.01 mm rounding and nothing else (sd ≈ 0.0029 mm).
    fn default() -> Self {
        NoiseModel {
            resolution: 1e-5,
            extra_sd: 0.0,
        }
    }
}

impl NoiseModel {
    /// Total noise sd (m): √(extra² + resolution²/12).
    pub fn sd(&self) -> f64 {
        (self.extra_sd * self.extra_sd + self.resolution * self.resolution / 12.0).sqrt()
    }

    /// Checks the values (at least one of them > 0).
    pub fn validate(&self) -> LoopResult<()> {
        check_non_negative("noise.resolution", self.resolution)?;
        check_non_negative("noise.extra_sd", self.extra_sd)?;
        check_positive("noise sd", self.sd())
    }
}

/// One measured point on the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MappedPoint {
    /// Index into `DeflectionData::points`.
    pub index: usize,
    /// Loaded seat number (Z number).
    pub loaded_seat: i64,
    /// Measured seat number (Z number).
    pub measured_seat: i64,
    /// Model seat of the load.
    pub load: usize,
    /// Model seat of the reading.
    pub read: usize,
    /// Offset in seats (|read − load|).
    pub offset_index: usize,
    /// Wheel load (N).
    pub force: f64,
    /// Index of the wheel load in `Prepared::levels`.
    pub level: usize,
    /// Measured deflection (m).
    pub measured: f64,
    /// Index of the load case.
    pub case: usize,
    /// 0-based core (measured-section) index of the loaded seat.
    pub core_load: usize,
}

/// One static load case: a wheel load on one seat, with the points read under it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadCase {
    /// Model seat of the load.
    pub load: usize,
    /// Wheel load (N).
    pub force: f64,
    /// Loaded seat number.
    pub loaded_seat: i64,
    /// Indices of the points of this case.
    pub points: Vec<usize>,
}

/// Measured data on the model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prepared {
    /// Points in input order.
    pub points: Vec<MappedPoint>,
    /// Load cases, by loaded seat then wheel load.
    pub cases: Vec<LoadCase>,
    /// Distinct wheel loads (N), ascending.
    pub levels: Vec<f64>,
    /// Seat numbers of the core seats (rail index order).
    pub core_seats: Vec<i64>,
    /// Boundary seats per end.
    pub n_boundary: usize,
    /// Seat spacing (m).
    pub spacing: f64,
    /// Direction of the lines along x: +1 toward higher seat numbers, −1 lower.
    pub direction: f64,
    /// Largest offset in seats.
    pub max_offset: usize,
}

impl Prepared {
    /// Maps validated data onto a model with `n_boundary` seats added at each end.
    pub fn new(data: &DeflectionData, n_boundary: usize) -> LoopResult<Prepared> {
        if data.points.is_empty() {
            return Err(LoopError::Data("no points".into()));
        }
        let n_core = data.n_rail_seats();
        let levels = data.wheel_loads();
        let mut points = Vec::with_capacity(data.points.len());
        let (mut up, mut down) = (0usize, 0usize);
        let mut keys: std::collections::BTreeMap<(usize, usize), usize> = Default::default();
        let mut cases: Vec<LoadCase> = Vec::new();
        let mut max_offset = 0;
        for (index, p) in data.points.iter().enumerate() {
            let (Some(lr), Some(mr)) = (
                data.rail_index(p.loaded_seat),
                data.rail_index(p.measured_seat),
            ) else {
                return Err(LoopError::Data(format!(
                    "point {index}: seats {} / {} not on the data's rail",
                    p.loaded_seat, p.measured_seat
                )));
            };
            let level = levels
                .iter()
                .position(|&w| w == p.wheel_load)
                .ok_or_else(|| LoopError::Data(format!("point {index}: unknown wheel load")))?;
            let (load, read) = (lr + n_boundary, mr + n_boundary);
            if read > load {
                up += 1;
            } else if read < load {
                down += 1;
            }
            let key = (load, level);
            let case = *keys.entry(key).or_insert_with(|| {
                cases.push(LoadCase {
                    load,
                    force: p.wheel_load,
                    loaded_seat: p.loaded_seat,
                    points: Vec::new(),
                });
                cases.len() - 1
            });
            cases[case].points.push(index);
            let offset_index = load.abs_diff(read);
            max_offset = max_offset.max(offset_index);
            points.push(MappedPoint {
                index,
                loaded_seat: p.loaded_seat,
                measured_seat: p.measured_seat,
                load,
                read,
                offset_index,
                force: p.wheel_load,
                level,
                measured: p.deflection,
                case,
                core_load: lr,
            });
        }
        Ok(Prepared {
            points,
            cases,
            levels,
            core_seats: (0..n_core).map(|r| data.seat_number(r)).collect(),
            n_boundary,
            spacing: data.spacing,
            direction: if down > up { -1.0 } else { 1.0 },
            max_offset,
        })
    }

    /// Number of core seats.
    pub fn n_core(&self) -> usize {
        self.core_seats.len()
    }

    /// Number of model seats (core + boundary).
    pub fn n_seats(&self) -> usize {
        self.core_seats.len() + 2 * self.n_boundary
    }

    /// Model seat positions (m): first core seat at 0.
    pub fn seat_x(&self) -> Vec<f64> {
        (0..self.n_seats())
            .map(|i| (i as f64 - self.n_boundary as f64) * self.spacing)
            .collect()
    }

    /// Seat number of a model seat (None for boundary seats).
    pub fn seat_number(&self, model_seat: usize) -> Option<i64> {
        model_seat
            .checked_sub(self.n_boundary)
            .and_then(|r| self.core_seats.get(r).copied())
    }

    /// Measured deflections (m) in point order.
    pub fn measured(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.measured).collect()
    }
}
