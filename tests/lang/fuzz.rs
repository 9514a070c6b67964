//! The parser, formatter and resolver never panic, whatever they are given.
//!
//! Three properties, each over proptest's default 256 cases:
//! - arbitrary bytes (decoded lossily) parse or fail with a `SyntaxError`, and resolve
//!   (`check_source`) without panicking;
//! - grammar-shaped token soup: the same, and when it parses, formatting is idempotent and
//!   keeps the meaning (same tree apart from comments and `use` order);
//! - generated valid files: they parse, format idempotently, keep their meaning and every
//!   comment.
//!
//! Run longer with e.g. `PROPTEST_CASES=100000 cargo test --release -p dvti --test lang fuzz`
//! (docs/LANGUAGE.md, "Robustness").

use dvti::resolve::check_source;
use dvti::syntax::ast::*;
use dvti::syntax::{fmt::format_module, parse, EraseSpans, FileId};
use proptest::prelude::*;

/// A copy of the tree without spans, comments, blank-line flags and `use` order.
fn strip(m: &Module) -> Vec<ItemKind> {
    let mut m = m.clone();
    m.erase_spans();
    let m = &m;
    fn block(b: &Block) -> Block {
        let mut b = b.clone();
        b.header_comment = None;
        b.end_comments.clear();
        for e in &mut b.entries {
            e.trivia = Trivia::default();
            if let EntryKind::Block(inner) = &e.kind {
                e.kind = EntryKind::Block(block(inner));
            }
        }
        b
    }
    let mut uses: Vec<String> = Vec::new();
    let mut rest = Vec::new();
    for i in &m.items {
        match &i.kind {
            ItemKind::Use(u) => {
                let key = format!(
                    "{:?}{:?}",
                    match &u.target {
                        UseTarget::Path(p) => p.dotted(),
                        UseTarget::File(s) => format!("\"{}\"", s.value),
                    },
                    u.alias.as_ref().map(|a| a.name.clone())
                );
                if !uses.contains(&key) {
                    uses.push(key);
                }
            }
            ItemKind::Block(b) => rest.push(ItemKind::Block(block(b))),
            other => rest.push(other.clone()),
        }
    }
    uses.sort();
    let mut out: Vec<ItemKind> = uses
        .into_iter()
        .map(|u| {
            ItemKind::Let(Let {
                name: Ident {
                    name: u,
                    span: Default::default(),
                },
                value: Expr {
                    kind: ExprKind::Bool(true),
                    span: Default::default(),
                },
            })
        })
        .collect();
    out.extend(rest);
    out
}

fn comments(m: &Module) -> Vec<String> {
    fn t(v: &mut Vec<String>, tr: &Trivia) {
        v.extend(tr.leading.iter().map(|c| c.text.trim().to_string()));
        v.extend(tr.trailing.iter().map(|c| c.text.trim().to_string()));
    }
    fn b(v: &mut Vec<String>, bl: &Block) {
        v.extend(bl.header_comment.iter().map(|c| c.text.trim().to_string()));
        for e in &bl.entries {
            t(v, &e.trivia);
            if let EntryKind::Block(inner) = &e.kind {
                b(v, inner);
            }
        }
        v.extend(bl.end_comments.iter().map(|c| c.text.trim().to_string()));
    }
    let mut v: Vec<String> = m.header.iter().map(|c| c.text.trim().to_string()).collect();
    for i in &m.items {
        t(&mut v, &i.trivia);
        if let ItemKind::Block(bl) = &i.kind {
            b(&mut v, bl);
        }
    }
    v.extend(m.end_comments.iter().map(|c| c.text.trim().to_string()));
    v.sort();
    v
}

/// Parses; if it works, formatting must be idempotent and keep the tree.
fn round_trip(src: &str) {
    let Ok(m) = parse(src, FileId(0)) else {
        return;
    };
    let once = format_module(&m);
    let m2 = parse(&once, FileId(0))
        .unwrap_or_else(|e| panic!("formatted output does not parse: {e:?}\n{once}"));
    let twice = format_module(&m2);
    assert_eq!(once, twice, "not idempotent for {src:?}");
    assert_eq!(
        strip(&m),
        strip(&m2),
        "formatting changed the meaning of {src:?}"
    );
    assert_eq!(
        comments(&m),
        comments(&m2),
        "formatting lost comments of {src:?}"
    );
}

const TOKENS: &[&str] = &[
    "track",
    "scenario",
    "pad",
    "x",
    "rail",
    "r60e2",
    "stdlib.rails.r60e2",
    "a.b.c",
    "{",
    "}",
    "=",
    "600 mm",
    "300 kN/mm",
    "1",
    "-",
    "+",
    "*",
    "/",
    "(",
    ")",
    "[",
    "]",
    ",",
    "..",
    "step",
    "\"file.csv\"",
    "\"a//b\"",
    "// note\n",
    "//\n",
    "\n",
    "\n\n",
    " ",
    "use",
    "let",
    "extends",
    "as",
    "true",
    "false",
    "psd(",
    "seed = 3",
    "5 %",
    "km/h",
    "1e-7",
    "0.5",
    "g",
    "case c {",
    "\"unterminated",
    "\\",
    "²",
    "µm",
    "#",
    "@",
    ";",
    "\t",
];

fn token_soup() -> impl Strategy<Value = String> {
    proptest::collection::vec(proptest::sample::select(TOKENS), 0..60).prop_map(|ts| {
        let mut s = String::new();
        for t in ts {
            s.push_str(t);
            s.push(' ');
        }
        s
    })
}

fn ident() -> impl Strategy<Value = String> {
    proptest::sample::select(
        &[
            "a",
            "b",
            "spacing",
            "pad",
            "speed",
            "x1",
            "track_modes",
            "step",
        ][..],
    )
    .prop_map(str::to_string)
}

fn expr() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        proptest::sample::select(
            &[
                "1",
                "0.5",
                "600 mm",
                "300 kN/mm",
                "160 km/h",
                "5 %",
                "4.032e-7 m*rad",
                "21.5 t"
            ][..]
        )
        .prop_map(str::to_string),
        ident(),
        Just("\"data.csv\"".to_string()),
        Just("true".to_string()),
        Just("r60e2.area".to_string()),
    ];
    leaf.prop_recursive(4, 24, 4, |inner| {
        prop_oneof![
            (
                inner.clone(),
                proptest::sample::select(&["+", "-", "*", "/"][..]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("{a} {op} {b}")),
            inner.clone().prop_map(|a| format!("({a})")),
            inner.clone().prop_map(|a| format!("-{a}")),
            proptest::collection::vec(inner.clone(), 0..4)
                .prop_map(|v| format!("[{}]", v.join(", "))),
            // A range cannot hold another range unparenthesised.
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} .. {b})")),
            (inner.clone(), inner.clone(), inner.clone())
                .prop_map(|(a, b, c)| format!("({a} .. {b} step {c})")),
            (
                ident(),
                proptest::collection::vec(inner.clone(), 0..3),
                inner
            )
                .prop_map(|(f, pos, named)| {
                    let mut args = pos;
                    args.push(format!("seed = {named}"));
                    format!("{f}({})", args.join(",\n   "))
                }),
        ]
    })
}

fn comment() -> impl Strategy<Value = String> {
    proptest::sample::select(&["", " // c1", " //c2 § ä", "  // \"q\" {"][..])
        .prop_map(str::to_string)
}

fn entry() -> impl Strategy<Value = String> {
    let assign = (ident(), expr(), comment()).prop_map(|(k, v, c)| format!("{k} = {v}{c}\n"));
    assign.prop_recursive(3, 12, 4, |inner| {
        (
            ident(),
            proptest::option::of(ident()),
            proptest::collection::vec(inner, 0..4),
            comment(),
        )
            .prop_map(|(k, n, es, c)| {
                let name = n.map(|n| format!(" {n}")).unwrap_or_default();
                format!("{k}{name} {{{c}\n{}}}\n", es.concat())
            })
    })
}

fn file() -> impl Strategy<Value = String> {
    let item = prop_oneof![
        (ident(), expr(), comment()).prop_map(|(n, v, c)| format!("let {n} = {v}{c}\n")),
        proptest::sample::select(
            &[
                "use stdlib.rails.r60e2\n",
                "use stdlib.pads\n",
                "use \"other.dvti\" as o\n",
                "// lone comment\n",
                "\n"
            ][..]
        )
        .prop_map(str::to_string),
        (
            proptest::sample::select(&["track", "scenario", "pad"][..]),
            ident(),
            proptest::option::of(ident()),
            proptest::collection::vec(entry(), 0..5)
        )
            .prop_map(|(k, n, ext, es)| {
                let ext = ext.map(|e| format!(" extends {e}")).unwrap_or_default();
                format!("{k} {n}{ext} {{\n{}}}\n", es.concat())
            }),
    ];
    proptest::collection::vec(item, 0..8).prop_map(|v| v.concat())
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let _ = parse(&text, FileId(0));
        let _ = check_source("fuzz.dvti", &text, None);
    }

    #[test]
    fn token_soup_never_panics(src in token_soup()) {
        round_trip(&src);
        let _ = check_source("soup.dvti", &src, None);
    }

    #[test]
    fn generated_files_round_trip(src in file()) {
        prop_assert!(parse(&src, FileId(0)).is_ok(), "generated file does not parse:\n{}", src);
        round_trip(&src);
        let _ = check_source("generated.dvti", &src, None);
    }
}
