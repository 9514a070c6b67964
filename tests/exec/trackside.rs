//! `trackside` blocks on strain records generated from the Winkler beam's closed form (rail-foot
//! strain of a rail on a continuous elastic support under the Bo'Bo' locomotive's axles), with
//! noise, a dead, a noisy and a clipped channel, and dropouts: the speed, the axle spacing, the
//! left-out channels and the CV of the peaks by location must come back.
//!
//! The generator (tests/exec/trackside_gen.rs): Zimmermann's moment line
//! M(ξ) = Q·L/4·e^(−|ξ|/L)·(cos(|ξ|/L) − sin(|ξ|/L)) summed over the axles, ε = M·z/(EI).

use super::trackside_gen::{characteristic_length, generate, Passage, FOOT, I, Q0};
use dvti::cli::render_exec_error;
use dvti::report::bundle::build_bundle;
use dvti::report::render::table_csv;
use dvti::report::{Bundle, Cell, Table};
use dvti::resolve::check_files;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `records` (one file per passage) and a scenario into `dir`; the scenario's path.
fn write_case(dir: &Path, passages: &[Passage], extra: &str) -> (String, Vec<Vec<f64>>) {
    let mut loads = Vec::new();
    let mut list = Vec::new();
    for (k, p) in passages.iter().enumerate() {
        let (rec, alloc, q) = generate(p);
        std::fs::write(dir.join(format!("passage_{}.csv", k + 1)), rec).unwrap();
        std::fs::write(dir.join("allocation.csv"), alloc).unwrap();
        list.push(format!(
            "strain_record(\"passage_{}.csv\", allocation = \"allocation.csv\")",
            k + 1
        ));
        loads.push(q);
    }
    let text = format!(
        "use stdlib.vehicles.locomotive_bobo\n\ntrackside array {{\n  records = [{}]\n  \
         vehicle = locomotive_bobo\n{extra}}}\n",
        list.join(", ")
    );
    let path = dir.join("array.dvti");
    std::fs::write(&path, text).unwrap();
    (path.to_string_lossy().into_owned(), loads)
}

fn run(path: &str) -> Result<Bundle, String> {
    let checked = check_files(&[path]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(path).unwrap();
    build_bundle(&checked.modules[0], &text)
        .map_err(|e| render_exec_error(e, &checked.sources, false))
}

fn table<'b>(b: &'b Bundle, suffix: &str) -> &'b Table {
    b.sections
        .iter()
        .flat_map(|s| &s.tables)
        .find(|t| t.id.ends_with(suffix))
        .unwrap_or_else(|| panic!("no table {suffix}"))
}

fn num(c: &Cell) -> f64 {
    match c {
        Cell::Number { value, .. } => *value,
        _ => f64::NAN,
    }
}

fn col(t: &Table, name: &str) -> usize {
    t.columns.iter().position(|c| c.name == name).unwrap()
}

fn sd_percent(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64;
    100.0 * var.sqrt() / m
}

/// The shipped example's trains: the locomotive at 160 and at 120 km/h.
fn shipped() -> [Passage; 2] {
    [Passage::array(1, 160.0), Passage::array(2, 120.0)]
}

/// `scenarios/data/trackside/` holds the generator's output for [`shipped`], byte for byte
/// (`DVTI_WRITE_DATA=1` rewrites it).
#[test]
fn shipped_trackside_records_are_the_generators_output() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/data/trackside");
    for (k, p) in shipped().iter().enumerate() {
        let (rec, alloc, _) = generate(p);
        let files = [
            (format!("passage_{}.csv", k + 1), rec),
            ("allocation.csv".into(), alloc),
        ];
        for (name, text) in files {
            let path = dir.join(&name);
            if std::env::var_os("DVTI_WRITE_DATA").is_some() {
                std::fs::create_dir_all(&dir).unwrap();
                std::fs::write(&path, &text).unwrap();
            }
            let shipped = std::fs::read_to_string(&path).unwrap();
            assert!(
                shipped == text,
                "{name} differs from the generator: run with DVTI_WRITE_DATA=1"
            );
        }
    }
}

#[test]
fn two_trains_give_speed_spacing_health_and_cv_by_location() {
    let passages = shipped();
    let loads: Vec<Vec<f64>> = passages.iter().map(|p| generate(p).2).collect();
    let path = format!(
        "{}/scenarios/trackside_array.dvti",
        env!("CARGO_MANIFEST_DIR")
    );
    let b = run(&path).unwrap();

    let trains = table(&b, "_trains");
    for (row, p) in trains.rows.iter().zip(&passages) {
        let v = num(&row[col(trains, "speed")]);
        assert!(
            (v - p.speed_kmh).abs() < 0.003 * p.speed_kmh,
            "speed {v} vs {}",
            p.speed_kmh
        );
        assert_eq!(num(&row[col(trains, "axles")]), 4.0);
        assert_eq!(num(&row[col(trains, "left out")]), 3.0);
    }
    let spacing = table(&b, "_axle_spacing");
    for row in &spacing.rows {
        let diff = num(&row[col(spacing, "difference")]);
        assert!(diff.abs() <= 20.0, "axle spacing off by {diff} mm");
    }
    let health = table(&b, "_channel_health");
    let left: Vec<String> = health
        .rows
        .iter()
        .filter(|r| !r[col(health, "left out")].render().is_empty())
        .map(|r| {
            format!(
                "{} {}",
                r[col(health, "channel")].render(),
                r[col(health, "left out")].render()
            )
        })
        .collect();
    assert_eq!(
        left,
        [
            "CH6 dead",
            "CH10 noisy",
            "CH13 clipped",
            "CH6 dead",
            "CH10 noisy",
            "CH13 clipped"
        ]
    );

    // The mean peak stress is the closed form's Q0·z/(4βI) within 3 % (sampling of the cusp
    // under the wheel, the neighbouring axle, noise), and each location's CV is the sd of the
    // generated wheel loads of both trains within 1.5 points (each location pools the same
    // eight axle loads).
    // M0 = Q·L/4 (Zimmermann), σ = M0·z/I.
    let closed = Q0 * characteristic_length() / 4.0 * FOOT / I / 1e6;
    let all: Vec<f64> = loads.iter().flatten().copied().collect();
    let cv = sd_percent(&all);
    let by_loc = table(&b, "_cv_by_location");
    assert_eq!(by_loc.rows.len(), 13, "16 gauges less the three left out");
    for row in &by_loc.rows {
        let mean = num(&row[col(by_loc, "mean")]);
        assert!(
            (mean / closed - 1.0).abs() < 0.03,
            "mean {mean} vs closed form {closed}"
        );
        let c = num(&row[col(by_loc, "CV")]);
        assert!((c - cv).abs() < 1.5, "CV {c} vs generated {cv}");
        assert_eq!(num(&row[col(by_loc, "peaks")]), 8.0);
    }
    let mut snap = String::new();
    for t in [trains, by_loc] {
        writeln!(snap, "## {}\n{}", t.id, table_csv(t).unwrap()).unwrap();
    }
    insta::assert_snapshot!("trackside_two_trains", snap);
    assert!(b
        .sections
        .iter()
        .flat_map(|s| &s.figures)
        .any(|f| f.id.ends_with("peaks_along_array")));
}

#[test]
fn a_declared_axle_count_the_peaks_do_not_show_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = write_case(dir.path(), &[Passage::array(3, 160.0)], "  axles = 6\n");
    let err = run(&path).unwrap_err();
    assert!(err.contains("axle_count"), "{err}");
    assert!(
        err.contains("`axles = 6` does not match `passage_1.csv`"),
        "{err}"
    );
    assert!(err.contains("show 4 axle peaks"), "{err}");
}

#[test]
fn a_record_that_ends_while_the_train_is_over_the_gauges_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Passage::array(4, 160.0);
    // The last axle passes the last gauge (18.3 m) at 0.25 + (18.3 + 12.9)/44.4 = 0.95 s.
    p.duration_s = 0.90;
    let (path, _) = write_case(dir.path(), &[p], "");
    let err = run(&path).unwrap_err();
    assert!(err.contains("incomplete_passage"), "{err}");
    assert!(err.contains("does not hold the whole passage"), "{err}");
    assert!(err.contains("CH16 (18.3 m)"), "{err}");
}

#[test]
fn allocation_and_sampling_problems_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = Passage::array(5, 160.0);
    let (path, _) = write_case(dir.path(), &[p], "");
    // A channel the allocation does not list.
    let alloc = std::fs::read_to_string(dir.path().join("allocation.csv")).unwrap();
    let without: String = alloc
        .lines()
        .filter(|l| !l.starts_with("CH7,"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.path().join("allocation.csv"), &without).unwrap();
    let out = check(&path);
    assert!(out.contains("channel `CH7` has no allocation"), "{out}");
    assert!(out.contains("passage_1.csv:2:"), "{out}");
    // A position that goes back while the seat number goes up (seat 2i + 1 under CHi).
    let mut seated = String::from("channel,position_m,kind,rail,seat\n");
    for (i, l) in alloc.lines().skip(1).enumerate() {
        writeln!(seated, "{l},{}", 2 * i + 1).unwrap();
    }
    let swapped = seated.replace("CH4,3.900", "CH4,0.100");
    std::fs::write(dir.path().join("allocation.csv"), &swapped).unwrap();
    let out = check(&path);
    let want =
        "gauge `CH4` at seat 7 lies at 0.1 m, but gauge `CH1` at seat 1 (line 2) lies at 0.3 m";
    assert!(out.contains(want), "{out}");
    assert!(out.contains("allocation.csv:5:"), "{out}");
    // A gap in the time column.
    std::fs::write(dir.path().join("allocation.csv"), &alloc).unwrap();
    let rec = std::fs::read_to_string(dir.path().join("passage_1.csv")).unwrap();
    let gap: String = rec
        .lines()
        .enumerate()
        .filter(|(i, _)| !(1000..1010).contains(i))
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    std::fs::write(dir.path().join("passage_1.csv"), gap).unwrap();
    let out = check(&path);
    assert!(out.contains("passage_1.csv:1001:"), "{out}");
    assert!(out.contains("off the sampling grid"), "{out}");
}

/// `dvti check`'s diagnostics (it reads the data files as the stage does).
fn check(path: &str) -> String {
    let checked = check_files(&[path]);
    let inputs = dvti::exec::inputs::check_inputs(&checked.modules);
    let mut out = dvti::diag::render_plain(&checked.diagnostics);
    for e in inputs.errors {
        out.push_str(&render_exec_error(e, &checked.sources, false));
    }
    out
}
