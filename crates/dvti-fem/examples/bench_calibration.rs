//! Benchmark of both calibrators.
//!
//! `cargo run --release -p dvti-fem --example bench_calibration` prints:
//! 1. wall time (median of 5 runs), iterations and residuals of both calibrators on the four
//!    Benkelman files in /work/shared/data (or the directory given as first argument);
//! 2. time and peak memory (VmHWM) of one least-squares and one dissertation calibration of
//!    synthetic sections of 75, 750 and 7 500 seats, each size in a fresh child process so
//!    the peak belongs to that size alone.

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::calibrate::dissertation::{calibrate_dissertation, DissertationParams};
use dvti_fem::calibrate::influence::seat_influence;
use dvti_fem::calibrate::least_squares::{calibrate_least_squares, LeastSquaresParams};
use dvti_fem::{Calibration, CalibrationSetup, Mesh, SeatSupport, StaticSolver, Track};
use std::time::{Duration, Instant};

const FILES: [(&str, f64); 4] = [
    ("section3_field_side.csv", 100e3),
    ("section3_inside.csv", 85e3),
    ("section4_field_side.csv", 100e3),
    ("section4_inside.csv", 85e3),
];

fn load(dir: &str, name: &str, wheel_load: f64) -> Result<DeflectionData, String> {
    let path = format!("{dir}/{name}");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let body: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut points = Vec::new();
    for (i, row) in csv::Reader::from_reader(body.as_bytes())
        .records()
        .enumerate()
    {
        let row = row.map_err(|e| format!("{path}: {e}"))?;
        let field = |c: usize| -> Result<f64, String> {
            row.get(c)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .ok_or_else(|| format!("{path}: row {i}, column {c}"))
        };
        points.push(DeflectionPoint {
            loaded_seat: field(0)? as i64,
            measured_seat: field(1)? as i64,
            offset: field(2)?,
            deflection: field(3)? * 1e-3,
            wheel_load,
        });
    }
    DeflectionData::new(points, 0.6).map_err(|e| format!("{path}: {e}"))
}

/// Peak resident memory of this process (MB), from /proc/self/status.
fn peak_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn median_time<T>(runs: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed());
    }
    times.sort();
    (times[runs / 2], last.expect("runs >= 1"))
}

fn summary(c: &Calibration) -> String {
    format!(
        "rms {:.4} mm, max {:.3} mm, {} it{}, {} solves, converged {}",
        c.rms_residual * 1e3,
        c.max_abs_residual * 1e3,
        c.stats.iterations,
        if c.stats.rejected > 0 {
            format!(" (+{} rejected)", c.stats.rejected)
        } else {
            String::new()
        },
        c.stats.solves,
        c.converged
    )
}

/// Synthetic section of `n` seats: moduli log-uniform ±35 % around 40 MPa (xorshift, fixed
/// seed), full deflection lines of 9 values at 100 kN from the FEM, rounded to 0.01 mm.
fn synthetic(n: usize) -> Result<DeflectionData, String> {
    let setup = CalibrationSetup::default();
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    let seat = |e: f64| {
        let mut s = SeatSupport::dissertation_ballasted(setup.template.pad.stiffness, e);
        s.sleeper_mass = 0.0;
        s
    };
    let core: Vec<SeatSupport> = (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            seat(40e6 * (0.3 * (2.0 * u - 1.0)).exp())
        })
        .collect();
    let kmin = core
        .iter()
        .map(|s| s.total_stiffness())
        .fold(f64::INFINITY, f64::min);
    let track = Track::with_boundary_seats(setup.rail, 0.6, core, 10, seat(40e6), 0.0)
        .map_err(|e| e.to_string())?;
    let mut solver = StaticSolver::new(
        &track,
        &Mesh {
            elements_per_bay: 1,
            ..Mesh::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let g = seat_influence(&mut solver, 8, kmin).map_err(|e| e.to_string())?;
    let mut points = Vec::with_capacity(9 * n);
    for l in 0..n {
        for i in 0..=8usize {
            if l + i < n {
                let w = 1e5 * g.get(l + 10 + i, l + 10);
                points.push(DeflectionPoint {
                    loaded_seat: 1 + 2 * l as i64,
                    measured_seat: 1 + 2 * (l + i) as i64,
                    offset: 0.6 * i as f64,
                    deflection: (w * 1e5).round() / 1e5,
                    wheel_load: 1e5,
                });
            }
        }
    }
    DeflectionData::new(points, 0.6).map_err(|e| e.to_string())
}

/// Child mode: one size, one calibrator; prints "time_s peak_mb rms_mm iterations".
fn child(n: usize, method: &str) -> Result<(), String> {
    let data = synthetic(n)?;
    let setup = CalibrationSetup::default();
    let t = Instant::now();
    let c = match method {
        "ls" => calibrate_least_squares(&data, &setup, &LeastSquaresParams::default()),
        _ => calibrate_dissertation(&data, &setup, &DissertationParams::default()),
    }
    .map_err(|e| e.to_string())?;
    let dt = t.elapsed().as_secs_f64();
    println!(
        "{dt} {} {} {} {}",
        peak_mb(),
        c.rms_residual * 1e3,
        c.stats.iterations,
        c.converged
    );
    Ok(())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--child") {
        let n = args
            .get(2)
            .and_then(|v| v.parse().ok())
            .ok_or("--child N METHOD")?;
        return child(n, args.get(3).map_or("ls", String::as_str));
    }
    let dir = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| "/work/shared/data".into());
    let setup = CalibrationSetup::default();
    println!("== Real Benkelman files (median of 5 runs, this process) ==");
    for (name, q) in FILES {
        let data = load(&dir, name, q)?;
        let (t_ls, ls) = median_time(5, || {
            calibrate_least_squares(&data, &setup, &LeastSquaresParams::default())
        });
        let ls = ls.map_err(|e| e.to_string())?;
        let (t_d, d) = median_time(5, || {
            calibrate_dissertation(&data, &setup, &DissertationParams::default())
        });
        let d = d.map_err(|e| e.to_string())?;
        println!(
            "{name} ({} points, {} seats)",
            data.points.len(),
            data.n_rail_seats()
        );
        println!(
            "  least squares : {:8.2} ms  {}",
            t_ls.as_secs_f64() * 1e3,
            summary(&ls)
        );
        println!(
            "  dissertation  : {:8.2} ms  {}",
            t_d.as_secs_f64() * 1e3,
            summary(&d)
        );
    }
    println!("peak memory so far: {:.1} MB", peak_mb());
    println!(
        "== Scaling, synthetic sections (fresh process per run; time excludes data generation) =="
    );
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    for method in ["ls", "dissertation"] {
        for n in [75usize, 750, 7500] {
            let out = std::process::Command::new(&exe)
                .args(["--child", &n.to_string(), method])
                .output()
                .map_err(|e| e.to_string())?;
            let text = String::from_utf8_lossy(&out.stdout);
            let f: Vec<&str> = text.split_whitespace().collect();
            if !out.status.success() || f.len() < 5 {
                return Err(format!(
                    "child {n} {method} failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            println!(
                "{method:>12} {n:>5} seats: {:>8.3} s, peak {:>7.1} MB, rms {} mm, {} iterations, converged {}",
                f[0].parse::<f64>().unwrap_or(f64::NAN),
                f[1].parse::<f64>().unwrap_or(f64::NAN),
                f[2],
                f[3],
                f[4]
            );
        }
    }
    Ok(())
}
