//! `dvti check` and `dvti fmt` as a user runs them: exit codes, output, files rewritten.

use std::process::Command;

fn dvti(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dvti"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("run dvti");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_passes_on_the_shipped_files_and_fails_on_a_fixture() {
    let (code, stdout, _) = dvti(&[
        "check",
        "scenarios/table1_zimmermann.dvti",
        "stdlib/rails.dvti",
    ]);
    assert_eq!(code, 0, "{stdout}");
    assert!(stdout.contains("dvti check: 2 files ok"), "{stdout}");
    let (code, _, stderr) = dvti(&["check", "tests/fixtures/errors/out_of_range.dvti"]);
    assert_eq!(code, 1);
    // Both problems are printed, not only the first.
    assert!(
        stderr.contains("`spacing` must be greater than zero"),
        "{stderr}"
    );
    assert!(
        stderr.contains("`stiffness` must be greater than zero"),
        "{stderr}"
    );
    assert!(stderr.contains("2 errors"), "{stderr}");
}

#[test]
fn fmt_check_reports_and_fmt_rewrites() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("loose.dvti");
    std::fs::write(&f, "let a=1 m+2 m\nuse stdlib.rails.r60e2\n").unwrap();
    let path = f.to_str().unwrap();
    let (code, stdout, _) = dvti(&["fmt", "--check", path]);
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("not formatted"), "{stdout}");
    assert_eq!(
        std::fs::read_to_string(&f).unwrap(),
        "let a=1 m+2 m\nuse stdlib.rails.r60e2\n"
    );
    let (code, _, _) = dvti(&["fmt", path]);
    assert_eq!(code, 0);
    assert_eq!(
        std::fs::read_to_string(&f).unwrap(),
        "use stdlib.rails.r60e2\n\nlet a = 1 m + 2 m\n"
    );
    let (code, _, _) = dvti(&["fmt", "--check", path]);
    assert_eq!(code, 0);
    // A file that does not parse is reported and left alone.
    let bad = dir.path().join("bad.dvti");
    std::fs::write(&bad, "track t {\n").unwrap();
    let (code, _, stderr) = dvti(&["fmt", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stderr.contains("a block is not closed"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&bad).unwrap(), "track t {\n");
}
