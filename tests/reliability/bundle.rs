//! `--out` replaces only what dvti provably wrote, and an interrupt or a kill never leaves a
//! half-written folder or a moment without the previous bundle.

use dvti::report::{
    write_bundle, write_bundle_with, Bundle, Manifest, ReportError, Section, Table,
};
use dvti::report::{Cell, WriteOptions};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Everything under a folder: files with their bytes, folders, links with their targets.
#[derive(Debug, PartialEq, Eq)]
enum Entry {
    File(Vec<u8>),
    Dir,
    Link(PathBuf),
}

fn tree(dir: &Path) -> BTreeMap<String, Entry> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Entry>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            let rel = e
                .path()
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let ty = e.file_type().unwrap();
            if ty.is_symlink() {
                out.insert(rel, Entry::Link(std::fs::read_link(e.path()).unwrap()));
            } else if ty.is_dir() {
                out.insert(rel, Entry::Dir);
                walk(root, &e.path(), out);
            } else {
                out.insert(rel, Entry::File(std::fs::read(e.path()).unwrap()));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The hidden siblings dvti makes next to a bundle (`.<name>.dvti-…`).
fn leftovers(parent: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(parent)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".dvti-"))
        .collect();
    v.sort();
    v
}

fn small_bundle(tag: &str) -> Bundle {
    let mut b = Bundle::new("t", Manifest::new("s", "scenario s {}\n"));
    let t = Table::new("numbers", "Numbers")
        .column("x", Some("mm"))
        .row(vec![Cell::num(1.25, 2)]);
    b.sections.push(Section::new(tag).paragraph("p").table(t));
    b
}

fn dvti() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dvti"));
    c.env("NO_COLOR", "1");
    c
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// A process id that is certainly not running any more.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

fn expect_refusal(out: &Path, what: &str) {
    let parent = out.parent().unwrap();
    let before = tree(parent);
    let e = write_bundle(&small_bundle("x"), out).unwrap_err();
    assert!(
        matches!(e, ReportError::NotABundle { .. }),
        "{what}: refused as not a bundle, got {e}"
    );
    assert_eq!(tree(parent), before, "{what}: left byte-identical");
}

/// The issue's case through the CLI: a git repository holding a `manifest.json`.
#[test]
fn a_git_repository_with_a_manifest_is_refused_and_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let proj = tmp.path().join("proj");
    std::fs::create_dir(&proj).unwrap();
    let has_git = Command::new("git")
        .args(["init", "-q"])
        .current_dir(&proj)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !has_git {
        std::fs::create_dir(proj.join(".git")).unwrap();
        std::fs::write(proj.join(".git/HEAD"), "ref: refs/heads/main\n").unwrap();
    }
    std::fs::write(proj.join("manifest.json"), "{}").unwrap();
    std::fs::write(proj.join("notes.txt"), "my notes\n").unwrap();
    std::fs::copy(scenario("table1_zimmermann.dvti"), proj.join("table1.dvti")).unwrap();
    let before = tree(tmp.path());
    let o = dvti()
        .arg("run")
        .arg(proj.join("table1.dvti"))
        .arg("--out")
        .arg(&proj)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "refused: {err}");
    assert!(err.contains("no `.dvti-bundle` marker"), "{err}");
    assert!(
        err.contains(".git/") && err.contains("notes.txt"),
        "says what is there: {err}"
    );
    assert!(
        err.contains("Choose another `--out`"),
        "says how to proceed: {err}"
    );
    assert_eq!(tree(tmp.path()), before, "nothing changed");
}

/// Every shape of "not provably dvti's" is refused and left as it was.
#[test]
fn foreign_or_changed_folders_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let foreign = p.join("extension");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(
        foreign.join("manifest.json"),
        r#"{"manifest_version": 3, "name": "ad blocker", "version": "1.0"}"#,
    )
    .unwrap();
    expect_refusal(&foreign, "foreign manifest");
    let empty_manifest = p.join("empty_manifest");
    std::fs::create_dir(&empty_manifest).unwrap();
    std::fs::write(empty_manifest.join("manifest.json"), "").unwrap();
    expect_refusal(&empty_manifest, "empty manifest");

    // A real bundle, then each way it can stop being only dvti's.
    let make = |name: &str| {
        let out = p.join(name);
        write_bundle(&small_bundle("old"), &out).unwrap();
        out
    };
    let extra = make("extra_file");
    std::fs::write(extra.join("my_notes.md"), "keep\n").unwrap();
    expect_refusal(&extra, "bundle with an extra user file");
    let extra_dir = make("extra_folder");
    std::fs::create_dir(extra_dir.join("tables/mine")).unwrap();
    expect_refusal(&extra_dir, "bundle with an extra folder");
    let edited = make("edited");
    std::fs::write(edited.join("report.md"), "my edits\n").unwrap();
    expect_refusal(&edited, "bundle with an edited file");
    let linked = make("linked");
    std::os::unix::fs::symlink("/etc/passwd", linked.join("tables/passwd")).unwrap();
    expect_refusal(&linked, "bundle with a symbolic link");
    let no_manifest = make("no_manifest");
    std::fs::remove_file(no_manifest.join("manifest.json")).unwrap();
    expect_refusal(&no_manifest, "marker without a manifest");
    let link = p.join("link_to_bundle");
    std::os::unix::fs::symlink(make("target"), &link).unwrap();
    expect_refusal(&link, "a symbolic link at the output path");
    let file = p.join("plain_file");
    std::fs::write(&file, "x").unwrap();
    expect_refusal(&file, "a regular file at the output path");
}

/// What may be replaced: an empty folder, an unchanged bundle, a bundle the user removed
/// files from (nothing of theirs is lost).
#[test]
fn unchanged_bundles_and_empty_folders_are_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    std::fs::create_dir(&out).unwrap();
    write_bundle(&small_bundle("first"), &out).unwrap();
    write_bundle(&small_bundle("second"), &out).unwrap();
    assert!(std::fs::read_to_string(out.join("report.md"))
        .unwrap()
        .contains("second"));
    std::fs::remove_file(out.join("tables/numbers.csv")).unwrap();
    write_bundle(&small_bundle("third"), &out).unwrap();
    assert!(out.join("tables/numbers.csv").is_file());
    assert_eq!(leftovers(tmp.path()), Vec::<String>::new());
}

/// `--out .`, `--out ..` and `--out /` name places, not bundle folders.
#[test]
fn output_paths_that_name_a_place_are_explained() {
    for out in [".", "..", "/", "a/.."] {
        let e = write_bundle(&small_bundle("x"), Path::new(out)).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ReportError::BadOutput { .. }), "{out}: {msg}");
        assert!(
            msg.contains("names a folder by where it is"),
            "{out}: {msg}"
        );
        assert!(!msg.contains("UTF-8"), "{out}: {msg}");
    }
}

/// Left-overs of dead processes are cleaned up on the next write; what is not provably
/// dvti's is left; an old bundle moved aside and never replaced is put back first.
#[test]
fn stale_folders_of_dead_processes_are_cleaned_up() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let pid = dead_pid();
    let partial = p.join(format!(".b.dvti-tmp-{pid}-0"));
    std::fs::create_dir_all(partial.join("tables")).unwrap();
    std::fs::write(
        partial.join(".dvti-bundle"),
        dvti::report::out_dir::MARKER_TEXT,
    )
    .unwrap();
    std::fs::write(partial.join("tables/half.csv"), "x [mm]\n1.").unwrap();
    let emptied = p.join(format!(".b.dvti-tmp-{pid}-1"));
    std::fs::create_dir(&emptied).unwrap();
    let not_ours = p.join(format!(".b.dvti-tmp-{pid}-2"));
    std::fs::create_dir(&not_ours).unwrap();
    std::fs::write(not_ours.join("thesis.tex"), "keep").unwrap();
    // A bundle moved aside by the two-rename fallback, its process killed before the second.
    let moved = p.join(format!(".b.dvti-old-{pid}-0"));
    write_bundle(&small_bundle("previous"), &moved).unwrap();
    let mine = p.join(".b.dvti-tmp-notapid-0");
    std::fs::create_dir(&mine).unwrap();

    let live = p.join(format!(".b.dvti-tmp-{}-9", std::process::id()));
    std::fs::create_dir(&live).unwrap();
    let stop = || false;
    let w = write_bundle_with(
        &small_bundle("new"),
        &p.join("b"),
        &WriteOptions {
            stop_requested: &stop,
        },
    )
    .unwrap();
    assert!(
        w.notes
            .iter()
            .any(|n| n.contains("restored the previous bundle")),
        "{:?}",
        w.notes
    );
    assert!(w
        .notes
        .iter()
        .any(|n| n.contains("holds files dvti did not write")));
    assert!(std::fs::read_to_string(p.join("b/report.md"))
        .unwrap()
        .contains("new"));
    let mut expect = vec![
        not_ours.file_name().unwrap().to_string_lossy().into_owned(),
        ".b.dvti-tmp-notapid-0".to_string(),
        live.file_name().unwrap().to_string_lossy().into_owned(),
    ];
    expect.sort();
    assert_eq!(
        leftovers(p),
        expect,
        "only the live process's and foreign folders stay"
    );
    assert_eq!(std::fs::read(not_ours.join("thesis.tex")).unwrap(), b"keep");
}

/// A stop request at any file leaves the old bundle and no temporary folder.
#[test]
fn a_stop_request_between_files_keeps_the_old_bundle() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    write_bundle(&small_bundle("old"), &out).unwrap();
    let before = tree(&out);
    let mut after = 0;
    loop {
        let n = std::cell::Cell::new(0);
        let stop = || {
            n.set(n.get() + 1);
            n.get() > after
        };
        let opts = WriteOptions {
            stop_requested: &stop,
        };
        match write_bundle_with(&small_bundle("new"), &out, &opts) {
            Err(ReportError::Interrupted) => {}
            Ok(_) => break,
            Err(e) => panic!("{after}: {e}"),
        }
        assert_eq!(tree(&out), before, "stopped after {after} polls");
        assert!(leftovers(tmp.path()).is_empty());
        after += 1;
    }
    assert!(
        after >= 6,
        "a stop is polled before every file and before the swap"
    );
}

/// A small deterministic generator for the chaos test's delays.
struct XorShift(u64);

impl XorShift {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n.max(1)
    }
}

/// Starts a run into `out` and returns it once its temporary folder exists (or it ended).
fn start_and_wait_for_write(out: &Path) -> (std::process::Child, Instant) {
    let child = dvti()
        .arg("run")
        .arg(scenario("section4_calibration.dvti"))
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let parent = out.parent().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut child = child;
    loop {
        if leftovers(parent).iter().any(|n| n.contains("dvti-tmp"))
            || child.try_wait().unwrap().is_some()
            || Instant::now() > deadline
        {
            return (child, Instant::now());
        }
        std::thread::sleep(Duration::from_micros(50));
    }
}

fn without_timing(mut t: BTreeMap<String, Entry>) -> BTreeMap<String, Entry> {
    t.remove("timing.json");
    t
}

/// The chaos test: SIGINT or SIGTERM at 50 random points of the write phase of a real run.
/// After each, the previous bundle is intact at its path and no temporary folder remains.
/// Then SIGKILL at 10 random points: the bundle at the path is still complete (the swap is
/// atomic), and the next run removes what the killed one left.
#[test]
fn interrupts_during_the_write_phase_never_lose_the_bundle() {
    use rustix::process::{kill_process, Pid, Signal};
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cal");
    let ok = dvti()
        .arg("run")
        .arg(scenario("section4_calibration.dvti"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let reference = without_timing(tree(&out));
    // How long the write phase lasts: from the temporary folder's appearance to the exit.
    let (mut c, t0) = start_and_wait_for_write(&out);
    c.wait().unwrap();
    let write_us = (t0.elapsed().as_micros() as u64).max(1000);

    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let mut stopped_before_swap = 0;
    for i in 0..50 {
        let (mut c, _) = start_and_wait_for_write(&out);
        std::thread::sleep(Duration::from_micros(rng.below(write_us)));
        let sig = if i % 2 == 0 {
            Signal::INT
        } else {
            Signal::TERM
        };
        let pid = Pid::from_raw(c.id() as i32).unwrap();
        let _ = kill_process(pid, sig);
        let status = c.wait().unwrap();
        match status.code() {
            Some(0) => {}
            Some(130) | Some(143) => stopped_before_swap += 1,
            other => panic!("run {i}: unexpected exit {other:?}"),
        }
        assert_eq!(
            without_timing(tree(&out)),
            reference,
            "run {i}: bundle intact"
        );
        assert!(
            leftovers(tmp.path()).is_empty(),
            "run {i}: {:?}",
            leftovers(tmp.path())
        );
    }
    // Not a vacuous test: a good share of the signals must land before the swap.
    eprintln!(
        "{stopped_before_swap} of 50 signals landed before the swap (write phase {write_us} µs)"
    );
    assert!(
        stopped_before_swap >= 10,
        "only {stopped_before_swap} of 50 landed in the write"
    );

    for i in 0..10 {
        let (mut c, _) = start_and_wait_for_write(&out);
        std::thread::sleep(Duration::from_micros(rng.below(write_us)));
        let _ = kill_process(Pid::from_raw(c.id() as i32).unwrap(), Signal::KILL);
        c.wait().unwrap();
        assert_eq!(
            without_timing(tree(&out)),
            reference,
            "kill {i}: bundle intact"
        );
    }
    let again = dvti()
        .arg("run")
        .arg(scenario("section4_calibration.dvti"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(again.status.success());
    assert!(
        leftovers(tmp.path()).is_empty(),
        "{:?}",
        leftovers(tmp.path())
    );
    assert_eq!(without_timing(tree(&out)), reference);
}

/// `dvti fmt` rewrites only the file it formats: a neighbour named like its old temporary
/// file is not overwritten, a link stays a link, the permissions stay.
#[test]
fn fmt_rewrites_only_the_formatted_file() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let real = tmp.path().join("real.dvti");
    std::fs::write(&real, "let   x = 1 m\n").unwrap();
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).unwrap();
    let link = tmp.path().join("link.dvti");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    for neighbour in ["link.dvti.fmt-tmp", "real.dvti.fmt-tmp"] {
        std::fs::write(tmp.path().join(neighbour), "mine\n").unwrap();
    }
    let o = dvti().arg("fmt").arg(&link).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&real).unwrap(), "let x = 1 m\n");
    assert!(link.symlink_metadata().unwrap().file_type().is_symlink());
    let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
    for neighbour in ["link.dvti.fmt-tmp", "real.dvti.fmt-tmp"] {
        assert_eq!(
            std::fs::read_to_string(tmp.path().join(neighbour)).unwrap(),
            "mine\n"
        );
    }
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 4);
}
