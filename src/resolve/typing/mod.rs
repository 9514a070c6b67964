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
#[cfg(test)]
mod schema_check;
mod study;
mod track;
mod track_dynamics;
mod trackside;
mod values;
mod vehicle;

pub(crate) use closed_loop::{closed_loop, effect};
pub(crate) use geometry::geometry;
pub(crate) use scenario::scenario;
pub(crate) use study::study;
pub(crate) use track::{
    calibration, layer, printed_any, printed_case, printed_study, rail, sleeper, stiffness_source,
    track,
};
pub(crate) use trackside::trackside;
pub(crate) use vehicle::vehicle;

pub(crate) use geometry::spectrum;

pub(crate) use crate::ir::schema::Limit;
pub(crate) use values::{
    choice, count, data_file, list, num, num_list, record, spec_count, spec_num, spec_num_list,
    string, symbol,
};

use super::value::{Record, Value};
use crate::diag::{did_you_mean, Diagnostic};
use crate::ir::schema::{BlockSpec, Fallback, FieldSpec, Need, Symbolic};
use crate::ir::FieldSpans;
use crate::syntax::Span;
use crate::units::Dim;
use std::path::Path;
use values::{count_in, num_in};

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
    /// The block's schema, when it has one: its fields are what the block takes.
    schema: Option<&'static BlockSpec>,
}

impl<'r> Fields<'r> {
    pub fn new(rec: &'r Record) -> Fields<'r> {
        Fields {
            rec,
            read: Vec::new(),
            spans: FieldSpans::new(),
            marked: Vec::new(),
            suggest: Vec::new(),
            schema: None,
        }
    }

    /// Reads a record whose fields are those of `schema`.
    pub fn of(rec: &'r Record, schema: &'static BlockSpec) -> Fields<'r> {
        Fields {
            schema: Some(schema),
            ..Fields::new(rec)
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

    /// The value of field `spec` as written; a required field is reported when absent.
    pub fn value(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<&'r Value> {
        if spec.required() {
            self.req(cx, spec.name, spec.example)
        } else {
            self.opt(spec.name)
        }
    }

    /// A quantity: required, or its default when absent.
    pub fn quantity(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<f64> {
        match (self.value(cx, spec), spec.need) {
            (Some(v), _) => spec_num(cx, v, spec),
            (
                None,
                Need::Default {
                    value: Fallback::Number(d),
                    ..
                },
            ) => Some(d),
            (None, _) => None,
        }
    }

    /// An optional quantity: `Some(None)` when absent, `None` when invalid.
    pub fn quantity_opt(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<Option<f64>> {
        match self.opt(spec.name) {
            None => Some(None),
            Some(v) => spec_num(cx, v, spec).map(Some),
        }
    }

    /// A required list of quantities.
    pub fn quantities(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<Vec<f64>> {
        let v = self.value(cx, spec)?;
        spec_num_list(cx, v, spec)
    }

    /// A whole number: required, or its default when absent.
    pub fn whole(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<u64> {
        match (self.value(cx, spec), spec.need) {
            (Some(v), _) => spec_count(cx, v, spec),
            (
                None,
                Need::Default {
                    value: Fallback::Count(d),
                    ..
                },
            ) => Some(d),
            (None, _) => None,
        }
    }

    /// An optional whole number: `Some(None)` when absent, `None` when invalid.
    pub fn whole_opt(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<Option<u64>> {
        match self.opt(spec.name) {
            None => Some(None),
            Some(v) => spec_count(cx, v, spec).map(Some),
        }
    }

    /// One of the names of `E`: required, or its default when absent.
    pub fn choice<E: Symbolic>(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<E> {
        match (self.value(cx, spec), spec.need) {
            (Some(v), _) => choice(cx, v, spec.name),
            (
                None,
                Need::Default {
                    value: Fallback::Symbol(d),
                    ..
                },
            ) => E::from_name(d),
            (None, _) => None,
        }
    }

    /// An optional name of `E`: `Some(None)` when absent, `None` when invalid.
    pub fn choice_opt<E: Symbolic>(
        &mut self,
        cx: &mut Cx<'_>,
        spec: &FieldSpec,
    ) -> Option<Option<E>> {
        match self.opt(spec.name) {
            None => Some(None),
            Some(v) => choice(cx, v, spec.name).map(Some),
        }
    }

    /// A required string.
    pub fn text(&mut self, cx: &mut Cx<'_>, spec: &FieldSpec) -> Option<String> {
        let v = self.value(cx, spec)?;
        string(cx, v, spec.name, spec.example).map(str::to_string)
    }

    /// Reports every field that no getter asked for; gives back where the fields read are
    /// written.
    pub fn finish(self, cx: &mut Cx<'_>) -> FieldSpans {
        for f in &self.rec.fields {
            if self.read.contains(&f.key.as_str()) || self.marked.contains(&f.key) {
                continue;
            }
            let declared: Vec<&str> = self.schema.into_iter().flat_map(|b| b.names()).collect();
            let pool = self
                .read
                .iter()
                .chain(declared.iter())
                .chain(self.suggest.iter())
                .copied();
            let help = match did_you_mean(&f.key, pool) {
                Some(h) => format!("did you mean `{h}`?"),
                None => {
                    let mut known: Vec<&str> =
                        self.read.iter().chain(declared.iter()).copied().collect();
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

/// The span of a record's header (for IR declarations).
pub(crate) fn decl_span(r: &Record) -> Span {
    r.span
}
