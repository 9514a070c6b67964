//! Untyped values: what expressions and blocks evaluate to before the schema types them.

use crate::syntax::Span;
use crate::units::Quantity;
use std::path::PathBuf;
use std::rc::Rc;

/// Index of a loaded module.
pub(crate) type ModuleId = usize;

/// An evaluated value with the span of the expression that produced it (for references:
/// the place the name was used).
#[derive(Debug, Clone)]
pub(crate) struct Value {
    pub kind: VKind,
    pub span: Span,
    /// The value was written as this bare identifier (lets enum-valued fields accept
    /// `model = flexible` even when a block of that name exists).
    pub ident: Option<String>,
}

/// The kinds of value.
#[derive(Debug, Clone)]
pub(crate) enum VKind {
    Num(Quantity),
    Str(String),
    Bool(bool),
    /// A name with a fixed meaning in some field (`flexible`, `passenger`, `very_good`).
    Symbol(String),
    List(Vec<Value>),
    Range {
        start: Box<Value>,
        end: Box<Value>,
        step: Option<Box<Value>>,
    },
    Record(Rc<Record>),
    Call(Rc<Call>),
    /// An imported module used as a value.
    Namespace(ModuleId, String),
    /// An error was already reported for this value; everything built on it is silent.
    Error,
}

/// A block after evaluation: kind, name, fields (inherited ones first).
#[derive(Debug, Clone)]
pub(crate) struct Record {
    pub kind: String,
    pub name: Option<String>,
    /// The block header (kind, name, extends).
    pub span: Span,
    pub fields: Vec<Field>,
    /// True for blocks written at the top level of a file.
    pub top_level: bool,
    /// The record stands for the arguments of a call (`psd(…)`), for messages.
    pub is_call: bool,
}

/// One field of a record.
#[derive(Debug, Clone)]
pub(crate) struct Field {
    pub key: String,
    /// Where the key was written (for nested blocks: the block header).
    pub key_span: Span,
    pub value: Value,
}

/// A call of a built-in function with its arguments bound to parameter names.
#[derive(Debug, Clone)]
pub(crate) struct Call {
    pub func: &'static str,
    pub args: Vec<(String, Value)>,
    pub span: Span,
    /// Directory of the file the call was written in (data-file paths are relative to it).
    pub dir: Option<PathBuf>,
    /// 1 + the deepest call among the arguments (bounded, so typing cannot recurse deeply).
    pub depth: usize,
}

impl Value {
    pub fn new(kind: VKind, span: Span) -> Value {
        Value {
            kind,
            span,
            ident: None,
        }
    }

    pub fn error(span: Span) -> Value {
        Value::new(VKind::Error, span)
    }

    pub fn is_error(&self) -> bool {
        matches!(self.kind, VKind::Error)
    }

    /// "a speed (m/s)", "a string", "pad `zw700`", … for messages.
    pub fn describe(&self) -> String {
        match &self.kind {
            VKind::Num(q) if q.dim.is_none() => "a plain number (no unit)".to_string(),
            VKind::Num(q) => match q.dim.name() {
                Some(n) => format!("{} {n} ({})", article(n), q.dim.si_unit()),
                None => format!("a quantity in {}", q.dim.si_unit()),
            },
            VKind::Str(_) => "a string".to_string(),
            VKind::Bool(b) => format!("`{b}`"),
            VKind::Symbol(s) => format!("the name `{s}`"),
            VKind::List(_) => "a list".to_string(),
            VKind::Range { .. } => "a range".to_string(),
            VKind::Record(r) => r.describe(),
            VKind::Call(c) => format!("`{}(…)`", c.func),
            VKind::Namespace(_, n) => format!("the module `{n}`"),
            VKind::Error => "an invalid value".to_string(),
        }
    }

    /// The number and unit in SI for messages ("-3e8 N/m").
    pub fn show_si(&self) -> String {
        match &self.kind {
            VKind::Num(q) => q.display_si(),
            _ => self.describe(),
        }
    }
}

fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    }
}

impl Record {
    pub fn field(&self, key: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.key == key)
    }

    /// Sets a field, replacing an inherited one in place.
    pub fn set(&mut self, key: &str, key_span: Span, value: Value) {
        if let Some(f) = self.fields.iter_mut().find(|f| f.key == key) {
            f.value = value;
            f.key_span = key_span;
        } else {
            self.fields.push(Field {
                key: key.to_string(),
                key_span,
                value,
            });
        }
    }

    /// "track `section4_inside`", "the `pad` block".
    pub fn describe(&self) -> String {
        if self.is_call {
            return format!("`{}(…)`", self.kind);
        }
        match &self.name {
            Some(n) => format!("{} `{n}`", self.kind),
            None => format!("the `{}` block", self.kind),
        }
    }
}

impl Call {
    pub fn arg(&self, name: &str) -> Option<&Value> {
        self.args.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// The arguments as a record, so the field readers can check them.
    pub fn as_record(&self) -> Record {
        Record {
            kind: self.func.to_string(),
            name: None,
            span: self.span,
            fields: self
                .args
                .iter()
                .map(|(k, v)| Field {
                    key: k.clone(),
                    key_span: v.span,
                    value: v.clone(),
                })
                .collect(),
            top_level: false,
            is_call: true,
        }
    }
}
