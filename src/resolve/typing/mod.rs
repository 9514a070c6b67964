//! Schema: records and values → typed IR, with dimension, type and range checks.
//!
//! Each block kind has a function that reads its fields with the helpers below. Getters
//! record every problem and return `None` for the value concerned, so one pass reports all
//! problems of a block; a struct is only built when all its parts are valid.

mod analysis;
mod closed_loop;
mod geometry;
mod ranges;
mod scenario;
mod track;
mod vehicle;

pub(crate) use closed_loop::{closed_loop, effect};
pub(crate) use geometry::geometry;
pub(crate) use scenario::{scenario, study};
pub(crate) use track::{calibration, layer, rail, sleeper, stiffness_source, track};
pub(crate) use vehicle::vehicle;

pub(crate) use geometry::spectrum;

use super::builtins::G;
use super::value::{Record, VKind, Value};
use crate::diag::{did_you_mean, Diagnostic};
use crate::ir::{DataFile, FieldSpans};
use crate::syntax::Span;
use crate::units::{format_number, Dim};
use std::path::Path;

/// The typing context: where diagnostics go, and the directory of the checked (root) file,
/// which the IR's data paths are recorded relative to.
pub(crate) struct Cx<'a> {
    pub diags: &'a mut Vec<Diagnostic>,
    pub root_dir: Option<&'a Path>,
}

impl Cx<'_> {
    pub fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
}

/// Physical limits a number must respect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Limit {
    Any,
    /// > 0
    Positive,
    /// ≥ 0
    NonNegative,
    /// 0 ≤ x < 1 (damping ratios)
    Fraction,
}

/// Reads the fields of one record and remembers which were read, and where each field that
/// was read is written ([`FieldSpans`], for the IR struct built from the record).
pub(crate) struct Fields<'r> {
    pub rec: &'r Record,
    read: Vec<&'static str>,
    spans: FieldSpans,
    /// Fields handled elsewhere (nested blocks read by the caller).
    marked: Vec<String>,
    /// More names to suggest for misspelt fields.
    suggest: Vec<&'static str>,
}

impl<'r> Fields<'r> {
    pub fn new(rec: &'r Record) -> Fields<'r> {
        Fields {
            rec,
            read: Vec::new(),
            spans: FieldSpans::new(),
            marked: Vec::new(),
            suggest: Vec::new(),
        }
    }

    /// Adds names to suggest for a misspelt field (kinds of nested blocks).
    pub fn suggest_also(&mut self, keys: &[&'static str]) {
        self.suggest.extend_from_slice(keys);
    }

    /// Marks a field as handled by the caller.
    pub fn mark(&mut self, key: &str) {
        self.marked.push(key.to_string());
    }

    /// What to call the record in messages.
    pub fn what(&self) -> String {
        self.rec.describe()
    }

    /// The value of `key`, if set (its span is recorded for [`Fields::spans`]).
    pub fn opt(&mut self, key: &'static str) -> Option<&'r Value> {
        self.read.push(key);
        let f = self.rec.field(key)?;
        self.spans.insert(key, f.value.span);
        Some(&f.value)
    }

    /// Records the fields of a nested block or call read as `key` under `key.` (see
    /// [`FieldSpans::nest`]).
    pub fn nest(&mut self, key: &str, inner: &FieldSpans) {
        self.spans.nest(key, inner);
    }

    /// Where each field read so far is written.
    pub fn spans(&self) -> FieldSpans {
        self.spans.clone()
    }

    /// The value of `key`; reports it missing otherwise (`example` shows how to write it).
    pub fn req(&mut self, cx: &mut Cx<'_>, key: &'static str, example: &str) -> Option<&'r Value> {
        let v = self.opt(key);
        if v.is_none() {
            cx.err(
                Diagnostic::error("missing_field", format!("{} has no `{key}`", self.what()))
                    .with_label(self.rec.span, format!("`{key}` is required here"))
                    .with_help(format!("add `{key} = {example}`")),
            );
        }
        v
    }

    /// A required quantity.
    pub fn req_num(
        &mut self,
        cx: &mut Cx<'_>,
        key: &'static str,
        dim: Dim,
        limit: Limit,
        example: &str,
    ) -> Option<f64> {
        let v = self.req(cx, key, example)?;
        num_in(cx, &self.rec.kind, v, dim, limit, key, example)
    }

    /// An optional quantity: `Some(None)` when absent, `None` when invalid.
    pub fn opt_num(
        &mut self,
        cx: &mut Cx<'_>,
        key: &'static str,
        dim: Dim,
        limit: Limit,
        example: &str,
    ) -> Option<Option<f64>> {
        match self.opt(key) {
            None => Some(None),
            Some(v) => num_in(cx, &self.rec.kind, v, dim, limit, key, example).map(Some),
        }
    }

    /// A quantity with a default.
    pub fn num_or(
        &mut self,
        cx: &mut Cx<'_>,
        key: &'static str,
        dim: Dim,
        limit: Limit,
        example: &str,
        default: f64,
    ) -> Option<f64> {
        self.opt_num(cx, key, dim, limit, example)
            .map(|o| o.unwrap_or(default))
    }

    /// A whole number ≥ `min` with a default.
    pub fn count_or(
        &mut self,
        cx: &mut Cx<'_>,
        key: &'static str,
        min: u64,
        default: u64,
    ) -> Option<u64> {
        match self.opt(key) {
            None => Some(default),
            Some(v) => count_in(cx, &self.rec.kind, v, min, key),
        }
    }

    /// A fixed name with a default.
    pub fn symbol_or(
        &mut self,
        cx: &mut Cx<'_>,
        key: &'static str,
        choices: &[&'static str],
        default: &'static str,
    ) -> Option<&'static str> {
        match self.opt(key) {
            None => Some(default),
            Some(v) => symbol(cx, v, key, choices),
        }
    }

    /// Reports every field that no getter asked for; gives back where the fields read are
    /// written.
    pub fn finish(self, cx: &mut Cx<'_>) -> FieldSpans {
        for f in &self.rec.fields {
            if self.read.contains(&f.key.as_str()) || self.marked.contains(&f.key) {
                continue;
            }
            let pool = self.read.iter().chain(self.suggest.iter()).copied();
            let help = match did_you_mean(&f.key, pool) {
                Some(h) => format!("did you mean `{h}`?"),
                None => {
                    let mut known: Vec<&str> = self.read.clone();
                    known.sort_unstable();
                    known.dedup();
                    format!("{} takes {}", self.rec.kind, known.join(", "))
                }
            };
            cx.err(
                Diagnostic::error(
                    "unknown_field",
                    format!("{} has no field `{}`", self.what(), f.key),
                )
                .with_label(f.key_span, "unknown field")
                .with_help(help),
            );
        }
        self.spans
    }
}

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
fn num_in(
    cx: &mut Cx<'_>,
    kind: &str,
    v: &Value,
    dim: Dim,
    limit: Limit,
    what: &str,
    example: &str,
) -> Option<f64> {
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
    let bad = match limit {
        Limit::Any => None,
        Limit::Positive if q.value <= 0.0 => Some("greater than zero"),
        Limit::NonNegative if q.value < 0.0 => Some("zero or more"),
        Limit::Fraction if !(0.0..1.0).contains(&q.value) => Some("between 0 and 100 %"),
        _ => None,
    };
    if let Some(need) = bad {
        let help = match limit {
            Limit::Positive if q.value == 0.0 => {
                format!(
                    "a zero `{what}` has no physical meaning here; write e.g. `{what} = {example}`"
                )
            }
            Limit::Positive | Limit::NonNegative => format!(
                "a negative `{what}` is not physical; check the sign (e.g. `{what} = {example}`)"
            ),
            _ => format!("write e.g. `{what} = {example}`"),
        };
        cx.err(
            Diagnostic::error("out_of_range", format!("`{what}` must be {need}"))
                .with_label(v.span, format!("this is {}", v.show_si()))
                .with_help(help),
        );
        return None;
    }
    let range = ranges::quantity(kind, what, dim);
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
fn count_in(cx: &mut Cx<'_>, kind: &str, v: &Value, min: u64, what: &str) -> Option<u64> {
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
    if let Some(((lo, hi), why)) = ranges::count(kind, what) {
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
        Some(d) => super::loader::normalize(&d.join(written)),
        None => super::loader::normalize(Path::new(written)),
    };
    if let Err(e) = crate::input::check(&path, crate::input::InputKind::data("a data file")) {
        cx.err(data_file_error(written, &path, v.span, &e));
        return None;
    }
    Some(DataFile {
        written: written.to_string(),
        from_root: super::loader::relative_to(&path, cx.root_dir),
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
        format!("looked for {}", super::loader::display_path(path)),
    )
    .with_help(
        help.unwrap_or_else(|| "data paths are relative to the .dvti file that names them".into()),
    )
}

/// A seed: a whole number that fits in u64 exactly.
pub(crate) fn seed(cx: &mut Cx<'_>, v: &Value) -> Option<u64> {
    count(cx, v, 0, "seed")
}

/// The span of a record's header (for IR declarations).
pub(crate) fn decl_span(r: &Record) -> Span {
    r.span
}
