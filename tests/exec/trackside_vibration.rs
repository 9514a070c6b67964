//! `vibration_record(…)` in `trackside` blocks against closed forms: a sine acceleration's
//! one-third-octave velocity level, and a free mass's mobility 1/(2π·f·m) under a random
//! hammer force.

use dvti::cli::render_exec_error;
use dvti::report::bundle::build_bundle;
use dvti::report::{Bundle, Cell, Table};
use dvti::resolve::check_files;
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;
use std::path::Path;

const FS: f64 = 10_000.0;

/// Writes `t_s` and the columns of `cols` (name, values) into `dir/name`.
fn write_record(dir: &Path, name: &str, cols: &[(&str, Vec<f64>)]) {
    let mut s = String::from("t_s");
    for (c, _) in cols {
        write!(s, ",{c}").unwrap();
    }
    s.push('\n');
    for k in 0..cols[0].1.len() {
        write!(s, "{:.5}", k as f64 / FS).unwrap();
        for (_, v) in cols {
            write!(s, ",{:.6e}", v[k]).unwrap();
        }
        s.push('\n');
    }
    std::fs::write(dir.join(name), s).unwrap();
}

fn run(dir: &Path, block: &str) -> Result<Bundle, String> {
    let path = dir.join("vib.dvti");
    std::fs::write(&path, format!("trackside vib {{\n{block}}}\n")).unwrap();
    let path = path.to_string_lossy().into_owned();
    let checked = check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    build_bundle(&checked.modules[0], &text)
        .map_err(|e| render_exec_error(e, &checked.sources, false))
}

fn bands(b: &Bundle) -> &Table {
    b.sections
        .iter()
        .flat_map(|s| &s.tables)
        .find(|t| t.id.contains("third_octave"))
        .expect("a band table")
}

fn level(t: &Table, band_hz: f64, col: usize) -> f64 {
    let row = t
        .rows
        .iter()
        .find(|r| matches!(r[0], Cell::Number { value, .. } if (value - band_hz).abs() < 1e-6))
        .unwrap_or_else(|| panic!("no {band_hz} Hz band"));
    match row[col] {
        Cell::Number { value, .. } => value,
        _ => f64::NAN,
    }
}

/// 2 m/s² at 100 Hz: velocity amplitude 2/(2π·100) m/s, rms /√2, level re 5e-8 m/s.
#[test]
fn a_sine_gives_its_closed_form_level_in_its_band_only() {
    let dir = tempfile::tempdir().unwrap();
    let a: Vec<f64> = (0..16_000)
        .map(|k| 2.0 * (std::f64::consts::TAU * 100.0 * k as f64 / FS).sin())
        .collect();
    write_record(dir.path(), "train.csv", &[("rail", a)]);
    let b = run(
        dir.path(),
        "  vibration = vibration_record(\"train.csv\")\n",
    )
    .unwrap();
    let t = bands(&b);
    let v_rms = 2.0 / (std::f64::consts::TAU * 100.0) / 2f64.sqrt();
    let expected = 20.0 * (v_rms / 5e-8).log10();
    let got = level(t, 100.0, 3);
    assert!(
        (got - expected).abs() < 0.1,
        "100 Hz band {got} dB vs {expected:.2} dB"
    );
    for other in [63.0, 80.0, 125.0, 160.0] {
        assert!(
            level(t, other, 3) < expected - 40.0,
            "{other} Hz band holds no sine"
        );
    }
    let top = t.rows.last().map(|r| r[0].render()).unwrap();
    assert_eq!(
        top, "4000.0",
        "the highest band the 10 kHz sampling holds below 5 kHz"
    );
}

/// A free mass m under any force has a = F/m, so the velocity per unit force is 1/(2π·f·m) and
/// its band average over a base-10 band is 1/(2π·m·f_c) exactly (f_c² = f_lo·f_hi).
#[test]
fn a_hammer_on_a_free_mass_gives_its_mobility() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let force: Vec<f64> = (0..40_000)
        .map(|_| 1e4 * (((rng.next_u64() >> 11) as f64) / (1u64 << 53) as f64 - 0.5))
        .collect();
    let m = 500.0;
    let a: Vec<f64> = force.iter().map(|f| f / m).collect();
    write_record(dir.path(), "hammer.csv", &[("rail", a), ("force_n", force)]);
    let b = run(
        dir.path(),
        "  vibration = [vibration_record(\"hammer.csv\", hammer = \"force_n\")]\n",
    )
    .unwrap();
    let t = bands(&b);
    assert_eq!(
        t.columns.len(),
        4,
        "one accelerometer; the force is not a channel"
    );
    for (band, x) in [(16.0, -18.0), (100.0, -10.0), (1000.0, 0.0), (2500.0, 4.0)] {
        let fc = 1000.0 * 10f64.powf(x / 10.0);
        let expected = 20.0 * ((1.0 / (std::f64::consts::TAU * m * fc)) / 5e-11).log10();
        let got = level(t, band, 3);
        assert!(
            (got - expected).abs() < 0.2,
            "{band} Hz: {got} dB vs {expected:.2} dB"
        );
    }
}

#[test]
fn vibration_records_refuse_what_they_cannot_analyse() {
    let dir = tempfile::tempdir().unwrap();
    write_record(dir.path(), "short.csv", &[("rail", vec![0.1; 4000])]);
    let err = run(
        dir.path(),
        "  vibration = vibration_record(\"short.csv\")\n",
    )
    .unwrap_err();
    assert!(
        err.contains("record_too_short") && err.contains("1.25 Hz bin"),
        "{err}"
    );
    let err = run(
        dir.path(),
        "  vibration = vibration_record(\"short.csv\", hammer = \"force\")\n",
    )
    .unwrap_err();
    assert!(err.contains("no hammer column `force`"), "{err}");
}
