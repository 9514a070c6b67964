//! Parser and formatter on hand-written inputs: precedence, units, ranges, comments,
//! canonical layout, idempotence and the syntax errors' wording.

use dvti::syntax::ast::{BinOp, EntryKind, Expr, ExprKind, ItemKind, Module};
use dvti::syntax::{self, fmt::format_module, parse, EraseSpans, FileId};

/// The task's sketch of a scenario file, written loosely (aligned comments, a duplicate and
/// unsorted `use`, a multi-line call, `0.86mm`, `--4 m`), as an engineer might type it.
const SKETCH: &str = r#"// Model 4, section 4 inside rail at 160 km/h (dissertation §5.5, Table 35).

use stdlib.vehicles.locomotive_bobo
use stdlib.rails.r60e2
use stdlib.spectra.erri_low_vertical
use "section4_base.dvti" as base            // another file
use stdlib.rails.r60e2

track section4_inside {
  rail = r60e2
  spacing = 600 mm
  boundary_seats = 10                        // §5.2.1: 10 assumed seats at each end
  pad {   // the rail pad
    stiffness = 300 kN/mm                    // assumption: Zw700 static stiffness, not in the thesis
    damping = 50 kN*s/m
  }


  sleeper {
    mass = 150 kg
  }
  ballast {
    modulus = 14 N/mm^2                      // calibrated per seat; this is the start value
    thickness = 300 mm                       // §5.2.1
    area = 273000 mm^2                       // half a B70 sleeper (THESIS.md, Table 1 notes)
    // end of ballast
  }
  stiffness = benkelman("../../shared/data/section4_inside.csv", wheel_load = 85 kN)
  calibration = least_squares(regularisation = 0.1)
}
let g2012 = scale_sd(psd(erri_low_vertical, length = 500 m, band = 0.5 m .. 50 m, seed = 2012), 0.74 mm)
let g2014 = scale_sd(psd(erri_low_vertical,
     length = 500 m,   // a long comment in the middle
     band = 0.5 m..50 m, seed = 2014), 0.86mm)

scenario model4_2012 {
  vehicle = locomotive_bobo
  track = section4_inside
  geometry = g2012
  speed = 160 km/h
  track_modes = 150
  modal_damping = 5 %
  speeds = 80 km/h .. 350 km/h step 40 km/h
  x = -(3 m + 2 m) * 2 - --4 m
}

scenario model4_2014 extends model4_2012 {
  geometry = g2014
  track.pad.stiffness = 250 kN/mm            // single-value override: a one-line diff
} // trailing

// the end
"#;

fn parse_ok(src: &str) -> Module {
    parse(src, FileId(0)).unwrap_or_else(|e| panic!("{src:?}: {e:?}"))
}

/// The value of `let x = …` in `src`.
fn let_value(src: &str) -> Expr {
    let m = parse_ok(src);
    match &m.items[0].kind {
        ItemKind::Let(l) => l.value.clone(),
        other => panic!("not a let: {other:?}"),
    }
}

fn fmt(src: &str) -> String {
    syntax::format_source(src).unwrap_or_else(|e| panic!("{src:?}: {e:?}"))
}

#[test]
fn multiplication_binds_tighter_than_addition() {
    // a + b * c parses as a + (b * c): a chain of one `+` whose second operand is a `*` chain.
    let e = let_value("let x = 1 m + 2 m * 3");
    let ExprKind::Chain { first, rest } = &e.kind else {
        panic!("{e:?}")
    };
    assert!(matches!(first.kind, ExprKind::Number { .. }));
    assert_eq!(rest.len(), 1);
    assert_eq!(rest[0].0, BinOp::Add);
    assert!(matches!(&rest[0].1.kind, ExprKind::Chain { rest, .. } if rest[0].0 == BinOp::Mul));
}

#[test]
fn units_attach_to_numbers_not_to_operators() {
    // `21.5 t * g / 2`: the unit is `t`; `* g / 2` are operators.
    let e = let_value("let q = 21.5 t * g / 2");
    let ExprKind::Chain { first, rest } = &e.kind else {
        panic!("{e:?}")
    };
    let ExprKind::Number { text, unit, .. } = &first.kind else {
        panic!("{first:?}")
    };
    assert_eq!(text, "21.5");
    assert_eq!(unit.as_ref().map(|u| u.text.as_str()), Some("t"));
    assert_eq!(rest.len(), 2);
    // Compound units stay one token.
    for u in [
        "kN/mm", "N*s/m", "N·s/m", "kg*m^2", "N/mm^2", "km/h", "%", "mm²", "m*rad",
    ] {
        let e = let_value(&format!("let v = 3 {u}"));
        let ExprKind::Number { unit, .. } = &e.kind else {
            panic!("{u}: {e:?}")
        };
        assert_eq!(unit.as_ref().map(|x| x.text.as_str()), Some(u));
    }
}

#[test]
fn a_unit_does_not_continue_on_the_next_line() {
    let m = parse_ok("track t {\n  boundary_seats = 10\n  mm = 3\n}\n");
    let ItemKind::Block(b) = &m.items[0].kind else {
        panic!()
    };
    assert_eq!(b.entries.len(), 2);
}

#[test]
fn ranges_with_and_without_step() {
    let e = let_value("let v = 80 km/h .. 350 km/h step 40 km/h");
    assert!(matches!(&e.kind, ExprKind::Range { step: Some(_), .. }));
    let e = let_value("let v = 1 .. 7");
    assert!(matches!(&e.kind, ExprKind::Range { step: None, .. }));
    // `step` is also an ordinary name (a `psd` argument).
    let e = let_value("let g = psd(s, band = 0.5 m .. 50 m, step = 0.01 m, seed = 1)");
    let ExprKind::Call { args, .. } = &e.kind else {
        panic!()
    };
    assert_eq!(args.len(), 4);
    assert_eq!(args[2].name.as_ref().map(|n| n.name.as_str()), Some("step"));
}

#[test]
fn trees_compare_by_content_once_spans_are_erased() {
    let mut a = parse_ok("let x = 1 m");
    let mut b = parse_ok("\n\n   let   x =   1 m");
    assert!(!a.items[0].span.same_range(&b.items[0].span));
    assert_ne!(
        a.items[0].kind, b.items[0].kind,
        "spans are part of equality"
    );
    a.erase_spans();
    b.erase_spans();
    assert_eq!(a.items[0].kind, b.items[0].kind);
}

#[test]
fn nested_blocks_overrides_and_extends() {
    let m = parse_ok(
        "scenario b extends base.a {\n  track.pad.stiffness = 250 kN/mm\n  zimmermann t1 {\n    case soft { pad_stiffness = 40 kN/mm }\n  }\n}\n",
    );
    let ItemKind::Block(b) = &m.items[0].kind else {
        panic!()
    };
    assert_eq!(
        b.extends.as_ref().map(|p| p.dotted()),
        Some("base.a".to_string())
    );
    let EntryKind::Assign { path, .. } = &b.entries[0].kind else {
        panic!()
    };
    assert_eq!(path.dotted(), "track.pad.stiffness");
    let EntryKind::Block(z) = &b.entries[1].kind else {
        panic!()
    };
    assert_eq!(z.kind.name, "zimmermann");
    assert_eq!(z.name.as_ref().map(|n| n.name.as_str()), Some("t1"));
}

#[test]
fn double_negation_folds() {
    assert_eq!(fmt("let x = --3 m\n"), "let x = 3 m\n");
    assert_eq!(fmt("let x = ---3 m\n"), "let x = -3 m\n");
}

#[test]
fn formatter_canonical_layout() {
    let src = "use stdlib.rails.r60e2\nuse \"b.dvti\" as b\nuse stdlib.pads.zw700\nuse stdlib.rails.r60e2\nlet a=1 m+2 m   // sum\ntrack t{rail=r60e2 spacing=600mm\n\n\n  pad{stiffness=300 kN/mm}}\n";
    let want = "use stdlib.pads.zw700\nuse stdlib.rails.r60e2\nuse \"b.dvti\" as b\n\nlet a = 1 m + 2 m  // sum\n\ntrack t {\n  rail = r60e2\n  spacing = 600 mm\n\n  pad {\n    stiffness = 300 kN/mm\n  }\n}\n";
    assert_eq!(fmt(src), want);
    assert_eq!(fmt(want), want);
}

#[test]
fn comments_are_kept_in_place() {
    let src = "// file header\n\n// about t\ntrack t {  // header comment\n  // leading\n  a = 1  // trailing\n  b = [1,\n    2]  // after list\n  // end of block\n}  // after block\n// end of file\n";
    let out = fmt(src);
    let want = "// file header\n\n// about t\ntrack t {  // header comment\n  // leading\n  a = 1  // trailing\n  b = [1, 2]  // after list\n  // end of block\n}  // after block\n\n// end of file\n";
    assert_eq!(out, want);
    assert_eq!(fmt(&out), out);
}

#[test]
fn comment_inside_a_multiline_expression_moves_above_the_statement() {
    let src = "let g = psd(s,\n  length = 500 m,  // long\n  seed = 1)\n";
    assert_eq!(
        fmt(src),
        "// long\nlet g = psd(s, length = 500 m, seed = 1)\n"
    );
}

#[test]
fn header_comments_stay_on_top_when_uses_are_sorted() {
    let src = "// Header.\n\nuse stdlib.rails.r60e2\n// pads\nuse stdlib.pads.zw700\n";
    let out = fmt(src);
    assert_eq!(
        out,
        "// Header.\n\n// pads\nuse stdlib.pads.zw700\nuse stdlib.rails.r60e2\n"
    );
    assert_eq!(fmt(&out), out);
}

#[test]
fn strings_round_trip_with_escapes() {
    let src = "let s = \"a \\\"quoted\\\" \\\\ path\"\n";
    assert_eq!(fmt(src), src);
    let e = let_value(src);
    assert_eq!(e.kind, ExprKind::Str("a \"quoted\" \\ path".into()));
}

#[test]
fn comment_markers_inside_strings_are_not_comments() {
    let src = "let s = \"http://example\"  // real comment\n";
    assert_eq!(fmt(src), src);
}

#[test]
fn the_readme_sketch_formats_idempotently() {
    let once = fmt(SKETCH);
    assert_eq!(fmt(&once), once);
    insta::assert_snapshot!("sketch_formatted", once);
}

#[test]
fn every_shipped_file_is_canonical() {
    for dir in ["stdlib", "scenarios"] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().and_then(|e| e.to_str()) != Some("dvti") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            assert_eq!(fmt(&text), text, "{} is not formatted", p.display());
        }
    }
}

fn syntax_error(src: &str) -> Box<syntax::SyntaxError> {
    match parse(src, FileId(0)) {
        Ok(m) => panic!("{src:?} parsed: {m:?}"),
        Err(e) => e,
    }
}

#[test]
fn syntax_errors_say_what_was_expected() {
    let e = syntax_error("track t {\n  spacing 600 mm\n}\n");
    assert_eq!(e.message, "expected `=` after `spacing`, found `600`");
    assert_eq!(
        &"track t {\n  spacing 600 mm\n}\n"[e.span.start..e.span.end],
        "600"
    );
    let e = syntax_error("track t {\n  a = 1\n");
    assert!(e.message.contains("not closed"), "{}", e.message);
    assert_eq!(e.span.start, 8);
    let e = syntax_error("let x = 1 m +\n");
    assert!(e.message.contains("expected"), "{}", e.message);
    let e = syntax_error("let x = \"open\n");
    assert!(e.message.contains("found"), "{}", e.message);
}

#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let deep = format!("let x = {}1{}", "(".repeat(10_000), ")".repeat(10_000));
    let e = syntax_error(&deep);
    assert!(e.message.contains("nested"), "{}", e.message);
    let ok = format!("let x = {}1{}", "(".repeat(40), ")".repeat(40));
    parse_ok(&ok);
}

#[test]
fn long_flat_expressions_parse() {
    // A sum of 20 000 terms is a flat chain, not a deep tree.
    let src = format!("let x = {}1 m", "1 m + ".repeat(20_000));
    let m = parse_ok(&src);
    let out = format_module(&m);
    assert!(out.starts_with("let x = 1 m + 1 m"));
}
