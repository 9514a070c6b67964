//! Blocks → records: `extends`, nested blocks, duplicate keys and dotted overrides.

use super::Evaluator;
use crate::diag::{did_you_mean, Diagnostic};
use crate::resolve::builtins::builtin;
use crate::resolve::value::{ModuleId, Record, VKind, Value};
use crate::syntax::ast::{self, EntryKind};
use crate::syntax::Span;
use std::collections::BTreeMap;
use std::rc::Rc;

impl Evaluator<'_> {
    /// Evaluates a block into a record: inherited fields (from `extends`, or from `base` for a
    /// nested block that refines an inherited one), then this block's entries.
    pub fn block(
        &mut self,
        m: ModuleId,
        b: &ast::Block,
        base: Option<Record>,
        top_level: bool,
    ) -> Record {
        self.block_on(m, b, base, top_level, true)
    }

    /// [`Evaluator::block`]; `resolve_extends = false` when `base` already is the parent.
    fn block_on(
        &mut self,
        m: ModuleId,
        b: &ast::Block,
        base: Option<Record>,
        top_level: bool,
        resolve_extends: bool,
    ) -> Record {
        let header_end = b
            .extends
            .as_ref()
            .map(|e| e.span.end)
            .or_else(|| b.name.as_ref().map(|n| n.span.end))
            .unwrap_or(b.kind.span.end);
        let header = Span::new(b.span.file, b.kind.span.start, header_end);
        let mut rec = match (&b.extends, base) {
            (Some(ext), _) if resolve_extends => self.parent(m, b, ext),
            (_, Some(r)) => r,
            (_, None) => Record {
                kind: b.kind.name.clone(),
                name: None,
                span: header,
                fields: Vec::new(),
                top_level,
                is_call: false,
            },
        };
        rec.kind = b.kind.name.clone();
        rec.name = b.name.as_ref().map(|n| n.name.clone());
        rec.span = header;
        rec.top_level = top_level;
        let mut frame: Vec<String> = rec
            .fields
            .iter()
            .filter(|f| matches!(&f.value.kind, VKind::Record(r) if r.name.is_some()))
            .map(|f| f.key.clone())
            .collect();
        for entry in &b.entries {
            if let EntryKind::Block(nb) = &entry.kind {
                if let Some(n) = &nb.name {
                    frame.push(n.name.clone());
                }
            }
        }
        self.local.push(frame);
        let mut own: BTreeMap<String, Span> = BTreeMap::new();
        for entry in &b.entries {
            match &entry.kind {
                EntryKind::Assign { path, value } => {
                    let v = self.expr(m, value);
                    let key = path.dotted();
                    if let Some(prev) = own.get(&key) {
                        self.dup_entry(&rec, &key, path.span, *prev);
                        continue;
                    }
                    own.insert(key, path.span);
                    self.set_path(&mut rec, &path.segments, v, path);
                }
                EntryKind::Block(nb) => {
                    let key_ident = nb.name.as_ref().unwrap_or(&nb.kind);
                    let key = key_ident.name.clone();
                    if let Some(prev) = own.get(&key) {
                        self.dup_entry(&rec, &key, key_ident.span, *prev);
                        continue;
                    }
                    own.insert(key.clone(), key_ident.span);
                    // `wheelset ws2 extends ws1 { … }` may name a sibling block.
                    let sibling =
                        nb.extends
                            .as_ref()
                            .and_then(|ext| match ext.segments.as_slice() {
                                [one] => rec.field(&one.name).and_then(|f| match &f.value.kind {
                                    VKind::Record(r) if r.kind == nb.kind.name => {
                                        Some((**r).clone())
                                    }
                                    _ => None,
                                }),
                                _ => None,
                            });
                    let inherited = match (&sibling, rec.field(&key)) {
                        (Some(_), _) => sibling.clone(),
                        (None, Some(f)) => match &f.value.kind {
                            VKind::Record(r) if r.kind == nb.kind.name => Some((**r).clone()),
                            _ => None,
                        },
                        (None, None) => None,
                    };
                    let inner = if sibling.is_some() {
                        self.block_on(m, nb, inherited, false, false)
                    } else {
                        self.block(m, nb, inherited, false)
                    };
                    let span = inner.span;
                    rec.set(&key, span, Value::new(VKind::Record(Rc::new(inner)), span));
                }
            }
        }
        self.local.pop();
        rec
    }

    fn dup_entry(&mut self, rec: &Record, key: &str, span: Span, prev: Span) {
        self.err(
            Diagnostic::error(
                "duplicate",
                format!("`{key}` is set twice in {}", rec.describe()),
            )
            .with_label(span, "set again here")
            .with_label(prev, "first set here")
            .with_help("keep one of them"),
        );
    }

    fn parent(&mut self, m: ModuleId, b: &ast::Block, ext: &ast::Path) -> Record {
        let v = self.path(m, ext);
        let empty = Record {
            kind: b.kind.name.clone(),
            name: None,
            span: b.span,
            fields: Vec::new(),
            top_level: false,
            is_call: false,
        };
        match &v.kind {
            VKind::Record(r) if r.kind == b.kind.name => (**r).clone(),
            VKind::Error => empty,
            _ => {
                self.err(
                    Diagnostic::error(
                        "wrong_type",
                        format!(
                            "a {} can only extend another {}; `{}` is {}",
                            b.kind.name,
                            b.kind.name,
                            ext.dotted(),
                            v.describe()
                        ),
                    )
                    .with_label(ext.span, v.describe()),
                );
                empty
            }
        }
    }

    /// `a.b.c = v`: sets a nested value (copying what it changes).
    fn set_path(&mut self, rec: &mut Record, segs: &[ast::Ident], v: Value, full: &ast::Path) {
        let Some(head) = segs.first() else {
            return;
        };
        if segs.len() == 1 {
            rec.set(&head.name, head.span, v);
            return;
        }
        let desc = rec.describe();
        let keys: Vec<String> = rec.fields.iter().map(|f| f.key.clone()).collect();
        let Some(field) = rec.fields.iter_mut().find(|f| f.key == head.name) else {
            let help = match did_you_mean(&head.name, keys.iter().map(String::as_str)) {
                Some(h) => format!("did you mean `{h}`?"),
                None => "an override changes a value the block already has (usually through \
                         `extends`); set the whole value instead"
                    .to_string(),
            };
            self.err(
                Diagnostic::error(
                    "unknown_field",
                    format!(
                        "cannot set `{}`: {desc} has no `{}`",
                        full.dotted(),
                        head.name
                    ),
                )
                .with_label(head.span, "not set in this block or its parent")
                .with_help(help),
            );
            return;
        };
        let rest = &segs[1..];
        match &mut field.value.kind {
            VKind::Record(r) => {
                let inner = Rc::make_mut(r);
                self.set_path(inner, rest, v, full);
            }
            VKind::Call(c) if rest.len() == 1 => {
                let call = Rc::make_mut(c);
                let arg = &rest[0];
                let known = builtin(call.func)
                    .map(|b| b.params.iter().any(|p| p.name == arg.name))
                    .unwrap_or(false);
                if !known {
                    self.err(
                        Diagnostic::error(
                            "unknown_field",
                            format!("`{}(…)` has no argument `{}`", call.func, arg.name),
                        )
                        .with_label(arg.span, "unknown argument"),
                    );
                    return;
                }
                if let Some(slot) = call.args.iter_mut().find(|(k, _)| *k == arg.name) {
                    slot.1 = v;
                } else {
                    call.args.push((arg.name.clone(), v));
                }
            }
            VKind::Error => {}
            other => {
                let shown = Value::new(other.clone(), head.span).describe();
                self.err(
                    Diagnostic::error(
                        "wrong_type",
                        format!("cannot set `{}`: `{}` is {shown}", full.dotted(), head.name),
                    )
                    .with_label(head.span, "has no fields"),
                );
            }
        }
    }
}
