//! Vehicles: rigid bodies, wheelsets, suspension elements, contact.
//!
//! Positions are longitudinal, m, in the vehicle frame: x = 0 at the car-body centre,
//! positive forward (in the running direction).

use super::FieldSpans;
use crate::syntax::Span;
use serde::Serialize;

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
