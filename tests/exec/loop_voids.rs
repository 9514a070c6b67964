//! The loop through the language on a file whose effect nobody declared: three hanging
//! sleepers (seats 29, 77 and 121; gaps 0.3, 0.5 and 0.2 mm) measured at two wheel loads
//! (tests/fixtures/loop/voids_two_loads.csv, from dvti-loop's truth generator). The loop must
//! name the effect and its seats (±1 seat), the same as dvti-loop's own test finds.

use dvti::report::bundle::build_bundle;
use dvti::resolve::check_files;

#[test]
fn the_loop_finds_the_voided_sleepers_from_the_language() {
    let file = "tests/fixtures/loop/voids.dvti";
    let checked = check_files(&[file]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(file).unwrap();
    let b = build_bundle(&checked.modules[0], &text).unwrap_or_else(|e| panic!("{e}"));
    let (_, data) = b
        .data
        .iter()
        .find(|(n, _)| n == "undeclared_effect_loop")
        .expect("loop data set");
    let r = &data["report"];
    let levels = r["load_levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2, "both load levels are used");
    let chosen = r["chosen"].as_array().unwrap();
    assert!(!chosen.is_empty(), "no effect chosen");
    let mut seats = Vec::new();
    for c in chosen {
        assert_eq!(c["candidate"], "voided_sleeper", "{c}");
        for s in c["locations"].as_array().unwrap() {
            seats.push(s.as_i64().unwrap());
        }
    }
    // Seat numbers step by 2 along one rail: ±1 seat is ±2 in the numbering.
    for truth in [29i64, 77, 121] {
        assert!(
            seats.iter().any(|s| (s - truth).abs() <= 2),
            "void at seat {truth} not found in {seats:?}"
        );
    }
    let (before, after) = (
        r["before"]["rms"].as_f64().unwrap(),
        r["after"]["rms"].as_f64().unwrap(),
    );
    assert!(after < before, "RMS {before} -> {after}");
    // The report names the voided seats in its chosen-effects table.
    let md = dvti::report::render::markdown(&b);
    assert!(md.contains("voided_sleeper"));
}
