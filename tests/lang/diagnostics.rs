//! Every error fixture in `tests/fixtures/errors/`, rendered as an engineer sees it
//! (miette's graphical handler, no colours) and snapshotted with insta.
//!
//! Review snapshots with `cargo insta review` (or delete `tests/snapshots/lang_diagnostics__*`
//! and rerun with `INSTA_UPDATE=always`).

use dvti::diag::render_plain;
use dvti::resolve::check_files;

/// Checks one fixture, asserts it fails with the expected codes, returns the rendering.
fn render(name: &str, codes: &[&str]) -> String {
    let path = format!("tests/fixtures/errors/{name}.dvti");
    let checked = check_files(&[path.as_str()]);
    assert!(checked.has_errors(), "{name}: expected errors, got none");
    let got: Vec<&str> = checked
        .diagnostics
        .iter()
        .map(|d| d.code.as_str())
        .collect();
    for c in codes {
        assert!(got.contains(c), "{name}: expected {c}, got {got:?}");
    }
    render_plain(&checked.diagnostics)
}

macro_rules! fixture {
    ($name:ident, $($code:literal),+) => {
        #[test]
        fn $name() {
            let out = render(stringify!($name), &[$($code),+]);
            insta::assert_snapshot!(stringify!($name), out);
        }
    };
}

fixture!(syntax_error, "dvti::syntax");
fixture!(unclosed_block, "dvti::syntax");
fixture!(unknown_name, "dvti::unknown_name");
fixture!(unknown_import, "dvti::unknown_name");
fixture!(unit_mismatch, "dvti::unit_mismatch");
fixture!(unknown_unit, "dvti::unknown_unit");
fixture!(wrong_type, "dvti::wrong_type");
fixture!(missing_field, "dvti::missing_field");
fixture!(duplicate_definition, "dvti::duplicate");
fixture!(import_cycle_a, "dvti::import_cycle");
fixture!(missing_data_file, "dvti::data_file_missing");
fixture!(out_of_range, "dvti::out_of_range");
fixture!(mass_as_force, "dvti::wrong_unit");
fixture!(psd_without_seed, "dvti::missing_argument");
fixture!(unconnected_body, "dvti::unconnected_body");
fixture!(unknown_field, "dvti::unknown_field");
fixture!(
    loop_effect_settings,
    "dvti::wrong_unit",
    "dvti::unknown_field",
    "dvti::out_of_range",
    "dvti::missing_field"
);
fixture!(
    loop_unknown_physics,
    "dvti::unknown_name",
    "dvti::wrong_type"
);

/// The partner of the cycle fixture reports the same cycle from its side.
#[test]
fn import_cycle_from_the_other_file() {
    let checked = check_files(&["tests/fixtures/errors/import_cycle_b.dvti"]);
    let cycles: Vec<_> = checked
        .diagnostics
        .iter()
        .filter(|d| d.code == "dvti::import_cycle")
        .collect();
    assert_eq!(cycles.len(), 1);
    assert!(cycles[0].message.contains("import_cycle_b.dvti → tests/fixtures/errors/import_cycle_a.dvti → tests/fixtures/errors/import_cycle_b.dvti"));
}

/// Every fixture file has a test above (so a new fixture cannot go unsnapshotted).
#[test]
fn every_fixture_is_tested() {
    let tested = [
        "syntax_error",
        "unclosed_block",
        "unknown_name",
        "unknown_import",
        "unit_mismatch",
        "unknown_unit",
        "wrong_type",
        "missing_field",
        "duplicate_definition",
        "import_cycle_a",
        "import_cycle_b",
        "missing_data_file",
        "out_of_range",
        "mass_as_force",
        "psd_without_seed",
        "unconnected_body",
        "unknown_field",
        "loop_effect_settings",
        "loop_unknown_physics",
        // Checks clean; fails when its data file is read (tests/exec/error_fixtures.rs).
        "malformed_csv_row",
    ];
    for entry in std::fs::read_dir("tests/fixtures/errors").unwrap() {
        let p = entry.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("dvti") {
            continue;
        }
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        assert!(
            tested.contains(&stem.as_str()),
            "fixture {stem} has no test"
        );
    }
}
