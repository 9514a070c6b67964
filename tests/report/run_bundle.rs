//! End to end: `.dvti` file → check → plan → run → bundle on disk.
//!
//! Two runs of the same inputs must give byte-identical bundles except `timing.json`, and a
//! failing run must leave no bundle (and not replace an existing one).

use dvti::exec::graph::plan_scenario;
use dvti::report::bundle::build_bundle;
use dvti::report::write_bundle;
use dvti::resolve::check_files;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// Checks, runs and writes `file` into `out`.
fn run(file: &Path, out: &Path) -> PathBuf {
    let checked = check_files(&[file]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let module = &checked.modules[0];
    let text = std::fs::read_to_string(file).unwrap();
    let bundle = build_bundle(module, &text).unwrap_or_else(|e| panic!("run failed: {e}"));
    write_bundle(&bundle, out).unwrap()
}

/// Every file of a bundle, relative path → bytes.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

fn assert_identical_runs(name: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let a = run(&scenario(name), &tmp.path().join("a"));
    let b = run(&scenario(name), &tmp.path().join("b"));
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "same file list"
    );
    for (path, bytes) in &fa {
        if path == Path::new("timing.json") {
            continue;
        }
        assert!(
            bytes == &fb[path],
            "{name}: {} differs between runs",
            path.display()
        );
    }
    for needed in ["report.md", "report.html", "manifest.json", "timing.json"] {
        assert!(
            fa.contains_key(Path::new(needed)),
            "{name}: {needed} missing"
        );
    }
}

#[test]
fn closed_form_bundle_is_byte_identical_across_runs() {
    assert_identical_runs("table1_zimmermann.dvti");
}

#[test]
fn calibration_bundle_is_byte_identical_across_runs() {
    assert_identical_runs("section4_calibration.dvti");
}

#[test]
fn loop_bundle_is_byte_identical_across_runs() {
    assert_identical_runs("loop_real_data.dvti");
}

#[test]
fn manifest_records_input_hashes_and_canonical_text() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run(
        &scenario("section4_calibration.dvti"),
        &tmp.path().join("m"),
    );
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let inputs = m["inputs"].as_array().unwrap();
    assert!(!inputs.is_empty(), "the Benkelman files are recorded");
    for i in inputs {
        let path = i["path"].as_str().unwrap();
        let sha = i["sha256"].as_str().unwrap();
        let file = scenario(path);
        let bytes = std::fs::read(&file).unwrap();
        assert_eq!(sha, dvti::report::sha256_hex(&bytes), "hash of {path}");
    }
    let text = m["scenario"]["canonical_text"].as_str().unwrap();
    assert_eq!(
        m["scenario"]["sha256"].as_str().unwrap(),
        dvti::report::sha256_hex(text.as_bytes())
    );
}

#[test]
fn failed_run_leaves_no_bundle_and_keeps_the_old_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bundle");
    run(&scenario("table1_zimmermann.dvti"), &out);
    let before = files(&out);
    // A scenario whose data file is malformed fails during execution.
    let dir = tmp.path().join("src");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("bad.csv"),
        "loaded_seat,measured_seat,offset_m,deflection_mm\n1,1,0.0,0.92\n3,3,0.0,oops\n",
    )
    .unwrap();
    let scen = dir.join("bad.dvti");
    std::fs::write(
        &scen,
        format!(
            "use \"{}\" as sections\n\ntrack t extends sections.ballasted {{\n  stiffness = benkelman(\"bad.csv\", wheel_load = 100 kN)\n}}\n\nscenario s {{\n  model = static\n  track = t\n}}\n",
            scenario("sections.dvti").display()
        ),
    )
    .unwrap();
    let checked = check_files(&[&scen]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&scen).unwrap();
    let err = build_bundle(&checked.modules[0], &text).expect_err("malformed row must fail");
    let msg = err.to_string();
    assert!(msg.contains("bad.csv:3"), "names file:line, got: {msg}");
    // Nothing was written: the old bundle is unchanged and no temporary folder is left.
    assert_eq!(files(&out), before);
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(
        leftovers.is_empty(),
        "temporary folders left: {leftovers:?}"
    );
}

#[test]
fn plans_share_identical_stages() {
    let checked = check_files(&[scenario("section4_calibration.dvti")]);
    let module = &checked.modules[0];
    for sc in &module.scenarios {
        let plan = plan_scenario(sc);
        let mut hashes: Vec<&str> = plan.graph.stages().map(|s| s.hash.as_str()).collect();
        hashes.sort_unstable();
        hashes.dedup();
        assert_eq!(hashes.len(), plan.graph.len(), "no duplicate stages");
        assert!(plan
            .graph
            .explain(&plan.name)
            .contains("reads ../../shared/data/"));
    }
}
