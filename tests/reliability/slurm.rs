//! On a real Slurm (`.ci/slurm-up.sh` starts a single-node one; `.ci/run` sets
//! DVTI_REQUIRE_SLURM=1): `dvti slurm --tasks 4 --submit` runs a study as a 4-task array and a
//! dependent merge, and the merged bundle is the single-machine bundle byte for byte (except
//! timing.json). Without Slurm the tests say they are skipped, unless DVTI_REQUIRE_SLURM=1.

use crate::scale::{assert_same_bundle, small_study};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The Slurm configuration slurm-up.sh writes, when SLURM_CONF is not set.
const DEFAULT_CONF: &str = "/tmp/dvti-slurm/slurm.conf";

/// A command for the Slurm client `name`, with the configuration of the test cluster.
fn slurm_cmd(name: &str) -> Command {
    let mut c = Command::new(name);
    if std::env::var_os("SLURM_CONF").is_none() && Path::new(DEFAULT_CONF).is_file() {
        c.env("SLURM_CONF", DEFAULT_CONF);
    }
    c
}

/// True when sbatch, squeue and a responding cluster are there; otherwise fails under
/// DVTI_REQUIRE_SLURM=1, else says the test is skipped.
fn slurm_available() -> bool {
    let up = slurm_cmd("sinfo")
        .arg("-h")
        .output()
        .is_ok_and(|o| o.status.success())
        && slurm_cmd("squeue")
            .arg("-h")
            .output()
            .is_ok_and(|o| o.status.success());
    if up {
        return true;
    }
    if std::env::var_os("DVTI_REQUIRE_SLURM").is_some_and(|v| v == "1") {
        panic!("DVTI_REQUIRE_SLURM=1 but no Slurm answers (sinfo/squeue); start it with .ci/slurm-up.sh");
    }
    println!("skipped: slurm not found (sinfo/squeue; .ci/run installs and starts it)");
    false
}

fn dvti() -> Command {
    let mut c = slurm_cmd(env!("CARGO_BIN_EXE_dvti"));
    c.env("NO_COLOR", "1");
    c
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Waits until job `id` has left the queue (finished, failed or cancelled).
fn wait_for(id: &str, limit: Duration) {
    let t0 = Instant::now();
    loop {
        let o = slurm_cmd("squeue")
            .args(["-h", "-j", id])
            .output()
            .expect("squeue");
        let listed = String::from_utf8_lossy(&o.stdout);
        if o.status.success() && listed.trim().is_empty() {
            return;
        }
        if !o.status.success() {
            // squeue refuses ids it no longer knows: the job is gone.
            return;
        }
        assert!(
            t0.elapsed() < limit,
            "job {id} still queued after {limit:?}:\n{listed}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// Runs `file` on one machine and as a 4-task array, and compares the bundles.
/// `recomputed`: how many stages the merge may compute (those whose output is not stored,
/// e.g. a calibrated track's calibration).
fn array_equals_single_run(file: &Path, limit: Duration, recomputed: usize) {
    let t = tempfile::tempdir().expect("temp");
    let single = t.path().join("single");
    let o = dvti()
        .args(["run", s(file), "--out", s(&single)])
        .output()
        .expect("dvti");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (work, merged) = (t.path().join("work"), t.path().join("merged"));
    let o = dvti()
        .args(["slurm", s(file), "--tasks", "4", "--submit"])
        .args(["--work", s(&work), "--out", s(&merged)])
        .output()
        .expect("dvti slurm");
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let ids = out
        .lines()
        .find_map(|l| l.strip_prefix("array_job="))
        .expect("job ids printed");
    let (array, merge) = ids.split_once(" merge_job=").expect("both ids");
    assert!(array.chars().all(|c| c.is_ascii_digit()), "{array}");
    wait_for(merge, limit);
    let log = std::fs::read_to_string(work.join("logs/merge.out")).unwrap_or_default();
    assert!(
        merged.join("manifest.json").is_file(),
        "no merged bundle; merge log:\n{log}"
    );
    let computed: usize = log
        .lines()
        .find_map(|l| {
            l.strip_prefix("dvti merge: ")?
                .split_once(" stages computed")
        })
        .and_then(|(n, _)| n.parse().ok())
        .expect("the merge says what it computed");
    assert!(
        computed <= recomputed,
        "the merge recomputed stages:\n{log}"
    );
    let shards: Vec<PathBuf> = (0..4).map(|i| work.join(format!("shard-{i}"))).collect();
    assert!(shards.iter().all(|p| p.join(".dvti-shard").is_file()));
    assert_same_bundle(&single, &merged);
}

#[test]
fn a_slurm_array_of_the_small_study_merges_into_the_single_run_bundle() {
    if !slurm_available() {
        return;
    }
    array_equals_single_run(&small_study(), Duration::from_secs(600), 0);
}

#[test]
fn a_slurm_array_of_the_table37_study_merges_into_the_single_run_bundle() {
    if !slurm_available() {
        return;
    }
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/table37_study.dvti");
    // Section 3's calibrated track (its Benkelman data and calibration) is not stored.
    array_equals_single_run(&f, Duration::from_secs(1800), 2);
}
