//! Where each field of a declaration was written.
//!
//! An IR struct keeps the span of its declaration (`span`) and, in `field_spans`, the span of
//! every field value the resolver read (`elements_per_bay = 10000` → the `10000`). Exec errors
//! caused by one field point at that field instead of the whole block: use the struct's
//! `span_of("field")`, which falls back to the declaration when the field was not written
//! (a default) or is unknown.
//!
//! Fields of nested blocks and calls are kept under a dotted path in the enclosing struct as
//! well (`track.span_of("mesh.elements_per_bay")`, `track.span_of("rail.area")`,
//! `track.span_of("calibration.tolerance")`), so a stage that only has the track can still
//! point at the field of its rail or mesh. A path that was not written resolves to its
//! longest written prefix (`mesh.elements_per_bay` → the `mesh { … }` block when only
//! `theory` was written in it), then to the declaration.
//!
//! Field spans are not part of the IR's meaning: they are not serialised (the bundle's
//! `scenario_ir.json` does not depend on where things were written) and two [`FieldSpans`]
//! always compare equal, like [`Span`]s do.

use crate::syntax::Span;
use std::collections::BTreeMap;

/// Field path → span of the value written for it (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct FieldSpans {
    map: BTreeMap<String, Span>,
}

impl PartialEq for FieldSpans {
    /// Always equal: where a value was written does not change what it means.
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl FieldSpans {
    /// No field spans (IR built in code rather than from source).
    pub fn new() -> FieldSpans {
        FieldSpans::default()
    }

    /// Records the span of field `path` (a later record of the same path wins).
    pub fn insert(&mut self, path: impl Into<String>, span: Span) {
        self.map.insert(path.into(), span);
    }

    /// Adds every entry of `inner` under `prefix.` (the fields of a nested block or call).
    pub fn nest(&mut self, prefix: &str, inner: &FieldSpans) {
        for (k, s) in &inner.map {
            self.map.insert(format!("{prefix}.{k}"), *s);
        }
    }

    /// The span of exactly `path`, if it was written.
    pub fn get(&self, path: &str) -> Option<Span> {
        self.map.get(path).copied()
    }

    /// The span of `path`, else of its longest written prefix (`a.b.c` → `a.b` → `a`), else
    /// `fallback` (the declaration).
    pub fn resolve(&self, path: &str, fallback: Span) -> Span {
        let mut p = path;
        loop {
            if let Some(s) = self.get(p) {
                return s;
            }
            match p.rfind('.') {
                Some(i) => p = &p[..i],
                None => return fallback,
            }
        }
    }

    /// The recorded paths, sorted.
    pub fn paths(&self) -> impl Iterator<Item = &str> {
        self.map.keys().map(String::as_str)
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

/// Gives IR structs with `span` and `field_spans` the accessor `span_of`.
macro_rules! span_of {
    ($($t:ty),* $(,)?) => {$(
        impl $t {
            /// The span of the value written for field `path` (dotted for nested blocks and
            /// calls, e.g. `"mesh.elements_per_bay"`), falling back to its longest written
            /// prefix and then to the declaration. Use it to label an error that one field
            /// causes.
            pub fn span_of(&self, path: &str) -> Span {
                self.field_spans.resolve(path, self.span)
            }
        }
    )*};
}

span_of!(
    super::Rail,
    super::SpringLayer,
    super::Sleeper,
    super::Ballast,
    super::StiffnessSource,
    super::Track,
    super::Scenario,
    super::WheelFlat,
    super::Study,
    super::Body,
    super::Wheelset,
    super::Suspension,
    super::Vehicle,
    super::Spectrum,
    super::Geometry,
    super::Analysis,
    super::ZimmermannCase,
    super::Db1993Case,
    super::Effect,
    super::ClosedLoop,
    super::Trackside,
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::FileId;

    fn sp(a: usize) -> Span {
        Span::new(FileId(0), a, a + 1)
    }

    #[test]
    fn resolve_falls_back_to_prefix_then_declaration() {
        let mut inner = FieldSpans::new();
        inner.insert("theory", sp(5));
        let mut f = FieldSpans::new();
        f.insert("mesh", sp(3));
        f.nest("mesh", &inner);
        assert!(f.resolve("mesh.theory", sp(0)).same_range(&sp(5)));
        assert!(f.resolve("mesh.elements_per_bay", sp(0)).same_range(&sp(3)));
        assert!(f.resolve("overhang", sp(0)).same_range(&sp(0)));
    }
}
