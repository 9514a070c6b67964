//! The closed-form tables through `exec::closed_form::run`, built from IR values as the
//! scenarios in `scenarios/table*.dvti` declare them. Each table is snapshotted as rendered
//! (rounded cells, never raw floats) and its computed column asserted against THESIS.md with
//! the stated tolerance. The "dissertation (printed)" columns are checked to hold exactly the
//! printed values, and their difference column to equal computed − printed.

use crate::static_support as sup;
use dvti::exec::closed_form::run;
use dvti::exec::StageCtx;
use dvti::ir::{
    Analysis, AnalysisKind, Db1993, Db1993Case, LimitCurve, MinLength, TrackQuality, TrainKind,
    Wavelength, Zimmermann, ZimmermannCase,
};
use dvti::report::sections::closed_form::sections;
use dvti::report::{Cell, Section, Table};
use dvti::syntax::Span;

fn kmh(v: f64) -> f64 {
    v / 3.6
}

fn analysis(name: &str, kind: AnalysisKind) -> Vec<Section> {
    let mut ctx = StageCtx::default();
    let a = Analysis {
        name: name.into(),
        kind,
        span: Span::default(),
        field_spans: Default::default(),
    };
    let out = run(&a, &mut ctx).unwrap();
    let s = sections(&a, &out).unwrap();
    assert_eq!(ctx.settings.len(), 1, "settings recorded");
    s
}

fn only_table(s: &[Section]) -> &Table {
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].tables.len(), 1);
    &s[0].tables[0]
}

/// The numeric value of a cell (panics on text: a test helper).
fn value(c: &Cell) -> f64 {
    match c {
        Cell::Number { value, .. } => *value,
        other => panic!("not a number: {other:?}"),
    }
}

/// The column index by heading.
fn col(t: &Table, name: &str) -> usize {
    t.columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn db_case(label: &str, v_kmh: f64, q: TrackQuality) -> Db1993Case {
    Db1993Case {
        label: label.into(),
        speed: kmh(v_kmh),
        n: q.n(),
        quality: Some(q),
        span: Span::default(),
        field_spans: Default::default(),
    }
}

/// Table 1: C to 0.05 kN/mm, y0 and p to 0.005 (the printed rounding), S within 0.1 kN of the
/// printed value from above (the table truncates: 35.58 → 35.5, 47.96 → 47.9).
#[test]
fn table1_zimmermann() {
    let case = |label: &str, pad: f64| ZimmermannCase {
        label: label.into(),
        pad_stiffness: pad,
        ballast_stiffness: 125e6,
        span: Span::default(),
        field_spans: Default::default(),
    };
    let s = analysis(
        "table1",
        AnalysisKind::Zimmermann(Zimmermann {
            rail: sup::r60e2(),
            spacing: 0.6,
            wheel_load: 100e3,
            sleeper_area: Some(0.546),
            cases: vec![case("soft pad", 40e6), case("stiff pad", 500e6)],
        }),
    );
    let t = only_table(&s);
    let row = |sym: &str| {
        t.rows
            .iter()
            .find(|r| r[1] == Cell::text(sym))
            .unwrap_or_else(|| panic!("row {sym}"))
    };
    let (soft, stiff) = (col(t, "soft pad"), col(t, "stiff pad"));
    for (c, (cc, y0, sl, p)) in [
        (soft, (30.3, 1.17, 35.5, 0.13)),
        (stiff, (100.0, 0.48, 47.9, 0.18)),
    ] {
        assert!((value(&row("C")[c]) - cc).abs() <= 0.05);
        assert!((value(&row("y0")[c]) - y0).abs() <= 0.005);
        let s_kn = value(&row("S")[c]);
        assert!(s_kn - sl >= 0.0 && s_kn - sl < 0.1, "S {s_kn} vs {sl}");
        assert!((value(&row("p")[c]) - p).abs() <= 0.005);
        // Printed beside: exactly Table 1's values, difference = computed − printed.
        assert_eq!(value(&row("y0")[c + 1]), y0);
        assert!((value(&row("y0")[c + 2]) - (value(&row("y0")[c]) - y0)).abs() < 1e-12);
    }
    assert!(
        !t.rows.iter().any(|r| r[1] == Cell::text("σz")),
        "σz left out"
    );
    assert!(s[0]
        .paragraphs
        .iter()
        .any(|p| p.contains("σz") && p.contains("left out")));
    assert_eq!(s[0].figures.len(), 1);
    insta::assert_snapshot!("table1", sup::csv(t));
}

/// Table 2 worked example: 144.8 and 156.4 kN within 0.05 kN.
#[test]
fn table2_worked_example() {
    let s = analysis(
        "table2",
        AnalysisKind::Db1993(Db1993 {
            t: 3.0,
            train: TrainKind::Passenger,
            wheel_load: Some(105e3),
            cases: vec![
                db_case("160 km/h", 160.0, TrackQuality::VeryGood),
                db_case("300 km/h", 300.0, TrackQuality::VeryGood),
            ],
        }),
    );
    let t = only_table(&s);
    let c = col(t, "max Q");
    for (r, expected) in t.rows.iter().zip([144.8, 156.4]) {
        assert!((value(&r[c]) - expected).abs() <= 0.05, "{r:?}");
        assert_eq!(value(&r[c + 1]), expected);
    }
    insta::assert_snapshot!("table2", sup::csv(t));
}

/// Table 41: φ to the printed 3 decimals exactly, DLF within 0.1 %-points (the table
/// multiplied the rounded φ; row 333 is 0.06 above even that).
#[test]
fn table41_dlf() {
    let s = analysis(
        "table41",
        AnalysisKind::Db1993(Db1993 {
            t: 3.0,
            train: TrainKind::Passenger,
            wheel_load: None,
            cases: vec![
                db_case("611", 300.0, TrackQuality::VeryGood),
                db_case("522", 250.0, TrackQuality::VeryGood),
                db_case("333", 160.0, TrackQuality::Good),
                db_case("244", 120.0, TrackQuality::Bad),
                db_case("154", 80.0, TrackQuality::VeryBad),
            ],
        }),
    );
    let t = only_table(&s);
    let (phi, dlf) = (col(t, "φ"), col(t, "DLF"));
    let printed = [
        (1.632, 49.0),
        (1.500, 45.0),
        (1.263, 56.9),
        (1.158, 69.5),
        (1.053, 79.0),
    ];
    for (r, (p, d)) in t.rows.iter().zip(printed) {
        assert_eq!(r[phi].render(), format!("{p:.3}"));
        assert!((value(&r[dlf]) - d).abs() <= 0.1, "{r:?}");
        assert_eq!((value(&r[phi + 1]), value(&r[dlf + 1])), (p, d));
    }
    assert!(
        t.columns.iter().all(|c| c.name != "max Q"),
        "no load, no max Q"
    );
    insta::assert_snapshot!("table41", sup::csv(t));
}

/// Table 6: λ to 0.1 m and the length exactly.
#[test]
fn table6_min_length() {
    let s = analysis(
        "table6",
        AnalysisKind::MinLength(MinLength {
            car_body_frequency: 1.0,
            repeats: 8,
            round_down_to: 50.0,
            speeds: vec![kmh(160.0), kmh(250.0), kmh(300.0)],
        }),
    );
    let t = only_table(&s);
    let (l, m) = (col(t, "λ = V/f"), col(t, "minimum length"));
    for (r, (lambda, len)) in t
        .rows
        .iter()
        .zip([(44.4, 350.0), (69.4, 550.0), (83.3, 650.0)])
    {
        assert_eq!(r[l].render(), format!("{lambda:.1}"));
        assert_eq!(value(&r[m]), len);
        assert_eq!(value(&r[m + 2]), 0.0);
    }
    insta::assert_snapshot!("table6", sup::csv(t));
}

/// Table 42: λ = V/f to 0.01 m; the printed 2.20 (160 km/h, 20 Hz) is 2.22 computed.
#[test]
fn table42_wavelength() {
    let speeds = [80.0, 120.0, 160.0, 200.0, 250.0, 300.0, 350.0];
    let s = analysis(
        "table42",
        AnalysisKind::Wavelength(Wavelength {
            frequencies: vec![4.5, 20.0],
            speeds: speeds.iter().map(|v| kmh(*v)).collect(),
        }),
    );
    let t = only_table(&s);
    let (a, b) = (col(t, "λ at 4.5 Hz"), col(t, "λ at 20 Hz"));
    let f45 = [4.94, 7.41, 9.88, 12.35, 15.43, 18.52, 21.60];
    let f20 = [1.11, 1.67, 2.22, 2.78, 3.47, 4.17, 4.86];
    for (i, r) in t.rows.iter().enumerate() {
        assert_eq!(r[a].render(), format!("{:.2}", f45[i]));
        assert_eq!(r[b].render(), format!("{:.2}", f20[i]));
    }
    assert_eq!(value(&t.rows[2][b + 1]), 2.20, "printed as in the text");
    insta::assert_snapshot!("table42", sup::csv(t));
}

/// §6.4: 1.35 at 300 km/h (1.3488), below DB 1993 (1.489) everywhere; table and figure.
#[test]
fn limit_curve() {
    let speeds: Vec<f64> = (3..=15).map(|i| kmh(f64::from(i) * 20.0)).collect();
    let s = analysis(
        "section_6_4",
        AnalysisKind::LimitCurve(LimitCurve {
            wheel_load: Some(105e3),
            speeds,
        }),
    );
    let t = only_table(&s);
    let (lc, db) = (col(t, "limit curve max Q/Q"), col(t, "DB 1993 max Q/Q"));
    let last = t.rows.last().unwrap();
    assert_eq!(last[lc].render(), "1.35");
    assert_eq!(value(&last[lc + 1]), 1.35);
    assert_eq!(last[db].render(), "1.489");
    for r in &t.rows {
        assert!(value(&r[lc]) < value(&r[db]));
    }
    assert_eq!(s[0].figures.len(), 1);
    assert!(s[0].figures[0].svg.contains("<svg"));
    insta::assert_snapshot!("limit_curve", sup::csv(t));
}

/// Outside the curve's 60–300 km/h the stage fails, labelled at the analysis.
#[test]
fn limit_curve_outside_its_range_is_an_error() {
    let mut ctx = StageCtx::default();
    let e = run(
        &Analysis {
            name: "bad".into(),
            kind: AnalysisKind::LimitCurve(LimitCurve {
                wheel_load: None,
                speeds: vec![kmh(350.0)],
            }),
            span: Span::default(),
            field_spans: Default::default(),
        },
        &mut ctx,
    )
    .unwrap_err();
    assert!(e.to_string().contains("300"), "{e}");
}

/// Inputs other than the dissertation's get no printed values (a comparison, never a result).
#[test]
fn no_printed_values_for_other_inputs() {
    let s = analysis(
        "other",
        AnalysisKind::Zimmermann(Zimmermann {
            rail: sup::r60e2(),
            spacing: 0.65,
            wheel_load: 100e3,
            sleeper_area: None,
            cases: vec![ZimmermannCase {
                label: "soft pad".into(),
                pad_stiffness: 40e6,
                ballast_stiffness: 125e6,
                span: Span::default(),
                field_spans: Default::default(),
            }],
        }),
    );
    let t = only_table(&s);
    let c = col(t, "soft pad");
    assert!(t
        .rows
        .iter()
        .all(|r| r[c + 1] == Cell::Empty && r[c + 2] == Cell::Empty));
    assert!(!t.rows.iter().any(|r| r[1] == Cell::text("p")));
}
