//! The wheel-load series reader: the dvti export and a plain measured file are read, and
//! every malformed file gets a diagnostic at its line and column.

use dvti::data::{parse_wheel_load, DataErrorKind};

fn series(rows: usize, dt: f64) -> String {
    let mut s = String::from("# a measured wheel\nt_s,x_m,ws1.right_kn,ws1.right_raw_kn\n");
    for i in 0..rows {
        let t = i as f64 * dt;
        s.push_str(&format!(
            "{t:.6},{:.4},{:.4},{:.4}\n",
            6.0 + 20.0 * t,
            100.0 + t,
            101.0 + t
        ));
    }
    s
}

#[test]
fn reads_the_filtered_or_the_raw_column() {
    let text = series(80, 1e-4);
    let f = parse_wheel_load("w.csv", text.as_bytes(), "ws1.right", true).unwrap();
    assert_eq!(f.column, "ws1.right_kn");
    assert_eq!(f.load_n.len(), 80);
    // Reference: 1/dt = 10 kHz, exact to the 1 µs printing of t_s.
    assert!(
        (f.sample_rate_hz - 1e4).abs() < 1e-6,
        "{}",
        f.sample_rate_hz
    );
    assert!((f.load_n[0] - 100e3).abs() < 1e-9);
    let r = parse_wheel_load("w.csv", text.as_bytes(), "ws1.right", false).unwrap();
    assert_eq!(r.column, "ws1.right_raw_kn");
    assert!((r.load_n[0] - 101e3).abs() < 1e-9);
}

#[test]
fn a_single_load_column_may_be_called_wheel_load_kn() {
    let mut s = String::from("t_s,wheel_load_kn\n");
    for i in 0..64 {
        s.push_str(&format!("{:.4},{}\n", i as f64 * 0.002, 100 + i));
    }
    let f = parse_wheel_load("m.csv", s.as_bytes(), "any", true).unwrap();
    assert_eq!(f.column, "wheel_load_kn");
    assert!((f.sample_rate_hz - 500.0).abs() < 1e-9);
}

#[test]
fn a_missing_wheel_column_suggests_the_closest() {
    let text = series(40, 1e-4);
    let e = parse_wheel_load("w.csv", text.as_bytes(), "ws1.rigth", true).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::MissingColumn);
    assert_eq!(e.line(), Some(2));
    assert!(e.message().contains("ws1.rigth_kn"), "{}", e.message());
    assert!(
        e.help_text().unwrap().contains("ws1.right_kn"),
        "{:?}",
        e.help_text()
    );
}

#[test]
fn a_malformed_row_is_reported_at_its_line_and_column() {
    let text = series(40, 1e-4).replace("100.0010,", "10o.0010,");
    let e = parse_wheel_load("w.csv", text.as_bytes(), "ws1.right", true).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::NotANumber);
    // Header on line 2, first sample on line 3: t = 0.001 s is sample 10, line 13.
    assert_eq!(e.line(), Some(13));
    assert_eq!(e.column(), Some(17));
}

#[test]
fn a_gap_in_the_time_column_is_an_error() {
    let mut text = series(40, 1e-4);
    text = text.replace("0.002000,", "0.002500,");
    let e = parse_wheel_load("w.csv", text.as_bytes(), "ws1.right", true).unwrap_err();
    assert!(
        matches!(
            e.kind(),
            DataErrorKind::BadStep | DataErrorKind::NotIncreasing
        ),
        "{e}"
    );
    assert!(e.line().is_some());
}

#[test]
fn too_short_or_empty_files_are_errors() {
    let e = parse_wheel_load("w.csv", series(5, 1e-4).as_bytes(), "ws1.right", true).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Empty);
    let e = parse_wheel_load("w.csv", b"# nothing\n", "ws1.right", true).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Empty);
}
