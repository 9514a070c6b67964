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

/// A `vehicle` block.
pub(crate) fn vehicle(cx: &mut Cx<'_>, rec: &Record) -> Option<Vehicle> {
    let mut bodies = Vec::new();
    let mut wheelsets = Vec::new();
    let mut raw_susp = Vec::new();
    let mut contact_law = Some(Contact::default());
    let mut ok = true;
    // The vehicle's fields are its parts (by name) and `contact` with its arguments.
    let mut field_spans = FieldSpans::new();
    for field in &rec.fields {
        field_spans.insert(field.key.clone(), field.value.span);
        match &field.value.kind {
            VKind::Record(r) if r.kind == "body" => match body(cx, r) {
                Some(b) => bodies.push(b),
                None => ok = false,
            },
            VKind::Record(r) if r.kind == "wheelset" => match wheelset(cx, r) {
                Some(w) => wheelsets.push(w),
                None => ok = false,
            },
            VKind::Record(r) if r.kind == "suspension" => match suspension(cx, r) {
                Some(s) => raw_susp.push(s),
                None => ok = false,
            },
            _ if field.key == "contact" => {
                contact_law = contact(cx, &field.value).map(|(c, spans)| {
                    field_spans.nest("contact", &spans);
                    c
                });
                ok &= contact_law.is_some();
            }
            VKind::Error => ok = false,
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
                ok = false;
            }
        }
    }
    if bodies.is_empty() || wheelsets.is_empty() {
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
    let body_names: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
    let all_names: Vec<&str> = body_names
        .iter()
        .copied()
        .chain(wheelsets.iter().map(|(w, _)| w.name.as_str()))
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
    for (w, span) in &wheelsets {
        if !body_names.contains(&w.carrier.as_str()) {
            unknown(cx, &w.carrier, *span, "body", &body_names);
            ok = false;
        }
    }
    for r in &raw_susp {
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
    if !ok {
        return None;
    }
    // Every body and wheelset must hang on something, and everything must reach a wheelset.
    let mut linked: BTreeSet<&str> = BTreeSet::new();
    for r in &raw_susp {
        linked.insert(&r.s.upper);
        linked.insert(&r.s.lower);
    }
    let decls: Vec<(&str, Span, &str)> = bodies
        .iter()
        .map(|b| (b.name.as_str(), b.span, "body"))
        .chain(
            wheelsets
                .iter()
                .map(|(w, _)| (w.name.as_str(), w.span, "wheelset")),
        )
        .collect();
    for (name, span, what) in &decls {
        if !linked.contains(name) {
            cx.err(
                Diagnostic::error(
                    "unconnected_body",
                    format!("{what} `{name}` is connected to nothing"),
                )
                .with_label(*span, "no suspension element attaches to it")
                .with_help(format!(
                    "add a `suspension` block with `upper = {name}` or `lower = {name}`, or remove the {what}"
                )),
            );
            ok = false;
        }
    }
    if !ok {
        return None;
    }
    let mut reached: BTreeSet<&str> = wheelsets.iter().map(|(w, _)| w.name.as_str()).collect();
    loop {
        let before = reached.len();
        for r in &raw_susp {
            if reached.contains(r.s.lower.as_str()) {
                reached.insert(&r.s.upper);
            }
        }
        if reached.len() == before {
            break;
        }
    }
    for b in &bodies {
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
    if !ok {
        return None;
    }
    Some(Vehicle {
        name: rec.name.clone().unwrap_or_default(),
        bodies,
        wheelsets: wheelsets.into_iter().map(|(w, _)| w).collect(),
        suspensions: raw_susp.into_iter().map(|r| r.s).collect(),
        contact: contact_law?,
        span: decl_span(rec),
        field_spans,
    })
}
