//! Comparing syntax trees by what they say: [`EraseSpans`] resets every span of a tree to
//! [`Span::default`], so two trees written at different places compare equal exactly when
//! their content is the same. Spans themselves compare by position; the formatter's
//! round-trip check erases them first instead of making `Span == Span` always true.

use super::ast::*;

/// Resets every [`Span`] inside a node to the default (file 0, empty range at 0).
pub trait EraseSpans {
    /// Erases the spans of `self` and of everything it contains.
    fn erase_spans(&mut self);
}

impl EraseSpans for Span {
    fn erase_spans(&mut self) {
        *self = Span::default();
    }
}

impl<T: EraseSpans> EraseSpans for Vec<T> {
    fn erase_spans(&mut self) {
        self.iter_mut().for_each(EraseSpans::erase_spans);
    }
}

impl<T: EraseSpans> EraseSpans for Option<T> {
    fn erase_spans(&mut self) {
        if let Some(x) = self {
            x.erase_spans();
        }
    }
}

impl<T: EraseSpans> EraseSpans for Box<T> {
    fn erase_spans(&mut self) {
        (**self).erase_spans();
    }
}

impl EraseSpans for Comment {
    fn erase_spans(&mut self) {
        self.span.erase_spans();
    }
}

impl EraseSpans for Trivia {
    fn erase_spans(&mut self) {
        self.leading.erase_spans();
        self.trailing.erase_spans();
    }
}

impl EraseSpans for Module {
    fn erase_spans(&mut self) {
        self.header.erase_spans();
        self.items.erase_spans();
        self.end_comments.erase_spans();
        self.span.erase_spans();
    }
}

impl EraseSpans for Item {
    fn erase_spans(&mut self) {
        self.kind.erase_spans();
        self.trivia.erase_spans();
        self.span.erase_spans();
    }
}

impl EraseSpans for ItemKind {
    fn erase_spans(&mut self) {
        match self {
            ItemKind::Use(u) => {
                match &mut u.target {
                    UseTarget::Path(p) => p.erase_spans(),
                    UseTarget::File(s) => s.erase_spans(),
                }
                u.alias.erase_spans();
            }
            ItemKind::Let(l) => {
                l.name.erase_spans();
                l.value.erase_spans();
            }
            ItemKind::Block(b) => b.erase_spans(),
        }
    }
}

impl EraseSpans for Block {
    fn erase_spans(&mut self) {
        self.kind.erase_spans();
        self.name.erase_spans();
        self.extends.erase_spans();
        self.entries.erase_spans();
        self.header_comment.erase_spans();
        self.end_comments.erase_spans();
        self.span.erase_spans();
    }
}

impl EraseSpans for Entry {
    fn erase_spans(&mut self) {
        match &mut self.kind {
            EntryKind::Assign { path, value } => {
                path.erase_spans();
                value.erase_spans();
            }
            EntryKind::Block(b) => b.erase_spans(),
        }
        self.trivia.erase_spans();
        self.span.erase_spans();
    }
}

impl EraseSpans for Ident {
    fn erase_spans(&mut self) {
        self.span.erase_spans();
    }
}

impl EraseSpans for Path {
    fn erase_spans(&mut self) {
        self.segments.erase_spans();
        self.span.erase_spans();
    }
}

impl EraseSpans for StringLit {
    fn erase_spans(&mut self) {
        self.span.erase_spans();
    }
}

impl EraseSpans for UnitText {
    fn erase_spans(&mut self) {
        self.span.erase_spans();
    }
}

impl EraseSpans for Arg {
    fn erase_spans(&mut self) {
        self.name.erase_spans();
        self.value.erase_spans();
        self.span.erase_spans();
    }
}

impl EraseSpans for Expr {
    fn erase_spans(&mut self) {
        self.span.erase_spans();
        match &mut self.kind {
            ExprKind::Number { unit, .. } => unit.erase_spans(),
            ExprKind::Str(_) | ExprKind::Bool(_) => {}
            ExprKind::Path(p) => p.erase_spans(),
            ExprKind::List(items) => items.erase_spans(),
            ExprKind::Range { start, end, step } => {
                start.erase_spans();
                end.erase_spans();
                step.erase_spans();
            }
            ExprKind::Call { func, args } => {
                func.erase_spans();
                args.erase_spans();
            }
            ExprKind::Neg(e) | ExprKind::Paren(e) => e.erase_spans(),
            ExprKind::Chain { first, rest } => {
                first.erase_spans();
                rest.iter_mut().for_each(|(_, e)| e.erase_spans());
            }
        }
    }
}
