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

/// Checks a piecewise-linear damper table.
fn validate_table(velocity: &[f64], force: &[f64]) -> Result<(), String> {
    if velocity.len() != force.len() {
        return Err(format!(
            "{} velocities but {} forces",
            velocity.len(),
            force.len()
        ));
    }
    if velocity.len() < 2 {
        return Err("a damper table needs at least 2 points".into());
    }
    if velocity.iter().chain(force).any(|v| !v.is_finite()) {
        return Err("table values must be finite".into());
    }
    for i in 1..velocity.len() {
        if velocity[i] <= velocity[i - 1] {
            return Err(format!(
                "velocities must strictly increase (point {i}: {} after {})",
                velocity[i],
                velocity[i - 1]
            ));
        }
        if force[i] < force[i - 1] {
            return Err(format!(
                "force must not decrease with velocity (point {i}); a passive damper"
            ));
        }
    }
    let scale = force.iter().fold(0.0f64, |m, f| m.max(f.abs())).max(1.0);
    if table_force(velocity, force, 0.0).0.abs() > 1e-9 * scale {
        return Err("force at zero velocity must be 0".into());
    }
    Ok(())
}

/// Piecewise-linear table value and slope at `v` (linear extrapolation outside).
pub(crate) fn table_force(velocity: &[f64], force: &[f64], v: f64) -> (f64, f64) {
    let n = velocity.len().min(force.len());
    if n < 2 {
        return (0.0, 0.0);
    }
    let upper = velocity[..n].partition_point(|&x| x <= v);
    let i = upper.saturating_sub(1).min(n - 2);
    let slope = (force[i + 1] - force[i]) / (velocity[i + 1] - velocity[i]);
    (force[i] + slope * (v - velocity[i]), slope)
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
    /// Checks every body and element, then connectivity: a body connected to no element is
    /// an error naming it, and every group of connected bodies must contain a wheelset.
    pub fn validate(&self) -> DynResult<()> {
        if self.bodies.is_empty() {
            return Err(DynError::Vehicle("no bodies".into()));
        }
        let body_err = |b: &Body, what: String| DynError::Body {
            body: b.name.clone(),
            what,
        };
        for (i, b) in self.bodies.iter().enumerate() {
            if b.name.trim().is_empty() {
                return Err(DynError::Vehicle(format!("body {i} has an empty name")));
            }
            if self.bodies[..i].iter().any(|o| o.name == b.name) {
                return Err(body_err(b, "duplicate body name".into()));
            }
            if !positive(b.mass) {
                return Err(body_err(
                    b,
                    format!("mass {} kg must be finite and > 0", b.mass),
                ));
            }
            if !b.x.is_finite() {
                return Err(body_err(b, format!("position x = {} m is not finite", b.x)));
            }
            match b.kind {
                BodyKind::Rigid => {
                    if !positive(b.pitch_inertia) {
                        return Err(body_err(
                            b,
                            format!(
                                "pitch inertia {} kg·m² must be finite and > 0",
                                b.pitch_inertia
                            ),
                        ));
                    }
                    if !b.contacts.is_empty() {
                        return Err(body_err(b, "only wheelsets carry contacts".into()));
                    }
                }
                BodyKind::Wheelset => {
                    if b.contacts.is_empty() {
                        return Err(body_err(b, "a wheelset needs at least one contact".into()));
                    }
                    for c in &b.contacts {
                        if !positive(c.wheel_radius) {
                            return Err(body_err(
                                b,
                                format!(
                                    "wheel '{}': radius {} m must be finite and > 0",
                                    c.name, c.wheel_radius
                                ),
                            ));
                        }
                        if !c.dy.is_finite() {
                            return Err(body_err(b, format!("wheel '{}': dy not finite", c.name)));
                        }
                    }
                }
            }
            if self.model_roll && !positive(b.roll_inertia) {
                return Err(body_err(
                    b,
                    format!(
                        "roll is modelled: roll inertia {} kg·m² must be finite and > 0",
                        b.roll_inertia
                    ),
                ));
            }
        }
        let wheels: Vec<&Contact> = self.bodies.iter().flat_map(|b| &b.contacts).collect();
        for (i, c) in wheels.iter().enumerate() {
            if wheels[..i].iter().any(|o| o.name == c.name) {
                return Err(DynError::Vehicle(format!(
                    "duplicate wheel name '{}'",
                    c.name
                )));
            }
        }
        for (i, e) in self.elements.iter().enumerate() {
            let el_err = |what: String| DynError::Element {
                element: if e.name.is_empty() {
                    format!("#{i}")
                } else {
                    e.name.clone()
                },
                what,
            };
            for (end, a) in [("upper", e.upper), ("lower", e.lower)] {
                if a.body >= self.bodies.len() {
                    return Err(el_err(format!(
                        "{end} body index {} out of range ({} bodies)",
                        a.body,
                        self.bodies.len()
                    )));
                }
                if !a.dx.is_finite() || !a.dy.is_finite() {
                    return Err(el_err(format!("{end} attachment offset not finite")));
                }
            }
            if e.upper.body == e.lower.body {
                return Err(el_err("connects a body to itself".into()));
            }
            e.law.validate().map_err(el_err)?;
        }
        self.check_connectivity()
    }

    /// Union-find over bodies; errors name the first offending body.
    fn check_connectivity(&self) -> DynResult<()> {
        let n = self.bodies.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut connected = vec![false; n];
        for e in &self.elements {
            connected[e.upper.body] = true;
            connected[e.lower.body] = true;
            let (a, b) = (
                find(&mut parent, e.upper.body),
                find(&mut parent, e.lower.body),
            );
            parent[a] = b;
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let lone_wheelset = n == 1 && b.kind == BodyKind::Wheelset;
            if !connected[i] && !lone_wheelset {
                return Err(DynError::Body {
                    body: b.name.clone(),
                    what: "is connected to nothing (no suspension element attaches to it)".into(),
                });
            }
        }
        let mut has_wheelset = vec![false; n];
        for (i, b) in self.bodies.iter().enumerate() {
            if b.kind == BodyKind::Wheelset {
                let r = find(&mut parent, i);
                has_wheelset[r] = true;
            }
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let r = find(&mut parent, i);
            if !has_wheelset[r] {
                return Err(DynError::Body {
                    body: b.name.clone(),
                    what: "belongs to a group of bodies that reaches no wheelset (it would float)"
                        .into(),
                });
            }
        }
        Ok(())
    }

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

/// The vehicle's linear structure in matrix form, built once: dof list, diagonal mass,
/// linear stiffness and damping, the compression rows of nonlinear and series elements,
/// contact rows and gravity.
#[derive(Debug, Clone)]
pub struct VehicleSystem {
    /// Generalised coordinates.
    pub dofs: Vec<Dof>,
    /// Diagonal mass matrix (kg or kg·m²).
    pub mass: Vec<f64>,
    /// Linear stiffness of the parallel springs (row-major n×n).
    pub stiffness: Vec<f64>,
    /// Linear damping of the parallel dampers (row-major n×n); tables excluded.
    pub damping: Vec<f64>,
    /// Series spring–damper elements: (compression row, k_m, c, element index).
    pub series: Vec<(Vec<f64>, f64, f64, usize)>,
    /// Table dampers: (compression row, element index).
    pub tables: Vec<(Vec<f64>, usize)>,
    /// Contact rows: wheel displacement w_c = row·q; (row, wheelset body, contact).
    pub contact_rows: Vec<Vec<f64>>,
    /// Gravity load vector (N).
    pub gravity: Vec<f64>,
}

impl VehicleSystem {
    /// Builds the matrices of a validated vehicle.
    pub fn new(vehicle: &Vehicle) -> DynResult<VehicleSystem> {
        vehicle.validate()?;
        let dofs = vehicle.dofs();
        let n = dofs.len();
        let index =
            |body: usize, kind: DofKind| dofs.iter().position(|d| d.body == body && d.kind == kind);
        let point_row = |a: &Attachment| -> Vec<f64> {
            let mut r = vec![0.0; n];
            if let Some(i) = index(a.body, DofKind::Bounce) {
                r[i] += 1.0;
            }
            if let Some(i) = index(a.body, DofKind::Pitch) {
                r[i] += a.dx;
            }
            if let Some(i) = index(a.body, DofKind::Roll) {
                r[i] += a.dy;
            }
            r
        };
        let mut mass = vec![0.0; n];
        let mut gravity = vec![0.0; n];
        for (i, d) in dofs.iter().enumerate() {
            let b = &vehicle.bodies[d.body];
            mass[i] = match d.kind {
                DofKind::Bounce => b.mass,
                DofKind::Pitch => b.pitch_inertia,
                DofKind::Roll => b.roll_inertia,
            };
            if d.kind == DofKind::Bounce {
                gravity[i] = b.mass * GRAVITY;
            }
        }
        let mut stiffness = vec![0.0; n * n];
        let mut damping = vec![0.0; n * n];
        let mut series = Vec::new();
        let mut tables = Vec::new();
        for (ei, e) in vehicle.elements.iter().enumerate() {
            let up = point_row(&e.upper);
            let lo = point_row(&e.lower);
            let a: Vec<f64> = up.iter().zip(&lo).map(|(u, l)| u - l).collect();
            let add = |m: &mut [f64], k: f64| {
                if k != 0.0 {
                    for i in 0..n {
                        for j in 0..n {
                            m[i * n + j] += k * a[i] * a[j];
                        }
                    }
                }
            };
            match &e.law {
                ElementLaw::SeriesSpringDamper {
                    mounting_stiffness,
                    damping: c,
                } => series.push((a.clone(), *mounting_stiffness, *c, ei)),
                ElementLaw::DamperTable { .. } => tables.push((a.clone(), ei)),
                law => {
                    add(&mut stiffness, law.parallel_stiffness());
                    add(&mut damping, law.parallel_damping());
                }
            }
        }
        let mut contact_rows = Vec::new();
        for (bi, b) in vehicle.bodies.iter().enumerate() {
            for c in &b.contacts {
                contact_rows.push(point_row(&Attachment {
                    body: bi,
                    dx: 0.0,
                    dy: c.dy,
                }));
            }
        }
        Ok(VehicleSystem {
            dofs,
            mass,
            stiffness,
            damping,
            series,
            tables,
            contact_rows,
            gravity,
        })
    }

    /// Number of generalised coordinates.
    pub fn n(&self) -> usize {
        self.dofs.len()
    }
}
