//! Scenarios (one simulation or set of closed-form tables) and studies (X/Y/Z sweeps).

use super::FieldSpans;
use super::{Analysis, Geometry, StiffnessSource, Track, Vehicle};
use crate::syntax::Span;
use serde::Serialize;

/// Which of the dissertation's models a scenario runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Model {
    /// Model 1: static FEM of the track (and calibration against Benkelman data).
    Static,
    /// Model 2: the vehicle on rigid track with irregularity.
    Rigid,
    /// Model 3: the vehicle on modal flexible track at crawling speed (default 1 m/s).
    QuasiStatic,
    /// Model 4: the vehicle on modal flexible track with irregularity, at speed.
    Flexible,
    /// No simulation: only the scenario's closed-form analyses.
    ClosedForm,
}

/// Outputs a scenario or study asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Report {
    /// min / max / mean / sd / CV / DLF of the 20 Hz-filtered wheel load, per wheel.
    WheelLoadStatistics,
    /// Wheel load over distance (figure).
    WheelLoadPlot,
    /// Energy spectral density of the wheel load (kN²/Hz).
    Esd,
    /// Statistical frequency distribution (histogram) of the wheel load.
    FrequencyDistribution,
    /// Calibration result: per-seat stiffness, residual map, iteration history.
    Calibration,
    /// Measured and simulated deflection lines.
    DeflectionLines,
    /// Benkelman statistics (Table 17 style).
    BenkelmanStatistics,
    /// Track eigenfrequencies (appendix 30 style).
    TrackModes,
    /// Vehicle rigid-body eigenvalues (Table 33 style).
    VehicleModes,
    /// PSD of the geometry realisation.
    GeometryPsd,
    /// Study: DLF per run (Tables 38–40 style).
    DlfTable,
    /// The wheel-load time series of every wheel as CSV (`exports/<scenario>_wheel_load.csv`:
    /// filtered, and unfiltered when the output rate is the integration rate). Only when
    /// asked for: a long run gives a large file.
    WheelLoadExport,
}

impl Report {
    /// Every report with its name in the language.
    pub const ALL: &'static [(&'static str, Report)] = &[
        ("wheel_load_statistics", Report::WheelLoadStatistics),
        ("wheel_load_plot", Report::WheelLoadPlot),
        ("esd", Report::Esd),
        ("frequency_distribution", Report::FrequencyDistribution),
        ("calibration", Report::Calibration),
        ("deflection_lines", Report::DeflectionLines),
        ("benkelman_statistics", Report::BenkelmanStatistics),
        ("track_modes", Report::TrackModes),
        ("vehicle_modes", Report::VehicleModes),
        ("geometry_psd", Report::GeometryPsd),
        ("dlf_table", Report::DlfTable),
        ("wheel_load_export", Report::WheelLoadExport),
    ];

    /// The report's name in the language.
    pub fn name(self) -> &'static str {
        Report::ALL
            .iter()
            .find(|(_, r)| *r == self)
            .map_or("?", |(n, _)| n)
    }
}

/// One scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Block name (for study runs: `DVTI_XYZ`).
    pub name: String,
    /// The model to run.
    pub model: Model,
    /// The vehicle (required for rigid, quasi-static and flexible models).
    pub vehicle: Option<Vehicle>,
    /// The track (required for static, quasi-static and flexible models).
    pub track: Option<Track>,
    /// Vertical irregularity; `None` = perfect track (index 0 of Table 37).
    pub geometry: Option<Geometry>,
    /// Running speed, m/s.
    pub speed: Option<f64>,
    /// Static wheel load used to normalise the results (DLF = max/static − 1), N;
    /// `None`: computed from the vehicle's masses.
    pub wheel_load: Option<f64>,
    /// Number of track modes kept (default 150, §5.4).
    pub track_modes: usize,
    /// Modal damping ratio of the track modes (default 0.05, §5.5.1).
    pub modal_damping: f64,
    /// Integrator time step, s (`None`: the solver chooses a stable one).
    pub time_step: Option<f64>,
    /// Sampling frequency of the output signals, Hz (Table 37's "simulation frequency").
    pub simulation_frequency: Option<f64>,
    /// Low-pass cut-off for the wheel load, Hz (default 20, EN 14363).
    pub filter_cutoff: f64,
    /// Butterworth order of that filter (default 4).
    pub filter_order: usize,
    /// Position of the track's first seat along the geometry, m (default 0).
    pub track_position: f64,
    /// Simulated running distance, m (`None`: the geometry's length, or the track's).
    pub run_length: Option<f64>,
    /// Requested outputs.
    pub reports: Vec<Report>,
    /// Closed-form analyses.
    pub analyses: Vec<Analysis>,
    /// Wheel defects (`wheel_defects = [flat(…)]`), rolling with their wheels.
    pub wheel_defects: Vec<WheelFlat>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// A wheel flat on one wheel: the standard flat of depth d and length L = √(8·R·d) (R the
/// wheel's rolling radius), a cosine dip of the wheel centre once per revolution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelFlat {
    /// Wheel (contact) name, e.g. `ws1.right`.
    pub wheel: String,
    /// Depth d, m.
    pub depth: f64,
    /// Rolling distance from the run's start to the first contact of the flat, m (default 0).
    pub start: f64,
    /// The `flat(…)` call.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// One speed level of a study (index X of Table 37).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedLevel {
    /// X, 1-based.
    pub index: u8,
    /// Speed, m/s.
    pub speed: f64,
    /// Output sampling frequency at this speed, Hz, if declared.
    pub simulation_frequency: Option<f64>,
}

/// One geometry level (index Y; 0 = no excitation is implicit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryLevel {
    /// Y, 1-based.
    pub index: u8,
    /// The name the level was written with (the `let` name), if any.
    pub label: Option<String>,
    /// The source.
    pub geometry: Geometry,
}

/// One stiffness level (index Z; 0 = uniform track is implicit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessLevel {
    /// Z, 1-based.
    pub index: u8,
    /// The name the level was written with, if any.
    pub label: Option<String>,
    /// The source.
    pub stiffness: StiffnessSource,
}

/// One run of a study, fully materialised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyRun {
    /// The three digits, e.g. `611`.
    pub code: String,
    /// X index (1..).
    pub x: u8,
    /// Y index (0 = no geometry).
    pub y: u8,
    /// Z index (0 = uniform stiffness).
    pub z: u8,
    /// The base scenario with speed, geometry and stiffness replaced; named `DVTI_<code>`.
    pub scenario: Scenario,
}

/// A sweep over speed (X), geometry (Y) and stiffness (Z), named as in Table 37.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Block name.
    pub name: String,
    /// The scenario every run starts from.
    pub base: Scenario,
    /// X levels.
    pub speeds: Vec<SpeedLevel>,
    /// Y levels (1-based).
    pub geometries: Vec<GeometryLevel>,
    /// Z levels (1-based).
    pub stiffnesses: Vec<StiffnessLevel>,
    /// Runs in declaration order, without duplicates.
    pub runs: Vec<StudyRun>,
    /// Requested study outputs.
    pub reports: Vec<Report>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}
