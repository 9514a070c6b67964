//! The syntax tree of one `.dvti` file.
//!
//! Every node carries a [`Span`]. Spans compare by position; to compare two trees by what
//! they say, wherever it was written, erase their spans first ([`super::EraseSpans`]). Comments and
//! blank lines are kept as [`Trivia`] on the statement they belong to, so the formatter can
//! write them back.

use serde::Serialize;

/// Which loaded file a span points into (an index into the resolver's source map).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct FileId(pub u32);

/// A byte range `start..end` in one file.
///
/// Equal spans cover the same bytes of the same file; to compare trees by content, erase
/// their spans ([`super::EraseSpans`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize)]
pub struct Span {
    /// The file the range lies in.
    pub file: FileId,
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// A span in `file` from `start` to `end` (bytes).
    pub fn new(file: FileId, start: usize, end: usize) -> Self {
        Span {
            file,
            start,
            end: end.max(start),
        }
    }

    /// True when both spans cover the same bytes of the same file.
    pub fn same_range(&self, other: &Span) -> bool {
        self.file.0 == other.file.0 && self.start == other.start && self.end == other.end
    }

    /// The smallest span covering `self` and `other` (same file assumed).
    pub fn to(&self, other: &Span) -> Span {
        Span::new(
            self.file,
            self.start.min(other.start),
            self.end.max(other.end),
        )
    }

    /// Length in bytes.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// True for an empty span.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// One `// …` comment; `text` is what follows the slashes, trailing white space removed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comment {
    /// The comment's text without `//`.
    pub text: String,
    /// Where it was written.
    pub span: Span,
    /// The source had an empty line before this comment.
    pub blank_before: bool,
}

/// Comments and blank lines around one statement.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Trivia {
    /// Comments on the lines above the statement (and comments that were inside a
    /// multi-line expression: the formatter writes one statement per line, so they move up).
    pub leading: Vec<Comment>,
    /// A comment at the end of the statement's last line.
    pub trailing: Option<Comment>,
    /// The source had an empty line before the statement (or before its first leading comment).
    pub blank_before: bool,
}

/// One parsed file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Module {
    /// Comments at the top of the file, separated from the first item by a blank line
    /// (they stay at the top when the formatter sorts the `use` lines).
    pub header: Vec<Comment>,
    /// Items in source order.
    pub items: Vec<Item>,
    /// Comments after the last item.
    pub end_comments: Vec<Comment>,
    /// The whole file.
    pub span: Span,
}

/// A top-level statement with its comments.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    /// What the statement is.
    pub kind: ItemKind,
    /// Its comments.
    pub trivia: Trivia,
    /// The statement's text.
    pub span: Span,
}

/// The three kinds of top-level statement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ItemKind {
    /// `use stdlib.rails.r60e2`, `use "base.dvti" as base`.
    Use(Use),
    /// `let g2012 = …`.
    Let(Let),
    /// `track section4_inside { … }`.
    Block(Block),
}

/// An import.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Use {
    /// What is imported.
    pub target: UseTarget,
    /// `as name`, if given.
    pub alias: Option<Ident>,
}

/// The thing a `use` names.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum UseTarget {
    /// A dotted path starting with `stdlib` (`stdlib.rails.r60e2`).
    Path(Path),
    /// Another file, relative to the importing file.
    File(StringLit),
}

/// `let name = value`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Let {
    /// The bound name.
    pub name: Ident,
    /// Its value.
    pub value: Expr,
}

/// `<kind> [name] [extends path] { entries }`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Block {
    /// Block kind (`track`, `scenario`, `pad`, `body`, …).
    pub kind: Ident,
    /// Block name; required at top level, optional for nested blocks.
    pub name: Option<Ident>,
    /// `extends <path>`.
    pub extends: Option<Path>,
    /// Entries in source order.
    pub entries: Vec<Entry>,
    /// A comment at the end of the header line (`pad {   // …`).
    pub header_comment: Option<Comment>,
    /// Comments after the last entry, before `}`.
    pub end_comments: Vec<Comment>,
    /// From the kind to the closing brace.
    pub span: Span,
}

/// A statement inside a block.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    /// What the statement is.
    pub kind: EntryKind,
    /// Its comments.
    pub trivia: Trivia,
    /// The statement's text.
    pub span: Span,
}

/// The two kinds of block entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum EntryKind {
    /// `key = value` or `a.b.c = value` (an override of a nested value).
    Assign {
        /// The key (one segment) or the override path.
        path: Path,
        /// The value.
        value: Expr,
    },
    /// A nested block.
    Block(Block),
}

/// A name.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ident {
    /// The name as written.
    pub name: String,
    /// Where.
    pub span: Span,
}

/// `a.b.c`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Path {
    /// At least one segment.
    pub segments: Vec<Ident>,
    /// The whole path.
    pub span: Span,
}

impl Path {
    /// The path as written, segments joined by dots.
    pub fn dotted(&self) -> String {
        let names: Vec<&str> = self.segments.iter().map(|s| s.name.as_str()).collect();
        names.join(".")
    }
}

/// A string literal (escapes already decoded).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StringLit {
    /// The decoded value.
    pub value: String,
    /// Including the quotes.
    pub span: Span,
}

/// An expression.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Its text.
    pub span: Span,
}

/// A unit as written after a number (`kN/mm`); parsed by `crate::units`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UnitText {
    /// The unit text, exactly as written.
    pub text: String,
    /// Where.
    pub span: Span,
}

/// Binary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

impl BinOp {
    /// The operator's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
}

/// A call argument: positional or `name = value`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Arg {
    /// The parameter name for a named argument.
    pub name: Option<Ident>,
    /// The value.
    pub value: Expr,
    /// The whole argument.
    pub span: Span,
}

/// Expression kinds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ExprKind {
    /// A number with an optional unit: `600 mm`, `0.1`, `5 %`.
    Number {
        /// The numeral as written (kept so the formatter does not change it).
        text: String,
        /// Its value (before the unit is applied).
        value: f64,
        /// The unit, if any.
        unit: Option<UnitText>,
    },
    /// A string (data file paths, channel names, labels).
    Str(String),
    /// `true` or `false`.
    Bool(bool),
    /// A name or dotted path.
    Path(Path),
    /// `[a, b, c]`.
    List(Vec<Expr>),
    /// `a .. b` or `a .. b step c`.
    Range {
        /// Lower end.
        start: Box<Expr>,
        /// Upper end (inclusive).
        end: Box<Expr>,
        /// Optional step.
        step: Option<Box<Expr>>,
    },
    /// `f(a, name = b)`.
    Call {
        /// The function.
        func: Ident,
        /// Arguments in source order.
        args: Vec<Arg>,
    },
    /// `-x`.
    Neg(Box<Expr>),
    /// A chain of operators of one precedence level, left to right:
    /// `a + b - c` is `first = a, rest = [(+, b), (-, c)]`. Kept flat (not a nested tree) so
    /// that long sums cannot make the tree deep.
    Chain {
        /// The first operand.
        first: Box<Expr>,
        /// The following operators and operands.
        rest: Vec<(BinOp, Expr)>,
    },
    /// `( e )`, kept so the formatter writes the parentheses back.
    Paren(Box<Expr>),
}
