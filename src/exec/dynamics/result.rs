//! What a simulation produced: the statistics of every wheel, the wheel-load series and
//! spectra the report draws, the rail deflections and accelerations, and what the run used
//! of its modal track.

use super::frame::RunFrame;
use super::post::{Distribution, Spectrum};
use crate::ir;
use dvti_dyn::{ContactLoss, CosimStats, DlfDefinition, WheelStatistics, GRAVITY};
use serde::{Deserialize, Serialize};

/// Rail deflection at one point of the track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeflectionPoint {
    /// Run coordinate, m.
    pub x: f64,
    /// Largest deflection (downward) during the evaluation window, m.
    pub max: f64,
}

/// Vertical acceleration of one body centre over the evaluation window (unfiltered).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccelerationSummary {
    /// Body.
    pub body: String,
    /// Root mean square, m/s².
    pub rms: f64,
    /// Largest magnitude, m/s².
    pub max_abs: f64,
}

/// A post-processed run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationResult {
    /// Scenario name.
    pub scenario: String,
    /// Model run.
    pub model: ir::Model,
    /// Vehicle name.
    pub vehicle: String,
    /// Where the run lies.
    pub frame: RunFrame,
    /// Integration step, s (quasi-static: the time between equilibria at the nominal speed).
    pub dt_s: f64,
    /// Output sampling of the signals and statistics, Hz.
    pub output_rate_hz: f64,
    /// Decimation from the integration rate to the output rate.
    pub decimation: usize,
    /// An undeclared default step that was too coarse and replaced, s.
    pub replaced_step_s: Option<f64>,
    /// `rigid` or `modal`.
    pub track_kind: String,
    /// The modal track, when flexible.
    pub track: Option<TrackInfo>,
    /// Seat spacing of the scenario's track, m.
    pub sleeper_spacing_m: Option<f64>,
    /// Sleeper-passing frequency V/a, Hz.
    pub sleeper_passing_hz: Option<f64>,
    /// Low-pass (cut-off Hz, Butterworth order) of the wheel force, applied forward and
    /// backward (zero phase); `None` for quasi-static runs.
    pub filter: Option<(f64, usize)>,
    /// The scenario's declared static wheel load (`wheel_load`), N.
    pub declared_static_load_n: Option<f64>,
    /// The DLF's definition (every wheel's statistics use it).
    pub dlf: DlfDefinition,
    /// Total mass of the solver's vehicle, kg.
    pub vehicle_mass_kg: f64,
    /// Wheels (contacts) of the solver's vehicle; the mirrored rail's count as their own.
    pub wheel_count: usize,
    /// Quantile of DLF_p.
    pub percentile: f64,
    /// Statistics of every wheel (N, %).
    pub wheels: Vec<WheelStatistics>,
    /// Wheels' longitudinal positions in the vehicle frame, m.
    pub wheel_x: Vec<f64>,
    /// Index of the reference (leading) wheel in `wheels`.
    pub reference_wheel: usize,
    /// Spectrum of the reference wheel's filtered force (banded), kN²/Hz.
    pub esd: Spectrum,
    /// Spectrum of its unfiltered force at the integration rate (banded), kN²/Hz.
    pub esd_unfiltered: Spectrum,
    /// Frequency distribution of the reference wheel's filtered force.
    pub distribution: Distribution,
    /// Contact losses longer than the solver's threshold (1 ms).
    pub contact_losses: Vec<ContactLoss>,
    /// Critical speed of the track, m/s.
    pub critical_speed_m_s: Option<f64>,
    /// The speed is at or above it.
    pub above_critical_speed: bool,
    /// Highest wheel–rail contact frequency, Hz.
    pub contact_frequency_hz: f64,
    /// Largest admissible time step, s.
    pub max_step_s: f64,
    /// Solver counters.
    pub stats: CosimStats,
    /// Rail deflection at interview points (flexible track).
    pub deflections: Vec<DeflectionPoint>,
    /// Body accelerations.
    pub accelerations: Vec<AccelerationSummary>,
    /// Reference positions of the output samples, m (not serialised).
    #[serde(skip)]
    pub position: Vec<f64>,
    /// Filtered (quasi-static: raw) force of every wheel at the output rate, N (not
    /// serialised).
    #[serde(skip)]
    pub force: Vec<Vec<f64>>,
    /// Unfiltered contact force of every wheel at the output rate (point samples), N, kept
    /// only for the wheel-load export (not serialised).
    #[serde(skip)]
    pub raw_force: Vec<Vec<f64>>,
    /// Rail deflection histories at the interview points, output rate, m (not serialised).
    #[serde(skip)]
    pub deflection_series: Vec<Vec<f64>>,
}

/// What a run used of its modal track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackInfo {
    /// IR track name.
    pub name: String,
    /// Modes kept.
    pub modes: usize,
    /// Seats.
    pub seats: usize,
    /// Region seats, run coordinates, m.
    pub region: (f64, f64),
}

impl SimulationResult {
    /// The reference wheel's statistics.
    pub fn reference(&self) -> Option<&WheelStatistics> {
        self.wheels.get(self.reference_wheel)
    }

    /// DLF of the reference wheel, %.
    pub fn dlf_percent(&self) -> f64 {
        self.reference().map_or(f64::NAN, |w| w.dlf_percent)
    }

    /// The static wheel load the vehicle's masses give: its weight over its wheels, N (the
    /// load of every wheel of a symmetric vehicle).
    pub fn static_load_from_masses_n(&self) -> f64 {
        self.vehicle_mass_kg * GRAVITY / self.wheel_count.max(1) as f64
    }
}
