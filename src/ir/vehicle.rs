//! Vehicles: rigid bodies, wheelsets, suspension elements, contact.
//!
//! Positions are longitudinal, m, in the vehicle frame: x = 0 at the car-body centre,
//! positive forward (in the running direction).

use super::schema::ranges::{r, NONE, POSITION, SUSPENSION_STIFFNESS};
use super::schema::{FieldSpec, Limit, Range};
use super::FieldSpans;
use crate::syntax::Span;
use crate::units::Dim;
use serde::Serialize;

crate::schema! {
    /// Fields of `body` blocks.
    pub mod body_schema ["body"] "A rigid body (car body, bogie frame)." {
        MASS = FieldSpec::quantity("mass", Dim::MASS, Limit::Positive).example("48000 kg").doc("mass")
            .range(r(10.0, 1e6, "t", 1e3, "car bodies weigh 10–100 t, bogie frames a few t"));
        PITCH_INERTIA = FieldSpec::quantity("pitch_inertia", Dim::INERTIA, Limit::Positive)
            .example("2397000 kg*m^2").doc("pitch inertia Iyy");
        ROLL_INERTIA = FieldSpec::quantity("roll_inertia", Dim::INERTIA, Limit::Positive)
            .example("89998 kg*m^2").optional("none").doc("roll inertia Ixx (for later lateral models)");
        YAW_INERTIA = FieldSpec::quantity("yaw_inertia", Dim::INERTIA, Limit::Positive)
            .example("2397000 kg*m^2").optional("none").doc("yaw inertia Izz");
        X = FieldSpec::quantity("x", Dim::LENGTH, Limit::Any).example("0 m").default_num(0.0, "0")
            .doc("position of the centre of mass").range(POSITION);
    }
}

/// Plausible wheel sizes.
const WHEEL_SIZE: &str =
    "wheels range from 0.335 m (small freight wheels) to 2.3 m diameter (steam driving wheels)";

crate::schema! {
    /// Fields of `wheelset` blocks.
    pub mod wheelset_schema ["wheelset"] "A wheelset on its carrier." {
        MASS = FieldSpec::quantity("mass", Dim::MASS, Limit::Positive).example("1500 kg").doc("mass")
            .range(r(10.0, 1e5, "kg", 1.0, "a wheelset weighs about 1–3 t"));
        X = FieldSpec::quantity("x", Dim::LENGTH, Limit::Any).example("6.45 m").doc("position").range(POSITION);
        WHEEL_RADIUS = FieldSpec::quantity("wheel_radius", Dim::LENGTH, Limit::Positive).example("0.575 m")
            .optional("from `wheel_diameter`").doc("rolling radius (or give `wheel_diameter`)")
            .range(r(0.1, 1.5, "m", 1.0, WHEEL_SIZE));
        WHEEL_DIAMETER = FieldSpec::quantity("wheel_diameter", Dim::LENGTH, Limit::Positive).example("1.15 m")
            .optional("from `wheel_radius`").doc("wheel diameter (or give `wheel_radius`)")
            .range(r(0.2, 3.0, "m", 1.0, WHEEL_SIZE));
        CARRIER = FieldSpec::other("carrier", "a body of this vehicle").example("bogie_front")
            .doc("the body it carries");
        WHEELS = FieldSpec::count("wheels", 1).default_count(2, "2").doc("wheels (a planar model lumps them)")
            .counts(1, 16, "a wheelset has two wheels; a planar model lumps them");
    }
}

crate::schema! {
    /// Fields of `suspension` blocks; the law follows from the fields given.
    pub mod suspension_schema ["suspension"]
        "A suspension element: `stiffness` → spring; `damping` → damper; both → spring ∥ damper; `damping` + `mounting_stiffness` → spring ∥ (damper in series with its mounting); `damper_curve` → nonlinear damper." {
        UPPER = FieldSpec::other("upper", "a body of this vehicle").example("car_body").doc("the body above");
        LOWER = FieldSpec::other("lower", "a body or wheelset of this vehicle").example("bogie_front")
            .doc("the body or wheelset below");
        X = FieldSpec::quantity("x", Dim::LENGTH, Limit::Any).example("4.95 m").doc("position").range(POSITION);
        COUNT = FieldSpec::count("count", 1).default_count(1, "1").doc("identical elements acting in parallel")
            .counts(1, 100, "a suspension stage has a few identical elements per position");
        STIFFNESS = FieldSpec::quantity("stiffness", Dim::STIFFNESS, Limit::NonNegative).example("8.91e6 N/m")
            .optional("none").doc("spring stiffness").range(SUSPENSION_STIFFNESS);
        DAMPING = FieldSpec::quantity("damping", Dim::DAMPING, Limit::Positive).example("4.5e4 N*s/m")
            .optional("none").doc("linear damping")
            .range(r(NONE, 1e8, "N*s/m", 1.0, "vehicle dampers are 1e3–1e5 N·s/m per element"));
        MOUNTING_STIFFNESS = FieldSpec::quantity("mounting_stiffness", Dim::STIFFNESS, Limit::Positive)
            .example("6.0e6 N/m").optional("rigid mounting").doc("stiffness in series with the damper")
            .range(SUSPENSION_STIFFNESS);
        DAMPER_CURVE = FieldSpec::other("damper_curve", "`curve(velocity, force)`")
            .example("curve(velocity = [0 m/s, 0.1 m/s], force = [0 kN, 2 kN])").optional("none")
            .doc("a nonlinear damper's force–velocity table");
    }
}

/// Plausible damper velocities.
const VELOCITY_RANGE: Range = r(
    -100.0,
    100.0,
    "m/s",
    1.0,
    "damper velocities stay within a few m/s",
);

crate::schema! {
    /// Arguments of `curve(…)`.
    pub mod curve_schema ["curve"] "A force–velocity table for a nonlinear damper." {
        VELOCITY = FieldSpec::quantity("velocity", Dim::SPEED, Limit::Any).example("[0 m/s, 0.1 m/s]")
            .list("0.1 m/s").doc("velocities, increasing").range(VELOCITY_RANGE);
        FORCE = FieldSpec::quantity("force", Dim::FORCE, Limit::Any).example("[0 kN, 2 kN]")
            .list("2 kN").doc("forces, one per velocity");
    }
}

crate::schema! {
    /// Arguments of `hertz(…)` (THESIS.md: G = 3.86·R^(−0.115)·10⁻⁸ m/N^(2/3), worn profile).
    pub mod hertz_schema ["hertz"] "Hertz wheel–rail contact, G = coefficient·R^radius_exponent." {
        COEFFICIENT = FieldSpec::quantity("coefficient", Dim::NONE, Limit::Positive).example("3.86e-8")
            .default_num(3.86e-8, "3.86e-8").doc("Hertz's G at R = 1 m, m/N^(2/3)")
            .range(r(1e-9, 1e-6, "", 1.0, "Hertz's G is 3.86e-8 m/N^(2/3) (at R = 1 m) for a worn wheel profile"));
        RADIUS_EXPONENT = FieldSpec::quantity("radius_exponent", Dim::NONE, Limit::Any).example("-0.115")
            .default_num(-0.115, "-0.115").doc("exponent of the wheel radius in G")
            .range(r(-2.0, 2.0, "", 1.0, "Hertz's G scales with R^-0.115 for a worn wheel profile"));
    }
}

crate::schema! {
    /// Arguments of `linear_contact(…)`.
    pub mod linear_contact_schema ["linear_contact"] "A linear contact spring." {
        STIFFNESS = FieldSpec::quantity("stiffness", Dim::STIFFNESS, Limit::Positive).example("1.4 GN/m")
            .doc("contact stiffness")
            .range(r(1e6, 1e11, "GN/m", 1e9, "linearised wheel–rail contact is about 1–2 GN/m"));
    }
}

/// A rigid body (car body, bogie frame).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Body {
    /// Name (`car_body`).
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Pitch inertia Iyy (about the lateral axis), kg·m².
    pub pitch_inertia: f64,
    /// Roll inertia Ixx, kg·m², if declared (for later lateral models).
    pub roll_inertia: Option<f64>,
    /// Yaw inertia Izz, kg·m², if declared.
    pub yaw_inertia: Option<f64>,
    /// Position of the centre of mass, m.
    pub x: f64,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// A wheelset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Wheelset {
    /// Name (`ws1`).
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Position, m.
    pub x: f64,
    /// Wheel rolling radius, m.
    pub wheel_radius: f64,
    /// The body (bogie) it belongs to.
    pub carrier: String,
    /// Wheels on the modelled rail line(s) (default 2: both rails lumped in a planar model).
    pub wheels: u32,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// The force law of a suspension element (per element; see [`Suspension::count`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum SuspensionLaw {
    /// Linear spring, stiffness N/m.
    Spring {
        /// N/m.
        stiffness: f64,
    },
    /// Linear damper, N·s/m.
    Damper {
        /// N·s/m.
        damping: f64,
    },
    /// Spring and damper in parallel.
    SpringDamper {
        /// N/m.
        stiffness: f64,
        /// N·s/m.
        damping: f64,
    },
    /// A spring in parallel with a damper that is mounted through its own stiffness
    /// (damper and mounting spring in series: one internal massless degree of freedom).
    SpringSeriesDamper {
        /// Main spring, N/m (0 for a bare damper with mounting).
        stiffness: f64,
        /// Damper, N·s/m.
        damping: f64,
        /// Mounting stiffness in series with the damper, N/m.
        mounting_stiffness: f64,
    },
    /// A nonlinear damper given by a force–velocity table (piecewise linear; odd extension
    /// for negative velocities when the table starts at 0), with an optional parallel spring.
    DamperCurve {
        /// Parallel spring, N/m (0 when none).
        stiffness: f64,
        /// Relative velocities, m/s, strictly increasing.
        velocity: Vec<f64>,
        /// Damper forces at those velocities, N.
        force: Vec<f64>,
    },
}

/// A suspension element between two bodies (or a body and a wheelset).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Suspension {
    /// Name (`primary_ws1`).
    pub name: String,
    /// The body above.
    pub upper: String,
    /// The body or wheelset below.
    pub lower: String,
    /// Longitudinal position of the element, m.
    pub x: f64,
    /// Identical elements acting in parallel at this position (default 1).
    pub count: u32,
    /// Force law of one element.
    pub law: SuspensionLaw,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// Wheel–rail contact.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Contact {
    /// Hertz: P = (δ/G)^(3/2), G = coefficient · R^exponent (m/N^(2/3), R in m);
    /// no tension (P = 0 for δ ≤ 0).
    Hertz {
        /// 3.86e-8 for a worn profile (THESIS.md).
        coefficient: f64,
        /// -0.115 (THESIS.md).
        radius_exponent: f64,
    },
    /// A linear contact spring, N/m (no tension).
    Linear {
        /// N/m.
        stiffness: f64,
    },
}

impl Default for Contact {
    /// Hertz with the defaults of `hertz(…)` (THESIS.md, worn profile).
    fn default() -> Self {
        Contact::Hertz {
            coefficient: hertz_schema::COEFFICIENT
                .number_default()
                .unwrap_or(f64::NAN),
            radius_exponent: hertz_schema::RADIUS_EXPONENT
                .number_default()
                .unwrap_or(f64::NAN),
        }
    }
}

/// A vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Vehicle {
    /// Block name.
    pub name: String,
    /// Rigid bodies in declaration order.
    pub bodies: Vec<Body>,
    /// Wheelsets in declaration order (front first is the usual convention).
    pub wheelsets: Vec<Wheelset>,
    /// Suspension elements.
    pub suspensions: Vec<Suspension>,
    /// Wheel–rail contact law.
    pub contact: Contact,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

impl Vehicle {
    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum::<f64>()
            + self.wheelsets.iter().map(|w| w.mass).sum::<f64>()
    }
}
