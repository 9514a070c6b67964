//! Bad input through the stiffness stage: malformed rows come back as file:line:column data
//! errors (from the reader, and from the FEM crate's point checks mapped back to their row),
//! seats that do not fit the declared section are an error, and tracks without seat count.

use crate::static_support as sup;
use crate::static_support::run;
use dvti::data::DataErrorKind;
use dvti::exec::stiffness::calibrated_track;
use dvti::exec::{ExecError, StageCtx};
use dvti::ir::Spacing;
use std::io::Write;

/// A track calibrated (least squares) against a temporary file with `text`.
fn with_file(text: &str, wheel_load: Option<f64>) -> (tempfile::NamedTempFile, dvti::ir::Track) {
    let mut f = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
    f.write_all(text.as_bytes()).unwrap();
    let path = f.path().to_string_lossy().into_owned();
    let track = dvti::ir::Track {
        name: "t".into(),
        stiffness: Some(sup::benkelman(&path, wheel_load)),
        calibration: Some(sup::least_squares()),
        boundary_seats: 3,
        ..sup::ballasted()
    };
    (f, track)
}

const HEADER: &str = "# test file\nloaded_seat,measured_seat,offset_m,deflection_mm\n";

/// Three loaded seats with lines of four readings (a valid little file).
fn lines() -> String {
    let mut s = String::from(HEADER);
    for seat in [2, 4, 6] {
        for (k, d) in [(0, 1.0), (1, 0.7), (2, 0.3), (3, 0.05)] {
            s.push_str(&format!(
                "{seat},{},{:.1},{d}\n",
                seat + 2 * k,
                0.6 * k as f64
            ));
        }
    }
    s
}

#[test]
fn a_valid_small_file_calibrates() {
    let (_f, track) = with_file(&lines(), Some(85e3));
    let (t, c) = calibrated_track(&track, None, &mut StageCtx::default()).unwrap();
    let c = c.unwrap();
    // Seats 2…12 are on the rail (the lines reach seat 12): 6 section + 2 × 3 boundary seats.
    assert_eq!(c.seats.len(), 6);
    assert_eq!(t.n_seats(), 12);
    assert!(c.rms_residual < 0.05e-3, "{}", c.rms_residual);
}

#[test]
fn a_non_number_is_a_data_error_at_its_line_and_column() {
    let text = lines().replace("4,8,1.2,0.3", "4,8,1.2,0.3x");
    let (_f, track) = with_file(&text, Some(85e3));
    let e = sup::data_error(calibrated_track(&track, None, &mut StageCtx::default()).unwrap_err());
    assert_eq!(e.kind(), DataErrorKind::NotANumber);
    // Header is line 2; seat 4's third reading is data row 7 → line 9, column 9.
    assert_eq!((e.line(), e.column()), (Some(9), Some(9)), "{e}");
    assert!(e.to_string().contains(":9:9:"), "{e}");
}

/// The FEM crate checks offset = rail distance of the seats; its point index comes back as the
/// file's line (here on the second load level of a file with a `wheel_load_kn` column, so the
/// rows used are not the file's rows one to one).
#[test]
fn a_fem_point_error_points_at_the_file_row() {
    let mut text = String::from("loaded_seat,measured_seat,offset_m,deflection_mm,wheel_load_kn\n");
    for q in [60, 85] {
        for seat in [2, 4, 6] {
            for (k, d) in [(0, 1.0), (1, 0.7), (2, 0.3)] {
                let off = if q == 85 && seat == 4 && k == 2 {
                    0.6
                } else {
                    0.6 * k as f64
                };
                text.push_str(&format!("{seat},{},{off:.1},{d},{q}\n", seat + 2 * k));
            }
        }
    }
    let (_f, track) = with_file(&text, Some(85e3));
    let e = sup::data_error(calibrated_track(&track, None, &mut StageCtx::default()).unwrap_err());
    // Header line 1, 9 rows at 60 kN (lines 2–10), then seat 4's third reading at 85 kN: line 16.
    assert_eq!(e.line(), Some(16), "{e}");
    assert!(e.message().contains("offset"), "{e}");
}

#[test]
fn seats_beyond_the_section_are_an_error_at_the_first_such_row() {
    let track = dvti::ir::Track {
        seats: Some(20),
        ..sup::calibrated("section4_inside.csv", 85e3, sup::least_squares())
    };
    let e = sup::data_error(calibrated_track(&track, None, &mut StageCtx::default()).unwrap_err());
    assert!(e.message().contains("outside the section"), "{e}");
    assert!(e.message().contains("20 seats"), "{e}");
    assert!(e.help_text().unwrap_or("").contains("seats = 50"), "{e:?}");
    // The first reading of seat 42 or beyond in file order.
    let text = std::fs::read_to_string(format!("{}/section4_inside.csv", sup::DATA_DIR)).unwrap();
    let line = text
        .lines()
        .position(|l| {
            let f: Vec<i64> = l
                .split(',')
                .take(2)
                .filter_map(|v| v.parse().ok())
                .collect();
            f.len() == 2 && f.iter().any(|s| *s > 40)
        })
        .unwrap()
        + 1;
    assert_eq!(e.line(), Some(line), "{e}");
}

#[test]
fn a_file_shorter_than_the_section_is_an_error() {
    let track = dvti::ir::Track {
        seats: Some(60),
        ..sup::calibrated("section4_inside.csv", 85e3, sup::least_squares())
    };
    let e = calibrated_track(&track, None, &mut StageCtx::default()).unwrap_err();
    assert!(matches!(e, ExecError::Scenario(_)), "{e}");
    assert!(e.to_string().contains("covers 50 rail seats"), "{e}");
}

#[test]
fn declared_seat_count_equal_to_the_file_is_fine() {
    let track = dvti::ir::Track {
        seats: Some(50),
        ..sup::calibrated("section4_inside.csv", 85e3, sup::least_squares())
    };
    assert!(calibrated_track(&track, None, &mut StageCtx::default()).is_ok());
}

#[test]
fn a_missing_file_is_a_data_error() {
    let track = dvti::ir::Track {
        stiffness: Some(sup::benkelman("/nonexistent/deflections.csv", Some(85e3))),
        ..sup::ballasted()
    };
    let e = sup::data_error(calibrated_track(&track, None, &mut StageCtx::default()).unwrap_err());
    assert_eq!(e.kind(), DataErrorKind::Io);
}

#[test]
fn unequal_bays_cannot_be_calibrated() {
    let track = dvti::ir::Track {
        spacing: Spacing::Bays(vec![0.6, 0.65]),
        ..sup::calibrated("section4_inside.csv", 85e3, sup::least_squares())
    };
    let e = calibrated_track(&track, None, &mut StageCtx::default()).unwrap_err();
    assert!(e.to_string().contains("unequal bays"), "{e}");
}

#[test]
fn a_uniform_track_needs_a_seat_count() {
    let e = calibrated_track(&sup::ballasted(), None, &mut StageCtx::default()).unwrap_err();
    assert!(e.to_string().contains("neither `seats`"), "{e}");
    let track = dvti::ir::Track {
        seats: Some(30),
        spacing: Spacing::Uniform(0.6),
        ..sup::ballasted()
    };
    let out = run(&track, None, &[], &mut StageCtx::default()).unwrap();
    assert_eq!(out.track.n_seats(), 50);
    assert!(out.calibration.is_none());
    // Every seat as declared: pad 500 kN/mm in series with 45.5 kN/mm ballast.
    let c = 1.0 / (1.0 / 500e6 + 1.0 / (50e6 * 0.273 / 0.30));
    assert!((out.track.supports[7].total_stiffness() - c).abs() < 1e-6 * c);
}

/// Per-bay spacing is honoured for a uniform track (positions are cumulative bays).
#[test]
fn per_bay_spacing() {
    let track = dvti::ir::Track {
        spacing: Spacing::Bays(vec![0.6, 0.5, 0.7]),
        boundary_seats: 2,
        ..sup::ballasted()
    };
    let (t, _) = calibrated_track(&track, None, &mut StageCtx::default()).unwrap();
    let x: Vec<f64> = t.seat_x.iter().map(|x| (x * 1e6).round() / 1e6).collect();
    assert_eq!(x, vec![-1.2, -0.6, 0.0, 0.6, 1.1, 1.8, 2.5, 3.2]);
}
