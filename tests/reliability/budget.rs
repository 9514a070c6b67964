//! Size is checked before anything runs: a scenario that would exhaust the machine is refused
//! with a diagnostic on the field that makes it large, and the estimates that decide this stay
//! close to the memory the runs really use.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dvti() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dvti"));
    c.env("NO_COLOR", "1");
    c
}

fn sections() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/sections.dvti")
        .display()
        .to_string()
}

fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

fn static_track(seats: u64, elements_per_bay: u32) -> String {
    format!(
        "use \"{}\" as sections\ntrack t extends sections.ballasted {{\n  seats = {seats}\n  \
         mesh {{\n    elements_per_bay = {elements_per_bay}\n  }}\n}}\n\
         scenario s {{\n  model = static\n  track = t\n}}\n",
        sections()
    )
}

/// A calibrated track over a synthetic Benkelman file of `loaded` loaded seats, nine readings
/// each (a Winkler-beam bowl with ±10 % seat stiffness).
fn calibrated(dir: &Path, loaded: u32) -> String {
    let mut csv = String::from("loaded_seat,measured_seat,offset_m,deflection_mm\n");
    for i in 0..loaded {
        let seat = 1 + 2 * i;
        let k = 1.0 + 0.1 * f64::from((i * 7919) % 17) / 16.0;
        for j in 0..9u32 {
            let x = 0.6 * f64::from(j) / 1.2;
            let d = 1.2 / k * (-x).exp() * (x.cos() + x.sin());
            csv.push_str(&format!(
                "{seat},{},{:.1},{d:.2}\n",
                seat + 2 * j,
                0.6 * f64::from(j)
            ));
        }
    }
    std::fs::write(dir.join("lines.csv"), csv).unwrap();
    format!(
        "use \"{}\" as sections\ntrack t extends sections.ballasted {{\n  stiffness = \
         benkelman(\"lines.csv\", wheel_load = 85 kN)\n  calibration = \
         least_squares(regularisation = 0.001 mm^2)\n}}\nscenario s {{\n  model = static\n  \
         track = t\n}}\n",
        sections()
    )
}

/// The most seats a track may declare, and a run over its whole length.
fn long_flexible() -> String {
    format!(
        "use \"{}\" as sections\nuse stdlib.vehicles.locomotive_bobo\n\
         track t extends sections.ballasted {{\n  seats = 100000\n}}\nscenario f {{\n  \
         model = flexible\n  vehicle = locomotive_bobo\n  track = t\n  speed = 160 km/h\n  \
         run_length = 100 m\n}}\n",
        sections()
    )
}

fn flexible(run_length_m: u32) -> String {
    format!(
        "use \"{}\" as sections\nuse stdlib.vehicles.locomotive_bobo\nscenario f {{\n  \
         model = flexible\n  vehicle = locomotive_bobo\n  track = sections.section4_uniform\n  \
         speed = 160 km/h\n  run_length = {run_length_m} m\n  track_modes = 150\n  \
         reports = [wheel_load_statistics]\n}}\n",
        sections()
    )
}

fn rigid(run_length_m: u32) -> String {
    format!(
        "use stdlib.vehicles.locomotive_bobo\nuse stdlib.spectra.erri_low_vertical\n\
         scenario r {{\n  model = rigid\n  vehicle = locomotive_bobo\n  geometry = \
         psd(erri_low_vertical, length = {} m, band = 0.5 m .. 50 m, step = 0.01 m, seed = 1)\n  \
         speed = 160 km/h\n  run_length = {run_length_m} m\n  reports = [wheel_load_statistics]\n}}\n",
        run_length_m + 100
    )
}

/// A modal track over 100 000 seats (60 km): refused by `check` and by `run`, before any
/// allocation, at the `seats` line, with the estimate and the budget in the message.
#[test]
fn a_run_beyond_the_budget_is_refused_before_it_starts() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "huge.dvti", &long_flexible());
    let out = tmp.path().join("bundle");
    for args in [vec!["check"], vec!["run"]] {
        let mut c = dvti();
        c.args(&args).arg(&file);
        if args[0] == "run" {
            c.arg("--out").arg(&out);
        }
        let t0 = std::time::Instant::now();
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}: {err}");
        assert!(err.contains("dvti::memory_budget"), "{args:?}: {err}");
        assert!(err.contains("100 021 condensed seats"), "{args:?}: {err}");
        assert!(err.contains("the budget is"), "{args:?}: {err}");
        assert!(err.contains("--max-memory"), "{args:?}: {err}");
        assert!(
            err.contains("huge.dvti:4:"),
            "points at the seats line: {err}"
        );
        assert!(
            t0.elapsed().as_secs() < 30,
            "refused at once, not after the work"
        );
    }
    assert!(!out.exists(), "nothing written");
}

/// A small budget refuses what the machine default allows; a large enough one runs it.
#[test]
fn max_memory_sets_the_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "flex.dvti", &flexible(100));
    let o = dvti()
        .args(["run", "--max-memory", "20MiB"])
        .arg(&file)
        .arg("--out")
        .arg(tmp.path().join("a"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--max-memory 20MiB"),
        "{err}"
    );
    let o = dvti()
        .args(["run", "--max-memory", "lots"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a size"));
    let o = dvti()
        .args(["run", "--max-memory", "4GiB"])
        .arg(&file)
        .arg("--out")
        .arg(tmp.path().join("b"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `dvti explain` shows every stage's estimate and the run's peak against the budget.
#[test]
fn explain_prints_the_estimate_of_every_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "flex.dvti", &flexible(300));
    let o = dvti().arg("explain").arg(&file).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for stage in ["track section4_uniform", "modes f", "simulate f"] {
        let line = text
            .lines()
            .find(|l| l.contains(stage) && l.contains("peak"));
        assert!(line.is_some(), "{stage}: {text}");
    }
    assert!(text.contains("condensed seats"), "{text}");
    assert!(text.contains("time steps"), "{text}");
    assert!(
        text.contains("peak of the run") && text.contains("within the budget"),
        "{text}"
    );
}

/// The estimate is never below the measured peak and not far above it (factor 4 + 64 MiB),
/// over the stages that grow: the FEM track, the modal track, the time integration.
#[test]
fn estimates_bound_the_measured_peak_memory() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("static_1e5_seats_40_elements", static_track(100_000, 40)),
        ("calibrated_3000_seats", calibrated(tmp.path(), 3000)),
        ("flexible_300m", flexible(300)),
        ("flexible_600m", flexible(600)),
        ("rigid_4000m", rigid(4000)),
    ];
    let mut table = String::new();
    for (name, text) in cases {
        let file = write(tmp.path(), &format!("{name}.dvti"), &text);
        let out = tmp.path().join(name);
        let o = dvti()
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let timing: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("timing.json")).unwrap()).unwrap();
        let est = timing["estimated_peak_bytes"].as_f64().unwrap();
        let Some(measured) = timing["measured_peak_bytes"].as_f64() else {
            return; // no /proc here: nothing to compare
        };
        table.push_str(&format!(
            "{name}: estimated {:.0} MiB, measured {:.0} MiB\n",
            est / 1048576.0,
            measured / 1048576.0
        ));
        assert!(
            est >= measured,
            "{name}: estimate below the measurement\n{table}"
        );
        assert!(
            est <= 4.0 * measured + 64.0 * 1048576.0,
            "{name}: estimate far above the measurement\n{table}"
        );
    }
    eprintln!("{table}");
}

/// A 100 km geometry under a 99 km rigid run records 22 million steps: refused at the
/// `run_length` line under an 8 GiB budget (whatever the machine), and `check` takes the
/// same `--max-memory`.
#[test]
fn a_long_run_is_refused_at_its_run_length() {
    let tmp = tempfile::tempdir().unwrap();
    let text = rigid(99_000).replace("length = 99100 m", "length = 100000 m");
    let file = write(tmp.path(), "long.dvti", &text);
    let o = dvti()
        .args(["check", "--max-memory", "8GiB"])
        .arg(&file)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("dvti::memory_budget"), "{err}");
    assert!(err.contains("22 275 000 time steps"), "{err}");
    assert!(err.contains("long.dvti:8:"), "points at run_length: {err}");
    assert!(
        err.contains("--max-memory 8GiB"),
        "names the budget's source: {err}"
    );
}
