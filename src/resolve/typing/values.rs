//! Checks of single values: quantities with their dimension, sign limit and plausible range,
//! whole numbers, strings, fixed names, nested records, lists and ranges, data files.

use super::ranges;
use super::Cx;
use crate::diag::{did_you_mean, Diagnostic};
use crate::ir::schema::{CountRange, FieldSpec, Limit, Range, Symbolic};
use crate::ir::DataFile;
use crate::resolve::builtins::G;
use crate::resolve::value::{Record, VKind, Value};
use crate::syntax::Span;
use crate::units::{format_number, Dim};
use std::path::Path;

/// "`speed` must be a speed (m/s)" with a help line that fits the mistake.
fn wrong_dim(cx: &mut Cx<'_>, v: &Value, want: Dim, what: &str, example: &str) {
    let (found_dim, found) = match &v.kind {
        VKind::Num(q) => (Some(q.dim), v.describe()),
        _ => (None, v.describe()),
    };
    let mut help = format!("write it like `{what} = {example}`");
    if want == Dim::FORCE && found_dim == Some(Dim::MASS) {
        help = format!(
            "a mass is not a load. Write a load as a force: the wheel load of a 21.5 t axle is \
             `21.5 t * g / 2` (g = {G} m/s², standard gravity), or give it directly in kN, \
             e.g. `{what} = 105 kN`"
        );
    } else if found_dim == Some(Dim::NONE) && !want.is_none() {
        help = format!(
            "a number needs its unit here ({}): write `{what} = {example}`",
            want.si_unit()
        );
    }
    cx.err(
        Diagnostic::error(
            if found_dim.is_some() {
                "wrong_unit"
            } else {
                "wrong_type"
            },
            format!("`{what}` must be {}, found {found}", article_dim(want)),
        )
        .with_label(v.span, format!("this is {found}"))
        .with_help(help),
    );
}

fn article_dim(d: Dim) -> String {
    if d.is_none() {
        return "a plain number".to_string();
    }
    let n = d.describe();
    match n.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => format!("an {n}"),
        _ => format!("a {n}"),
    }
}

/// A quantity of dimension `dim` within `limit` and its plausible range, SI value (the range
/// of field `what` in any block: see [`ranges::quantity`]).
pub(crate) fn num(
    cx: &mut Cx<'_>,
    v: &Value,
    dim: Dim,
    limit: Limit,
    what: &str,
    example: &str,
) -> Option<f64> {
    num_in(cx, "*", v, dim, limit, what, example)
}

/// [`num`] for field `what` of a `kind` block (which selects the plausible range).
pub(super) fn num_in(
    cx: &mut Cx<'_>,
    kind: &str,
    v: &Value,
    dim: Dim,
    limit: Limit,
    what: &str,
    example: &str,
) -> Option<f64> {
    let range = ranges::quantity(kind, what, dim);
    checked_num(
        cx,
        v,
        &Want {
            dim,
            limit,
            what,
            example,
            range,
        },
    )
}

/// A quantity as field `spec` declares it (one item of it, for a list field).
pub(crate) fn spec_num(cx: &mut Cx<'_>, v: &Value, spec: &FieldSpec) -> Option<f64> {
    checked_num(cx, v, &Want::of(spec))
}

/// What a quantity must be.
struct Want<'a> {
    dim: Dim,
    limit: Limit,
    what: &'a str,
    example: &'a str,
    range: Range,
}

impl Want<'static> {
    fn of(spec: &FieldSpec) -> Want<'static> {
        Want {
            dim: spec.dim(),
            limit: spec.limit(),
            what: spec.name,
            example: spec.one_example(),
            range: spec.plausible(),
        }
    }
}

fn checked_num(cx: &mut Cx<'_>, v: &Value, want: &Want<'_>) -> Option<f64> {
    let Want {
        dim,
        limit,
        what,
        example,
        range,
    } = *want;
    let q = match &v.kind {
        VKind::Num(q) => *q,
        VKind::Error => return None,
        _ => {
            wrong_dim(cx, v, dim, what, example);
            return None;
        }
    };
    if q.dim != dim {
        wrong_dim(cx, v, dim, what, example);
        return None;
    }
    if !q.value.is_finite() {
        cx.err(
            Diagnostic::error("out_of_range", format!("`{what}` is not a finite number"))
                .with_label(v.span, "overflows"),
        );
        return None;
    }
    if let Some(d) = sign_error(v, q.value, limit, what, example) {
        cx.err(d);
        return None;
    }
    if !range.contains(q.value) {
        cx.err(implausible(
            v,
            what,
            &range.show(q.value),
            &range.describe(),
            range.why,
        ));
        return None;
    }
    Some(q.value)
}

/// "`stiffness` must be greater than zero", when `x` breaks `limit`.
fn sign_error(v: &Value, x: f64, limit: Limit, what: &str, example: &str) -> Option<Diagnostic> {
    let need = match limit {
        Limit::Any => None,
        Limit::Positive if x <= 0.0 => Some("greater than zero"),
        Limit::NonNegative if x < 0.0 => Some("zero or more"),
        Limit::Fraction if !(0.0..1.0).contains(&x) => Some("between 0 and 100 %"),
        _ => None,
    }?;
    let help = match limit {
        Limit::Positive if x == 0.0 => {
            format!("a zero `{what}` has no physical meaning here; write e.g. `{what} = {example}`")
        }
        Limit::Positive | Limit::NonNegative => format!(
            "a negative `{what}` is not physical; check the sign (e.g. `{what} = {example}`)"
        ),
        _ => format!("write e.g. `{what} = {example}`"),
    };
    Some(
        Diagnostic::error("out_of_range", format!("`{what}` must be {need}"))
            .with_label(v.span, format!("this is {}", v.show_si()))
            .with_help(help),
    )
}

/// "`speed` = 1e300 km/h is not plausible", with the range and where it comes from.
fn implausible(v: &Value, what: &str, shown: &str, range: &str, why: &str) -> Diagnostic {
    Diagnostic::error(
        "implausible",
        format!("`{what}` = {shown} is not a plausible value"),
    )
    .with_label(v.span, format!("this is {}", v.show_si()))
    .with_help(format!("`{what}` must {range}: {why}"))
}

/// A whole number ≥ `min` (no unit) within the plausible range of field `what` (see
/// [`ranges::count`]).
pub(crate) fn count(cx: &mut Cx<'_>, v: &Value, min: u64, what: &str) -> Option<u64> {
    count_in(cx, "*", v, min, what)
}

/// [`count`] for field `what` of a `kind` block.
pub(super) fn count_in(
    cx: &mut Cx<'_>,
    kind: &str,
    v: &Value,
    min: u64,
    what: &str,
) -> Option<u64> {
    let range = ranges::count(kind, what).map(|((lo, hi), why)| CountRange { lo, hi, why });
    checked_count(cx, v, min, what, range)
}

/// A whole number as field `spec` declares it.
pub(crate) fn spec_count(cx: &mut Cx<'_>, v: &Value, spec: &FieldSpec) -> Option<u64> {
    let min = match spec.kind {
        crate::ir::schema::Kind::Count { min } => min,
        _ => 0,
    };
    checked_count(cx, v, min, spec.name, spec.counts)
}

fn checked_count(
    cx: &mut Cx<'_>,
    v: &Value,
    min: u64,
    what: &str,
    range: Option<CountRange>,
) -> Option<u64> {
    let q = match &v.kind {
        VKind::Num(q) if q.dim.is_none() => *q,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}` must be a whole number, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(format!(
                    "write a whole number without unit, e.g. `{what} = {}`",
                    min.max(1)
                )),
            );
            return None;
        }
    };
    let ok = q.value.fract() == 0.0 && q.value >= min as f64 && q.value <= 9.0e15;
    if !ok {
        cx.err(
            Diagnostic::error(
                "out_of_range",
                format!("`{what}` must be a whole number of at least {min}"),
            )
            .with_label(v.span, format!("this is {}", format_number(q.value))),
        );
        return None;
    }
    let n = q.value as u64;
    if let Some(CountRange { lo, hi, why }) = range {
        if n < lo || n > hi {
            let range = format!("lie between {lo} and {hi}");
            cx.err(implausible(v, what, &n.to_string(), &range, why));
            return None;
        }
    }
    Some(n)
}

/// A string.
pub(crate) fn string<'v>(
    cx: &mut Cx<'_>,
    v: &'v Value,
    what: &str,
    example: &str,
) -> Option<&'v str> {
    match &v.kind {
        VKind::Str(s) => Some(s),
        VKind::Error => None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}` must be a string, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(format!("write it in quotes: `{what} = {example}`")),
            );
            None
        }
    }
}

/// One of a fixed set of names.
pub(crate) fn symbol(
    cx: &mut Cx<'_>,
    v: &Value,
    what: &str,
    choices: &[&'static str],
) -> Option<&'static str> {
    let written = match (&v.kind, &v.ident) {
        (VKind::Error, _) => return None,
        (VKind::Symbol(s), _) => Some(s.as_str()),
        (_, Some(i)) => Some(i.as_str()),
        _ => None,
    };
    if let Some(w) = written {
        if let Some(c) = choices.iter().find(|c| **c == w) {
            return Some(c);
        }
    }
    let help = match written.and_then(|w| did_you_mean(w, choices.iter().copied())) {
        Some(h) => format!("did you mean `{h}`?"),
        None => format!("write one of {}", choices.join(", ")),
    };
    cx.err(
        Diagnostic::error(
            "wrong_type",
            format!("`{what}` must be one of {}", choices.join(", ")),
        )
        .with_label(v.span, format!("this is {}", v.describe()))
        .with_help(help),
    );
    None
}

/// One of the names of enum `E` (field `what`).
pub(crate) fn choice<E: Symbolic>(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<E> {
    symbol(cx, v, what, E::NAMES).and_then(E::from_name)
}

/// A record of the given kind (a nested block or a reference to a block).
pub(crate) fn record<'v>(
    cx: &mut Cx<'_>,
    v: &'v Value,
    kind: &str,
    what: &str,
) -> Option<&'v Record> {
    match &v.kind {
        VKind::Record(r) if r.kind == kind => Some(r),
        VKind::Error => None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}` must be a {kind}, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(format!(
                    "refer to a `{kind}` block by name, or write one here: `{what} {{ … }}`"
                )),
            );
            None
        }
    }
}

/// A list of values; a range of numbers is expanded; a single value is a list of one.
pub(crate) fn list(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<Vec<Value>> {
    match &v.kind {
        VKind::List(items) => Some(items.clone()),
        VKind::Range { start, end, step } => expand_range(cx, v, start, end, step.as_deref(), what),
        VKind::Error => None,
        _ => Some(vec![v.clone()]),
    }
}

/// Most values a range may expand to.
const MAX_RANGE: usize = 100_000;

fn expand_range(
    cx: &mut Cx<'_>,
    whole: &Value,
    start: &Value,
    end: &Value,
    step: Option<&Value>,
    what: &str,
) -> Option<Vec<Value>> {
    let (VKind::Num(a), VKind::Num(b)) = (&start.kind, &end.kind) else {
        if !start.is_error() && !end.is_error() {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}`: a range needs numbers at both ends"),
                )
                .with_label(whole.span, "not a range of numbers"),
            );
        }
        return None;
    };
    if a.dim != b.dim {
        return None;
    }
    let st = match step {
        None if a.dim.is_none() => 1.0,
        None => {
            cx.err(
                Diagnostic::error("missing_argument", format!("`{what}`: this range needs a `step`"))
                    .with_label(whole.span, "no step")
                    .with_help("write e.g. `80 km/h .. 350 km/h step 40 km/h` (only ranges of plain numbers step by 1)"),
            );
            return None;
        }
        Some(s) => match &s.kind {
            VKind::Num(q) if q.dim == a.dim && q.value > 0.0 => q.value,
            VKind::Error => return None,
            _ => {
                cx.err(
                    Diagnostic::error(
                        "out_of_range",
                        format!("`{what}`: the step must be positive and in the range's unit"),
                    )
                    .with_label(s.span, format!("this is {}", s.show_si())),
                );
                return None;
            }
        },
    };
    if b.value < a.value {
        cx.err(
            Diagnostic::error(
                "out_of_range",
                format!("`{what}`: the range runs backwards"),
            )
            .with_label(whole.span, "the end is below the start")
            .with_help("write the smaller value first"),
        );
        return None;
    }
    let n = ((b.value - a.value) / st * (1.0 + 1e-12)).floor();
    if !n.is_finite() || n as usize >= MAX_RANGE {
        cx.err(
            Diagnostic::error(
                "out_of_range",
                format!("`{what}`: the range has too many values"),
            )
            .with_label(whole.span, format!("more than {MAX_RANGE} values")),
        );
        return None;
    }
    let vals = (0..=n as usize)
        .map(|k| {
            Value::new(
                VKind::Num(crate::units::Quantity::new(a.value + k as f64 * st, a.dim)),
                whole.span,
            )
        })
        .collect();
    Some(vals)
}

/// A list of quantities as field `spec` declares them.
pub(crate) fn spec_num_list(cx: &mut Cx<'_>, v: &Value, spec: &FieldSpec) -> Option<Vec<f64>> {
    let items = list(cx, v, spec.name)?;
    let mut out = Vec::with_capacity(items.len());
    let mut ok = true;
    for i in &items {
        match spec_num(cx, i, spec) {
            Some(x) => out.push(x),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// A list of quantities.
pub(crate) fn num_list(
    cx: &mut Cx<'_>,
    v: &Value,
    dim: Dim,
    limit: Limit,
    what: &str,
    example: &str,
) -> Option<Vec<f64>> {
    let items = list(cx, v, what)?;
    let mut out = Vec::with_capacity(items.len());
    let mut ok = true;
    for i in &items {
        match num(cx, i, dim, limit, what, example) {
            Some(x) => out.push(x),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// A data file path relative to `dir`; reports it when it does not exist.
pub(crate) fn data_file(
    cx: &mut Cx<'_>,
    v: &Value,
    dir: Option<&Path>,
    what: &str,
) -> Option<DataFile> {
    let written = string(cx, v, what, "\"data/file.csv\"")?;
    let path = match dir {
        Some(d) => crate::resolve::loader::normalize(&d.join(written)),
        None => crate::resolve::loader::normalize(Path::new(written)),
    };
    if let Err(e) = crate::input::check(&path, crate::input::InputKind::data("a data file")) {
        cx.err(data_file_error(written, &path, v.span, &e));
        return None;
    }
    Some(DataFile {
        written: written.to_string(),
        from_root: crate::resolve::loader::relative_to(&path, cx.root_dir),
        path,
        span: v.span,
    })
}

/// Why the data file at `path` (written `written` at `span`) cannot be used.
fn data_file_error(
    written: &str,
    path: &Path,
    span: Span,
    e: &crate::input::InputError,
) -> Diagnostic {
    use crate::input::{InputError, InputKind};
    let code = match e {
        InputError::NotFound => "data_file_missing",
        InputError::TooLarge { .. } => "data_file_too_large",
        _ => "data_file_unusable",
    };
    let help = match e {
        InputError::NotFound => None,
        _ => e.help(InputKind::data("a data file")),
    };
    Diagnostic::error(
        code,
        format!(
            "data file `{written}` {}",
            e.predicate(InputKind::data("a data file"))
        ),
    )
    .with_label(
        span,
        format!("looked for {}", crate::resolve::loader::display_path(path)),
    )
    .with_help(
        help.unwrap_or_else(|| "data paths are relative to the .dvti file that names them".into()),
    )
}
