//! The dissertation's closed-form tables, produced by running the scenarios in `scenarios/`
//! end to end (check → plan → run) and snapshotted as the bundle's rounded CSV tables.
//!
//! The numeric agreement with THESIS.md (and its tolerances) is asserted in
//! `exec_static_closed_form.rs`; here the point is that the shipped scenario files produce
//! those tables, and that a change to a scenario or formula shows up as a reviewed diff.

use dvti::report::bundle::build_bundle;
use dvti::report::render::table_csv;
use dvti::resolve::check_files;

fn tables_of(file: &str) -> String {
    let path = format!("{}/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let checked = check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let bundle = build_bundle(&checked.modules[0], &text).unwrap();
    let mut out = String::new();
    for s in &bundle.sections {
        for t in &s.tables {
            out.push_str(&format!("## {}: {}\n", t.id, t.caption));
            out.push_str(&table_csv(t).unwrap());
            out.push('\n');
        }
    }
    out
}

/// Cell of a CSV table by row label (first column) and column name.
fn cell(csv: &str, table: &str, row: &str, col: &str) -> f64 {
    let block = csv
        .split("## ")
        .find(|b| b.starts_with(&format!("{table}:")))
        .unwrap_or_else(|| panic!("table {table} missing"));
    let mut lines = block.lines().skip(1);
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header
        .iter()
        .position(|h| h.trim_matches('"').starts_with(col))
        .unwrap_or_else(|| panic!("column {col} missing in {header:?}"));
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        if cells[0].trim_matches('"') == row {
            return cells[c].trim_matches('"').parse().unwrap();
        }
    }
    panic!("row {row} missing in {table}")
}

#[test]
fn table1_zimmermann() {
    let t = tables_of("table1_zimmermann.dvti");
    // THESIS.md Table 1: y0 1.17 / 0.48 mm (tolerance: the table's rounding, 0.005 mm).
    assert!((cell(&t, "table1", "maximum rail deflection", "soft pad") - 1.17).abs() < 0.005);
    assert!((cell(&t, "table1", "maximum rail deflection", "stiff pad") - 0.48).abs() < 0.005);
    insta::assert_snapshot!("table1_zimmermann", t);
}

#[test]
fn table2_db1993() {
    insta::assert_snapshot!("table2_db1993", tables_of("table2_db1993.dvti"));
}

#[test]
fn table6_min_length() {
    insta::assert_snapshot!("table6_min_length", tables_of("table6_min_length.dvti"));
}

#[test]
fn table41_dlf() {
    insta::assert_snapshot!("table41_dlf", tables_of("table41_dlf.dvti"));
}

#[test]
fn table42_wavelength() {
    insta::assert_snapshot!("table42_wavelength", tables_of("table42_wavelength.dvti"));
}

#[test]
fn limit_curve() {
    insta::assert_snapshot!("limit_curve", tables_of("limit_curve.dvti"));
}
