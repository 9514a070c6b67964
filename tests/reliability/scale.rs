//! The stage cache, shards and their merge: a warm cache runs nothing and gives the same
//! bundle byte for byte (except timing.json); a corrupted, truncated or foreign entry is
//! detected and recomputed; shards merged give the single run's bundle; bad shard sets,
//! shard indices and cache folders are refused with a diagnostic and nothing is overwritten.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn dvti() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dvti"));
    c.env("NO_COLOR", "1");
    c
}

/// The reduced Table 37 study (a base scenario and 12 study runs).
pub fn small_study() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/reliability/scale/small_study.dvti")
}

fn run(args: &[&str]) -> Output {
    dvti().args(args).output().expect("dvti starts")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(o: Output) -> String {
    let t = text(&o);
    assert!(o.status.success(), "dvti failed:\n{t}");
    t
}

/// Every file of a bundle folder but timing.json, by relative path.
pub fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).expect("bundle folder") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n != "timing.json") {
                let rel = p.strip_prefix(dir).expect("inside").to_path_buf();
                out.insert(rel, fs::read(&p).expect("file"));
            }
        }
    }
    out
}

/// Asserts two bundles are byte-identical except timing.json.
pub fn assert_same_bundle(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "the bundles list different files"
    );
    for (k, v) in &fa {
        assert!(
            v == &fb[k],
            "{} differs between {} and {}",
            k.display(),
            a.display(),
            b.display()
        );
    }
    assert!(fa.len() > 5, "a bundle has its report, tables and data");
}

/// One single-machine bundle of the small study, shared by the tests (in cargo's test
/// scratch folder: a static temporary folder would never be removed).
fn single() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scale-single");
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("scratch folder");
        let out = dir.join("single");
        let f = small_study();
        ok(run(&[
            "run",
            f.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]));
        out
    })
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn a_warm_cache_runs_no_stage_and_gives_the_same_bundle() {
    let t = tempfile::tempdir().expect("temp");
    let (cache, cold, warm) = (
        t.path().join("cache"),
        t.path().join("cold"),
        t.path().join("warm"),
    );
    let f = small_study();
    let c = ok(run(&[
        "run",
        s(&f),
        "--cache",
        s(&cache),
        "--out",
        s(&cold),
    ]));
    assert!(c.contains("30 stages computed, 0 read from stores"), "{c}");
    let w = ok(run(&[
        "run",
        s(&f),
        "--cache",
        s(&cache),
        "--out",
        s(&warm),
    ]));
    assert!(w.contains("0 stages computed, 30 read from stores"), "{w}");
    assert_same_bundle(single(), &cold);
    assert_same_bundle(single(), &warm);
    // No temporary file is left in the cache.
    let tmp = fs::read_dir(cache.join("tmp")).map_or(0, |d| d.count());
    assert_eq!(tmp, 0);
    let e = ok(run(&["explain", s(&f), "--cache", s(&cache)]));
    assert!(e.contains("0 of 30 stages run"), "{e}");
}

/// Every entry file of a cache.
fn entries(cache: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(cache)
        .expect("cache")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && p.file_name().is_some_and(|n| n.len() == 2))
        .flat_map(|d| {
            fs::read_dir(d)
                .expect("fan")
                .filter_map(|e| e.ok().map(|e| e.path()))
        })
        .collect();
    v.sort();
    v
}

#[test]
fn corrupted_truncated_and_foreign_entries_are_recomputed_never_trusted() {
    let t = tempfile::tempdir().expect("temp");
    let cache = t.path().join("cache");
    let f = small_study();
    ok(run(&[
        "run",
        s(&f),
        "--cache",
        s(&cache),
        "--out",
        s(&t.path().join("cold")),
    ]));
    let e = entries(&cache);
    assert_eq!(e.len(), 30);
    // One bit flipped in the payload, one entry cut short, one entry copied under another
    // stage's name.
    let mut b = fs::read(&e[0]).expect("entry");
    let last = b.len() - 1;
    b[last] ^= 1;
    fs::write(&e[0], b).expect("write");
    let b = fs::read(&e[1]).expect("entry");
    fs::write(&e[1], &b[..b.len() / 2]).expect("write");
    fs::copy(&e[3], &e[2]).expect("copy");
    let out = t.path().join("warm");
    let w = ok(run(&["run", s(&f), "--cache", s(&cache), "--out", s(&out)]));
    assert!(w.contains("does not match its recorded sha256"), "{w}");
    assert!(w.contains("truncated"), "{w}");
    assert!(
        w.contains("written for another stage (a foreign entry)"),
        "{w}"
    );
    // The three stages run again, with whatever unstored inputs they read (frames, geometry).
    assert!(!w.contains(" 0 stages computed"), "{w}");
    assert_same_bundle(single(), &out);
}

#[test]
fn shards_merge_into_the_single_run_bundle() {
    let t = tempfile::tempdir().expect("temp");
    let f = small_study();
    let shards: Vec<PathBuf> = (0..3).map(|i| t.path().join(format!("s{i}"))).collect();
    for (i, p) in shards.iter().enumerate() {
        let o = ok(run(&[
            "run",
            s(&f),
            "--shard",
            &format!("{i}/3"),
            "--out",
            s(p),
        ]));
        assert!(o.contains(&format!("shard {i}/3")), "{o}");
    }
    let merged = t.path().join("merged");
    let mut args = vec!["merge", s(&merged)];
    args.extend(shards.iter().map(|p| s(p)));
    let m = ok(run(&args));
    assert!(m.contains("0 stages computed"), "{m}");
    assert_same_bundle(single(), &merged);

    // Missing and duplicated shards are named; nothing is written.
    let out = t.path().join("bad");
    let o = run(&["merge", s(&out), s(&shards[0]), s(&shards[2])]);
    assert!(!o.status.success());
    assert!(text(&o).contains("shard 1/3 missing"), "{}", text(&o));
    let o = run(&[
        "merge",
        s(&out),
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[1]),
        s(&shards[2]),
    ]);
    assert!(text(&o).contains("shard 1/3 ("), "{}", text(&o));
    assert!(text(&o).contains("given more than once"), "{}", text(&o));
    assert!(!out.exists());

    // A shard of another scenario (one seed changed) does not merge with these.
    let other = t.path().join("other.dvti");
    let src = fs::read_to_string(&f).expect("fixture");
    fs::write(&other, src.replace("seed = 12)", "seed = 13)")).expect("write");
    let odd = t.path().join("odd");
    ok(run(&["run", s(&other), "--shard", "1/3", "--out", s(&odd)]));
    let o = run(&["merge", s(&out), s(&shards[0]), s(&odd), s(&shards[2])]);
    assert!(!o.status.success());
    assert!(text(&o).contains("scenario hashes differ"), "{}", text(&o));
    assert!(!out.exists());
}

#[test]
fn bad_shard_indices_and_cache_folders_are_refused_and_nothing_is_overwritten() {
    let t = tempfile::tempdir().expect("temp");
    let f = small_study();
    for bad in ["3/3", "1/0", "x/2", "2"] {
        let o = run(&[
            "run",
            s(&f),
            "--shard",
            bad,
            "--out",
            s(&t.path().join("s")),
        ]);
        assert!(!o.status.success(), "{bad}");
        assert!(text(&o).contains("nothing was run"), "{}", text(&o));
    }
    let o = run(&["run", s(&f), "--shard", "3/3"]);
    assert!(
        text(&o).contains("shard index 3 is out of range"),
        "{}",
        text(&o)
    );
    // A folder of someone else's files is not a cache.
    let mine = t.path().join("mine");
    fs::create_dir(&mine).expect("dir");
    fs::write(mine.join("notes.txt"), "keep me").expect("write");
    let o = run(&[
        "run",
        s(&f),
        "--cache",
        s(&mine),
        "--out",
        s(&t.path().join("b")),
    ]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("is not a dvti stage cache"),
        "{}",
        text(&o)
    );
    assert_eq!(fs::read_dir(&mine).expect("dir").count(), 1);
    assert_eq!(
        fs::read_to_string(mine.join("notes.txt")).expect("kept"),
        "keep me"
    );
    let file = t.path().join("file");
    fs::write(&file, "x").expect("write");
    let o = run(&["run", s(&f), "--cache", s(&file)]);
    assert!(text(&o).contains("is not a folder"), "{}", text(&o));
    // A shard's --out that holds other files is not replaced.
    let o = run(&["run", s(&f), "--shard", "0/3", "--out", s(&mine)]);
    assert!(!o.status.success());
    assert!(text(&o).contains("is not a shard bundle"), "{}", text(&o));
    assert_eq!(fs::read_dir(&mine).expect("dir").count(), 1);
    // A folder that is not a shard bundle does not merge.
    let o = run(&["merge", s(&t.path().join("m")), s(&mine)]);
    assert!(text(&o).contains("is not a shard bundle"), "{}", text(&o));
}

/// A network of `n` generated track sections, each a study of its own drawn stiffness (a
/// stand-in seeded by the section number).
fn network(n: usize) -> String {
    let head = fs::read_to_string(small_study()).expect("fixture");
    let head = head.split("study small").next().expect("head");
    let mut s = head.to_string();
    for i in 0..n {
        let sd = 0.05 + 0.3 * ((i * 37) % 100) as f64 / 100.0;
        s.push_str(&format!(
            "\nlet sec{i}_z = stand_in(sd = {sd:.3} mm, mean = 1.05 mm, seats = 20, seed = {})\n\
             study sec{i} {{\n  base = base\n  x {{\n    speed = [120 km/h]\n    \
             simulation_frequency = [250 Hz]\n  }}\n  z {{\n    stiffness = [sec{i}_z]\n  }}\n  \
             runs = [grid(x = 1, y = 0, z = 1)]\n  reports = [dlf_table]\n}}\n",
            1000 + i
        ));
    }
    s
}

#[test]
fn fifty_sections_split_five_ways_merge_into_the_single_run_bundle() {
    let t = tempfile::tempdir().expect("temp");
    let f = t.path().join("network.dvti");
    fs::write(&f, network(50)).expect("write");
    let single = t.path().join("single");
    ok(run(&["run", s(&f), "--out", s(&single)]));
    let shards: Vec<PathBuf> = (0..5).map(|i| t.path().join(format!("s{i}"))).collect();
    for (i, p) in shards.iter().enumerate() {
        ok(run(&[
            "run",
            s(&f),
            "--shard",
            &format!("{i}/5"),
            "--out",
            s(p),
        ]));
    }
    let merged = t.path().join("merged");
    let mut args = vec!["merge", s(&merged)];
    args.extend(shards.iter().rev().map(|p| s(p)));
    let m = ok(run(&args));
    assert!(m.contains(" 0 stages computed"), "{m}");
    assert_same_bundle(&single, &merged);
}
