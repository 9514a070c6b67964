//! Arithmetic with units, ranges and calls of built-in functions.

use super::{Evaluator, MAX_CALL_DEPTH};
use crate::diag::{did_you_mean, Diagnostic};
use crate::resolve::builtins::{self, builtin, BUILTINS};
use crate::resolve::value::{Call, ModuleId, VKind, Value};
use crate::syntax::ast::{self, BinOp};
use crate::syntax::Span;
use crate::units::Quantity;
use std::rc::Rc;

impl Evaluator<'_> {
    pub(super) fn check_same_dim(&mut self, a: &Value, b: &Value, what: &str) {
        if let (VKind::Num(x), VKind::Num(y)) = (&a.kind, &b.kind) {
            if x.dim != y.dim {
                self.err(
                    Diagnostic::error(
                        "unit_mismatch",
                        format!(
                            "the two ends of `{what}` differ: {} and {}",
                            a.describe(),
                            b.describe()
                        ),
                    )
                    .with_label(a.span, a.describe())
                    .with_label(b.span, b.describe())
                    .with_help("a range needs both ends (and its step) in the same dimension"),
                );
            }
        }
    }

    pub(super) fn binary(&mut self, op: BinOp, a: Value, b: Value, span: Span) -> Value {
        if a.is_error() || b.is_error() {
            return Value::error(span);
        }
        match (&a.kind, &b.kind) {
            (VKind::Num(x), VKind::Num(y)) => match op {
                BinOp::Add | BinOp::Sub => {
                    if x.dim != y.dim {
                        let verb = if op == BinOp::Add { "add" } else { "subtract" };
                        let (l, r) = if op == BinOp::Add {
                            (a.describe(), b.describe())
                        } else {
                            (b.describe(), a.describe())
                        };
                        let joiner = if op == BinOp::Add { "and" } else { "from" };
                        self.err(
                            Diagnostic::error(
                                "unit_mismatch",
                                format!("cannot {verb} {l} {joiner} {r}"),
                            )
                            .with_label(a.span, format!("this is {}", a.describe()))
                            .with_label(b.span, format!("this is {}", b.describe()))
                            .with_help(format!(
                                "both sides of `{}` must have the same dimension; check the units \
                                 (for example km/h is a speed, mm a length)",
                                op.symbol()
                            )),
                        );
                        return Value::error(span);
                    }
                    let v = if op == BinOp::Add {
                        x.value + y.value
                    } else {
                        x.value - y.value
                    };
                    Value::new(VKind::Num(Quantity::new(v, x.dim)), span)
                }
                BinOp::Mul => Value::new(
                    VKind::Num(Quantity::new(x.value * y.value, x.dim * y.dim)),
                    span,
                ),
                BinOp::Div => {
                    if y.value == 0.0 {
                        self.err(
                            Diagnostic::error("division_by_zero", "division by zero")
                                .with_label(b.span, "this is zero"),
                        );
                        return Value::error(span);
                    }
                    Value::new(
                        VKind::Num(Quantity::new(x.value / y.value, x.dim / y.dim)),
                        span,
                    )
                }
            },
            (VKind::Call(ca), VKind::Call(cb)) if op == BinOp::Add => {
                // `a + b` of geometry sources is their sum.
                let mut parts = Vec::new();
                for (c, v) in [(ca, &a), (cb, &b)] {
                    if c.func == "sum" {
                        if let Some(Value {
                            kind: VKind::List(items),
                            ..
                        }) = c.arg("sources")
                        {
                            parts.extend(items.iter().cloned());
                            continue;
                        }
                    }
                    parts.push(v.clone());
                }
                let depth = 1 + parts.iter().map(call_depth).max().unwrap_or(0);
                if depth > MAX_CALL_DEPTH {
                    self.err(
                        Diagnostic::error("too_deep", "this sum of geometries nests too deeply")
                            .with_label(span, "too deep"),
                    );
                    return Value::error(span);
                }
                let call = Call {
                    func: "sum",
                    args: vec![("sources".into(), Value::new(VKind::List(parts), span))],
                    span,
                    dir: ca.dir.clone(),
                    depth,
                };
                Value::new(VKind::Call(Rc::new(call)), span)
            }
            _ => {
                let help = if matches!(a.kind, VKind::Call(_)) || matches!(b.kind, VKind::Call(_)) {
                    "geometry sources can be added (`a + b`); to scale one, use `scale_sd(source, sd)`"
                } else {
                    "arithmetic works on numbers with units"
                };
                self.err(
                    Diagnostic::error(
                        "wrong_type",
                        format!(
                            "cannot apply `{}` to {} and {}",
                            op.symbol(),
                            a.describe(),
                            b.describe()
                        ),
                    )
                    .with_label(a.span, a.describe())
                    .with_label(b.span, b.describe())
                    .with_help(help),
                );
                Value::error(span)
            }
        }
    }

    /// A call of a built-in function: its arguments bound to the parameters of its schema.
    pub(super) fn call(
        &mut self,
        m: ModuleId,
        func: &ast::Ident,
        args: &[ast::Arg],
        span: Span,
    ) -> Value {
        let Some(b) = builtin(&func.name) else {
            self.unknown_function(func);
            for a in args {
                let _ = self.expr(m, &a.value);
            }
            return Value::error(span);
        };
        let (mut bound, positional, mut ok) = self.bind_named(m, b, args);
        if b.variadic {
            if let (Some(p), false) = (b.params.first(), positional.is_empty()) {
                let list_span = Span::new(
                    span.file,
                    positional.first().map_or(span.start, |v| v.span.start),
                    positional.last().map_or(span.end, |v| v.span.end),
                );
                bound.push((
                    p.name.to_string(),
                    Value::new(VKind::List(positional), list_span),
                ));
            }
        } else {
            ok &= self.bind_positional(b, &mut bound, positional, args.len());
        }
        if !(ok && self.all_required(b, &bound, span)) {
            return Value::error(span);
        }
        // Keep the declaration order of the parameters: deterministic and readable.
        bound.sort_by_key(|(k, _)| b.params.iter().position(|p| p.name == k));
        let depth = 1 + bound.iter().map(|(_, v)| call_depth(v)).max().unwrap_or(0);
        if depth > MAX_CALL_DEPTH {
            self.err(
                Diagnostic::error(
                    "too_deep",
                    format!("calls are nested more than {MAX_CALL_DEPTH} deep"),
                )
                .with_label(func.span, "too deep"),
            );
            return Value::error(span);
        }
        let call = Call {
            func: b.name,
            args: bound,
            span,
            dir: self.loaded.modules.get(m).and_then(|md| md.dir.clone()),
            depth,
        };
        Value::new(VKind::Call(Rc::new(call)), span)
    }

    fn unknown_function(&mut self, func: &ast::Ident) {
        let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
        let help = match did_you_mean(&func.name, names.iter().copied()) {
            Some(h) => {
                let summary = builtin(&h).map_or("", |b| b.summary);
                format!("did you mean `{h}` ({summary})?")
            }
            None => format!("the functions are {}", names.join(", ")),
        };
        self.err(
            Diagnostic::error("unknown_name", format!("unknown function `{}`", func.name))
                .with_label(func.span, "not a function dvti knows")
                .with_help(help),
        );
    }

    /// Evaluates every argument: the named ones bound (each once, to a parameter of `b`),
    /// the positional ones returned in order; false when a name is unknown or repeated.
    fn bind_named(
        &mut self,
        m: ModuleId,
        b: &builtins::Builtin,
        args: &[ast::Arg],
    ) -> (Vec<(String, Value)>, Vec<Value>, bool) {
        let mut bound: Vec<(String, Value)> = Vec::new();
        let mut positional: Vec<Value> = Vec::new();
        let mut ok = true;
        for a in args {
            let v = self.expr(m, &a.value);
            let Some(n) = &a.name else {
                positional.push(v);
                continue;
            };
            if !b.params.iter().any(|p| p.name == n.name) {
                let names: Vec<&str> = b.params.iter().map(|p| p.name).collect();
                let help = match did_you_mean(&n.name, names.iter().copied()) {
                    Some(h) => format!("did you mean `{h}`?"),
                    None => format!("`{}` takes {}", b.name, names.join(", ")),
                };
                self.err(
                    Diagnostic::error(
                        "bad_call",
                        format!("`{}` has no argument `{}`", b.name, n.name),
                    )
                    .with_label(n.span, "unknown argument")
                    .with_help(help),
                );
                ok = false;
                continue;
            }
            if let Some((_, prev)) = bound.iter().find(|(k, _)| *k == n.name) {
                let prev_span = prev.span;
                self.err(
                    Diagnostic::error("duplicate", format!("argument `{}` is given twice", n.name))
                        .with_label(n.span, "given again here")
                        .with_label(prev_span, "first given here"),
                );
                ok = false;
                continue;
            }
            bound.push((n.name.clone(), v));
        }
        (bound, positional, ok)
    }

    /// Binds positional arguments to the parameters not named, in order; false when there
    /// are more than those (`given`: how many arguments the call has, for the message).
    fn bind_positional(
        &mut self,
        b: &builtins::Builtin,
        bound: &mut Vec<(String, Value)>,
        positional: Vec<Value>,
        given: usize,
    ) -> bool {
        let free: Vec<&crate::ir::schema::FieldSpec> = b
            .params
            .iter()
            .filter(|p| !bound.iter().any(|(k, _)| k == p.name))
            .collect();
        let mut ok = true;
        if positional.len() > free.len() {
            let extra = &positional[free.len()];
            self.err(
                Diagnostic::error(
                    "bad_call",
                    format!(
                        "`{}` takes {} argument{}, {} given",
                        b.name,
                        b.params.len(),
                        if b.params.len() == 1 { "" } else { "s" },
                        given
                    ),
                )
                .with_label(extra.span, "one too many")
                .with_help(format!("for example `{}`", call_example(b))),
            );
            ok = false;
        }
        for (p, v) in free.iter().zip(positional) {
            bound.push((p.name.to_string(), v));
        }
        ok
    }

    /// Whether every required parameter of `b` is bound; reports the first one missing.
    fn all_required(
        &mut self,
        b: &builtins::Builtin,
        bound: &[(String, Value)],
        span: Span,
    ) -> bool {
        let Some(p) = b
            .params
            .iter()
            .filter(|p| p.required())
            .find(|p| !bound.iter().any(|(k, _)| k == p.name))
        else {
            return true;
        };
        let help = if b.name == "psd" && p.name == "seed" {
            "add `seed = 2012` (any whole number): the random phases come from it, so the \
             same seed always gives the same track"
                .to_string()
        } else {
            format!("add `{} = {}`", p.name, p.example)
        };
        self.err(
            Diagnostic::error(
                "missing_argument",
                format!("`{}` needs `{}`", b.name, p.name),
            )
            .with_label(span, format!("no `{}` given", p.name))
            .with_help(help),
        );
        false
    }
}

/// Nesting depth of calls in a value (lists are looked through one level).
fn call_depth(v: &Value) -> usize {
    match &v.kind {
        VKind::Call(c) => c.depth,
        VKind::List(items) => items
            .iter()
            .map(|i| match &i.kind {
                VKind::Call(c) => c.depth,
                _ => 0,
            })
            .max()
            .unwrap_or(0),
        _ => 0,
    }
}

/// `psd(spectrum = …, length = …)` for help lines.
pub(crate) fn call_example(b: &builtins::Builtin) -> String {
    let args: Vec<String> = b
        .params
        .iter()
        .filter(|p| p.required())
        .map(|p| {
            if b.variadic {
                p.example.to_string()
            } else {
                format!("{} = {}", p.name, p.example)
            }
        })
        .collect();
    format!("{}({})", b.name, args.join(", "))
}
