//! Resolved values as leaves: a declaration's serialised IR flattened into `path = value`
//! pairs, each number shown in the unit its schema field is written in.
//!
//! The IR serialises every schema field (stage keys hash it), so comparing the flattened IR of
//! two declarations compares what they mean. Paths follow the IR (`geometry.source.seed`);
//! the schema context is tracked while walking down so `sd` under `scale_sd(…)` is known to be
//! a length shown in `mm` (the unit of the field's example), not a bare SI float.

use crate::ir::schema::{self, FieldSpec, Kind};
use crate::units::{format_number, parse_unit, Dim};
use serde_json::Value;

/// One resolved value of a declaration.
#[derive(Debug, Clone, PartialEq)]
pub struct Leaf {
    /// Dotted IR path (`geometry.source.seed`, `reports[1]`).
    pub path: String,
    /// The raw value (numbers SI).
    pub value: Value,
    /// The schema field the value belongs to, when one is known.
    pub spec: Option<&'static FieldSpec>,
}

impl Leaf {
    /// The value as an engineer writes it: a quantity in its field's unit, a string quoted, a
    /// missing optional value as `none`.
    pub fn show(&self) -> String {
        show_value(&self.value, self.spec)
    }
}

/// Shows a leaf value; numbers in the unit of `spec` when it is a quantity.
pub fn show_value(v: &Value, spec: Option<&'static FieldSpec>) -> String {
    match v {
        Value::Null => "none".into(),
        Value::Bool(b) => b.to_string(),
        Value::String(s) => format!("{s:?}"),
        Value::Number(n) => match (n.as_f64(), spec) {
            (Some(x), Some(f)) if matches!(f.kind, Kind::Quantity { .. }) => show_quantity(x, f),
            (Some(x), _) if n.is_f64() => format!("{} (SI)", format_number(x)),
            _ => n.to_string(),
        },
        // Containers are flattened before they are shown; an empty one stays a leaf.
        Value::Array(_) => "[]".into(),
        Value::Object(_) => "{}".into(),
    }
}

/// `x` (SI) in the unit of the field's example (`160 km/h` → km/h), else of its range.
pub fn show_quantity(x: f64, f: &FieldSpec) -> String {
    let (unit, per) = display_unit(f);
    let v = format_number(x / per);
    if unit.is_empty() {
        v
    } else {
        format!("{v} {unit}")
    }
}

/// The unit a quantity field is shown in and its SI value: the unit of the schema's example
/// when it has the field's dimension, else the unit its plausible range is written in.
pub fn display_unit(f: &FieldSpec) -> (String, f64) {
    let dim = f.dim();
    if let Some(u) = example_unit(f.one_example()) {
        if let Ok((per, d)) = parse_unit(&u) {
            if d == dim && per > 0.0 {
                return (u, per);
            }
        }
    }
    let r = f.plausible();
    if r.unit.is_empty() && dim != Dim::NONE {
        return (dim.si_unit(), 1.0);
    }
    (r.unit.to_string(), r.per)
}

/// The unit part of an example such as `160 km/h` or `0.5 m .. 50 m` (`km/h`, `m`).
fn example_unit(example: &str) -> Option<String> {
    let first = example.split("..").next()?.trim();
    let (num, unit) = first.split_once(' ')?;
    num.parse::<f64>().ok()?;
    let unit = unit.trim();
    (!unit.is_empty()).then(|| unit.to_string())
}

/// Flattens the serialised IR of a declaration of block kind `kind` into leaves, in
/// serialisation order. Its `name` is left out: a renamed block means the same.
pub fn flatten(kind: &str, v: &Value) -> Vec<Leaf> {
    let mut out = Vec::new();
    if let Value::Object(m) = v {
        for (k, x) in m {
            if k != "name" {
                walk(&mut out, k.clone(), Some(kind), k, x);
            }
        }
    } else {
        walk(&mut out, String::new(), Some(kind), "", v);
    }
    out
}

fn walk(out: &mut Vec<Leaf>, path: String, ctx: Option<&str>, key: &str, v: &Value) {
    let spec = ctx.and_then(|c| field_in(c, key));
    // The schema kind the children of this value are read against.
    let inner = match spec.map(|f| f.kind) {
        Some(Kind::Block(k)) => Some(k),
        _ => schema::of(&snake(key))
            .map(|_| leak_kind(&snake(key)))
            .or(ctx),
    };
    match v {
        Value::Object(m) if !m.is_empty() => {
            for (k, x) in m {
                walk(out, format!("{path}.{k}"), inner, k, x);
            }
        }
        Value::Array(a) if !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                // Items of a list field share its spec: `reports[1]`, `speeds[0]`.
                let item_key = if x.is_object() { "" } else { key };
                walk_item(out, format!("{path}[{i}]"), inner, item_key, spec, x);
            }
        }
        _ => out.push(Leaf {
            path,
            value: v.clone(),
            spec: spec.or_else(|| fallback_spec(key)),
        }),
    }
}

fn walk_item(
    out: &mut Vec<Leaf>,
    path: String,
    ctx: Option<&str>,
    key: &str,
    spec: Option<&'static FieldSpec>,
    v: &Value,
) {
    if v.is_object() || v.is_array() {
        walk(out, path, ctx, key, v);
    } else {
        out.push(Leaf {
            path,
            value: v.clone(),
            spec: spec.or_else(|| fallback_spec(key)),
        });
    }
}

/// The static name of a schema kind (`schema::of` returns `'static` specs; their kind names
/// are the `'static` strings to keep).
fn leak_kind(kind: &str) -> &'static str {
    schema::of(kind)
        .and_then(|b| b.kinds.iter().copied().find(|k| *k == kind))
        .unwrap_or("")
}

/// The field `key` of schema kind `ctx`, under the IR's name for it.
fn field_in(ctx: &str, key: &str) -> Option<&'static FieldSpec> {
    let b = schema::of(ctx)?;
    b.field(key).or_else(|| b.field(ir_alias(key)))
}

/// IR members whose name differs from the schema field they hold.
fn ir_alias(key: &str) -> &str {
    match key {
        "target_sd" => "sd",
        "min_wavelength" | "max_wavelength" => "band",
        other => other,
    }
}

/// A quantity field of this name in any schema, when every such field has one dimension (an
/// IR member nested under a key the schema does not name, such as an enum's `kind`).
fn fallback_spec(key: &str) -> Option<&'static FieldSpec> {
    let key = ir_alias(key);
    let mut found: Option<&'static FieldSpec> = None;
    for b in schema::all() {
        if let Some(f) = b.field(key) {
            if !matches!(f.kind, Kind::Quantity { .. }) {
                continue;
            }
            match found {
                Some(g) if g.dim() != f.dim() => return None,
                Some(_) => {}
                None => found = Some(f),
            }
        }
    }
    found
}

/// `ScaleSd` → `scale_sd` (enum variants of the IR name the calls they come from).
fn snake(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if c.is_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

/// The IR path a field span is recorded under: enum wrappers and list indices dropped
/// (`geometry.kind.ScaleSd.sd` → `geometry.sd`; the span lookup falls back to prefixes).
pub fn span_path(path: &str) -> String {
    path.split('.')
        .map(|seg| seg.split('[').next().unwrap_or(seg))
        .filter(|seg| *seg != "kind" && !seg.chars().next().is_some_and(char::is_uppercase))
        .collect::<Vec<_>>()
        .join(".")
}

/// The path as shown: the IR's enum wrappers read as the calls they come from
/// (`geometry.kind.ScaleSd.sd` → `geometry.scale_sd.sd`).
pub fn display_path(path: &str) -> String {
    path.split('.')
        .filter(|seg| *seg != "kind")
        .map(|seg| {
            if seg.chars().next().is_some_and(char::is_uppercase) {
                snake(seg)
            } else {
                seg.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(".")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities_are_shown_in_their_fields_unit() {
        let v = serde_json::json!({"name": "s", "speed": 44.44444444444444, "modal_damping": 0.05,
            "geometry": {"kind": {"ScaleSd": {"sd": 0.00074, "source": {}}}}});
        let leaves = flatten("scenario", &v);
        let shown: Vec<_> = leaves
            .iter()
            .map(|l| format!("{} = {}", l.path, l.show()))
            .collect();
        assert_eq!(
            shown,
            [
                "geometry.kind.ScaleSd.sd = 0.74 mm",
                "geometry.kind.ScaleSd.source = {}",
                "modal_damping = 5 %",
                "speed = 160 km/h",
            ]
        );
        assert_eq!(span_path("geometry.kind.ScaleSd.sd"), "geometry.sd");
        assert_eq!(span_path("reports[2]"), "reports");
        assert_eq!(
            display_path("geometry.kind.ScaleSd.source.kind.Psd.seed"),
            "geometry.scale_sd.source.psd.seed"
        );
    }
}
