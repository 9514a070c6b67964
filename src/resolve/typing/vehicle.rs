//! `vehicle` blocks: bodies, wheelsets, suspension elements, contact.

use super::{decl_span, Cx, Fields};
use crate::diag::{did_you_mean, Diagnostic};
use crate::ir::{
    body_schema as bo, curve_schema as cu, hertz_schema as hz, linear_contact_schema as lc,
    suspension_schema as su, wheelset_schema as ws,
};
use crate::ir::{Body, Contact, FieldSpans, Suspension, SuspensionLaw, Vehicle, Wheelset};
use crate::resolve::value::{Record, VKind, Value};
use crate::syntax::Span;
use std::collections::BTreeSet;

fn body(cx: &mut Cx<'_>, rec: &Record) -> Option<Body> {
    let mut f = Fields::of(rec, &bo::BLOCK);
    let m = f.quantity(cx, &bo::MASS);
    let iyy = f.quantity(cx, &bo::PITCH_INERTIA);
    let ixx = f.quantity_opt(cx, &bo::ROLL_INERTIA);
    let izz = f.quantity_opt(cx, &bo::YAW_INERTIA);
    let x = f.quantity(cx, &bo::X);
    let field_spans = f.finish(cx);
    Some(Body {
        name: rec.name.clone().unwrap_or_default(),
        mass: m?,
        pitch_inertia: iyy?,
        roll_inertia: ixx?,
        yaw_inertia: izz?,
        x: x?,
        span: decl_span(rec),
        field_spans,
    })
}

/// The name a reference field (`upper = car_body`) was written with.
fn reference<'v>(cx: &mut Cx<'_>, v: &'v Value, what: &str) -> Option<(&'v str, Span)> {
    match (&v.kind, &v.ident) {
        (VKind::Error, _) => None,
        (_, Some(n)) => Some((n.as_str(), v.span)),
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!(
                        "`{what}` must name a body of this vehicle, found {}",
                        v.describe()
                    ),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(format!("write the body's name, e.g. `{what} = car_body`")),
            );
            None
        }
    }
}

fn wheelset(cx: &mut Cx<'_>, rec: &Record) -> Option<(Wheelset, Span)> {
    let mut f = Fields::of(rec, &ws::BLOCK);
    let m = f.quantity(cx, &ws::MASS);
    let x = f.quantity(cx, &ws::X);
    let r = f.quantity_opt(cx, &ws::WHEEL_RADIUS);
    let d = f.quantity_opt(cx, &ws::WHEEL_DIAMETER);
    let carrier = f
        .value(cx, &ws::CARRIER)
        .and_then(|v| reference(cx, v, "carrier"));
    let wheels = f.whole(cx, &ws::WHEELS);
    let field_spans = f.finish(cx);
    let radius = match (r?, d?) {
        (Some(r), None) => r,
        (None, Some(d)) => d / 2.0,
        (Some(_), Some(_)) => {
            cx.err(
                Diagnostic::error(
                    "conflicting_fields",
                    format!(
                        "{} gives both `wheel_radius` and `wheel_diameter`",
                        rec.describe()
                    ),
                )
                .with_label(rec.span, "give one of them"),
            );
            return None;
        }
        (None, None) => {
            cx.err(
                Diagnostic::error(
                    "missing_field",
                    format!("{} has no wheel size", rec.describe()),
                )
                .with_label(
                    rec.span,
                    "`wheel_radius` or `wheel_diameter` is required here",
                )
                .with_help("add `wheel_diameter = 1.15 m`"),
            );
            return None;
        }
    };
    let (carrier, carrier_span) = carrier?;
    Some((
        Wheelset {
            name: rec.name.clone().unwrap_or_default(),
            mass: m?,
            x: x?,
            wheel_radius: radius,
            carrier: carrier.to_string(),
            wheels: u32::try_from(wheels?).ok()?,
            span: decl_span(rec),
            field_spans,
        },
        carrier_span,
    ))
}

fn curve(cx: &mut Cx<'_>, v: &Value) -> Option<(Vec<f64>, Vec<f64>)> {
    let VKind::Call(c) = &v.kind else {
        if !v.is_error() {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`damper_curve` must be `curve(…)`, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help("write `damper_curve = curve(velocity = [0 m/s, 0.1 m/s], force = [0 kN, 2 kN])`"),
            );
        }
        return None;
    };
    let rec = c.as_record();
    let mut f = Fields::new(&rec);
    let vel = f.quantities(cx, &cu::VELOCITY);
    let force = f.quantities(cx, &cu::FORCE);
    let (vel, force) = (vel?, force?);
    if vel.len() != force.len() || vel.len() < 2 {
        cx.err(
            Diagnostic::error(
                "inconsistent",
                format!(
                    "a damper curve needs at least two points and as many forces as velocities ({} velocities, {} forces)",
                    vel.len(),
                    force.len()
                ),
            )
            .with_label(c.span, "here"),
        );
        return None;
    }
    if vel.windows(2).any(|w| w[1] <= w[0]) {
        cx.err(
            Diagnostic::error(
                "inconsistent",
                "the velocities of a damper curve must increase",
            )
            .with_label(c.span, "not strictly increasing"),
        );
        return None;
    }
    Some((vel, force))
}

struct RawSuspension {
    s: Suspension,
    upper_span: Span,
    lower_span: Span,
}

fn suspension(cx: &mut Cx<'_>, rec: &Record) -> Option<RawSuspension> {
    let mut f = Fields::of(rec, &su::BLOCK);
    let upper = f
        .value(cx, &su::UPPER)
        .and_then(|v| reference(cx, v, "upper"));
    let lower = f
        .value(cx, &su::LOWER)
        .and_then(|v| reference(cx, v, "lower"));
    let x = f.quantity(cx, &su::X);
    let n = f.whole(cx, &su::COUNT);
    let k = f.quantity_opt(cx, &su::STIFFNESS);
    let c = f.quantity_opt(cx, &su::DAMPING);
    let km = f.quantity_opt(cx, &su::MOUNTING_STIFFNESS);
    let cv = match f.value(cx, &su::DAMPER_CURVE) {
        None => Some(None),
        Some(v) => curve(cx, v).map(Some),
    };
    let field_spans = f.finish(cx);
    let (k, c, km, cv) = (k?, c?, km?, cv?);
    let law = match (k, c, km, cv) {
        (k, None, None, Some((velocity, force))) => SuspensionLaw::DamperCurve {
            stiffness: k.unwrap_or(0.0),
            velocity,
            force,
        },
        (_, Some(_), _, Some(_)) | (_, _, Some(_), Some(_)) => {
            cx.err(
                Diagnostic::error(
                    "conflicting_fields",
                    format!(
                        "{} has both a `damper_curve` and a linear damper",
                        rec.describe()
                    ),
                )
                .with_label(rec.span, "give `damping` or `damper_curve`, not both"),
            );
            return None;
        }
        (k, Some(c), Some(km), None) => SuspensionLaw::SpringSeriesDamper {
            stiffness: k.unwrap_or(0.0),
            damping: c,
            mounting_stiffness: km,
        },
        (_, None, Some(_), None) => {
            cx.err(
                Diagnostic::error(
                    "missing_field",
                    format!(
                        "{} has a `mounting_stiffness` but no `damping`",
                        rec.describe()
                    ),
                )
                .with_label(rec.span, "the mounting stiffness belongs to a damper")
                .with_help("add `damping = 4.5e4 N*s/m`"),
            );
            return None;
        }
        (Some(k), Some(c), None, None) => SuspensionLaw::SpringDamper {
            stiffness: k,
            damping: c,
        },
        (Some(k), None, None, None) => SuspensionLaw::Spring { stiffness: k },
        (None, Some(c), None, None) => SuspensionLaw::Damper { damping: c },
        (None, None, None, None) => {
            cx.err(
                Diagnostic::error(
                    "missing_field",
                    format!("{} has no spring or damper", rec.describe()),
                )
                .with_label(rec.span, "needs `stiffness`, `damping` or `damper_curve`")
                .with_help("add `stiffness = 2.5e6 N/m`"),
            );
            return None;
        }
    };
    let (upper, upper_span) = upper?;
    let (lower, lower_span) = lower?;
    Some(RawSuspension {
        s: Suspension {
            name: rec.name.clone().unwrap_or_default(),
            upper: upper.to_string(),
            lower: lower.to_string(),
            x: x?,
            count: u32::try_from(n?).ok()?,
            law,
            span: decl_span(rec),
            field_spans,
        },
        upper_span,
        lower_span,
    })
}

fn contact(cx: &mut Cx<'_>, v: &Value) -> Option<(Contact, FieldSpans)> {
    let c = match &v.kind {
        VKind::Call(c) if c.func == "hertz" || c.func == "linear_contact" => c,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`contact` must be a contact law, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(
                    "write `contact = hertz()` or `contact = linear_contact(stiffness = 1.4 GN/m)`",
                ),
            );
            return None;
        }
    };
    let rec = c.as_record();
    let mut f = Fields::new(&rec);
    if c.func == "hertz" {
        let g = f.quantity(cx, &hz::COEFFICIENT);
        let e = f.quantity(cx, &hz::RADIUS_EXPONENT);
        let c = Contact::Hertz {
            coefficient: g?,
            radius_exponent: e?,
        };
        Some((c, f.spans()))
    } else {
        let k = f.quantity(cx, &lc::STIFFNESS);
        Some((Contact::Linear { stiffness: k? }, f.spans()))
    }
}

/// A vehicle's parts as read, before their links are checked.
struct Parts {
    bodies: Vec<Body>,
    wheelsets: Vec<(Wheelset, Span)>,
    suspensions: Vec<RawSuspension>,
    contact: Option<Contact>,
    field_spans: FieldSpans,
    ok: bool,
}

/// The vehicle's fields: its parts (by name) and `contact` with its arguments.
fn parts(cx: &mut Cx<'_>, rec: &Record) -> Parts {
    let mut p = Parts {
        bodies: Vec::new(),
        wheelsets: Vec::new(),
        suspensions: Vec::new(),
        contact: Some(Contact::default()),
        field_spans: FieldSpans::new(),
        ok: true,
    };
    for field in &rec.fields {
        p.field_spans.insert(field.key.clone(), field.value.span);
        match &field.value.kind {
            VKind::Record(r) if r.kind == "body" => match body(cx, r) {
                Some(b) => p.bodies.push(b),
                None => p.ok = false,
            },
            VKind::Record(r) if r.kind == "wheelset" => match wheelset(cx, r) {
                Some(w) => p.wheelsets.push(w),
                None => p.ok = false,
            },
            VKind::Record(r) if r.kind == "suspension" => match suspension(cx, r) {
                Some(s) => p.suspensions.push(s),
                None => p.ok = false,
            },
            _ if field.key == "contact" => {
                let spans = &mut p.field_spans;
                p.contact = contact(cx, &field.value).map(|(c, nested)| {
                    spans.nest("contact", &nested);
                    c
                });
                p.ok &= p.contact.is_some();
            }
            VKind::Error => p.ok = false,
            _ => {
                let help = match did_you_mean(&field.key, ["contact"]) {
                    Some(h) => format!("did you mean `{h}`?"),
                    None => {
                        "a vehicle holds `body`, `wheelset` and `suspension` blocks and `contact`"
                            .into()
                    }
                };
                cx.err(
                    Diagnostic::error(
                        "unknown_field",
                        format!("{} has no field `{}`", rec.describe(), field.key),
                    )
                    .with_label(field.key_span, "unknown here")
                    .with_help(help),
                );
                p.ok = false;
            }
        }
    }
    p
}

/// Whether every carrier, `upper` and `lower` names a part of the vehicle (and no element
/// connects a part to itself).
fn names_resolve(cx: &mut Cx<'_>, rec: &Record, p: &Parts) -> bool {
    let body_names: Vec<&str> = p.bodies.iter().map(|b| b.name.as_str()).collect();
    let all_names: Vec<&str> = body_names
        .iter()
        .copied()
        .chain(p.wheelsets.iter().map(|(w, _)| w.name.as_str()))
        .collect();
    let unknown = |cx: &mut Cx<'_>, name: &str, span: Span, what: &str, pool: &[&str]| {
        let help = match did_you_mean(name, pool.iter().copied()) {
            Some(h) => format!("did you mean `{h}`?"),
            None => format!("this vehicle has {}", pool.join(", ")),
        };
        cx.err(
            Diagnostic::error(
                "unknown_name",
                format!("{} has no {what} `{name}`", rec.describe()),
            )
            .with_label(span, format!("not a {what} of this vehicle"))
            .with_help(help),
        );
    };
    let mut ok = true;
    for (w, span) in &p.wheelsets {
        if !body_names.contains(&w.carrier.as_str()) {
            unknown(cx, &w.carrier, *span, "body", &body_names);
            ok = false;
        }
    }
    for r in &p.suspensions {
        if !body_names.contains(&r.s.upper.as_str()) {
            unknown(cx, &r.s.upper, r.upper_span, "body", &body_names);
            ok = false;
        }
        if !all_names.contains(&r.s.lower.as_str()) {
            unknown(cx, &r.s.lower, r.lower_span, "body or wheelset", &all_names);
            ok = false;
        }
        if r.s.upper == r.s.lower {
            cx.err(
                Diagnostic::error(
                    "inconsistent",
                    format!(
                        "suspension `{}` connects `{}` to itself",
                        r.s.name, r.s.upper
                    ),
                )
                .with_label(r.lower_span, "same as `upper`"),
            );
            ok = false;
        }
    }
    ok
}

/// Whether every body and wheelset hangs on some suspension element.
fn all_attached(cx: &mut Cx<'_>, p: &Parts) -> bool {
    let mut linked: BTreeSet<&str> = BTreeSet::new();
    for r in &p.suspensions {
        linked.insert(&r.s.upper);
        linked.insert(&r.s.lower);
    }
    let decls = p
        .bodies
        .iter()
        .map(|b| (b.name.as_str(), b.span, "body"))
        .chain(
            p.wheelsets
                .iter()
                .map(|(w, _)| (w.name.as_str(), w.span, "wheelset")),
        );
    let mut ok = true;
    for (name, span, what) in decls {
        if !linked.contains(name) {
            cx.err(
                Diagnostic::error(
                    "unconnected_body",
                    format!("{what} `{name}` is connected to nothing"),
                )
                .with_label(span, "no suspension element attaches to it")
                .with_help(format!(
                    "add a `suspension` block with `upper = {name}` or `lower = {name}`, or remove the {what}"
                )),
            );
            ok = false;
        }
    }
    ok
}

/// Whether every body reaches a wheelset through a chain of suspensions.
fn all_carried(cx: &mut Cx<'_>, p: &Parts) -> bool {
    let mut reached: BTreeSet<&str> = p.wheelsets.iter().map(|(w, _)| w.name.as_str()).collect();
    loop {
        let before = reached.len();
        for r in &p.suspensions {
            if reached.contains(r.s.lower.as_str()) {
                reached.insert(&r.s.upper);
            }
        }
        if reached.len() == before {
            break;
        }
    }
    let mut ok = true;
    for b in &p.bodies {
        if !reached.contains(b.name.as_str()) {
            cx.err(
                Diagnostic::error(
                    "unconnected_body",
                    format!("body `{}` is not carried by any wheelset", b.name),
                )
                .with_label(
                    b.span,
                    "no chain of suspensions leads from it down to a wheelset",
                )
                .with_help(
                    "connect it (as `upper`) to a body or wheelset that rests on the wheels",
                ),
            );
            ok = false;
        }
    }
    ok
}

/// A `vehicle` block.
pub(crate) fn vehicle(cx: &mut Cx<'_>, rec: &Record) -> Option<Vehicle> {
    let p = parts(cx, rec);
    if p.bodies.is_empty() || p.wheelsets.is_empty() {
        cx.err(
            Diagnostic::error(
                "missing_field",
                format!(
                    "{} needs at least one body and one wheelset",
                    rec.describe()
                ),
            )
            .with_label(rec.span, "incomplete vehicle")
            .with_help("add `body car_body { … }` and `wheelset ws1 { … }` blocks"),
        );
        return None;
    }
    // Each check reports all it finds; a later one only runs on a vehicle the earlier passed.
    let linked = names_resolve(cx, rec, &p) && p.ok;
    if !(linked && all_attached(cx, &p) && all_carried(cx, &p)) {
        return None;
    }
    Some(Vehicle {
        name: rec.name.clone().unwrap_or_default(),
        bodies: p.bodies,
        wheelsets: p.wheelsets.into_iter().map(|(w, _)| w).collect(),
        suspensions: p.suspensions.into_iter().map(|r| r.s).collect(),
        contact: p.contact?,
        span: decl_span(rec),
        field_spans: p.field_spans,
    })
}
