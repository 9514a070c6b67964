//! Calibration of per-seat support stiffness against Benkelman deflection lines.
//!
//! Two calibrators share this module's model and output:
//! - [`dissertation::calibrate_dissertation`]: the §5.2.3 procedure as written;
//! - [`least_squares::calibrate_least_squares`]: Levenberg–Marquardt on all points at once.
//!
//! The model is the measured section (one rail seat per seat number of the data, at the data
//! spacing) extended by `n_boundary` seats at each end, as the dissertation's ANSYS model
//! (75 variable + 10 assumed seats per end). Each seat is static, so sleeper and ballast masses
//! play no role: every seat is one spring, the pad in series with the layers below it.

pub mod dissertation;
pub mod influence;
pub mod least_squares;
mod output;

pub use output::{
    Bound, CalibratedSeat, Calibration, CalibrationStats, IterationRecord, Method, PointResult,
};

use crate::benkelman::DeflectionData;
use crate::error::{FemError, FemResult};
use crate::model::{
    Mesh, Rail, SeatSupport, SpringDamper, Track, B70_HALF_AREA, BALLAST_THICKNESS,
    ZW700_PAD_STIFFNESS,
};
use crate::static_solve::StaticSolver;
use influence::SeatInfluence;
use serde::{Deserialize, Serialize};

/// Where an iterative calibration stands after one model evaluation, for a caller that shows
/// progress (the calibrators do no I/O themselves).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationProgress {
    /// Model evaluations so far (accepted and rejected steps).
    pub step: usize,
    /// Evaluations the iteration limit allows.
    pub max_steps: usize,
    /// RMS residual of the best iterate so far, m.
    pub rms: f64,
}

/// Which seat parameter is calibrated. The pad is always in series above it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum CalibratedLayer {
    /// The ballast spring only; the template's under sleeper pad, sub-ballast mat and subgrade
    /// (if any) stay fixed in series with it.
    #[default]
    Ballast,
    /// Everything below the pad as one spring (the dissertation's "ballast + substructure").
    BelowPad,
}

/// Seat numbers (Z numbers) a section declares; data outside them is an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SectionSeats {
    /// First seat number of the section's rail.
    pub first: i64,
    /// Last seat number of the section's rail.
    pub last: i64,
}

/// The calibration model. Defaults follow the dissertation (§5.2.1): 60E2, ballast 30 cm
/// under a B70 half sleeper, 10 boundary seats per end; the Zw700 pad is an assumption
/// ([`ZW700_PAD_STIFFNESS`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSetup {
    /// Rail.
    pub rail: Rail,
    /// Seat template: its pad and fixed layers are kept; the calibrated layer is replaced
    /// seat by seat. Masses are ignored (static model).
    pub template: SeatSupport,
    /// Calibrated parameter.
    pub layer: CalibratedLayer,
    /// Extra seats at each end with a common stiffness (dissertation: 10).
    pub n_boundary: usize,
    /// Rail discretisation (Euler–Bernoulli with one element per bay is exact for loads and
    /// readings at seats).
    pub mesh: Mesh,
    /// Area under the calibrated layer for the implied modulus E = k·h/A (m²).
    pub layer_area: f64,
    /// Thickness of the calibrated layer for the implied modulus (m).
    pub layer_thickness: f64,
    /// Number of measured maxima nearest each end whose mean sets the initial boundary
    /// stiffness (the dissertation's "assumed values").
    pub boundary_window: usize,
    /// Offsets (in seats) of a simulated deflection line: 0..=this (dissertation: 8).
    pub line_length: usize,
    /// Seat numbers of the declared section, if known: data outside is rejected.
    pub section: Option<SectionSeats>,
}

impl Default for CalibrationSetup {
    fn default() -> Self {
        CalibrationSetup {
            rail: Rail::r60e2(),
            template: SeatSupport::dissertation_ballasted(ZW700_PAD_STIFFNESS, 50e6),
            layer: CalibratedLayer::Ballast,
            n_boundary: 10,
            mesh: Mesh {
                elements_per_bay: 1,
                theory: crate::model::BeamTheory::EulerBernoulli,
            },
            layer_area: B70_HALF_AREA,
            layer_thickness: BALLAST_THICKNESS,
            boundary_window: 5,
            line_length: 8,
            section: None,
        }
    }
}

impl CalibrationSetup {
    /// Checks the setup.
    pub fn validate(&self) -> FemResult<()> {
        self.rail.validate()?;
        self.template.validate().map_err(|what| FemError::Param {
            name: "template",
            what,
        })?;
        self.mesh.validate()?;
        for (name, v) in [
            ("layer_area", self.layer_area),
            ("layer_thickness", self.layer_thickness),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(FemError::Param {
                    name,
                    what: format!("{v} must be finite and > 0"),
                });
            }
        }
        if self.boundary_window == 0 {
            return Err(FemError::Param {
                name: "boundary_window",
                what: "must be >= 1".into(),
            });
        }
        if let Some(s) = self.section {
            if s.last < s.first || (s.last - s.first) % 2 != 0 {
                return Err(FemError::Param {
                    name: "section",
                    what: format!("seats {}..{} must step by 2 upward", s.first, s.last),
                });
            }
        }
        Ok(())
    }

    /// Stiffness below the pad (N/m) for a calibrated-layer stiffness `k`.
    pub fn below_pad(&self, k: f64) -> f64 {
        match self.layer {
            CalibratedLayer::BelowPad => k,
            CalibratedLayer::Ballast => {
                let mut s = self.template;
                s.ballast = SpringDamper::spring(k);
                s.below_pad_stiffness()
            }
        }
    }

    /// Whole-seat stiffness (N/m) for a calibrated-layer stiffness `k`.
    pub fn seat_total(&self, k: f64) -> f64 {
        1.0 / (1.0 / self.template.pad.stiffness + 1.0 / self.below_pad(k))
    }

    /// d(seat_total)/dk: every series combination gives (k_total/k)².
    pub fn seat_total_derivative(&self, k: f64) -> f64 {
        let t = self.seat_total(k);
        (t / k) * (t / k)
    }

    /// The calibrated-layer stiffness giving whole-seat stiffness `total` (None if the pad
    /// and fixed layers alone are already softer).
    pub fn layer_for_total(&self, total: f64) -> Option<f64> {
        let mut compliance = 1.0 / total - 1.0 / self.template.pad.stiffness;
        if self.layer == CalibratedLayer::Ballast {
            for l in [
                self.template.under_sleeper_pad,
                self.template.sub_ballast_mat,
                self.template.subgrade,
            ]
            .into_iter()
            .flatten()
            {
                compliance -= 1.0 / l.stiffness;
            }
        }
        (compliance > 0.0).then(|| 1.0 / compliance)
    }

    /// Implied modulus E = k·h/A of the calibrated layer (Pa).
    pub fn implied_modulus(&self, k: f64) -> f64 {
        k * self.layer_thickness / self.layer_area
    }

    /// Layer stiffness from a modulus, k = E·A/h (N/m).
    pub fn layer_from_modulus(&self, e: f64) -> f64 {
        e * self.layer_area / self.layer_thickness
    }

    /// Checks the data fit the declared section (errors name the point index).
    pub fn check_section(&self, data: &DeflectionData) -> FemResult<()> {
        let Some(s) = self.section else { return Ok(()) };
        for (index, p) in data.points.iter().enumerate() {
            for seat in [p.loaded_seat, p.measured_seat] {
                if seat < s.first || seat > s.last || (seat - s.first) % 2 != 0 {
                    return Err(FemError::Data {
                        index,
                        what: format!(
                            "seat {seat} is not a seat of the section's rail ({}, {}, …, {})",
                            s.first,
                            s.first + 2,
                            s.last
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}

/// A measured point mapped to model seats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MappedPoint {
    /// Index into `DeflectionData::points`.
    pub index: usize,
    /// Track seat of the load.
    pub load: usize,
    /// Track seat of the reading.
    pub read: usize,
    /// Measured deflection (m).
    pub measured: f64,
    /// Wheel load (N).
    pub force: f64,
}

/// The static seat model used by both calibrators.
pub(crate) struct SeatModel {
    pub setup: CalibrationSetup,
    pub solver: StaticSolver,
    /// Number of core (measured-section) seats.
    pub n_core: usize,
    /// Calibrated-layer stiffness of every track seat (N/m).
    pub layer_k: Vec<f64>,
    pub points: Vec<MappedPoint>,
    /// Direction of the deflection lines along seat index (+1 or −1).
    pub direction: i64,
}

impl SeatModel {
    /// Builds the model for `data` with every seat at layer stiffness `k0`.
    pub fn new(setup: &CalibrationSetup, data: &DeflectionData, k0: f64) -> FemResult<SeatModel> {
        setup.validate()?;
        setup.check_section(data)?;
        let n_core = data.n_rail_seats();
        let n = n_core + 2 * setup.n_boundary;
        let mut seat = setup.template;
        seat.sleeper_mass = 0.0;
        seat.ballast_mass = 0.0;
        let track = Track::uniform(setup.rail, seat, data.spacing, n, 0.0)?;
        let mut solver = StaticSolver::new(&track, &setup.mesh)?;
        // Massless seats: exactly one spring per seat, in seat order.
        let totals = vec![setup.seat_total(k0); n];
        solver.set_spring_stiffness(&totals)?;
        let nb = setup.n_boundary;
        let mut points = Vec::with_capacity(data.points.len());
        let (mut up, mut down) = (0usize, 0usize);
        for (index, p) in data.points.iter().enumerate() {
            let idx = |s: i64| data.rail_index(s).map(|r| r + nb);
            let (Some(load), Some(read)) = (idx(p.loaded_seat), idx(p.measured_seat)) else {
                return Err(FemError::Data {
                    index,
                    what: "seat not on the data's rail".into(),
                });
            };
            if read > load {
                up += 1;
            } else if read < load {
                down += 1;
            }
            points.push(MappedPoint {
                index,
                load,
                read,
                measured: p.deflection,
                force: p.wheel_load,
            });
        }
        Ok(SeatModel {
            setup: setup.clone(),
            solver,
            n_core,
            layer_k: vec![k0; n],
            points,
            direction: if down > up { -1 } else { 1 },
        })
    }

    /// Number of track seats.
    pub fn n_seats(&self) -> usize {
        self.layer_k.len()
    }

    /// Sets every seat's calibrated-layer stiffness and refactors.
    pub fn set_layer_stiffness(&mut self, k: &[f64]) -> FemResult<()> {
        let totals: Vec<f64> = k.iter().map(|&k| self.setup.seat_total(k)).collect();
        self.solver.set_spring_stiffness(&totals)?;
        self.layer_k.copy_from_slice(k);
        Ok(())
    }

    /// Seat influence band of half-width `half_width` at the current stiffness.
    pub fn influence(&mut self, half_width: usize) -> FemResult<SeatInfluence> {
        let min_total = self
            .layer_k
            .iter()
            .map(|&k| self.setup.seat_total(k))
            .fold(f64::INFINITY, f64::min);
        influence::seat_influence(&mut self.solver, half_width, min_total)
    }

    /// Simulated deflection (m) of every mapped point.
    pub fn simulate(&self, g: &SeatInfluence) -> Vec<f64> {
        self.points
            .iter()
            .map(|p| p.force * g.get(p.read, p.load))
            .collect()
    }

    /// Simulated deflection line of core seat `r` (0-based) at offsets 0..=line_length in the
    /// data direction, for wheel load `force` (None beyond the model).
    pub fn line(&self, g: &SeatInfluence, r: usize, force: f64) -> Vec<Option<f64>> {
        let load = (r + self.setup.n_boundary) as i64;
        (0..=self.setup.line_length as i64)
            .map(|i| {
                let read = load + self.direction * i;
                (read >= 0 && (read as usize) < self.n_seats())
                    .then(|| force * g.get(read as usize, load as usize))
            })
            .collect()
    }

    /// The largest rail-seat gap between a load and its reading in the data.
    pub fn max_gap(&self) -> usize {
        self.points
            .iter()
            .map(|p| p.load.abs_diff(p.read))
            .max()
            .unwrap_or(0)
    }

    /// Point results (measured, simulated, residual) for the output.
    pub fn point_results(&self, data: &DeflectionData, simulated: &[f64]) -> Vec<PointResult> {
        self.points
            .iter()
            .zip(simulated)
            .map(|(p, &s)| {
                let d = &data.points[p.index];
                PointResult {
                    loaded_seat: d.loaded_seat,
                    measured_seat: d.measured_seat,
                    offset: d.offset,
                    wheel_load: d.wheel_load,
                    measured: p.measured,
                    simulated: s,
                    residual: p.measured - s,
                }
            })
            .collect()
    }

    /// Calibrated seats for the output (core seats only; boundary reported separately).
    pub fn seats(
        &self,
        data: &DeflectionData,
        at_bound: &[Option<output::Bound>],
    ) -> Vec<CalibratedSeat> {
        let nb = self.setup.n_boundary;
        (0..self.n_core)
            .map(|r| {
                let k = self.layer_k[r + nb];
                CalibratedSeat {
                    seat: data.seat_number(r),
                    x: r as f64 * data.spacing,
                    layer_stiffness: k,
                    below_pad_stiffness: self.setup.below_pad(k),
                    total_stiffness: self.setup.seat_total(k),
                    implied_modulus: self.setup.implied_modulus(k),
                    at_bound: at_bound.get(r + nb).copied().flatten(),
                }
            })
            .collect()
    }
}

/// Measured maximum (offset 0) deflection per unit wheel load (m/N) for every core rail
/// index: repeated load levels of one seat are averaged, seats without a maximum are
/// linearly interpolated between measured neighbours (held constant beyond the ends).
pub(crate) fn interpolated_compliance(data: &DeflectionData) -> FemResult<Vec<f64>> {
    let mut acc: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
    for p in data
        .points
        .iter()
        .filter(|p| p.loaded_seat == p.measured_seat)
    {
        if let Some(r) = data.rail_index(p.loaded_seat) {
            let e = acc.entry(r).or_insert((0.0, 0));
            e.0 += p.deflection / p.wheel_load;
            e.1 += 1;
        }
    }
    let known: Vec<(usize, f64)> = acc
        .into_iter()
        .map(|(r, (s, c))| (r, s / c as f64))
        .collect();
    let Some(&(_, first)) = known.first() else {
        return Err(FemError::DataSet(
            "no offset-0 (maximum) deflection to start from".into(),
        ));
    };
    let n = data.n_rail_seats();
    let mut out = vec![first; n];
    for (r, v) in out.iter_mut().enumerate() {
        let right = known.partition_point(|(k, _)| *k < r);
        *v = match (right.checked_sub(1).map(|i| known[i]), known.get(right)) {
            (_, Some(&(k, d))) if k == r => d,
            (Some((k0, d0)), Some(&(k1, d1))) => {
                d0 + (d1 - d0) * (r - k0) as f64 / (k1 - k0) as f64
            }
            (Some((_, d0)), None) => d0,
            (None, Some(&(_, d1))) => d1,
            (None, None) => first,
        };
    }
    Ok(out)
}

/// Mean of the first and last `window` values.
pub(crate) fn end_means(v: &[f64], window: usize) -> (f64, f64) {
    let w = window.clamp(1, v.len().max(1));
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len().max(1) as f64;
    (
        mean(&v[..w.min(v.len())]),
        mean(&v[v.len().saturating_sub(w)..]),
    )
}

/// Zimmermann inverse: the whole-seat stiffness C giving maximum deflection `y0` under `q`
/// on uniform track: y0 = Q·a/(2·C·L), L = (4EI·a/C)^¼ ⇒ C = (Q·a/(2·y0))^{4/3}·(4EI·a)^{−1/3}.
pub(crate) fn zimmermann_support(ei: f64, a: f64, q: f64, y0: f64) -> f64 {
    (q * a / (2.0 * y0)).powf(4.0 / 3.0) * (4.0 * ei * a).powf(-1.0 / 3.0)
}
