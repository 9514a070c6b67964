//! Table 17 through the stiffness stage for all four files (`benkelman_statistics` only).
//!
//! Tolerances: section 3 reproduces every printed field within the print's rounding
//! (0.005 mm, CV 0.05 %). Section 4 is split at the sub-ballast mat (the FEM crate's zones,
//! transition seats left out); the printed rows there use seat selections the dissertation
//! does not state (see crates/dvti-fem/tests/table17.rs), so they are shown beside ours, and
//! only the field-side mat row is asserted (n, max, min, mean within 0.005 mm).

use crate::static_support as sup;
use crate::static_support::run;
use dvti::exec::StageCtx;
use dvti::ir::Report;
use dvti::report::{Cell, Table};

fn table17(file: &str, q: f64) -> Table {
    let track = sup::calibrated(file, q, sup::least_squares());
    let out = run(
        &track,
        None,
        &[Report::BenkelmanStatistics],
        &mut StageCtx::default(),
    )
    .unwrap();
    assert_eq!(out.sections.len(), 1, "only the statistics were asked for");
    out.sections[0].tables[0].clone()
}

fn num(c: &Cell) -> f64 {
    match c {
        Cell::Number { value, .. } => *value,
        other => panic!("not a number: {other:?}"),
    }
}

/// The computed row of a population: (n, max, min, mean, sd, CV).
fn computed(t: &Table, population: &str) -> [f64; 6] {
    let r = t
        .rows
        .iter()
        .find(|r| r[0] == Cell::text(population) && r[3] == Cell::text("computed"))
        .unwrap_or_else(|| panic!("no row {population}"));
    [4, 5, 6, 7, 8, 9].map(|i| num(&r[i]))
}

#[test]
fn section3_both_rails() {
    for (file, q, printed) in [
        (
            "section3_field_side.csv",
            100e3,
            [75.0, 1.25, 0.86, 1.05, 0.08, 7.8],
        ),
        (
            "section3_inside.csv",
            85e3,
            [75.0, 1.05, 0.77, 0.90, 0.07, 7.9],
        ),
    ] {
        let t = table17(file, q);
        let c = computed(&t, "all seats");
        assert_eq!(c[0], printed[0]);
        for i in 1..5 {
            assert!(
                (c[i] - printed[i]).abs() <= 0.005 + 1e-9,
                "{file} field {i}: {c:?}"
            );
        }
        assert!((c[5] - printed[5]).abs() <= 0.05 + 1e-9, "{file} CV {c:?}");
        // No mat step in section 3: no split.
        assert!(!t
            .rows
            .iter()
            .any(|r| r[0] == Cell::text("with sub-ballast mat")));
        insta::assert_snapshot!(file.trim_end_matches(".csv"), sup::csv(&t));
    }
}

#[test]
fn section4_split_at_the_mat() {
    for (file, q) in [
        ("section4_field_side.csv", 100e3),
        ("section4_inside.csv", 85e3),
    ] {
        let t = table17(file, q);
        let mat = computed(&t, "with sub-ballast mat");
        let no_mat = computed(&t, "without sub-ballast mat");
        // The step: about 2.0–2.2 mm with mat against about 1.0–1.1 mm without.
        assert!(
            mat[3] > 1.8 && no_mat[3] < 1.15,
            "{file}: {mat:?} {no_mat:?}"
        );
        assert!(t
            .rows
            .iter()
            .any(|r| r[3] == Cell::text("dissertation (printed)")));
        insta::assert_snapshot!(file.trim_end_matches(".csv"), sup::csv(&t));
    }
    // Field side with mat, seats 1–13: Table 17 prints n 7, max 2.33, min 2.10, mean 2.21.
    let t = table17("section4_field_side.csv", 100e3);
    let m = computed(&t, "with sub-ballast mat");
    assert_eq!(m[0], 7.0);
    for (i, p) in [(1, 2.33), (2, 2.10), (3, 2.21)] {
        assert!((m[i] - p).abs() <= 0.005 + 1e-9, "field {i}: {m:?}");
    }
}
