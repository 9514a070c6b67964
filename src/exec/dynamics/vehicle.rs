//! IR vehicle → `dvti_dyn::Vehicle`: bodies, wheelsets with their contacts, suspension
//! elements with their laws, and the Hertz constant.
//!
//! - Positions: an element's attachment offset is its declared x minus the body's x.
//! - `count` identical elements in parallel become one element with `count` times the
//!   stiffness, damping, mounting stiffness or table force. That is exact for every law here,
//!   including the series spring–damper (n equal Maxwell elements starting from the same state
//!   stay equal, and their sum is one Maxwell element with n·k_m and n·c).
//! - A spring with a series-mounted damper becomes a spring and a Maxwell element in
//!   parallel; a damper curve with a parallel spring becomes a spring and a table damper. A
//!   curve whose velocities start at 0 is extended oddly to negative velocities.
//! - A wheelset with `wheels = 2` carries one contact on each rail (rail 0 right, rail 1 left);
//!   both rails get the same track and irregularity, so only rail 0 is simulated
//!   (`mirror_rails`). `wheels = 1` is one contact on rail 0.

use crate::exec::ExecError;
use crate::ir;
use crate::syntax::Span;
use dvti_dyn::{Attachment, Body, Contact, DynError, Element, ElementLaw, WheelProfile};

/// Half the lateral distance of the two wheels of a wheelset, m (only used when roll is
/// modelled, which the planar model does not).
const WHEEL_DY: f64 = 0.75;

/// What a body is for the Table 33 comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Role {
    /// A rigid body that carries no wheelset (the car body).
    CarBody,
    /// A rigid body named as the carrier of a wheelset (a bogie frame).
    Bogie,
    /// A wheelset.
    Wheelset,
}

/// A converted vehicle.
#[derive(Debug, Clone)]
pub struct Converted {
    /// The solver's vehicle.
    pub vehicle: dvti_dyn::Vehicle,
    /// Role of every body, in `vehicle.bodies` order.
    pub roles: Vec<Role>,
    /// The Hertz constant.
    pub profile: WheelProfile,
    /// Both rails carry wheels (simulate rail 0, mirror rail 1).
    pub two_rails: bool,
}

impl Converted {
    /// Longitudinal extent of the wheels in the vehicle frame, m: (rearmost, foremost).
    pub fn wheel_extent(&self) -> (f64, f64) {
        let xs = self
            .vehicle
            .bodies
            .iter()
            .filter(|b| !b.contacts.is_empty())
            .map(|b| b.x);
        xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs()
}

/// The solver's Hertz constant for the declared contact law.
fn contact_profile(v: &ir::Vehicle) -> Result<WheelProfile, ExecError> {
    match &v.contact {
        ir::Contact::Hertz {
            coefficient,
            radius_exponent,
        } => {
            if close(*coefficient, 3.86e-8) && close(*radius_exponent, -0.115) {
                Ok(WheelProfile::Worn)
            } else if close(*coefficient, 4.57e-8) && close(*radius_exponent, -0.149) {
                Ok(WheelProfile::Conical)
            } else {
                Err(ExecError::at(
                    v.span,
                    "unsupported_contact",
                    format!(
                        "vehicle `{}`: Hertz constant G = {coefficient:e}·R^{radius_exponent} is \
                         not one the co-simulation offers",
                        v.name
                    ),
                    "use the worn profile hertz(coefficient = 3.86e-8, radius_exponent = -0.115) \
                     (THESIS.md) or Zhai's conical tread (4.57e-8, -0.149)",
                ))
            }
        }
        ir::Contact::Linear { stiffness } => Err(ExecError::at(
            v.span,
            "unsupported_contact",
            format!(
                "vehicle `{}`: a linear contact spring ({stiffness:e} N/m) is not offered by the \
                 co-simulation, which solves nonlinear Hertz contact",
                v.name
            ),
            "declare `contact = hertz(coefficient = 3.86e-8, radius_exponent = -0.115)`",
        )),
    }
}

/// The element laws of one declared suspension (`count` folded in), with name suffixes.
fn laws(s: &ir::Suspension) -> Result<Vec<(String, ElementLaw)>, ExecError> {
    let n = f64::from(s.count);
    let bad = |what: String| {
        ExecError::at(
            s.span,
            "suspension",
            format!("suspension `{}`: {what}", s.name),
            "a suspension element needs a positive stiffness or damping",
        )
    };
    if s.count == 0 {
        return Err(bad("`count = 0` acts with no element".into()));
    }
    let spring = |k: f64| ElementLaw::Spring { stiffness: n * k };
    let mut out = Vec::new();
    match &s.law {
        ir::SuspensionLaw::Spring { stiffness } => out.push((String::new(), spring(*stiffness))),
        ir::SuspensionLaw::Damper { damping } => out.push((
            String::new(),
            ElementLaw::Damper {
                damping: n * damping,
            },
        )),
        ir::SuspensionLaw::SpringDamper { stiffness, damping } => {
            if *stiffness > 0.0 {
                out.push((
                    String::new(),
                    ElementLaw::SpringDamper {
                        stiffness: n * stiffness,
                        damping: n * damping,
                    },
                ));
            } else if *damping > 0.0 {
                out.push((
                    String::new(),
                    ElementLaw::Damper {
                        damping: n * damping,
                    },
                ));
            } else {
                return Err(bad("neither stiffness nor damping is positive".into()));
            }
        }
        ir::SuspensionLaw::SpringSeriesDamper {
            stiffness,
            damping,
            mounting_stiffness,
        } => {
            if *stiffness > 0.0 {
                out.push((" spring".into(), spring(*stiffness)));
            }
            out.push((
                " damper".into(),
                ElementLaw::SeriesSpringDamper {
                    mounting_stiffness: n * mounting_stiffness,
                    damping: n * damping,
                },
            ));
        }
        ir::SuspensionLaw::DamperCurve {
            stiffness,
            velocity,
            force,
        } => {
            if *stiffness > 0.0 {
                out.push((" spring".into(), spring(*stiffness)));
            }
            let (v, f) = odd_extension(velocity, force);
            out.push((
                " damper".into(),
                ElementLaw::DamperTable {
                    velocity: v,
                    force: f.iter().map(|x| n * x).collect(),
                },
            ));
        }
    }
    Ok(out)
}

/// A table starting at zero velocity extended to negative velocities by F(−v) = −F(v).
fn odd_extension(velocity: &[f64], force: &[f64]) -> (Vec<f64>, Vec<f64>) {
    if velocity.first() != Some(&0.0) || velocity.len() != force.len() {
        return (velocity.to_vec(), force.to_vec());
    }
    let mut v: Vec<f64> = velocity[1..].iter().rev().map(|x| -x).collect();
    let mut f: Vec<f64> = force[1..].iter().rev().map(|x| -x).collect();
    v.extend_from_slice(velocity);
    f.extend_from_slice(force);
    (v, f)
}

/// Converts and validates a vehicle. Errors carry the span of the body, wheelset or
/// suspension they name, else the vehicle's.
pub fn convert(v: &ir::Vehicle) -> Result<Converted, ExecError> {
    let profile = contact_profile(v)?;
    let carriers: Vec<&str> = v.wheelsets.iter().map(|w| w.carrier.as_str()).collect();
    let mut bodies = Vec::new();
    let mut roles = Vec::new();
    for b in &v.bodies {
        let mut body = Body::rigid(&b.name, b.mass, b.pitch_inertia, b.x);
        body.roll_inertia = b.roll_inertia.unwrap_or(0.0);
        bodies.push(body);
        roles.push(if carriers.contains(&b.name.as_str()) {
            Role::Bogie
        } else {
            Role::CarBody
        });
    }
    let mut two_rails = !v.wheelsets.is_empty();
    for w in &v.wheelsets {
        let contacts = match w.wheels {
            1 => {
                two_rails = false;
                vec![Contact {
                    name: w.name.clone(),
                    rail: 0,
                    dy: 0.0,
                    wheel_radius: w.wheel_radius,
                }]
            }
            2 => vec![
                Contact {
                    name: format!("{}.right", w.name),
                    rail: 0,
                    dy: WHEEL_DY,
                    wheel_radius: w.wheel_radius,
                },
                Contact {
                    name: format!("{}.left", w.name),
                    rail: 1,
                    dy: -WHEEL_DY,
                    wheel_radius: w.wheel_radius,
                },
            ],
            n => {
                return Err(ExecError::at(
                    w.span,
                    "wheels",
                    format!(
                        "wheelset `{}` declares {n} wheels; the vertical-plane model has one \
                         wheel per rail",
                        w.name
                    ),
                    "declare `wheels = 2` (both rails) or `wheels = 1` (one rail)",
                ))
            }
        };
        bodies.push(Body::wheelset(&w.name, w.mass, w.x, contacts));
        roles.push(Role::Wheelset);
    }
    let index = |name: &str| bodies.iter().position(|b| b.name == name);
    let mut elements = Vec::new();
    for s in &v.suspensions {
        let end = |name: &str, which: &str| {
            index(name).ok_or_else(|| {
                ExecError::at(
                    s.span,
                    "unknown_body",
                    format!(
                        "suspension `{}`: its {which} end `{name}` is no body or wheelset of \
                         vehicle `{}`",
                        s.name, v.name
                    ),
                    "name a `body` or `wheelset` of the same vehicle",
                )
            })
        };
        let (u, l) = (end(&s.upper, "upper")?, end(&s.lower, "lower")?);
        let upper = Attachment::at(u, s.x - bodies[u].x);
        let lower = Attachment::at(l, s.x - bodies[l].x);
        for (suffix, law) in laws(s)? {
            elements.push(Element {
                name: format!("{}{suffix}", s.name),
                upper,
                lower,
                law,
            });
        }
    }
    let vehicle = dvti_dyn::Vehicle {
        name: v.name.clone(),
        bodies,
        elements,
        model_roll: false,
    };
    vehicle.validate().map_err(|e| vehicle_error(v, e))?;
    Ok(Converted {
        vehicle,
        roles,
        profile,
        two_rails,
    })
}

/// The span of the declaration a dynamics error names (body, wheelset or suspension).
pub fn span_of(v: &ir::Vehicle, e: &DynError) -> Span {
    let find_body = |name: &str| {
        v.bodies
            .iter()
            .find(|b| b.name == name)
            .map(|b| b.span)
            .or_else(|| v.wheelsets.iter().find(|w| w.name == name).map(|w| w.span))
    };
    let found = match e {
        DynError::Body { body, .. } => find_body(body),
        DynError::Element { element, .. } => {
            let base = element
                .strip_suffix(" spring")
                .or_else(|| element.strip_suffix(" damper"))
                .unwrap_or(element);
            v.suspensions
                .iter()
                .find(|s| s.name == base)
                .map(|s| s.span)
        }
        _ => None,
    };
    found.unwrap_or(v.span)
}

/// A vehicle validation error at the declaration it names.
pub fn vehicle_error(v: &ir::Vehicle, e: DynError) -> ExecError {
    ExecError::at(
        span_of(v, &e),
        "vehicle",
        format!("vehicle `{}`: {e}", v.name),
        "every body must be connected by a suspension element, and every group of bodies must \
         reach a wheelset",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// F(−v) = −F(v) for a table given from 0.
    #[test]
    fn odd_extension_mirrors_the_table() {
        let (v, f) = odd_extension(&[0.0, 0.1, 0.3], &[0.0, 1e3, 2e3]);
        assert_eq!(v, vec![-0.3, -0.1, 0.0, 0.1, 0.3]);
        assert_eq!(f, vec![-2e3, -1e3, 0.0, 1e3, 2e3]);
        let (v, _) = odd_extension(&[-0.1, 0.1], &[-1.0, 1.0]);
        assert_eq!(v, vec![-0.1, 0.1]);
    }
}
