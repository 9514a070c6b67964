//! `dvti diff`: what a change to a `.dvti` file (or between two bundles) means.
//!
//! Two files are resolved and each top-level declaration's IR is compared value by value
//! ([`leaf`]): formatting and comments never reach the IR, so a pure reformat shows no
//! change in meaning. Declarations are matched by kind and name; a declaration that exists
//! under a new name with the same resolved content is reported as renamed. Each changed value
//! is shown in its field's unit with where it was written (the file and line of the value,
//! through `extends` chains and imports, or the schema default). Bundles are compared by
//! their manifests and tables ([`bundle`]).

pub mod bundle;
pub mod leaf;
pub mod render;

use crate::diag::SourceMap;
use crate::ir::{self, FieldSpans};
use crate::resolve::Checked;
use crate::syntax::Span;
use leaf::{flatten, span_path, Leaf};
use serde::Serialize;

/// One top-level declaration, serialised for comparison.
struct Decl<'a> {
    kind: &'static str,
    name: String,
    value: serde_json::Value,
    span: Span,
    fields: &'a FieldSpans,
    /// Declarations copied into this one (a scenario's track, vehicle and geometry; a
    /// track's rail, pad and sleeper): IR path prefix, their declaration and field spans, so
    /// a value that came through a reference points at where it was written.
    nested: Vec<(String, Span, &'a FieldSpans)>,
}

/// Where a value comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// Written at `file:line` (the value itself, or the nearest enclosing written field).
    Written(String),
    /// Not written: the schema's default, shown as the docs write it.
    Default(String),
    /// Not written and without a default (an optional field left out, or a derived value).
    Unwritten,
}

impl Origin {
    /// `sections.dvti:40`, `default 20 Hz`, `not written`.
    pub fn show(&self) -> String {
        match self {
            Origin::Written(at) => at.clone(),
            Origin::Default(d) => format!("default {d}"),
            Origin::Unwritten => "not written".into(),
        }
    }
}

/// One value that differs between the two sides.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The IR path.
    pub path: String,
    /// The value before (`None`: the path does not exist there).
    pub before: Option<String>,
    /// The value after.
    pub after: Option<String>,
    /// Where the value before comes from.
    pub from_before: Origin,
    /// Where the value after comes from.
    pub from_after: Origin,
}

/// What happened to one declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum DeclChange {
    /// Only in the second file.
    Added,
    /// Only in the first file.
    Removed,
    /// Same content under a new name.
    Renamed {
        /// The name in the first file.
        from: String,
    },
    /// These values differ (maybe renamed too).
    Changed(Vec<Change>),
}

/// A declaration that changed.
#[derive(Debug, Clone, PartialEq)]
pub struct DeclDiff {
    /// Block kind (`scenario`, `track`, `geometry` for a `let` geometry).
    pub kind: &'static str,
    /// Its name (in the second file when it exists there).
    pub name: String,
    /// What changed.
    pub change: DeclChange,
}

/// The meaning of a change from one file to another.
#[derive(Debug, Clone, PartialEq)]
pub struct FileDiff {
    /// How the first file is named (`HEAD:scenarios/a.dvti`).
    pub before: String,
    /// How the second file is named.
    pub after: String,
    /// Whether the texts differ at all.
    pub text_changed: bool,
    /// Declarations in both files that resolve identically.
    pub unchanged: usize,
    /// Declarations that changed, in the order of the second file (removed ones last).
    pub decls: Vec<DeclDiff>,
}

impl FileDiff {
    /// True when the two files mean the same.
    pub fn same_meaning(&self) -> bool {
        self.decls.is_empty()
    }
}

/// Every top-level declaration of a module, with its kind.
fn decls(m: &ir::Module) -> Vec<Decl<'_>> {
    fn push<'a, T: Serialize>(
        out: &mut Vec<Decl<'a>>,
        kind: &'static str,
        name: &str,
        x: &T,
        span: Span,
        fields: &'a FieldSpans,
    ) {
        let value = serde_json::to_value(x).unwrap_or(serde_json::Value::Null);
        out.push(Decl {
            kind,
            name: name.to_string(),
            value,
            span,
            fields,
            nested: Vec::new(),
        });
    }
    fn nest<'a>(out: &mut [Decl<'a>], prefix: &str, span: Span, f: &'a FieldSpans) {
        if let Some(d) = out.last_mut() {
            d.nested.push((prefix.to_string(), span, f));
        }
    }
    let mut out = Vec::new();
    let o = &mut out;
    for x in &m.rails {
        push(o, "rail", &x.name, x, x.span, &x.field_spans);
    }
    for x in &m.pads {
        let n = x.name.clone().unwrap_or_default();
        push(o, "pad", &n, x, x.span, &x.field_spans);
    }
    for x in &m.sleepers {
        let n = x.name.clone().unwrap_or_default();
        push(o, "sleeper", &n, x, x.span, &x.field_spans);
    }
    for x in &m.tracks {
        push(o, "track", &x.name, x, x.span, &x.field_spans);
        track_nest(o, "", x);
    }
    for x in &m.spectra {
        push(o, "spectrum", &x.name, x, x.span, &x.field_spans);
    }
    for x in &m.vehicles {
        push(o, "vehicle", &x.name, x, x.span, &x.field_spans);
    }
    for x in &m.geometries {
        let g = &x.geometry;
        push(o, "geometry", &x.name, g, g.span, &g.field_spans);
    }
    for x in &m.scenarios {
        push(o, "scenario", &x.name, x, x.span, &x.field_spans);
        if let Some(g) = &x.geometry {
            nest(o, "geometry", g.span, &g.field_spans);
        }
        if let Some(v) = &x.vehicle {
            nest(o, "vehicle", v.span, &v.field_spans);
        }
        if let Some(t) = &x.track {
            nest(o, "track", t.span, &t.field_spans);
            track_nest(o, "track.", t);
        }
        for (i, a) in x.analyses.iter().enumerate() {
            nest(o, &format!("analyses[{i}]"), a.span, &a.field_spans);
        }
    }
    for x in &m.studies {
        push(o, "study", &x.name, x, x.span, &x.field_spans);
    }
    for x in &m.effects {
        push(o, "effect", &x.name, x, x.span, &x.field_spans);
    }
    for x in &m.loops {
        push(o, "loop", &x.name, x, x.span, &x.field_spans);
    }
    out
}

/// The parts of a track that are declarations of their own.
fn track_nest<'a>(o: &mut [Decl<'a>], prefix: &'static str, t: &'a ir::Track) {
    let Some(d) = o.last_mut() else {
        return;
    };
    let p = |s: &'static str| -> &'static str {
        match (prefix, s) {
            ("", s) => s,
            (_, "rail") => "track.rail",
            (_, "pad") => "track.pad",
            (_, "sleeper") => "track.sleeper",
            _ => "track.ballast",
        }
    };
    let parts = [
        (p("rail"), t.rail.span, &t.rail.field_spans),
        (p("pad"), t.pad.span, &t.pad.field_spans),
        (p("sleeper"), t.sleeper.span, &t.sleeper.field_spans),
        (p("ballast"), t.ballast.span, &t.ballast.field_spans),
    ];
    for (pre, span, f) in parts {
        d.nested.push((pre.to_string(), span, f));
    }
}

/// One side of a file comparison.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// How it is named in the output (`HEAD:scenarios/a.dvti`).
    pub name: &'a str,
    /// What it resolved to (the first module is the file's).
    pub checked: &'a Checked,
    /// Its text (to tell a reformat from no change at all).
    pub text: &'a str,
    /// Only this declaration (`FILE#NAME`), compared with the other side's selected one.
    pub decl: Option<&'a str>,
}

/// One resolved value of a declaration, as an editor shows it on hover.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The display path (`geometry.scale_sd.sd`).
    pub path: String,
    /// The value in its field's unit.
    pub value: String,
    /// Where it comes from.
    pub origin: Origin,
    /// The span its origin points at (the value, or its declaration), when written.
    pub at: Option<Span>,
}

/// Every resolved value of the declaration `name` in the checked file (the first module).
pub fn resolved_values(checked: &Checked, name: &str) -> Vec<Resolved> {
    let Some(m) = checked.modules.first() else {
        return Vec::new();
    };
    let ds = decls(m);
    let Some(d) = ds.iter().find(|d| d.name == name) else {
        return Vec::new();
    };
    flatten(d.kind, &d.value)
        .iter()
        .map(|l| {
            let (origin, at) = origin_span(d, &checked.sources, l);
            Resolved {
                path: leaf::display_path(&l.path),
                value: l.show(),
                origin,
                at,
            }
        })
        .collect()
}

/// Compares the first module of each check (the requested file) declaration by declaration;
/// with a selected declaration on either side, only those two.
pub fn diff_checked(before: Input<'_>, after: Input<'_>) -> Result<FileDiff, String> {
    let empty = ir::Module::default();
    let am = before.checked.modules.first().unwrap_or(&empty);
    let bm = after.checked.modules.first().unwrap_or(&empty);
    let (a, b) = (before.checked, after.checked);
    let mut ad = decls(am);
    let mut bd = decls(bm);
    if before.decl.is_some() || after.decl.is_some() {
        return diff_selected(before, &mut ad, after, &mut bd);
    }
    let mut used_a = vec![false; ad.len()];
    let mut out = Vec::new();
    let mut unchanged = 0usize;
    let mut unmatched_b = Vec::new();
    for (j, d) in bd.iter().enumerate() {
        match ad.iter().position(|x| x.kind == d.kind && x.name == d.name) {
            Some(i) => {
                used_a[i] = true;
                let changes = compare(&ad[i], &a.sources, d, &b.sources);
                if changes.is_empty() {
                    unchanged += 1;
                } else {
                    out.push((j, d.kind, d.name.clone(), DeclChange::Changed(changes)));
                }
            }
            None => unmatched_b.push(j),
        }
    }
    // A declaration only in the second file is a rename when one only in the first file has
    // the same resolved content.
    for j in unmatched_b {
        let d = &bd[j];
        let same = ad.iter().enumerate().position(|(i, x)| {
            !used_a[i] && x.kind == d.kind && compare(x, &a.sources, d, &b.sources).is_empty()
        });
        let change = match same {
            Some(i) => {
                used_a[i] = true;
                DeclChange::Renamed {
                    from: ad[i].name.clone(),
                }
            }
            None => DeclChange::Added,
        };
        out.push((j, d.kind, d.name.clone(), change));
    }
    out.sort_by_key(|(j, ..)| *j);
    let mut decls: Vec<DeclDiff> = out
        .into_iter()
        .map(|(_, kind, name, change)| DeclDiff { kind, name, change })
        .collect();
    for (i, x) in ad.iter().enumerate() {
        if !used_a[i] {
            decls.push(DeclDiff {
                kind: x.kind,
                name: x.name.clone(),
                change: DeclChange::Removed,
            });
        }
    }
    Ok(FileDiff {
        before: before.name.to_string(),
        after: after.name.to_string(),
        text_changed: before.text != after.text,
        unchanged,
        decls,
    })
}

/// `FILE#A FILE#B`: the two selected declarations compared as one (a side without a
/// selection takes the other side's name).
fn diff_selected(
    before: Input<'_>,
    ad: &mut Vec<Decl<'_>>,
    after: Input<'_>,
    bd: &mut Vec<Decl<'_>>,
) -> Result<FileDiff, String> {
    let na = before.decl.or(after.decl).unwrap_or_default();
    let nb = after.decl.or(before.decl).unwrap_or_default();
    let pick = |ds: &mut Vec<Decl<'_>>, n: &str, file: &str| -> Result<usize, String> {
        ds.iter()
            .position(|d| d.name == n)
            .ok_or_else(|| format!("dvti diff: {file} declares nothing called `{n}`"))
    };
    let i = pick(ad, na, before.name)?;
    let j = pick(bd, nb, after.name)?;
    let (x, y) = (&ad[i], &bd[j]);
    if x.kind != y.kind {
        return Err(format!(
            "dvti diff: `{na}` is a {} and `{nb}` a {}; compare declarations of one kind",
            x.kind, y.kind
        ));
    }
    let changes = compare(x, &before.checked.sources, y, &after.checked.sources);
    let name = if na == nb {
        na.to_string()
    } else {
        format!("{na} → {nb}")
    };
    let same = changes.is_empty();
    Ok(FileDiff {
        before: format!("{}#{na}", before.name),
        after: format!("{}#{nb}", after.name),
        text_changed: true,
        unchanged: usize::from(same),
        decls: if same {
            Vec::new()
        } else {
            vec![DeclDiff {
                kind: y.kind,
                name,
                change: DeclChange::Changed(changes),
            }]
        },
    })
}

/// The values of two declarations of one kind that differ, in the order of the second.
fn compare(a: &Decl<'_>, a_src: &SourceMap, b: &Decl<'_>, b_src: &SourceMap) -> Vec<Change> {
    let la = flatten(a.kind, &a.value);
    let lb = flatten(b.kind, &b.value);
    let mut changes = Vec::new();
    for y in &lb {
        let x = la.iter().find(|x| x.path == y.path);
        if x.map(|x| &x.value) == Some(&y.value) {
            continue;
        }
        changes.push(Change {
            path: leaf::display_path(&y.path),
            before: x.map(Leaf::show),
            after: Some(y.show()),
            from_before: x.map_or(Origin::Unwritten, |x| origin(a, a_src, x)),
            from_after: origin(b, b_src, y),
        });
    }
    for x in la.iter().filter(|x| !lb.iter().any(|y| y.path == x.path)) {
        changes.push(Change {
            path: leaf::display_path(&x.path),
            before: Some(x.show()),
            after: None,
            from_before: origin(a, a_src, x),
            from_after: Origin::Unwritten,
        });
    }
    changes
}

/// Where a leaf's value was written: the span recorded for its path or the nearest written
/// enclosing field; a field nobody wrote shows its schema default.
fn origin(d: &Decl<'_>, sources: &SourceMap, l: &Leaf) -> Origin {
    origin_span(d, sources, l).0
}

/// [`origin`] with the span it names.
fn origin_span(d: &Decl<'_>, sources: &SourceMap, l: &Leaf) -> (Origin, Option<Span>) {
    let p = span_path(&l.path);
    let outer = written_at(d.fields, &p);
    // The deepest declaration copied in whose path holds this value: where its field was
    // written (or the declaration itself), reached through the outer field.
    let raw = l.path.as_str();
    let inner = d
        .nested
        .iter()
        .filter(|(pre, ..)| raw == pre || raw.starts_with(&format!("{pre}.")))
        .max_by_key(|(pre, ..)| pre.len());
    if let Some((pre, span, fields)) = inner {
        let rest = span_path(raw.get(pre.len() + 1..).unwrap_or(""));
        let written = written_at(fields, &rest);
        if written.is_none() {
            if let Some(crate::ir::schema::Need::Default { shown, .. }) = l.spec.map(|f| f.need) {
                return (Origin::Default(shown.into()), None);
            }
        }
        let at = written.or((span.end > span.start).then_some(*span));
        if let Some(at) = at {
            let here = location(sources, at);
            let o = Origin::Written(match outer {
                Some(o) if location(sources, o) != here => {
                    format!("{here} via {}", location(sources, o))
                }
                _ => here,
            });
            return (o, Some(at));
        }
    }
    let o = origin_in(d, sources, l, outer);
    let at = match &o {
        Origin::Written(_) => outer.or(Some(d.span)),
        _ => None,
    };
    (o, at)
}

/// The span written for `path` or its nearest written prefix.
fn written_at(fields: &FieldSpans, path: &str) -> Option<Span> {
    let mut q = path;
    loop {
        if let Some(s) = fields.get(q) {
            return Some(s);
        }
        match q.rfind('.') {
            Some(i) => q = &q[..i],
            None => return None,
        }
    }
}

/// Where a value not copied from another declaration comes from: the written span, else
/// its schema default, else the declaration.
fn origin_in(d: &Decl<'_>, sources: &SourceMap, l: &Leaf, written: Option<Span>) -> Origin {
    match written {
        Some(s) => Origin::Written(location(sources, s)),
        None => match l.spec.map(|f| f.need) {
            Some(crate::ir::schema::Need::Default { shown, .. }) => Origin::Default(shown.into()),
            _ if d.span.end > d.span.start => {
                Origin::Written(format!("{} (declaration)", location(sources, d.span)))
            }
            _ => Origin::Unwritten,
        },
    }
}

/// `file:line` of a span, the file as its bare name when it is a stdlib module or import.
fn location(sources: &SourceMap, s: Span) -> String {
    let (line, _) = sources.line_col(s.file, s.start);
    let name = sources.get(s.file).map_or("?", |f| f.name.as_str());
    format!("{name}:{line}")
}
