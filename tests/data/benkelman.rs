//! Benkelman deflection-line reader (FORMATS.md §1): the four real files, tolerated
//! variations, and one test per kind of bad input with its exact line and column.

use dvti::data::{parse_benkelman, read_benkelman, DataError, DataErrorKind};
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::path::Path;

const DATA: &str = "../shared/data";

fn data_path(name: &str) -> std::path::PathBuf {
    // The shared data sits beside the checkout (`/work/shared`), as CI lays it out.
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DATA).join(name)
}

fn render(e: &DataError) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut out, e)
        .expect("rendering into a String cannot fail");
    out
}

fn parse_err(text: &str) -> DataError {
    match parse_benkelman("bad.csv", text.as_bytes()) {
        Ok(d) => panic!("expected an error, got {} rows", d.rows.len()),
        Err(e) => e,
    }
}

/// Reads a fixture under its repository-relative name (stable in snapshots).
fn fixture_err(name: &str) -> DataError {
    let rel = format!("tests/fixtures/data/{name}");
    let bytes = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel)).unwrap();
    match parse_benkelman(&rel, &bytes) {
        Ok(d) => panic!("{rel}: expected an error, got {} rows", d.rows.len()),
        Err(e) => e,
    }
}

/// The real appendix files read completely: row counts from data/README.md
/// (639 / 639 / 414 / 234 values) and the seat ranges it states.
#[test]
fn real_files_read_with_documented_row_counts() {
    let cases = [
        ("section3_field_side.csv", 639, 75, (1, 149)),
        ("section3_inside.csv", 639, 75, (2, 150)),
        ("section4_field_side.csv", 414, 50, (1, 99)),
        ("section4_inside.csv", 234, 50, (2, 100)),
    ];
    for (name, rows, seats, (lo, hi)) in cases {
        let d = read_benkelman(&data_path(name)).unwrap_or_else(|e| panic!("{}", render(&e)));
        assert_eq!(d.rows.len(), rows, "{name}: row count");
        let loaded = d.loaded_seats();
        assert_eq!(loaded.len(), seats, "{name}: number of loaded seats");
        assert_eq!(
            (loaded[0], loaded[loaded.len() - 1]),
            (lo, hi),
            "{name}: seat range"
        );
        assert!(!d.has_wheel_load, "{name}: no wheel_load_kn column");
        assert!(d.comments[0].starts_with("Benkelman beam deflection lines"));
        // SI conversion: every offset is a multiple of the 0.6 m spacing, deflections are a few
        // mm at most (converted to m).
        for r in &d.rows {
            let k = r.offset_m / 0.6;
            assert!(
                (k - k.round()).abs() < 1e-9,
                "{name}:{}: offset {}",
                r.line,
                r.offset_m
            );
            assert!(
                r.deflection_m.abs() < 5e-3,
                "{name}:{}: deflection in m",
                r.line
            );
        }
    }
}

/// The first data row of section 3 field side is `1,1,0.0,0.92` on line 7.
#[test]
fn values_are_converted_to_si() {
    let d = read_benkelman(&data_path("section3_field_side.csv")).unwrap();
    let r = &d.rows[0];
    assert_eq!((r.loaded_seat, r.measured_seat, r.line), (1, 1, 7));
    assert_eq!(r.offset_m, 0.0);
    assert!((r.deflection_m - 0.92e-3).abs() < 1e-15);
    assert_eq!(r.wheel_load_n, None);
}

/// BOM, CRLF, trailing blanks, blank lines and reordered columns are all tolerated, and the
/// optional `wheel_load_kn` column is read in N.
#[test]
fn tolerates_bom_crlf_trailing_spaces_and_column_order() {
    let text =
        "\u{feff}# c\r\nmeasured_seat , loaded_seat,offset_m,deflection_mm,wheel_load_kn  \r\n\
                \r\n2,2,0.0,1.71 ,85\r\n4, 2,0.6,1.24\t,85\r\n2,2,0.0,1.95,100\r\n";
    let d = parse_benkelman("ok.csv", text.as_bytes()).unwrap_or_else(|e| panic!("{}", render(&e)));
    assert_eq!(d.rows.len(), 3);
    assert!(d.has_wheel_load);
    assert_eq!((d.rows[1].loaded_seat, d.rows[1].measured_seat), (2, 4));
    assert_eq!(d.rows[1].line, 5);
    assert_eq!(d.rows[0].wheel_load_n, Some(85_000.0));
    assert_eq!(d.wheel_loads_n(), vec![85_000.0, 100_000.0]);
    // Same seats at another load level are not duplicates.
    assert!((d.rows[2].deflection_m - 1.95e-3).abs() < 1e-15);
}

/// Each kind of bad input names its file:line:column (the column counts characters, 1-based).
#[test]
fn bad_input_names_line_and_column() {
    let cases: [(&str, DataErrorKind, usize, usize); 7] = [
        // Header lacks deflection_mm: reported at the end of the header line.
        ("loaded_seat,measured_seat,offset_m\n1,1,0.0\n", DataErrorKind::MissingColumn, 1, 35),
        // A row one value short.
        ("loaded_seat,measured_seat,offset_m,deflection_mm\n1,1,0.0\n", DataErrorKind::MissingColumn, 2, 8),
        // `l.24` (letter l) in deflection_mm, column 9 of line 3.
        ("loaded_seat,measured_seat,offset_m,deflection_mm\n2,2,0.0,1.71\n2,4,0.6,l.24\n", DataErrorKind::NotANumber, 3, 9),
        // Seat number 4.5.
        ("loaded_seat,measured_seat,offset_m,deflection_mm\n2,4.5,0.6,1.0\n", DataErrorKind::NotAnInteger, 2, 3),
        // Duplicate (2,4): the second occurrence on line 4, whole line labelled.
        ("loaded_seat,measured_seat,offset_m,deflection_mm\n2,4,0.6,1.24\n2,2,0,1.7\n2,4,0.6,1.25\n", DataErrorKind::DuplicateRow, 4, 1),
        // Seat 5 is on the odd rail, loaded seat 2 on the even one.
        ("loaded_seat,measured_seat,offset_m,deflection_mm\n2,5,0.6,1.24\n", DataErrorKind::WrongRail, 2, 3),
        // Negative offset.
        ("loaded_seat,measured_seat,offset_m,deflection_mm\n3,1,-0.6,0.55\n", DataErrorKind::OutOfRange, 2, 5),
    ];
    for (text, kind, line, column) in cases {
        let e = parse_err(text);
        assert_eq!(e.kind(), kind, "{text:?}: {e}");
        assert_eq!(
            (e.line(), e.column()),
            (Some(line), Some(column)),
            "{text:?}: {e}"
        );
        assert!(
            e.to_string()
                .starts_with(&format!("bad.csv:{line}:{column}: ")),
            "{e}"
        );
        assert!(e.help_text().is_some(), "{e}: every error has a help line");
    }
}

/// Empty files and files with only comments are errors, not empty data.
#[test]
fn empty_files_are_errors() {
    for text in [
        "",
        "# only a comment\n",
        "\n\n",
        "loaded_seat,measured_seat,offset_m,deflection_mm\n",
    ] {
        assert_eq!(parse_err(text).kind(), DataErrorKind::Empty, "{text:?}");
    }
}

/// A file that does not exist is an I/O error naming the path.
#[test]
fn missing_file_is_io_error() {
    let e = read_benkelman(Path::new("/nonexistent/deflection.csv")).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Io);
    assert!(
        e.to_string()
            .starts_with("/nonexistent/deflection.csv: cannot read"),
        "{e}"
    );
}

/// All problems of a file are listed (up to 10), the first one primary.
#[test]
fn several_problems_are_collected() {
    let e = fixture_err("benkelman_several.csv");
    let kinds: Vec<_> = e.all().map(|p| (p.kind(), p.line())).collect();
    assert_eq!(
        kinds,
        vec![
            (DataErrorKind::MissingColumn, Some(3)),
            (DataErrorKind::NotANumber, Some(4)),
            (DataErrorKind::WrongRail, Some(5)),
        ]
    );
}

/// A later check (e.g. in the FEM crate) can point back at the row's line.
#[test]
fn row_error_points_at_the_rows_line() {
    let d = read_benkelman(&data_path("section4_inside.csv")).unwrap();
    let e = d.row_error(3, "seat 8 does not fit the section", None);
    assert_eq!(e.line(), Some(d.rows[3].line));
    assert_eq!(e.column(), Some(1));
}

/// What an engineer sees, for each fixture (no-colour theme).
#[test]
fn diagnostics_snapshots() {
    for name in [
        "benkelman_missing_column.csv",
        "benkelman_field_count.csv",
        "benkelman_not_a_number.csv",
        "benkelman_duplicate_row.csv",
        "benkelman_wrong_rail.csv",
        "benkelman_negative_offset.csv",
        "benkelman_unexpected_column.csv",
        "benkelman_several.csv",
    ] {
        let e = fixture_err(name);
        insta::assert_snapshot!(name.trim_end_matches(".csv"), render(&e));
    }
}

/// The wheel load of each reading: declared by the scenario, or per row from the file, where a
/// declared load selects one load level.
#[test]
fn wheel_load_resolution() {
    let d = read_benkelman(&data_path("section3_inside.csv")).unwrap();
    assert!(
        d.rows_at_load(None).is_err(),
        "no column and nothing declared"
    );
    let rows = d.rows_at_load(Some(85e3)).unwrap();
    assert_eq!(rows.len(), 639);
    assert!(rows.iter().all(|r| r.wheel_load_n == Some(85e3)));
    assert!(d.rows_at_load(Some(-1.0)).is_err());
    let two_levels = "loaded_seat,measured_seat,offset_m,deflection_mm,wheel_load_kn\n\
                      2,2,0,1.71,85\n2,4,0.6,1.24,85\n2,2,0,2.0,100\n";
    let d = parse_benkelman("two.csv", two_levels.as_bytes()).unwrap();
    assert_eq!(d.rows_at_load(None).unwrap().len(), 3);
    assert_eq!(d.rows_at_load(Some(85e3)).unwrap().len(), 2);
    let e = d.rows_at_load(Some(90e3)).unwrap_err();
    assert_eq!(
        e.help_text(),
        Some("the file holds the load levels 85 kN, 100 kN")
    );
}
