//! Rails, support layers, tracks and their stiffness sources.

use super::schema::ranges::{self as rg, r, DEFLECTION, LAYER_DAMPING, LAYER_STIFFNESS, MM, NONE};
use super::schema::{FieldSpec, Limit, Symbolic};
use super::DataFile;
use super::FieldSpans;
use crate::syntax::Span;
use crate::units::Dim;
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

crate::schema! {
    /// Fields of `rail` blocks (EN 13674 profiles and crane/light rails).
    pub mod rail_schema ["rail"] "A rail profile (values per rail)." {
        YOUNGS_MODULUS = FieldSpec::quantity("youngs_modulus", Dim::PRESSURE, Limit::Positive)
            .example("210000 N/mm^2").doc("Young's modulus E")
            .range(r(50e9, 400e9, "N/mm^2", 1e6, "rail steels have E = 200–215 kN/mm²"));
        SECOND_MOMENT = FieldSpec::quantity("second_moment", Dim::SECOND_MOMENT, Limit::Positive)
            .example("3038 cm^4").doc("second moment of area I, vertical bending")
            .range(r(1e-6, 1e-3, "cm^4", 1e-8, "60E2 has 3038 cm⁴; light rails have a few hundred, crane rails up to some 10 000 cm⁴"));
        MASS_PER_LENGTH = FieldSpec::quantity("mass_per_length", Dim::MASS_PER_LENGTH, Limit::Positive)
            .example("60.21 kg/m").doc("mass per length")
            .range(r(10.0, 200.0, "kg/m", 1.0, "60E2 weighs 60.21 kg/m; light rails 20, crane rails up to 150 kg/m"));
        AREA = FieldSpec::quantity("area", Dim::AREA, Limit::Positive)
            .example("76.70 cm^2").doc("cross-section area")
            .range(r(1e-3, 3e-2, "cm^2", 1e-4, "60E2 has 76.70 cm²; rails lie within 10–300 cm²"));
        SHEAR_MODULUS = FieldSpec::quantity("shear_modulus", Dim::PRESSURE, Limit::Positive)
            .example("80770 N/mm^2").doc("shear modulus G (Timoshenko beams)")
            .range(r(20e9, 160e9, "N/mm^2", 1e6, "rail steels have G = 77–81 kN/mm²"));
        SHEAR_COEFFICIENT = FieldSpec::quantity("shear_coefficient", Dim::NONE, Limit::Positive)
            .example("0.4").doc("Timoshenko shear coefficient κ")
            .range(r(NONE, 1.0, "", 1.0, "Timoshenko's shear coefficient of a rail section is about 0.3–0.5 and at most 1"));
    }
}

crate::schema! {
    /// Fields of the support layers under one rail seat.
    pub mod layer_schema ["pad", "under_sleeper_pad", "sub_ballast_mat", "subgrade"]
        "A spring with a parallel damper, per rail seat." {
        STIFFNESS = FieldSpec::quantity("stiffness", Dim::STIFFNESS, Limit::Positive)
            .example("300 kN/mm").doc("spring stiffness per rail seat").range(LAYER_STIFFNESS);
        DAMPING = FieldSpec::quantity("damping", Dim::DAMPING, Limit::NonNegative)
            .example("50 kN*s/m").default_num(0.0, "0").doc("viscous damping per rail seat")
            .range(LAYER_DAMPING);
    }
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

crate::schema! {
    /// Fields of `sleeper` blocks.
    pub mod sleeper_schema ["sleeper"] "The sleeper under one rail seat." {
        MASS = FieldSpec::quantity("mass", Dim::MASS, Limit::Positive)
            .example("150 kg").doc("mass per rail seat (half a sleeper)")
            .range(r(10.0, 1000.0, "kg", 1.0, "half a concrete sleeper weighs about 150 kg, half a timber sleeper 40 kg"));
        AREA = FieldSpec::quantity("area", Dim::AREA, Limit::Positive)
            .example("273000 mm^2").optional("none").doc("contact area under the half sleeper")
            .range(LOADED_AREA);
    }
}

/// Loaded area of half a sleeper.
const LOADED_AREA: super::schema::Range = r(0.01, 2.0, "mm^2", 1e-6, "half a B70 sleeper bears on 273 000 mm²; loaded areas per seat lie within 10 000–2 000 000 mm²");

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

crate::schema! {
    /// Fields of `ballast` blocks: a spring given directly, or from modulus, thickness and area.
    pub mod ballast_schema ["ballast"]
        "The ballast under one rail seat: `stiffness`, or `modulus`, `thickness` and `area` (k = E·A/h)." {
        STIFFNESS = FieldSpec::quantity("stiffness", Dim::STIFFNESS, Limit::Positive)
            .example("150 kN/mm").optional("from `modulus`").doc("spring stiffness per rail seat")
            .range(LAYER_STIFFNESS);
        MODULUS = FieldSpec::quantity("modulus", Dim::PRESSURE, Limit::Positive)
            .example("14 N/mm^2").optional("`stiffness` given").doc("Young's modulus E of the ballast")
            .range(r(0.1e6, 10_000e6, "N/mm^2", 1e6, "ballast moduli are 10–500 N/mm² (the dissertation starts at 50 N/mm²)"));
        THICKNESS = FieldSpec::quantity("thickness", Dim::LENGTH, Limit::Positive)
            .example("300 mm").optional("none").doc("ballast thickness h")
            .range(r(0.05, 3.0, "mm", MM, "ballast beds are 250–500 mm deep"));
        AREA = FieldSpec::quantity("area", Dim::AREA, Limit::Positive)
            .example("273000 mm^2").optional("none").doc("loaded area A").range(LOADED_AREA);
        DAMPING = FieldSpec::quantity("damping", Dim::DAMPING, Limit::NonNegative)
            .example("58.8 kN*s/m").default_num(0.0, "0").doc("viscous damping per rail seat")
            .range(LAYER_DAMPING);
        MASS = FieldSpec::quantity("mass", Dim::MASS, Limit::NonNegative)
            .example("400 kg").default_num(0.0, "0").doc("participating ballast mass (0 = massless)")
            .range(r(NONE, 5000.0, "kg", 1.0, "the participating ballast mass per seat is some hundred kg"));
    }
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

crate::symbols!(BeamTheory {
    "euler_bernoulli" => EulerBernoulli,
    "timoshenko" => Timoshenko,
});

crate::schema! {
    /// Fields of `mesh` blocks.
    pub mod mesh_schema ["mesh"] "FEM discretisation options." {
        ELEMENTS_PER_BAY = FieldSpec::count("elements_per_bay", 1).default_count(4, "4")
            .doc("beam elements between two seats")
            .counts(1, 1024, "the FEM solver accepts up to 1024 elements per bay; 4 already converge (§5.2.1)");
        THEORY = FieldSpec::symbol("theory", BeamTheory::NAMES).default_symbol("euler_bernoulli")
            .doc("beam theory of the rail elements");
    }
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
        // The defaults of the `mesh` schema (4 elements per bay, Euler–Bernoulli).
        Mesh {
            elements_per_bay: mesh_schema::ELEMENTS_PER_BAY
                .count_default()
                .and_then(|n| usize::try_from(n).ok())
                .unwrap_or(4),
            theory: BeamTheory::EulerBernoulli,
        }
    }
}

/// Where per-seat stiffness comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessSource {
    /// Which source.
    pub kind: StiffnessKind,
    /// The dissertation's printed values to show beside those computed from it
    /// (`reference = thesis.section4_inside`); `None`: no comparison.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<super::printed::PrintedReference>,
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

crate::symbols!(CalibratedParameter {
    "ballast" => Ballast,
    "support" => Support,
});

crate::schema! {
    /// Arguments of `benkelman(…)`.
    pub mod benkelman_schema ["benkelman"] "Measured Benkelman deflection lines (CSV)." {
        FILE = FieldSpec::text("file").example("\"../data/section4_inside.csv\"")
            .doc("the CSV file (FORMATS.md §1), relative to the file that names it");
        WHEEL_LOAD = FieldSpec::quantity("wheel_load", Dim::FORCE, Limit::Positive)
            .example("85 kN").optional("the file's `wheel_load_kn` column")
            .doc("wheel load of the measurement").range(rg::WHEEL_LOAD);
        REFERENCE = FieldSpec::other("reference", "printed values (`printed(…)`, named in stdlib/thesis.dvti)")
            .example("thesis.section4_inside").optional("no comparison")
            .doc("the dissertation's printed values to compare with");
    }
}

crate::schema! {
    /// Arguments of `printed(…)`.
    pub mod printed_schema ["printed"] "The dissertation's printed values of one data set, simulation case or study table (stdlib/thesis.dvti names them)." {
        SET = FieldSpec::text("set").example("\"section4_inside\"")
            .doc("measured data sets `section3_field_side`, `section3_inside`, `section4_field_side`, `section4_inside` (for `benkelman(…)`); Table 35 cases `table35_2012`, `table35_2014`, `table35_2012_geometry_only`, `table35_2014_geometry_only` (for a scenario); `table40` (for a study)");
    }
}

crate::schema! {
    /// Arguments of `stand_in(…)`.
    pub mod stand_in_schema ["stand_in"] "A declared statistical stand-in for per-seat stiffness." {
        SD = FieldSpec::quantity("sd", Dim::LENGTH, Limit::Positive).example("0.20 mm")
            .doc("standard deviation of the maximum rail deflection").range(DEFLECTION);
        MEAN = FieldSpec::quantity("mean", Dim::LENGTH, Limit::Positive).example("1.0 mm")
            .doc("mean maximum rail deflection").range(DEFLECTION);
        SEATS = FieldSpec::count("seats", 1).example("75").doc("number of seats").counts(1, 100_000, SEATS_WHY);
        SEED = FieldSpec::count("seed", 0).example("3").doc("seed of the ChaCha8 generator");
        WHEEL_LOAD = FieldSpec::quantity("wheel_load", Dim::FORCE, Limit::Positive)
            .example("105 kN").optional("the scenario's static wheel load")
            .doc("wheel load the deflections refer to").range(rg::WHEEL_LOAD);
    }
}

/// Where the plausible number of seats comes from.
pub(crate) const SEATS_WHY: &str =
    "100 000 seats are 60 km of track; a calibrated section has some tens";
/// Where the plausible number of calibration iterations comes from.
const ITERATIONS_WHY: &str = "the calibrations converge in 5–50 iterations";

crate::schema! {
    /// Arguments of `dissertation(…)`.
    pub mod dissertation_schema ["dissertation"] "The dissertation's calibration procedure (§5.2.3)." {
        TOLERANCE = FieldSpec::quantity("tolerance", Dim::LENGTH, Limit::Positive)
            .example("0.01 mm").default_num(1e-5, "0.01 mm")
            .doc("stop when no seat's maximum deflection changes by more")
            .range(r(1e-9, 1e-3, "mm", MM, "the data are rounded to 0.01 mm; a stop rule above 1 mm stops before fitting anything"));
        MAX_ITERATIONS = FieldSpec::count("max_iterations", 1).example("30").default_count(30, "30")
            .doc("iteration limit").counts(1, 100_000, ITERATIONS_WHY);
    }
}

crate::schema! {
    /// Arguments of `least_squares(…)`.
    pub mod least_squares_schema ["least_squares"] "Least-squares calibration of per-seat stiffness." {
        // The weight multiplies (ln k_{j+1} − ln k_j)² against squared deflection residuals,
        // so it is an area; the default is the FEM crate's 1e-3 mm².
        REGULARISATION = FieldSpec::quantity("regularisation", Dim::AREA, Limit::NonNegative)
            .example("0.001 mm^2").default_num(1e-9, "0.001 mm^2")
            .doc("Tikhonov weight on (ln k_{j+1} − ln k_j)² of neighbouring seats")
            .range(r(NONE, 1.0, "mm^2", 1e-6, "the weight is set against squared deflections of about 1 mm² (default 0.001 mm²)"));
        MAX_ITERATIONS = FieldSpec::count("max_iterations", 1).example("100").default_count(100, "100")
            .doc("iteration limit").counts(1, 100_000, ITERATIONS_WHY);
        PARAMETER = FieldSpec::symbol("parameter", CalibratedParameter::NAMES)
            .example("ballast").default_symbol("ballast").doc("the calibrated seat parameter");
    }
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

crate::schema! {
    /// Fields of `track` blocks.
    pub mod track_schema ["track"] "A track section: rail on discrete seats with layered supports." {
        RAIL = FieldSpec::block("rail", "rail").example("r60e2").doc("the rail");
        SPACING = FieldSpec::quantity("spacing", Dim::LENGTH, Limit::Positive).example("600 mm")
            .list("600 mm").doc("seat spacing, or a list of the bay lengths between seats").range(rg::SPACING);
        SEATS = FieldSpec::count("seats", 2).example("75").optional("from the stiffness source")
            .doc("number of seats").counts(1, 100_000, SEATS_WHY);
        BOUNDARY_SEATS = FieldSpec::count("boundary_seats", 0).example("10").default_count(0, "0")
            .doc("seats with assumed (not calibrated) values at each end")
            .counts(0, 10_000, "the dissertation assumes 10 seats at each end");
        PAD = FieldSpec::block("pad", "pad").example("{ stiffness = 300 kN/mm }").doc("rail pad");
        SLEEPER = FieldSpec::block("sleeper", "sleeper").example("{ mass = 150 kg }").doc("sleeper");
        BALLAST = FieldSpec::block("ballast", "ballast").example("{ stiffness = 150 kN/mm }").doc("ballast");
        UNDER_SLEEPER_PAD = FieldSpec::block("under_sleeper_pad", "under_sleeper_pad")
            .example("{ stiffness = 100 kN/mm }").optional("none").doc("under-sleeper pad");
        SUB_BALLAST_MAT = FieldSpec::block("sub_ballast_mat", "sub_ballast_mat")
            .example("{ stiffness = 100 kN/mm }").optional("none").doc("sub-ballast mat");
        SUBGRADE = FieldSpec::block("subgrade", "subgrade")
            .example("{ stiffness = 100 kN/mm }").optional("none").doc("subgrade spring");
        STIFFNESS = FieldSpec::other("stiffness", "`benkelman(…)` or `stand_in(…)`")
            .example("benkelman(\"file.csv\", wheel_load = 85 kN)").optional("uniform: every seat as declared")
            .doc("source of per-seat stiffness");
        CALIBRATION = FieldSpec::other("calibration", "`dissertation(…)` or `least_squares(…)`")
            .example("least_squares(regularisation = 0.001 mm^2)").optional("none")
            .doc("calibration method (needs a `benkelman` source)");
        MESH = FieldSpec::block("mesh", "mesh").example("{ elements_per_bay = 4 }")
            .optional("4 Euler–Bernoulli elements per bay").doc("FEM mesh");
        OVERHANG = FieldSpec::quantity("overhang", Dim::LENGTH, Limit::NonNegative).example("1.2 m")
            .optional("solver default").doc("free rail beyond the end seats")
            .range(r(NONE, 100.0, "m", 1.0, "free rail beyond the end seats is a few metres at most"));
    }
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
