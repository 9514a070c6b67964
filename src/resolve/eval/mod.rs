//! Evaluation: names, expressions, units, blocks, `extends` and overrides → [`Value`]s.
//!
//! Top-level items are evaluated lazily and at most once (a name used before its definition
//! is fine; a definition that needs itself is an error). Every error is reported once and
//! yields [`VKind::Error`], which silences everything built on it.

use super::builtins::{self, builtin, BUILTINS};
use super::loader::{Import, ImportTarget, Loaded};
use super::value::{Call, ModuleId, VKind, Value};
use crate::diag::{did_you_mean, Diagnostic};
use crate::syntax::ast::{self, ExprKind, ItemKind};
use crate::syntax::Span;
use crate::units::{parse_unit, Dim, Quantity};
use std::collections::BTreeMap;
use std::rc::Rc;

mod blocks;
mod ops;

pub(crate) use ops::call_example;

enum Slot {
    Busy,
    Done(Value),
}

/// Names visible at the top of one module.
struct Scope<'a> {
    items: BTreeMap<String, &'a ast::Item>,
    imports: BTreeMap<String, &'a Import>,
}

pub(crate) struct Evaluator<'a> {
    pub loaded: &'a Loaded,
    pub diags: Vec<Diagnostic>,
    scopes: Vec<Scope<'a>>,
    slots: Vec<BTreeMap<String, Slot>>,
    /// Names of the named nested blocks of the blocks being evaluated, innermost last:
    /// inside a vehicle, `upper = car_body` names the sibling block `body car_body`.
    local: Vec<Vec<String>>,
    /// How many top-level definitions are being evaluated inside each other.
    depth: usize,
}

/// Deepest chain of definitions evaluated inside each other (`let a2 = a1`, `let a1 = a0`,
/// …, or `extends` chains). Keeps evaluation off the end of the stack on hostile input.
const MAX_DEPTH: usize = 48;
/// Deepest nesting of calls inside calls (`scale_sd(scale_sd(…))`, also through `let`s).
const MAX_CALL_DEPTH: usize = 128;

/// The block kinds a file may declare at top level.
pub(crate) const TOP_KINDS: &[&str] = &[
    "rail",
    "pad",
    "sleeper",
    "track",
    "spectrum",
    "vehicle",
    "scenario",
    "study",
    "effect",
    "loop",
    "trackside",
];

impl<'a> Evaluator<'a> {
    pub fn new(loaded: &'a Loaded) -> Evaluator<'a> {
        let mut ev = Evaluator {
            loaded,
            diags: Vec::new(),
            scopes: Vec::new(),
            slots: Vec::new(),
            local: Vec::new(),
            depth: 0,
        };
        for m in 0..loaded.modules.len() {
            let scope = ev.build_scope(m);
            ev.scopes.push(scope);
            ev.slots.push(BTreeMap::new());
        }
        ev
    }

    fn build_scope(&mut self, m: ModuleId) -> Scope<'a> {
        let md = &self.loaded.modules[m];
        let mut items: BTreeMap<String, &'a ast::Item> = BTreeMap::new();
        let mut imports: BTreeMap<String, &'a Import> = BTreeMap::new();
        for imp in &md.imports {
            if let Some(prev) = imports.get(&imp.name) {
                self.diags.push(
                    Diagnostic::error("duplicate", format!("`{}` is imported twice", imp.name))
                        .with_label(imp.name_span, "imported again here")
                        .with_label(prev.name_span, "first imported here")
                        .with_help("give one of them another name with `as`"),
                );
                continue;
            }
            imports.insert(imp.name.clone(), imp);
        }
        let Some(ast) = md.ast.as_ref() else {
            return Scope { items, imports };
        };
        for item in &ast.items {
            let (name, span) = match &item.kind {
                ItemKind::Use(_) => continue,
                ItemKind::Let(l) => (l.name.name.clone(), l.name.span),
                ItemKind::Block(b) => match &b.name {
                    Some(n) => (n.name.clone(), n.span),
                    None => {
                        self.diags.push(
                            Diagnostic::error(
                                "missing_name",
                                format!("a top-level `{}` block needs a name", b.kind.name),
                            )
                            .with_label(b.kind.span, "no name")
                            .with_help(format!(
                                "write `{} my_name {{ … }}`; other blocks refer to it by that name",
                                b.kind.name
                            )),
                        );
                        continue;
                    }
                },
            };
            if let Some(prev) = items.get(&name) {
                let prev_span = item_name_span(prev).unwrap_or(span);
                self.diags.push(
                    Diagnostic::error("duplicate", format!("`{name}` is defined twice"))
                        .with_label(span, "defined again here")
                        .with_label(prev_span, "first defined here")
                        .with_help(
                            "rename one of them, or use `extends` to build one from the other",
                        ),
                );
                continue;
            }
            if let Some(imp) = imports.get(&name) {
                self.diags.push(
                    Diagnostic::error(
                        "duplicate",
                        format!("`{name}` is both imported and defined in this file"),
                    )
                    .with_label(span, "defined here")
                    .with_label(imp.name_span, "imported here")
                    .with_help(format!(
                        "import it under another name (`use … as {name}_std`) or rename the definition"
                    )),
                );
                continue;
            }
            items.insert(name, item);
        }
        Scope { items, imports }
    }

    /// True if `item` is the definition its name refers to (not a duplicate).
    pub fn is_registered(&self, m: ModuleId, name: &str, item: &ast::Item) -> bool {
        self.scopes
            .get(m)
            .and_then(|s| s.items.get(name))
            .is_some_and(|i| std::ptr::eq(*i, item))
    }

    /// Evaluates an item that is not in scope (a duplicate), only for its diagnostics.
    pub fn check_unregistered(&mut self, m: ModuleId, item: &ast::Item) {
        let saved_local = std::mem::take(&mut self.local);
        match &item.kind {
            ItemKind::Let(l) => {
                let _ = self.expr(m, &l.value);
            }
            ItemKind::Block(b) => {
                let _ = self.block(m, b, None, true);
            }
            ItemKind::Use(_) => {}
        }
        self.local = saved_local;
    }

    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// The value of a top-level name of module `m` (`use_span`: where it is needed).
    pub fn item(&mut self, m: ModuleId, name: &str, use_span: Span) -> Option<Value> {
        let item = *self.scopes.get(m)?.items.get(name)?;
        match self.slots[m].get(name) {
            Some(Slot::Done(v)) => return Some(v.clone()),
            Some(Slot::Busy) => {
                self.err(
                    Diagnostic::error(
                        "circular_definition",
                        format!("`{name}` is defined in terms of itself"),
                    )
                    .with_label(use_span, "used here while it is being defined")
                    .with_help(
                        "a definition cannot depend on itself, directly or through other names",
                    ),
                );
                return Some(Value::error(use_span));
            }
            None => {}
        }
        if self.depth >= MAX_DEPTH {
            self.err(
                Diagnostic::error(
                    "too_deep",
                    format!("definitions are nested more than {MAX_DEPTH} deep"),
                )
                .with_label(use_span, "here the chain of definitions gets too long")
                .with_help(
                    "a chain of names defined through each other this long is not supported",
                ),
            );
            return Some(Value::error(use_span));
        }
        self.depth += 1;
        self.slots[m].insert(name.to_string(), Slot::Busy);
        // A top-level item sees only top-level names, wherever it is first needed.
        let saved_local = std::mem::take(&mut self.local);
        let v = match &item.kind {
            ItemKind::Let(l) => self.expr(m, &l.value),
            ItemKind::Block(b) => {
                let rec = self.block(m, b, None, true);
                Value::new(VKind::Record(Rc::new(rec)), b.span)
            }
            ItemKind::Use(_) => Value::error(use_span),
        };
        self.local = saved_local;
        self.depth -= 1;
        self.slots[m].insert(name.to_string(), Slot::Done(v.clone()));
        Some(v)
    }

    /// The `effect` blocks of module `m` in source order (a loop's `candidates = effects`).
    pub fn effects_of(&mut self, m: ModuleId, use_span: Span) -> Vec<Value> {
        let loaded = self.loaded;
        let Some(ast) = loaded.modules.get(m).and_then(|md| md.ast.as_ref()) else {
            return Vec::new();
        };
        let names: Vec<&str> = ast
            .items
            .iter()
            .filter_map(|it| match &it.kind {
                ItemKind::Block(b) if b.kind.name == "effect" => {
                    b.name.as_ref().map(|n| n.name.as_str())
                }
                _ => None,
            })
            .collect();
        names
            .into_iter()
            .filter_map(|n| self.item(m, n, use_span))
            .collect()
    }

    /// Names a module defines (its own items), for suggestions.
    fn module_item_names(&self, m: ModuleId) -> Vec<String> {
        self.scopes
            .get(m)
            .map(|s| s.items.keys().cloned().collect())
            .unwrap_or_default()
    }

    /// Every name visible in module `m`, for suggestions.
    fn visible_names(&self, m: ModuleId) -> Vec<String> {
        let mut v = self.module_item_names(m);
        if let Some(s) = self.scopes.get(m) {
            v.extend(s.imports.keys().cloned());
        }
        v.extend(builtins::PRELUDE.iter().map(|s| s.to_string()));
        v.extend(builtins::enumerants().iter().map(|s| s.to_string()));
        v.extend(BUILTINS.iter().map(|b| b.name.to_string()));
        v
    }

    fn unknown_name(&mut self, m: ModuleId, id: &ast::Ident) -> Value {
        let names = self.visible_names(m);
        let hint = did_you_mean(&id.name, names.iter().map(String::as_str));
        let help = match hint {
            Some(h) => format!("did you mean `{h}`?"),
            None => "define it with `let`, as a block, or import it with `use`".to_string(),
        };
        self.err(
            Diagnostic::error("unknown_name", format!("unknown name `{}`", id.name))
                .with_label(id.span, "not defined in this file or its imports")
                .with_help(help),
        );
        Value::error(id.span)
    }

    /// Resolves a (dotted) name.
    pub fn path(&mut self, m: ModuleId, p: &ast::Path) -> Value {
        let Some(first) = p.segments.first() else {
            return Value::error(p.span);
        };
        let mut v = self.first_segment(m, first);
        let mut so_far = first.name.clone();
        for seg in p.segments.iter().skip(1) {
            v = self.member(&v, seg, &so_far);
            so_far = format!("{so_far}.{}", seg.name);
        }
        v.span = p.span;
        if p.segments.len() > 1 {
            v.ident = None;
        }
        v
    }

    fn first_segment(&mut self, m: ModuleId, id: &ast::Ident) -> Value {
        let name = id.name.as_str();
        if self
            .local
            .iter()
            .rev()
            .any(|frame| frame.iter().any(|n| n == name))
        {
            let mut v = Value::new(VKind::Symbol(name.to_string()), id.span);
            v.ident = Some(name.to_string());
            return v;
        }
        if let Some(mut v) = self.item(m, name, id.span) {
            v.ident = Some(name.to_string());
            return v;
        }
        let import = self
            .scopes
            .get(m)
            .and_then(|s| s.imports.get(name))
            .copied();
        if let Some(imp) = import {
            let mut v = match &imp.target {
                ImportTarget::Item(mm, item) => self
                    .item(*mm, item, id.span)
                    .unwrap_or_else(|| Value::error(id.span)),
                ImportTarget::Module(mm, shown) => {
                    Value::new(VKind::Namespace(*mm, shown.clone()), id.span)
                }
                ImportTarget::Broken => Value::error(id.span),
            };
            v.ident = Some(name.to_string());
            return v;
        }
        if let Some(q) = builtins::prelude(name) {
            return Value::new(VKind::Num(q), id.span);
        }
        if let Some(b) = builtin(name) {
            if b.params.iter().all(|p| !p.required()) {
                let call = Call {
                    func: b.name,
                    args: Vec::new(),
                    span: id.span,
                    dir: self.loaded.modules.get(m).and_then(|md| md.dir.clone()),
                    depth: 1,
                };
                return Value::new(VKind::Call(Rc::new(call)), id.span);
            }
            self.err(
                Diagnostic::error("bad_call", format!("`{name}` is a function"))
                    .with_label(id.span, "needs arguments")
                    .with_help(format!("call it: `{}`", call_example(b))),
            );
            return Value::error(id.span);
        }
        if builtins::is_enumerant(name) {
            let mut v = Value::new(VKind::Symbol(name.to_string()), id.span);
            v.ident = Some(name.to_string());
            return v;
        }
        if name == "stdlib" {
            self.err(
                Diagnostic::error("unknown_name", "`stdlib` must be imported before use")
                    .with_label(id.span, "not imported")
                    .with_help("add an import at the top, e.g. `use stdlib.rails.r60e2`, then write `r60e2`"),
            );
            return Value::error(id.span);
        }
        self.unknown_name(m, id)
    }

    /// `v.seg`: an item of a module, a field of a record or an argument of a call.
    fn member(&mut self, v: &Value, seg: &ast::Ident, so_far: &str) -> Value {
        match &v.kind {
            VKind::Error => Value::error(seg.span),
            VKind::Namespace(mm, shown) => {
                if let Some(mut x) = self.item(*mm, &seg.name, seg.span) {
                    x.ident = Some(seg.name.clone());
                    return x;
                }
                let names = self.module_item_names(*mm);
                let help = match did_you_mean(&seg.name, names.iter().map(String::as_str)) {
                    Some(h) => format!("did you mean `{h}`?"),
                    None => format!("`{shown}` defines {}", names.join(", ")),
                };
                self.err(
                    Diagnostic::error("unknown_name", format!("`{shown}` has no `{}`", seg.name))
                        .with_label(seg.span, "not defined there")
                        .with_help(help),
                );
                Value::error(seg.span)
            }
            VKind::Record(r) => match r.field(&seg.name) {
                Some(f) => f.value.clone(),
                None => {
                    let keys: Vec<&str> = r.fields.iter().map(|f| f.key.as_str()).collect();
                    let help = match did_you_mean(&seg.name, keys.iter().copied()) {
                        Some(h) => format!("did you mean `{so_far}.{h}`?"),
                        None if keys.is_empty() => format!("{} sets nothing", r.describe()),
                        None => format!("{} sets {}", r.describe(), keys.join(", ")),
                    };
                    self.err(
                        Diagnostic::error(
                            "unknown_field",
                            format!("{} has no `{}`", r.describe(), seg.name),
                        )
                        .with_label(seg.span, "not set there")
                        .with_help(help),
                    );
                    Value::error(seg.span)
                }
            },
            VKind::Call(c) => match c.arg(&seg.name) {
                Some(a) => a.clone(),
                None => {
                    self.err(
                        Diagnostic::error(
                            "unknown_field",
                            format!("`{}(…)` has no argument `{}`", c.func, seg.name),
                        )
                        .with_label(seg.span, "not given there"),
                    );
                    Value::error(seg.span)
                }
            },
            _ => {
                self.err(
                    Diagnostic::error(
                        "wrong_type",
                        format!("`{so_far}` is {}; it has no `.{}`", v.describe(), seg.name),
                    )
                    .with_label(seg.span, "nothing to look up here"),
                );
                Value::error(seg.span)
            }
        }
    }

    /// Evaluates an expression of module `m`.
    pub fn expr(&mut self, m: ModuleId, e: &ast::Expr) -> Value {
        match &e.kind {
            ExprKind::Number { value, unit, .. } => match unit {
                None => Value::new(VKind::Num(Quantity::new(*value, Dim::NONE)), e.span),
                Some(u) => match parse_unit(&u.text) {
                    Ok((factor, dim)) => {
                        Value::new(VKind::Num(Quantity::new(value * factor, dim)), e.span)
                    }
                    Err(ue) => {
                        let start = u.span.start + ue.offset;
                        let span = Span::new(u.span.file, start, start + ue.len.max(1));
                        let help = match &ue.suggestion {
                            Some(s) => format!("did you mean `{s}`?"),
                            None => format!(
                                "known units: {}; combine them with `*`, `/` and `^2`",
                                crate::units::unit_symbols().join(" ")
                            ),
                        };
                        self.err(
                            Diagnostic::error("unknown_unit", ue.message)
                                .with_label(span, "not a unit dvti knows")
                                .with_help(help),
                        );
                        Value::error(e.span)
                    }
                },
            },
            ExprKind::Str(s) => Value::new(VKind::Str(s.clone()), e.span),
            ExprKind::Bool(b) => Value::new(VKind::Bool(*b), e.span),
            ExprKind::Path(p) => self.path(m, p),
            ExprKind::List(items) => {
                let vals = items.iter().map(|i| self.expr(m, i)).collect();
                Value::new(VKind::List(vals), e.span)
            }
            ExprKind::Range { start, end, step } => {
                let s = self.expr(m, start);
                let en = self.expr(m, end);
                let st = step.as_ref().map(|x| self.expr(m, x));
                self.check_same_dim(&s, &en, "..");
                if let Some(stv) = &st {
                    self.check_same_dim(&s, stv, "step");
                }
                Value::new(
                    VKind::Range {
                        start: Box::new(s),
                        end: Box::new(en),
                        step: st.map(Box::new),
                    },
                    e.span,
                )
            }
            ExprKind::Call { func, args } => self.call(m, func, args, e.span),
            ExprKind::Neg(inner) => {
                let v = self.expr(m, inner);
                match v.kind {
                    VKind::Num(q) => Value::new(VKind::Num(Quantity::new(-q.value, q.dim)), e.span),
                    VKind::Error => Value::error(e.span),
                    _ => {
                        self.err(
                            Diagnostic::error(
                                "wrong_type",
                                format!("cannot negate {}", v.describe()),
                            )
                            .with_label(v.span, "not a number"),
                        );
                        Value::error(e.span)
                    }
                }
            }
            ExprKind::Chain { first, rest } => {
                let mut acc = self.expr(m, first);
                for (op, rhs) in rest {
                    let r = self.expr(m, rhs);
                    let span = Span::new(e.span.file, acc.span.start, r.span.end);
                    acc = self.binary(*op, acc, r, span);
                }
                acc
            }
            ExprKind::Paren(inner) => {
                let mut v = self.expr(m, inner);
                v.span = e.span;
                v
            }
        }
    }
}

fn item_name_span(i: &ast::Item) -> Option<Span> {
    match &i.kind {
        ItemKind::Let(l) => Some(l.name.span),
        ItemKind::Block(b) => b.name.as_ref().map(|n| n.span),
        ItemKind::Use(_) => None,
    }
}
