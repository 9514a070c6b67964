//! Rails, support layers, tracks and their stiffness sources.

use super::DataFile;
use super::FieldSpans;
use crate::syntax::Span;
use serde::Serialize;

/// A rail profile (values per rail).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rail {
    /// Block name (`r60e2`).
    pub name: String,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Second moment of area for vertical bending I, m⁴.
    pub second_moment: f64,
    /// Mass per length, kg/m.
    pub mass_per_length: f64,
    /// Cross-section area, m².
    pub area: f64,
    /// Shear modulus G, Pa (Timoshenko beams).
    pub shear_modulus: f64,
    /// Timoshenko shear coefficient κ, dimensionless.
    pub shear_coefficient: f64,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// A spring with an optional parallel damper (pad, under-sleeper pad, mat, subgrade).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpringLayer {
    /// Name of the reusable block it came from (`zw700`), if any.
    pub name: Option<String>,
    /// Stiffness, N/m (per rail seat).
    pub stiffness: f64,
    /// Viscous damping, N·s/m (0 when not given).
    pub damping: f64,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// The sleeper under one rail seat.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sleeper {
    /// Name of the reusable block it came from (`b70`), if any.
    pub name: Option<String>,
    /// Mass per rail seat (half a sleeper), kg.
    pub mass: f64,
    /// Contact area under the half sleeper, m², if declared.
    pub area: Option<f64>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// The ballast under one rail seat.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ballast {
    /// Spring stiffness, N/m: given directly, or k = E·A/h from modulus, area and thickness.
    pub stiffness: f64,
    /// Viscous damping, N·s/m (0 when not given).
    pub damping: f64,
    /// Participating ballast mass, kg (0 = massless).
    pub mass: f64,
    /// Young's modulus E of the ballast, Pa, when the spring was given that way.
    pub modulus: Option<f64>,
    /// Ballast thickness h, m, when given.
    pub thickness: Option<f64>,
    /// Loaded area A, m², when given.
    pub area: Option<f64>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// Seat spacing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Spacing {
    /// Every bay has this length, m.
    Uniform(f64),
    /// Bay lengths between consecutive seats, m (one fewer than seats).
    Bays(Vec<f64>),
}

/// Beam theory for the rail elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum BeamTheory {
    /// Euler–Bernoulli (default).
    EulerBernoulli,
    /// Timoshenko (shear deformation and rotary inertia).
    Timoshenko,
}

/// FEM discretisation options.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mesh {
    /// Beam elements between two seats (default 4).
    pub elements_per_bay: usize,
    /// Beam theory (default Euler–Bernoulli).
    pub theory: BeamTheory,
}

impl Default for Mesh {
    fn default() -> Self {
        Mesh {
            elements_per_bay: 4,
            theory: BeamTheory::EulerBernoulli,
        }
    }
}

/// Where per-seat stiffness comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessSource {
    /// Which source.
    pub kind: StiffnessKind,
    /// The call that declared it.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// The kinds of stiffness source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum StiffnessKind {
    /// Measured Benkelman deflection lines (FORMATS.md §1), calibrated into per-seat stiffness.
    Benkelman {
        /// The CSV file.
        file: DataFile,
        /// Wheel load of the measurement, N; `None` when the file carries `wheel_load_kn`.
        wheel_load: Option<f64>,
    },
    /// A declared statistical stand-in for unpublished data: per-seat maximum rail deflections
    /// drawn with this mean and sd (seeded), turned into per-seat stiffness downstream.
    StandIn {
        /// Standard deviation of the maximum rail deflection, m.
        sd: f64,
        /// Mean maximum rail deflection, m.
        mean: f64,
        /// Number of seats.
        seats: usize,
        /// Seed of the ChaCha8 generator.
        seed: u64,
        /// Wheel load the deflections refer to, N (`None`: the scenario's static wheel load).
        wheel_load: Option<f64>,
    },
}

/// Which seat parameter a calibration fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum CalibratedParameter {
    /// The ballast spring (the dissertation's per-seat ballast modulus), pad in series above.
    Ballast,
    /// The whole support under the rail at each seat.
    Support,
}

/// How Benkelman data become per-seat stiffness.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Calibration {
    /// The dissertation's §5.2.3 procedure (regression start, weighted updates).
    Dissertation {
        /// Stop when every change of a seat's maximum deflection is below this, m
        /// (default 0.01 mm).
        tolerance: f64,
        /// Iteration limit (default 30).
        max_iterations: usize,
    },
    /// Least squares over all deflection-line points at once.
    LeastSquares {
        /// Tikhonov weight α on (ln k_{j+1} − ln k_j)² of neighbouring seats, m² (it weighs
        /// against squared deflection residuals; default 1e-9 m² = 1e-3 mm², the FEM
        /// crate's default).
        regularisation: f64,
        /// Iteration limit (default 100).
        max_iterations: usize,
        /// Calibrated parameter (default ballast).
        parameter: CalibratedParameter,
    },
}

/// A track section: rail on discrete seats with layered supports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Track {
    /// Block name.
    pub name: String,
    /// The rail.
    pub rail: Rail,
    /// Seat spacing.
    pub spacing: Spacing,
    /// Number of seats, if declared (else it follows from the stiffness source).
    pub seats: Option<usize>,
    /// Seats with assumed (not calibrated) values at each end (default 0).
    pub boundary_seats: usize,
    /// Rail pad.
    pub pad: SpringLayer,
    /// Sleeper.
    pub sleeper: Sleeper,
    /// Under-sleeper pad, if any.
    pub under_sleeper_pad: Option<SpringLayer>,
    /// Ballast.
    pub ballast: Ballast,
    /// Sub-ballast mat, if any.
    pub sub_ballast_mat: Option<SpringLayer>,
    /// Subgrade spring, if any.
    pub subgrade: Option<SpringLayer>,
    /// Source of per-seat stiffness; `None`: every seat as declared.
    pub stiffness: Option<StiffnessSource>,
    /// Calibration method for a Benkelman source.
    pub calibration: Option<Calibration>,
    /// FEM mesh.
    pub mesh: Mesh,
    /// Free rail beyond the end seats, m (`None`: solver default).
    pub overhang: Option<f64>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}
