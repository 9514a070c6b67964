//! `dvti diff` as a user runs it: two files, two declarations, `REV:FILE`, git's diff driver in
//! a temporary repository, and two bundles.

use std::path::Path;
use std::process::Command;

fn dvti_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dvti"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .output()
        .expect("run dvti");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn dvti(args: &[&str]) -> (i32, String, String) {
    dvti_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

const TABLE1: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/table1_zimmermann.dvti"
);

#[test]
fn model4_2012_against_2014_is_only_the_geometry_its_sd_and_the_reference() {
    let (code, out, err) = dvti(&[
        "diff",
        "scenarios/model4_section4.dvti#model4_2012",
        "scenarios/model4_section4.dvti#model4_2014",
    ]);
    assert_eq!(code, 0, "{err}");
    insta::assert_snapshot!(out);
    let (code, md, err) = dvti(&[
        "diff",
        "--format",
        "markdown",
        "--exit-code",
        "scenarios/model4_section4.dvti#model4_2012",
        "scenarios/model4_section4.dvti#model4_2014",
    ]);
    assert_eq!(code, 1, "--exit-code with a difference: {err}");
    insta::assert_snapshot!(md);
}

#[test]
fn a_file_against_itself_and_the_geometry_only_variant() {
    let (code, out, _) = dvti(&[
        "diff",
        "--exit-code",
        "scenarios/model4_section4.dvti",
        "scenarios/model4_section4.dvti",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("no change: the files are identical"), "{out}");
    let (_, out, _) = dvti(&[
        "diff",
        "scenarios/model4_section4.dvti#model4_2012",
        "scenarios/model4_section4.dvti#model4_2012_geometry_only",
    ]);
    insta::assert_snapshot!(out);
}

/// A reformat with new comments, a rename and a changed value, each in a copy of Table 1.
#[test]
fn reformat_rename_and_change() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(TABLE1).unwrap();
    std::fs::write(dir.path().join("a.dvti"), &text).unwrap();
    // Reformatted: the formatter's own output of a version with odd spacing and comments.
    let loose = text
        .replace(
            "spacing = 600 mm",
            "spacing   =    0.6 m   // same, in metres",
        )
        .replace("wheel_load = 100 kN", "wheel_load=100000 N");
    std::fs::write(dir.path().join("b.dvti"), loose).unwrap();
    let (code, out, err) = dvti_in(dir.path(), &["diff", "--exit-code", "a.dvti", "b.dvti"]);
    assert_eq!(code, 0, "{out}{err}");
    assert_eq!(
        out,
        "dvti diff a.dvti → b.dvti\nno change in meaning: only formatting or comments differ \
         (1 declaration resolves identically)\n"
    );
    // Renamed, same content: matched by content.
    std::fs::write(
        dir.path().join("c.dvti"),
        text.replace("scenario table1_zimmermann", "scenario zimmermann_table1"),
    )
    .unwrap();
    let (code, out, _) = dvti_in(dir.path(), &["diff", "--exit-code", "a.dvti", "c.dvti"]);
    assert_eq!(code, 1);
    assert!(
        out.contains(
            "= scenario zimmermann_table1: renamed from `table1_zimmermann`, same resolved content"
        ),
        "{out}"
    );
    // A value changed: shown in the field's unit with where it was written.
    std::fs::write(
        dir.path().join("d.dvti"),
        text.replace("spacing = 600 mm", "spacing = 650 mm"),
    )
    .unwrap();
    let (_, out, _) = dvti_in(dir.path(), &["diff", "a.dvti", "d.dvti"]);
    let line = text
        .lines()
        .position(|l| l.contains("spacing = 600 mm"))
        .unwrap()
        + 1;
    assert!(out.contains("600 mm → 650 mm"), "{out}");
    assert!(
        out.contains(&format!("(from a.dvti:{line} → d.dvti:{line})")),
        "{out}"
    );
}

fn git(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("git")
        .args(args)
        .current_dir(dir)
        .env("GIT_CONFIG_NOSYSTEM", "1")
        .env("HOME", dir)
        .env("PATH", path_with_dvti())
        .output()
        .expect("run git");
    assert!(
        out.status.success(),
        "git {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// PATH with the built dvti first, as an installed dvti would be.
fn path_with_dvti() -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_dvti")).parent().unwrap();
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

/// The set-up docs/AUTHORING.md documents: a diff driver in `.git/config`, `*.dvti
/// diff=dvti` in `.gitattributes`; `git diff` then shows what the edit means.
#[test]
fn git_diff_driver_and_rev_file_in_a_temporary_repository() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    git(d, &["init", "-q"]);
    git(d, &["config", "user.email", "t@example.com"]);
    git(d, &["config", "user.name", "t"]);
    git(d, &["config", "diff.dvti.command", "dvti diff --git"]);
    std::fs::write(d.join(".gitattributes"), "*.dvti diff=dvti\n").unwrap();
    let text = std::fs::read_to_string(TABLE1).unwrap();
    std::fs::write(d.join("t1.dvti"), &text).unwrap();
    git(d, &["add", "."]);
    git(d, &["commit", "-q", "-m", "table 1"]);
    // A comment only: git diff says the meaning did not change.
    std::fs::write(d.join("t1.dvti"), format!("// a note\n{text}")).unwrap();
    let out = git(d, &["diff"]);
    assert!(out.contains("no change in meaning"), "{out}");
    // A value: the resolved difference, in the field's unit.
    std::fs::write(
        d.join("t1.dvti"),
        text.replace("wheel_load = 100 kN", "wheel_load = 110 kN"),
    )
    .unwrap();
    let out = git(d, &["diff"]);
    assert!(
        out.contains("dvti diff t1.dvti (before) → t1.dvti (after)"),
        "{out}"
    );
    assert!(out.contains("100 kN → 110 kN"), "{out}");
    // `dvti diff REV:FILE FILE` and its exit code, for a CI gate.
    let (code, out, err) = dvti_in(d, &["diff", "--exit-code", "HEAD:t1.dvti", "t1.dvti"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains("dvti diff HEAD:t1.dvti → t1.dvti"), "{out}");
    assert!(out.contains("100 kN → 110 kN"), "{out}");
    let (code, _, err) = dvti_in(d, &["diff", "--exit-code", "HEAD:t1.dvti", "HEAD:t1.dvti"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = dvti_in(d, &["diff", "HEAD:nope.dvti", "t1.dvti"]);
    assert_eq!(code, 2);
    assert!(err.contains("git show HEAD:nope.dvti failed"), "{err}");
}

/// Two bundles of Table 1, one with a stiffer soft pad: its rows moved, worst first, and the
/// tolerance gate decides the exit code.
#[test]
fn bundles_differ_by_inputs_stages_and_moved_cells() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = std::fs::read_to_string(TABLE1).unwrap();
    std::fs::write(d.join("a.dvti"), &text).unwrap();
    std::fs::write(
        d.join("b.dvti"),
        text.replace("wheel_load = 100 kN", "wheel_load = 101 kN"),
    )
    .unwrap();
    for f in ["a", "b"] {
        let (code, _, err) = dvti_in(d, &["run", &format!("{f}.dvti"), "--out", f]);
        assert_eq!(code, 0, "{err}");
    }
    let (code, out, err) = dvti_in(d, &["diff", "a", "a"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("no change"), "{out}");
    let (code, out, err) = dvti_in(d, &["diff", "--exit-code", "a", "b"]);
    assert_eq!(code, 1, "{err}");
    insta::assert_snapshot!(out);
    // The wheel load moves deflection and force by 1 %: within a 2 % relative tolerance.
    let (code, out, _) = dvti_in(d, &["diff", "--exit-code", "--rel-tol", "0.02", "a", "b"]);
    assert!(out.contains("0 moved beyond the tolerance"), "{out}");
    assert!(
        out.contains("stages with changed settings: closed_form.table1"),
        "{out}"
    );
    assert_eq!(code, 1, "the printed columns emptied: {out}");
    // The gate on chosen columns: the changed stage is reported, the results are within.
    let (code, out, _) = dvti_in(
        d,
        &[
            "diff",
            "--exit-code",
            "--columns",
            "soft pad,stiff pad",
            "--rel-tol",
            "0.02",
            "a",
            "b",
        ],
    );
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("table cells: 14 compared, 0 moved"), "{out}");
    // Per-unit absolute tolerances: 0.4 kN moves beyond 0.35 kN, 0.3 kN does not.
    let (_, out, _) = dvti_in(d, &["diff", "--tol", "kN=2", "--tol", "mm=0.1", "a", "b"]);
    assert!(out.contains("0 moved beyond the tolerance"), "{out}");
    let (_, out, _) = dvti_in(
        d,
        &["diff", "--tol", "kN=0.35", "--tol", "mm=0.1", "a", "b"],
    );
    assert!(out.contains("1 moved beyond the tolerance"), "{out}");
    assert!(out.contains("stiff pad: 48.0 → 48.4 kN"), "{out}");
    let (code, out, err) = dvti_in(
        d,
        &[
            "diff",
            "--format",
            "markdown",
            "--html",
            "side.html",
            "a",
            "b",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("| table | row | column |"), "{out}");
    let html = std::fs::read_to_string(d.join("side.html")).unwrap();
    assert!(html.contains("data:image/svg+xml,"), "{}", &html[..200]);
    assert!(html.contains("figures/table1_deflection.svg"));
    // An existing report is never replaced.
    let (code, _, err) = dvti_in(d, &["diff", "--html", "side.html", "a", "b"]);
    assert_eq!(code, 2);
    assert!(err.contains("exists"), "{err}");
}
