//! Printed reference values follow the scenario, not the data file's name: a measurement is
//! compared with the dissertation's values only when its `benkelman(…)` declares
//! `reference = thesis.<set>`, whatever the file is called; a wrong or misspelt reference is
//! refused with a diagnostic.

use dvti::exec::stiffness::run;
use dvti::exec::StageCtx;
use dvti::ir::{Report, Track};
use dvti::report::sections::stiffness::of_run;
use dvti::report::{Cell, Table};
use dvti::resolve::check_source;
use std::path::Path;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data");

/// A track measured by `file` (in `dir`) with extra `benkelman` arguments `extra`.
fn source(file: &str, extra: &str) -> String {
    format!(
        "use stdlib.thesis\nuse stdlib.rails.r60e2\nuse stdlib.pads.zw700\nuse stdlib.sleepers.b70\n\
         track t {{\n  rail = r60e2\n  spacing = 600 mm\n  boundary_seats = 10\n  pad = zw700\n  \
         sleeper = b70\n  ballast {{ modulus = 50 N/mm^2  thickness = 300 mm  area = b70.area }}\n  \
         stiffness = benkelman(\"{file}\", wheel_load = 85 kN{extra})\n  \
         calibration = least_squares(regularisation = 0.001 mm^2)\n}}\n"
    )
}

fn track(dir: &Path, file: &str, extra: &str) -> Track {
    let checked = check_source("reference.dvti", &source(file, extra), Some(dir));
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    checked.modules[0].tracks[0].clone()
}

/// The Table 17 section of a track: its paragraphs and table.
fn table17(track: &Track) -> (Vec<String>, Table) {
    let reports = [Report::BenkelmanStatistics];
    let r = run(track, None, &mut StageCtx::default()).expect("the statistics run");
    let out = of_run(track, &r, &reports).expect("the statistics section");
    let s = &out.sections[0];
    (s.paragraphs.clone(), s.tables[0].clone())
}

fn printed_rows(t: &Table) -> usize {
    t.rows
        .iter()
        .filter(|r| r.get(3) == Some(&Cell::text("dissertation (printed)")))
        .count()
}

/// The dissertation's data file under another name.
fn renamed_copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary folder");
    std::fs::copy(
        Path::new(DATA).join("section4_inside.csv"),
        dir.path().join("inside_rail_2012.csv"),
    )
    .expect("copy the data file");
    dir
}

#[test]
fn a_renamed_file_is_compared_with_the_set_it_declares() {
    let dir = renamed_copy();
    let t = track(
        dir.path(),
        "inside_rail_2012.csv",
        ", reference = thesis.section4_inside",
    );
    let (_, table) = table17(&t);
    // Section 4 splits at the sub-ballast mat: one printed row per population of the set.
    assert_eq!(printed_rows(&table), 2, "{table:?}");
    let printed: Vec<&Vec<Cell>> = table
        .rows
        .iter()
        .filter(|r| r[3] == Cell::text("dissertation (printed)"))
        .collect();
    assert!(
        printed
            .iter()
            .any(|r| matches!(r[4], Cell::Number { value, .. } if value == 23.0)),
        "Table 17 prints n = 23 seats without the mat: {printed:?}"
    );
}

#[test]
fn the_dissertations_file_without_a_reference_is_not_compared() {
    let t = track(Path::new(DATA), "section4_inside.csv", "");
    let (paragraphs, table) = table17(&t);
    assert_eq!(printed_rows(&table), 0, "{table:?}");
    assert!(
        paragraphs
            .iter()
            .any(|p| p.contains("declares no printed values")),
        "{paragraphs:?}"
    );
}

#[test]
fn a_reference_at_another_wheel_load_shows_no_printed_values() {
    // section4_field_side was printed at 100 kN; these data are declared at 85 kN.
    let t = track(
        Path::new(DATA),
        "section4_inside.csv",
        ", reference = thesis.section4_field_side",
    );
    assert_eq!(printed_rows(&table17(&t).1), 0);
}

fn errors(extra: &str) -> String {
    let checked = check_source(
        "reference.dvti",
        &source("section4_inside.csv", extra),
        Some(Path::new(DATA)),
    );
    assert!(checked.has_errors(), "`{extra}` must be refused");
    dvti::diag::render_plain(&checked.diagnostics)
}

#[test]
fn a_wrong_reference_is_refused_with_help() {
    let out = errors(", reference = 3");
    assert!(out.contains("must be printed values"), "{out}");
    assert!(out.contains("thesis.section4_inside"), "{out}");
    let out = errors(", reference = printed(\"section4_insde\")");
    assert!(out.contains("did you mean `section4_inside`"), "{out}");
    let out = errors(", reference = thesis.section4_insde");
    assert!(out.contains("section4_inside"), "{out}");
}

#[test]
fn printed_values_of_another_kind_are_refused() {
    // A Table 35 case is no measurement's reference.
    let out = errors(", reference = thesis.table35_2012");
    assert!(
        out.contains("must be a measured data set's printed values"),
        "{out}"
    );
    // A measured data set is no scenario's reference, a case no study's.
    let scenario = "use stdlib.thesis\nuse stdlib.vehicles.locomotive_bobo\n\
        scenario s {\n  model = rigid\n  vehicle = locomotive_bobo\n  speed = 100 km/h\n  \
        run_length = 50 m\n  reference = thesis.section4_inside\n}\n";
    let checked = check_source("kind.dvti", scenario, None);
    let out = dvti::diag::render_plain(&checked.diagnostics);
    assert!(out.contains("must be a printed simulation case"), "{out}");
    let fixed = scenario.replace("thesis.section4_inside", "thesis.table35_2014");
    let checked = check_source("kind.dvti", &fixed, None);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let case = checked.modules[0].scenarios[0].reference.expect("declared");
    assert_eq!(
        (case.case.row, case.case.column),
        ("geometry + stiffness", "2014")
    );
}
