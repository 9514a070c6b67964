//! Benchmark: `cargo run --release --example bench_trackside`.
//!
//! Peaks, speed and CV by location of 64 rail-foot channels (every 0.3 m over 19 m, 10 kHz)
//! under 10 trains (the Bo'Bo' locomotive at 80–170 km/h), through the `trackside` stage as
//! `dvti run` runs it: reading the CSV records, finding the peaks, pooling the statistics.
//! Reading alone is timed too. Prints wall times and the process's peak resident memory.

#[path = "../tests/exec/trackside_gen.rs"]
#[allow(dead_code)]
mod gen;

use std::fmt::Write as _;
use std::time::Instant;

fn main() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let mut list = Vec::new();
    let t_gen = Instant::now();
    for k in 0..10 {
        let speed = 80.0 + 10.0 * k as f64;
        let mut p = gen::Passage::array(100 + k, speed);
        p.positions = (0..64).map(|i| 0.15 + 0.3 * i as f64).collect();
        p.duration_s = 0.5 + (19.2 + 12.9 + 6.0) / (speed / 3.6);
        let (rec, alloc, _) = gen::generate(&p);
        std::fs::write(dir.path().join(format!("t{k}.csv")), rec).expect("write");
        std::fs::write(dir.path().join("alloc.csv"), alloc).expect("write");
        list.push(format!(
            "strain_record(\"t{k}.csv\", allocation = \"alloc.csv\")"
        ));
    }
    let mut text = String::from("use stdlib.vehicles.locomotive_bobo\n");
    writeln!(
        text,
        "trackside array {{\n  records = [{}]\n  vehicle = locomotive_bobo\n}}",
        list.join(", ")
    )
    .expect("text");
    let path = dir.path().join("bench.dvti");
    std::fs::write(&path, &text).expect("write");
    let bytes: u64 = std::fs::read_dir(dir.path())
        .expect("dir")
        .filter_map(|e| e.ok()?.metadata().ok())
        .map(|m| m.len())
        .sum();
    println!(
        "generated 10 records × 64 channels ({:.1} MB of CSV) in {:.1} s",
        bytes as f64 / 1e6,
        t_gen.elapsed().as_secs_f64()
    );

    let path = path.to_string_lossy().into_owned();
    let checked = dvti::resolve::check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let t = &checked.modules[0].tracksides[0];
    let t_read = Instant::now();
    for r in &t.records {
        dvti::exec::trackside::read(r).expect("a readable record");
    }
    let read_s = t_read.elapsed().as_secs_f64();
    let t_all = Instant::now();
    let bundle = dvti::report::bundle::build_bundle(&checked.modules[0], &text).expect("a bundle");
    let all_s = t_all.elapsed().as_secs_f64();
    let stage_s: f64 = bundle.timing.stages.iter().map(|s| s.wall_s).sum();
    println!("reading the 10 records and allocations: {read_s:.2} s");
    println!(
        "trackside stage (read + peaks + statistics): {stage_s:.2} s; with the report {all_s:.2} s"
    );
    println!("peaks and statistics alone: {:.2} s", stage_s - read_s);
    if let Some(peak) = dvti::exec::budget::measured_peak() {
        println!(
            "peak resident memory of the process: {:.0} MB",
            peak as f64 / 1e6
        );
    }
}
