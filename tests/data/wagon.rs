//! Track-recording-wagon export reader (FORMATS.md §2), on the dissertation's own sample rows
//! (User Instruction 1) in every variant the field produces, and on each kind of bad input.

use dvti::data::wagon::{parse_wagon, Radius, WagonChannel};
use dvti::data::{DataError, DataErrorKind};
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::path::Path;

fn fixture(name: &str) -> (String, Vec<u8>) {
    let rel = format!("tests/fixtures/data/{name}");
    let bytes = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel)).unwrap();
    (rel, bytes)
}

fn render(e: &DataError) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut out, e)
        .expect("rendering into a String cannot fail");
    out
}

fn fixture_err(name: &str) -> DataError {
    let (rel, bytes) = fixture(name);
    match parse_wagon(&rel, &bytes) {
        Ok(d) => panic!("{rel}: expected an error, got {} samples", d.len()),
        Err(e) => e,
    }
}

/// The sample rows of the dissertation's appendix, converted to SI: mm → m for the chord
/// signals, ‰ → m/m for the gradient, `>5000` as a bound.
#[test]
fn reads_the_dissertation_sample() {
    let (rel, bytes) = fixture("wagon_obb11lr.csv");
    let d = parse_wagon(&rel, &bytes).unwrap_or_else(|e| panic!("{}", render(&e)));
    assert_eq!(d.len(), 8);
    assert_eq!(d.header.track.as_deref(), Some("Leftrail"));
    assert_eq!(d.header.date.as_deref(), Some("22.07.2014"));
    assert_eq!(
        d.header.file.as_deref(),
        Some(r"C:\Program Files (x86)\VP\Data\obb11lr.CLS")
    );
    assert_eq!(d.header.start_km, Some(0.0));
    // Unknown keys are kept, in key order.
    let other: Vec<_> = d
        .header
        .other
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    assert_eq!(other, vec![("Gleisbezug", "0"), ("Kilometrierung", "0")]);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(d.position_m[7], 0.07));
    assert!(close(d.lateral_versine_m[0], -1.68e-3));
    assert!(close(d.gauge_m[0], 1.43657));
    assert!(close(d.cross_level_m[0], 2.88e-3));
    assert!(close(d.twist_m[0], 0.26e-3));
    assert!(close(d.chord_a1_m[0], -29.5e-3));
    assert!(close(d.chord_a2_m[7], 27.5e-3));
    assert!(close(d.gradient[0], 0.546e-3));
    assert_eq!(d.radius[0], Radius::GreaterThan(5000.0));
    assert_eq!(d.radius[1], Radius::Value(3425.0));
    assert_eq!(d.channel(WagonChannel::A1), &d.chord_a1_m[..]);
    assert_eq!(d.line[0], 14);
    // 0.01 m grid: mean step 0.01 m, deviation at the level of decimal rounding only.
    assert!(close(d.mean_step_m().unwrap(), 0.01));
    assert!(d.max_step_deviation_m() < 1e-12);
}

/// Tab separators, CRLF line ends, Windows-1252 umlauts, UTF-16 ("Unicode text") and ASCII
/// spellings of the column names all give the same data.
#[test]
fn field_variants_read_identically() {
    let (rel, bytes) = fixture("wagon_obb11lr.csv");
    let text = String::from_utf8(bytes.clone()).unwrap();
    let reference = parse_wagon(&rel, &bytes).unwrap();
    let tabs = text.replace(';', "\t");
    let crlf = text.replace('\n', "\r\n");
    let ascii = text
        .replace("Pfeilhöhe", "Pfeilhoehe")
        .replace("Querhöhe", "QUERHOEHE");
    let cp1252: Vec<u8> = text
        .chars()
        .map(|c| u8::try_from(u32::from(c)).unwrap())
        .collect();
    let mut utf16 = vec![0xff, 0xfe];
    utf16.extend(tabs.encode_utf16().flat_map(u16::to_le_bytes));
    for (what, variant) in [
        ("tabs", tabs.clone().into_bytes()),
        ("crlf", crlf.into_bytes()),
        ("ascii names", ascii.into_bytes()),
        ("windows-1252", cp1252),
        ("utf-16le", utf16),
    ] {
        let d = parse_wagon(what, &variant).unwrap_or_else(|e| panic!("{what}: {}", render(&e)));
        assert_eq!(d.chord_a1_m, reference.chord_a1_m, "{what}");
        assert_eq!(d.lateral_versine_m, reference.lateral_versine_m, "{what}");
        assert_eq!(d.radius, reference.radius, "{what}");
        assert_eq!(d.header.other, reference.header.other, "{what}");
    }
}

/// Radius cells: numbers, bounds either way, and other text are all kept.
#[test]
fn radius_text_values_are_typed() {
    let (_, bytes) = fixture("wagon_obb11lr.csv");
    let text = String::from_utf8(bytes).unwrap();
    let text = text
        .replace(";3425\n", ";<-800\n")
        .replace(";3432\n4;", ";gerade\n4;")
        .replace(
            "4;0.03;-3.64;1436.38;3.62;1.12;-28;24.4;-1.97;3432",
            "4;0.03;-3.64;1436.38;3.62;1.12;-28;24.4;-1.97;",
        );
    let d = parse_wagon("r.csv", text.as_bytes()).unwrap_or_else(|e| panic!("{}", render(&e)));
    assert_eq!(d.radius[1], Radius::LessThan(-800.0));
    assert_eq!(d.radius[2], Radius::Text("gerade".into()));
    assert_eq!(d.radius[3], Radius::Missing);
}

/// Each kind of bad input names its line (and column).
#[test]
fn bad_input_names_the_line() {
    let cases = [
        // The `@` line is missing: reported on the first data row, line 13.
        ("wagon_missing_at.csv", DataErrorKind::MissingLine, 13, 1),
        // `Verwindnug`: unexpected column at line 12, column 36 (characters, ö counts once).
        (
            "wagon_unexpected_column.csv",
            DataErrorKind::UnexpectedColumn,
            12,
            36,
        ),
        // `24,4`: a decimal comma in A2 of sample 3.
        ("wagon_not_a_number.csv", DataErrorKind::NotANumber, 16, 36),
        // Count 8, seven rows: the count field on the column line.
        ("wagon_row_count.csv", DataErrorKind::RowCount, 12, 1),
    ];
    for (name, kind, line, column) in cases {
        let e = fixture_err(name);
        assert_eq!(e.kind(), kind, "{name}: {e}");
        assert_eq!(
            (e.line(), e.column()),
            (Some(line), Some(column)),
            "{name}: {e}"
        );
        assert!(e.help_text().is_some());
    }
}

/// Structural damage that is not one of the fixtures.
#[test]
fn structural_errors() {
    let (_, bytes) = fixture("wagon_obb11lr.csv");
    let text = String::from_utf8(bytes).unwrap();
    let kind = |t: &str| parse_wagon("w.csv", t.as_bytes()).unwrap_err().kind();
    // No column line at all.
    assert_eq!(
        kind("Datei;x\nGleis;Leftrail\n"),
        DataErrorKind::MissingLine
    );
    // A missing column.
    assert_eq!(
        kind(&text.replace(";Radius", "")),
        DataErrorKind::MissingColumn
    );
    // Sample numbers must count up by one.
    assert_eq!(
        kind(&text.replace("\n5;0.04", "\n6;0.04")),
        DataErrorKind::NotIncreasing
    );
    // Positions must increase.
    assert_eq!(
        kind(&text.replace("5;0.04", "5;0.03")),
        DataErrorKind::NotIncreasing
    );
    // A comma-separated row is recognised and explained.
    let e = parse_wagon(
        "w.csv",
        text.replace(
            "8;0.07;-3.62;1436.39;2.75;0.13;-28;27.5;-0.273;3448",
            "8,0.07,-3.62",
        )
        .as_bytes(),
    )
    .unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::MissingColumn);
    assert!(e.help_text().unwrap().contains("separator"), "{e}");
    // A non-number start chainage.
    assert_eq!(
        kind(&text.replace("Start-KM;0", "Start-KM;km 0")),
        DataErrorKind::NotANumber
    );
    // No data after `@`.
    let head: String = text.lines().take(13).map(|l| format!("{l}\n")).collect();
    assert_eq!(kind(&head), DataErrorKind::Empty);
}

/// What an engineer sees, for each fixture (no-colour theme).
#[test]
fn diagnostics_snapshots() {
    for name in [
        "wagon_missing_at.csv",
        "wagon_unexpected_column.csv",
        "wagon_not_a_number.csv",
        "wagon_row_count.csv",
    ] {
        insta::assert_snapshot!(name.trim_end_matches(".csv"), render(&fixture_err(name)));
    }
}

/// A file of the real export's size (15 446 samples, 154.45 m at 0.01 m) reads completely,
/// with a known chord signal: A1 = 2 mm·sin(2πx/12 m), written with 2 decimals as the wagon
/// does, so read back within 0.005 mm.
#[test]
fn full_size_export_reads_completely() {
    let n: u32 = 15_446;
    let mut text = String::from("Datei;C:\\VP\\Data\\long.CLS\nGleis;Leftrail\nStart-KM;109.4\n");
    text.push_str(&format!(
        "{n};Position;Pfeilhöhe;Spur;Querhöhe;Verwindung;A1;A2;Gradient;Radius\n@\n"
    ));
    let a1 = |x: f64| 2.0 * (2.0 * std::f64::consts::PI * x / 12.0).sin();
    for i in 0..n {
        let x = f64::from(i) * 0.01;
        text.push_str(&format!(
            "{};{x:.2};0.5;1435.2;1.0;0.1;{:.2};{:.2};0.1;>5000\n",
            i + 1,
            a1(x),
            -a1(x)
        ));
    }
    let d = parse_wagon("long.csv", text.as_bytes()).unwrap_or_else(|e| panic!("{}", render(&e)));
    assert_eq!(d.len(), n as usize);
    assert_eq!(d.header.start_km, Some(109.4));
    assert!((d.position_m[d.len() - 1] - 154.45).abs() < 1e-9);
    let max_err = d
        .position_m
        .iter()
        .zip(&d.chord_a1_m)
        .map(|(x, v)| (v - a1(*x) * 1e-3).abs())
        .fold(0.0, f64::max);
    assert!(max_err <= 0.005e-3 + 1e-12, "max A1 error {max_err} m");
    assert!(d
        .chord_a2_m
        .iter()
        .zip(&d.chord_a1_m)
        .all(|(a, b)| (a + b).abs() < 1e-12));
}
