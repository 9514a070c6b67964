//! The root crate's end-to-end loop test (tests/exec/loop_voids.rs) reads a Benkelman file
//! made by this crate's truth generator: three hanging sleepers measured at two wheel loads.
//! This test regenerates it and checks the committed file is byte-identical, so the fixture
//! always comes from the documented truth. `DVTI_WRITE_FIXTURES=1` rewrites it.

use crate::common;

use common::{csv_text, Truth, TruthEffect};
use std::path::Path;

/// Voids at core seats 14, 38 and 60 (seat numbers 29, 77, 121) of 0.3, 0.5 and 0.2 mm,
/// measured at 50 and 100 kN (the loop_cases `voided_sleepers_at_two_loads` truth).
fn voids_truth() -> Truth {
    let voids = [(14usize, 0.3e-3), (38, 0.5e-3), (60, 0.2e-3)];
    Truth::section(vec![50e3, 100e3], TruthEffect::Voids(voids.to_vec()), 11)
}

#[test]
fn the_voids_fixture_is_the_truth_generators_output() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/loop/voids_two_loads.csv");
    let text = csv_text(&voids_truth());
    if std::env::var_os("DVTI_WRITE_FIXTURES").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap();
    assert!(
        committed == text,
        "the fixture differs from the truth generator's output"
    );
}
