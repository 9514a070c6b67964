//! Scenarios (one simulation or set of closed-form tables) and studies (X/Y/Z sweeps).

use super::schema::ranges::{self as rg, r, NONE, WHEEL_DEFECT_DEPTH};
use super::schema::{FieldSpec, Limit, Range, Symbolic};
use super::FieldSpans;
use super::{Analysis, Geometry, StiffnessSource, Track, Vehicle};
use crate::syntax::Span;
use crate::units::Dim;
use serde::Serialize;

/// Which of the dissertation's models a scenario runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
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
    /// A wheel flat's raw impact peaks on a ladder of track models, from the modal track of
    /// one master per seat to the direct FEM track (runs seven co-simulations).
    ImpactConvergence,
}

/// What the DLF divides the maximum of the filtered wheel load by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DlfDefinition {
    /// max/mean − 1, the mean of the evaluated record: the dissertation's arithmetic (Table 34:
    /// 121.4/103.8 kN → 17.0 %; Table 36: 172.9 kN → 66.2 % with a mean of 104.0 kN).
    MaxOverMean,
    /// max/static − 1 with the scenario's `wheel_load`, else each wheel's own static load.
    MaxOverStatic,
}

crate::symbols!(DlfDefinition {
    "max_over_mean" => MaxOverMean,
    "max_over_static" => MaxOverStatic,
});

crate::symbols!(Model {
    "static" => Static,
    "rigid" => Rigid,
    "quasi_static" => QuasiStatic,
    "flexible" => Flexible,
    "closed_form" => ClosedForm,
});

/// How the track's dynamics are integrated in flexible and quasi-static runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum TrackSolver {
    /// Modes of the condensed FEM track with residual flexibility (the dissertation's Model 3/4).
    Modal,
    /// The full FEM track (rail, sleeper and ballast dofs) integrated directly (Newmark, banded
    /// factor), right up to the element's own limit; slower.
    Direct,
}

crate::symbols!(TrackSolver {
    "modal" => Modal,
    "direct" => Direct,
});

/// Which FEM dofs the modal track keeps as masters before its eigenmodes are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum TrackCondensation {
    /// One master per seat (the dissertation, §5.4): the sleeper follows the rail statically.
    Seats,
    /// The seats and the sleeper and ballast masses: the sleeper resonance is kept.
    SeatsAndSleepers,
    /// Every dof: the FEM track's own modes, pinned–pinned rail modes included.
    None,
}

crate::symbols!(TrackCondensation {
    "seats" => Seats,
    "seats_and_sleepers" => SeatsAndSleepers,
    "none" => None,
});

/// Where the track's damping comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum TrackDamping {
    /// One modal damping ratio for every mode (`modal_damping`; modal solver only).
    Modal,
    /// The declared pad and ballast dampers (exact in the direct solver, projected on the
    /// modes in the modal solver, the projection error reported).
    Dampers,
}

crate::symbols!(TrackDamping {
    "modal" => Modal,
    "dampers" => Dampers,
});

crate::symbols!(Report {
    "wheel_load_statistics" => WheelLoadStatistics,
    "wheel_load_plot" => WheelLoadPlot,
    "esd" => Esd,
    "frequency_distribution" => FrequencyDistribution,
    "calibration" => Calibration,
    "deflection_lines" => DeflectionLines,
    "benkelman_statistics" => BenkelmanStatistics,
    "track_modes" => TrackModes,
    "vehicle_modes" => VehicleModes,
    "geometry_psd" => GeometryPsd,
    "dlf_table" => DlfTable,
    "wheel_load_export" => WheelLoadExport,
    "impact_convergence" => ImpactConvergence,
});

impl Report {
    /// Every report with its name in the language.
    pub const ALL: &'static [(&'static str, Report)] = <Report as Symbolic>::ALL;

    /// The report's name in the language.
    pub fn name(self) -> &'static str {
        self.symbol()
    }
}

/// Plausible lengths of a modelled line.
const LINE: Range = r(
    NONE,
    1e6,
    "km",
    1e3,
    "no line a scenario models is longer than 1000 km",
);
/// Plausible output sampling rates.
const SAMPLING: Range = r(
    1.0,
    10e6,
    "Hz",
    1.0,
    "outputs are sampled at 250 Hz–100 kHz (Table 37: 250–1000 Hz)",
);

crate::schema! {
    /// Fields of `scenario` blocks (closed-form analysis blocks are nested besides these).
    pub mod scenario_schema ["scenario"] "One simulation, or a set of closed-form tables." {
        VEHICLE = FieldSpec::block("vehicle", "vehicle").example("locomotive_bobo").optional("none")
            .doc("the vehicle (rigid, quasi_static, flexible)");
        TRACK = FieldSpec::block("track", "track").example("section4_inside").optional("none")
            .doc("the track (static, quasi_static, flexible)");
        GEOMETRY = FieldSpec::other("geometry", "geometry source").example("g2012").optional("perfect track")
            .doc("vertical irregularity");
        SPEED = FieldSpec::quantity("speed", Dim::SPEED, Limit::Positive).example("160 km/h")
            .optional("1 m/s for quasi_static").doc("running speed (rigid, flexible)").range(rg::SPEED);
        WHEEL_LOAD = FieldSpec::quantity("wheel_load", Dim::FORCE, Limit::Positive).example("105 kN")
            .optional("from the vehicle's masses")
            .doc("static wheel load: stand-in stiffness levels are drawn at it, `dlf = max_over_static` divides by it")
            .range(rg::WHEEL_LOAD);
        MODEL = FieldSpec::symbol("model", Model::NAMES).example("flexible")
            .optional("flexible with a vehicle, static with only a track, closed_form otherwise")
            .doc("Model 1 (static), 2 (rigid), 3 (quasi_static), 4 (flexible), or closed_form");
        TRACK_MODES = FieldSpec::count("track_modes", 1).default_count(150, "150")
            .doc("track modes kept (§5.4)")
            .counts(1, 20_000, "the dissertation keeps about 150 modes (§5.4); a track has one mode per seat");
        MODAL_DAMPING = FieldSpec::quantity("modal_damping", Dim::NONE, Limit::Fraction).example("5 %")
            .default_num(0.05, "5 %").doc("modal damping ratio of the track modes (§5.5.1)");
        TRACK_SOLVER = FieldSpec::symbol("track_solver", TrackSolver::NAMES).example("direct")
            .optional("modal").doc("track dynamics: `modal` (condensed modes) or `direct` (the full FEM track, right at impact frequencies)");
        TRACK_MODES_UP_TO = FieldSpec::quantity("track_modes_up_to", Dim::FREQUENCY, Limit::Positive).example("2 kHz")
            .optional("no limit (the count decides)").doc("keep the track modes up to this frequency; with it, `track_modes` is only a cap when written")
            .range(r(1.0, 1e6, "Hz", 1.0, "track modes start near 50 Hz; an Euler–Bernoulli rail element is not valid far above a few kHz"));
        TRACK_CONDENSATION = FieldSpec::symbol("track_condensation", TrackCondensation::NAMES).example("seats_and_sleepers")
            .optional("seats").doc("masters of the modal track: `seats` (§5.4), `seats_and_sleepers`, or `none` (every dof)");
        TRACK_DAMPING = FieldSpec::symbol("track_damping", TrackDamping::NAMES).example("dampers")
            .optional("`modal` for the modal solver, `dampers` for the direct one")
            .doc("track damping: `modal` (`modal_damping` on every mode) or `dampers` (the declared pad and ballast dampers)");
        TIME_STEP = FieldSpec::quantity("time_step", Dim::TIME, Limit::Positive).example("0.05 ms")
            .optional("solver chooses").doc("integrator time step")
            .range(r(1e-9, 0.01, "ms", 1e-3, "the wheel–rail contact needs steps below about 0.1 ms; 10 ms cannot resolve any track dynamics"));
        SIMULATION_FREQUENCY = FieldSpec::quantity("simulation_frequency", Dim::FREQUENCY, Limit::Positive)
            .example("500 Hz").optional("none").doc("output sampling (Table 37)").range(SAMPLING);
        FILTER_CUTOFF = FieldSpec::quantity("filter_cutoff", Dim::FREQUENCY, Limit::Positive).example("20 Hz")
            .default_num(20.0, "20 Hz").doc("low-pass cut-off of the wheel load (EN 14363)")
            .range(r(0.1, 100e3, "Hz", 1.0, "EN 14363 filters the wheel load at 20 Hz; vehicle–track dynamics end well below 100 kHz"));
        FILTER_ORDER = FieldSpec::count("filter_order", 1).default_count(4, "4").doc("Butterworth order of that filter")
            .counts(1, 24, "the Butterworth filter is stable up to order 24; EN 14363 filtering uses order 4");
        DLF = FieldSpec::symbol("dlf", DlfDefinition::NAMES).default_symbol("max_over_mean")
            .doc("DLF = max/mean − 1 (the dissertation's Tables 34/36) or max/static − 1 (static: `wheel_load`, else the masses')");
        TRACK_POSITION = FieldSpec::quantity("track_position", Dim::LENGTH, Limit::NonNegative).example("100 m")
            .default_num(0.0, "0").doc("where the track's first seat lies along the geometry").range(LINE);
        RUN_LENGTH = FieldSpec::quantity("run_length", Dim::LENGTH, Limit::Positive).example("500 m")
            .optional("the geometry's or the track's length").doc("simulated running distance").range(LINE);
        REPORTS = FieldSpec::symbol("reports", Report::NAMES).list("wheel_load_statistics").optional("none")
            .doc("requested outputs (`wheel_load_export` writes every wheel's series as `exports/<scenario>_wheel_load.csv`)");
        WHEEL_DEFECTS = FieldSpec::other("wheel_defects", "list of `flat(…)`")
            .example("[flat(wheel = \"ws1.right\", depth = 0.6 mm)]").optional("none")
            .doc("wheel flats rolling with their wheels");
        REFERENCE = FieldSpec::other("reference", "a printed simulation case (`printed(…)`, named in stdlib/thesis.dvti)")
            .example("thesis.table35_2012").optional("no comparison")
            .doc("the dissertation's printed case this run reproduces, shown beside its DLF and CV in the report's summary");
    }
}

crate::schema! {
    /// Arguments of `flat(…)`.
    pub mod flat_schema ["flat"] "A wheel flat of depth d and length √(8·R·d) on one wheel." {
        WHEEL = FieldSpec::text("wheel").example("\"ws1.right\"").doc("the wheel (contact) name");
        DEPTH = FieldSpec::quantity("depth", Dim::LENGTH, Limit::Positive).example("0.6 mm")
            .doc("depth d").range(WHEEL_DEFECT_DEPTH);
        START = FieldSpec::quantity("start", Dim::LENGTH, Limit::NonNegative).example("0.4 m")
            .default_num(0.0, "0").doc("rolling distance to the flat's first contact");
    }
}

crate::schema! {
    /// Fields of `study` blocks.
    pub mod study_schema ["study"] "A sweep over speed (X), geometry (Y) and stiffness (Z), as in Table 37." {
        BASE = FieldSpec::block("base", "scenario").example("model4_2012").doc("the scenario every run starts from");
        X = FieldSpec::block("x", "x").example("{ … }").doc("speed levels");
        Y = FieldSpec::block("y", "y").example("{ … }").optional("no geometry levels").doc("geometry levels");
        Z = FieldSpec::block("z", "z").example("{ … }").optional("no stiffness levels").doc("stiffness levels");
        RUNS = FieldSpec::other("runs", "list of `\"XYZ\"` codes and `grid(…)`").example("[\"611\", \"522\"]")
            .doc("the runs, duplicates dropped");
        REPORTS = scenario_schema::REPORTS.doc("requested study outputs");
        REFERENCE = FieldSpec::other("reference", "a printed study table (`printed(…)`, named in stdlib/thesis.dvti)")
            .example("thesis.table40").optional("no comparison")
            .doc("the dissertation's printed table the runs are shown beside (Table 40)");
    }
}

crate::schema! {
    /// Fields of a study's `x` block.
    pub mod study_x_schema ["x"] "Speed levels (X = 1, 2, …)." {
        SPEED = FieldSpec::quantity("speed", Dim::SPEED, Limit::Positive)
            .example("[80 km/h, 120 km/h, 160 km/h]").list("160 km/h").doc("speeds").range(rg::SPEED);
        SIMULATION_FREQUENCY = scenario_schema::SIMULATION_FREQUENCY.list("500 Hz")
            .doc("output sampling, one per speed");
    }
}

crate::schema! {
    /// Fields of a study's `y` block.
    pub mod study_y_schema ["y"] "Geometry levels (Y = 1, 2, …; 0 = perfect track)." {
        GEOMETRY = FieldSpec::other("geometry", "list of geometry sources").example("[g1, g2]").doc("geometries");
    }
}

crate::schema! {
    /// Fields of a study's `z` block.
    pub mod study_z_schema ["z"] "Stiffness levels (Z = 1, 2, …; 0 = uniform track)." {
        STIFFNESS = FieldSpec::other("stiffness", "list of stiffness sources").example("[me1, me3]")
            .doc("stiffness sources");
    }
}

crate::schema! {
    /// Arguments of `grid(…)`.
    pub mod grid_schema ["grid"] "Every combination of X, Y and Z indices." {
        X = FieldSpec::other("x", "level indices").example("1 .. 7").doc("speed levels");
        Y = FieldSpec::other("y", "level indices").example("0 .. 6").doc("geometry levels");
        Z = FieldSpec::other("z", "level indices").example("0").doc("stiffness levels");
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
    /// Static wheel load, N: stand-in stiffness levels are drawn at it and
    /// [`DlfDefinition::MaxOverStatic`] divides by it; `None`: each wheel's own (the masses').
    pub wheel_load: Option<f64>,
    /// Number of track modes kept (default 150, §5.4).
    pub track_modes: usize,
    /// Modal damping ratio of the track modes (default 0.05, §5.5.1).
    pub modal_damping: f64,
    /// How the track's dynamics are integrated (default modal).
    pub track_solver: TrackSolver,
    /// Keep the track modes up to this frequency, Hz (`None`: the count decides).
    pub track_modes_up_to: Option<f64>,
    /// Masters of the modal track (default one per seat).
    pub track_condensation: TrackCondensation,
    /// Where the track's damping comes from, when written (`None`: modal for the modal
    /// solver, the dampers for the direct one).
    pub track_damping: Option<TrackDamping>,
    /// Integrator time step, s (`None`: the solver chooses a stable one).
    pub time_step: Option<f64>,
    /// Sampling frequency of the output signals, Hz (Table 37's "simulation frequency").
    pub simulation_frequency: Option<f64>,
    /// Low-pass cut-off for the wheel load, Hz (default 20, EN 14363).
    pub filter_cutoff: f64,
    /// Butterworth order of that filter (default 4).
    pub filter_order: usize,
    /// What the DLF divides by (default: the mean, as the dissertation's tables).
    pub dlf: DlfDefinition,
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
    /// The printed case the run is compared with (report only). Serialised only when written,
    /// so the stage keys of a scenario without one are those it always had.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<super::printed::CaseReference>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

impl Scenario {
    /// The damping the scenario's track gets: `track_damping` as written, else a modal ratio
    /// for the modal solver (the dissertation's choice, §5.5.1) and the declared dampers for
    /// the direct one (which has no modes).
    pub fn damping_used(&self) -> TrackDamping {
        self.track_damping.unwrap_or(match self.track_solver {
            TrackSolver::Modal => TrackDamping::Modal,
            TrackSolver::Direct => TrackDamping::Dampers,
        })
    }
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
    /// The printed table the runs are compared with (report only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<super::printed::StudyReference>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}
