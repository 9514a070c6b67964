//! `DVTI_STDLIB` points the resolver at another stdlib folder. (Its own test binary: the
//! environment is process-wide.)

use dvti::resolve::{check_source, STDLIB_ENV};

#[test]
fn dvti_stdlib_overrides_the_stdlib_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("pads.dvti"),
        "pad house_pad {\n  stiffness = 120 MN/m\n}\n",
    )
    .unwrap();
    std::env::set_var(STDLIB_ENV, dir.path());
    let c = check_source(
        "t.dvti",
        "use stdlib.pads.house_pad\nlet k = house_pad.stiffness\n",
        None,
    );
    std::env::remove_var(STDLIB_ENV);
    assert!(
        !c.has_errors(),
        "{}",
        dvti::diag::render_plain(&c.diagnostics)
    );
    let c = check_source("t.dvti", "use stdlib.pads.house_pad\n", None);
    assert!(
        c.has_errors(),
        "without the variable the built-in stdlib is used"
    );
}
