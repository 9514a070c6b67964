//! Vehicle topology in the vertical plane: rigid bodies (car body, bogies) and wheelsets
//! connected by suspension elements, wheelsets carrying the wheel–rail contacts.
//!
//! Sign convention (the whole crate): vertical displacement z is positive **downward**, as
//! rail deflection is; pitch θ is positive when the front (+x) goes down, so a point at
//! longitudinal offset dx moves by z + dx·θ; roll φ (only when [`Vehicle::model_roll`]) is
//! positive when the +y side goes down, adding dy·φ. Element forces are positive in
//! compression. Displacements are measured from the state where every spring is unstressed
//! and every wheel just touches the undeformed, perfect rail; gravity then sets the static
//! equilibrium.
//!
//! Lateral motion is not modelled; the structure (attachment dy, rails per contact, roll as
//! an optional dof) is laid out so it can be added.

use crate::error::{non_negative, positive, DynError, DynResult};
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.81;

/// What kind of body this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BodyKind {
    /// A rigid body with bounce and pitch (car body, bogie frame).
    Rigid,
    /// A wheelset: bounce only (its rotation about the axle is not a vertical-plane motion);
    /// carries the contacts.
    Wheelset,
}

/// One wheel–rail contact of a wheelset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Name of the wheel (e.g. "ws1.right"), used in outputs and errors.
    pub name: String,
    /// Index of the rail this wheel runs on (0, 1, ...); the co-simulation provides one track
    /// per rail index used.
    pub rail: usize,
    /// Lateral position of the contact relative to the wheelset centre (m, + to the right);
    /// only used when roll is modelled.
    pub dy: f64,
    /// Rolling radius of the wheel (m); enters the Hertz constant.
    pub wheel_radius: f64,
}

/// A rigid body or wheelset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Unique name (e.g. "car body", "bogie 1", "ws1").
    pub name: String,
    /// Rigid body or wheelset.
    pub kind: BodyKind,
    /// Mass (kg), > 0.
    pub mass: f64,
    /// Pitch inertia I_yy about the lateral axis through the centre of mass (kg·m²); > 0 for
    /// rigid bodies, ignored for wheelsets.
    pub pitch_inertia: f64,
    /// Roll inertia I_xx (kg·m²); used only when the vehicle models roll.
    pub roll_inertia: f64,
    /// Longitudinal position of the centre of mass in the vehicle frame (m, + forward). For a
    /// wheelset this is where its wheels touch the rail.
    pub x: f64,
    /// Contacts; non-empty for wheelsets, empty for rigid bodies.
    pub contacts: Vec<Contact>,
}

impl Body {
    /// A rigid body without contacts.
    pub fn rigid(name: &str, mass: f64, pitch_inertia: f64, x: f64) -> Body {
        Body {
            name: name.to_string(),
            kind: BodyKind::Rigid,
            mass,
            pitch_inertia,
            roll_inertia: 0.0,
            x,
            contacts: Vec::new(),
        }
    }

    /// A wheelset with the given contacts.
    pub fn wheelset(name: &str, mass: f64, x: f64, contacts: Vec<Contact>) -> Body {
        Body {
            name: name.to_string(),
            kind: BodyKind::Wheelset,
            mass,
            pitch_inertia: 0.0,
            roll_inertia: 0.0,
            x,
            contacts,
        }
    }
}

/// Where an element attaches: a body and an offset from its centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Attachment {
    /// Index into [`Vehicle::bodies`].
    pub body: usize,
    /// Longitudinal offset from the body's centre of mass (m, + forward).
    pub dx: f64,
    /// Lateral offset (m, + right); used only when roll is modelled.
    pub dy: f64,
}

impl Attachment {
    /// Attachment at longitudinal offset `dx`, on the centre line.
    pub fn at(body: usize, dx: f64) -> Attachment {
        Attachment { body, dx, dy: 0.0 }
    }
}

/// Constitutive law of a suspension element (force positive in compression, as a function
/// of the compression Δ = w_upper − w_lower and its rate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ElementLaw {
    /// Linear spring F = k·Δ.
    Spring {
        /// Stiffness (N/m).
        stiffness: f64,
    },
    /// Linear viscous damper F = c·Δ̇.
    Damper {
        /// Damping (N·s/m).
        damping: f64,
    },
    /// Spring and damper in parallel (Kelvin–Voigt): F = k·Δ + c·Δ̇.
    SpringDamper {
        /// Stiffness (N/m).
        stiffness: f64,
        /// Damping (N·s/m).
        damping: f64,
    },
    /// Damper with a mounting spring in series (Maxwell): F = k_m·(Δ − d) = c·ḋ, d the
    /// damper's own stroke (an internal massless first-order state). The secondary vertical
    /// damper of the locomotive (Csz with Km).
    SeriesSpringDamper {
        /// Mounting stiffness k_m (N/m).
        mounting_stiffness: f64,
        /// Damping c (N·s/m).
        damping: f64,
    },
    /// Nonlinear damper: force–velocity table, piecewise linear between the points, linear
    /// extrapolation with the end segments' slopes outside. Velocities strictly increasing,
    /// force non-decreasing (a passive damper) and zero at zero velocity.
    DamperTable {
        /// Compression velocities (m/s), strictly increasing, spanning 0.
        velocity: Vec<f64>,
        /// Forces (N) at those velocities.
        force: Vec<f64>,
    },
}

/// A suspension element between two bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Element {
    /// Unique name (e.g. "primary spring ws1 left").
    pub name: String,
    /// Upper attachment (compression = upper moves down relative to lower).
    pub upper: Attachment,
    /// Lower attachment.
    pub lower: Attachment,
    /// Force law.
    pub law: ElementLaw,
}

/// A vehicle: bodies, wheelsets and suspension elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// Name (e.g. "Bo'Bo' locomotive").
    pub name: String,
    /// Bodies and wheelsets.
    pub bodies: Vec<Body>,
    /// Suspension elements.
    pub elements: Vec<Element>,
    /// Model roll of every body (needs contacts on two rails with distinct dy).
    pub model_roll: bool,
}

/// Generalised coordinate kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DofKind {
    /// Vertical translation (m, + down).
    Bounce,
    /// Rotation about the lateral axis (rad, + front down).
    Pitch,
    /// Rotation about the longitudinal axis (rad, + right down).
    Roll,
}

impl DofKind {
    /// Lower-case word for tables ("bounce", "pitch", "roll").
    pub fn word(self) -> &'static str {
        match self {
            DofKind::Bounce => "bounce",
            DofKind::Pitch => "pitch",
            DofKind::Roll => "roll",
        }
    }
}

/// One generalised coordinate of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Dof {
    /// Body index.
    pub body: usize,
    /// Kind.
    pub kind: DofKind,
}

impl ElementLaw {
    /// Checks the law's values.
    fn validate(&self) -> Result<(), String> {
        let check = |what: &str, v: f64, strictly: bool| -> Result<(), String> {
            let ok = if strictly {
                positive(v)
            } else {
                non_negative(v)
            };
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "{what} {v} must be finite and {}",
                    if strictly { "> 0" } else { ">= 0" }
                ))
            }
        };
        match self {
            ElementLaw::Spring { stiffness } => check("stiffness", *stiffness, true),
            ElementLaw::Damper { damping } => check("damping", *damping, true),
            ElementLaw::SpringDamper { stiffness, damping } => {
                check("stiffness", *stiffness, true)?;
                check("damping", *damping, false)
            }
            ElementLaw::SeriesSpringDamper {
                mounting_stiffness,
                damping,
            } => {
                check("mounting stiffness", *mounting_stiffness, true)?;
                check("damping", *damping, true)
            }
            ElementLaw::DamperTable { velocity, force } => validate_table(velocity, force),
        }
    }

    /// Linear stiffness acting in parallel (N/m): 0 for dampers and the series element.
    pub fn parallel_stiffness(&self) -> f64 {
        match self {
            ElementLaw::Spring { stiffness } | ElementLaw::SpringDamper { stiffness, .. } => {
                *stiffness
            }
            _ => 0.0,
        }
    }

    /// Linear damping acting in parallel (N·s/m); for a table, its slope at zero velocity.
    pub fn parallel_damping(&self) -> f64 {
        match self {
            ElementLaw::Damper { damping } | ElementLaw::SpringDamper { damping, .. } => *damping,
            ElementLaw::DamperTable { velocity, force } => table_force(velocity, force, 0.0).1,
            _ => 0.0,
        }
    }
}

impl Vehicle {
    /// The generalised coordinates in order: per body bounce, then pitch (rigid bodies), then
    /// roll (if modelled).
    pub fn dofs(&self) -> Vec<Dof> {
        let mut d = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            d.push(Dof {
                body: i,
                kind: DofKind::Bounce,
            });
            if b.kind == BodyKind::Rigid {
                d.push(Dof {
                    body: i,
                    kind: DofKind::Pitch,
                });
            }
            if self.model_roll {
                d.push(Dof {
                    body: i,
                    kind: DofKind::Roll,
                });
            }
        }
        d
    }

    /// All contacts in order (wheelset by wheelset) with the index of their wheelset.
    pub fn contacts(&self) -> Vec<(usize, &Contact)> {
        self.bodies
            .iter()
            .enumerate()
            .flat_map(|(i, b)| b.contacts.iter().map(move |c| (i, c)))
            .collect()
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
}

mod system;
pub(crate) use validate::{table_force, validate_table};
mod validate;

pub use system::VehicleSystem;
