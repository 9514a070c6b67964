//! Checking a vehicle before it is simulated: every body, wheel and element, and that every
//! group of connected bodies stands on a wheelset.

use super::*;

/// Checks a piecewise-linear damper table.
pub(crate) fn validate_table(velocity: &[f64], force: &[f64]) -> Result<(), String> {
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
}
