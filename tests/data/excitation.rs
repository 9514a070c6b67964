//! MBS excitation table (FORMATS.md §3): the writer reproduces the dissertation's sample rows
//! byte for byte, and writer → reader round-trips a profile to the written precision.

use dvti::data::excitation::{
    parse_excitation, write_excitation, ExcitationError, ExcitationFormat, ExcitationTable,
    LengthUnit,
};
use dvti::data::DataErrorKind;

/// The first rows of the dissertation's export (appendix, "direct importable" sheet), mm/mrad.
const SAMPLE_ROWS: [[f64; 5]; 5] = [
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [0.01, -0.00025889, 0.00678842, 0.00191452, -0.18],
    [0.02, -0.00053079, 0.01360917, 0.00226263, -0.19],
    [0.03, -0.00081565, 0.02041826, 0.00252022, -0.19],
    [0.04, -0.00111343, 0.02716989, 0.00235314, -0.19],
];

fn sample_table() -> ExcitationTable {
    let mut t = ExcitationTable::default();
    for r in SAMPLE_ROWS {
        t.s_m.push(r[0]);
        t.lateral_m.push(r[1] * 1e-3);
        t.vertical_m.push(r[2] * 1e-3);
        t.cross_level_rad.push(r[3] * 1e-3);
        t.gauge_m.push(r[4] * 1e-3);
    }
    t
}

/// Written from SI values, the rows read exactly as the dissertation's sample (mm, mrad).
#[test]
fn writer_reproduces_the_dissertation_sample() {
    let text = write_excitation(&sample_table(), &ExcitationFormat::default()).unwrap();
    let expected = "header.begin\n\
                    data.type=1\n\
                    data.par(1)=1.0\n\
                    ! units: s [m], Delta-y [mm], Delta-z [mm], Delta-phi [mrad], Delta-g [mm]\n\
                    header.end\n\
                    !s Delta-y Delta-z Delta-phi Delta-g\n\
                    0 0 0 0 0\n\
                    0.01 -0.00025889 0.00678842 0.00191452 -0.18\n\
                    0.02 -0.00053079 0.01360917 0.00226263 -0.19\n\
                    0.03 -0.00081565 0.02041826 0.00252022 -0.19\n\
                    0.04 -0.00111343 0.02716989 0.00235314 -0.19\n";
    assert_eq!(text, expected);
}

/// A 20 m profile (two wavelengths, vertical and lateral) at 0.01 m with s built by repeated
/// addition (so float drift is present), written in mm and in m and read back. Error bound:
/// half a unit of the 8th decimal of the file unit (5e-12 m in mm files, 5e-9 m in m files).
#[test]
fn round_trip_in_mm_and_m() {
    let n = 2001;
    let mut t = ExcitationTable::default();
    let mut s = 0.0;
    for _ in 0..n {
        t.s_m.push(s);
        t.vertical_m
            .push(1.5e-3 * (2.0 * std::f64::consts::PI * s / 7.3).sin());
        t.lateral_m
            .push(-0.8e-3 * (2.0 * std::f64::consts::PI * s / 19.1).cos());
        t.cross_level_rad.push(2e-3 * (s / 3.0).sin());
        t.gauge_m.push(0.2e-3 * (s / 5.0).cos());
        s += 0.01;
    }
    for (unit, bound) in [(LengthUnit::Mm, 5e-12), (LengthUnit::M, 5e-9)] {
        let format = ExcitationFormat {
            length_unit: unit,
            ..Default::default()
        };
        let text = write_excitation(&t, &format).unwrap();
        let back = parse_excitation("rt.txt", text.as_bytes(), None).unwrap();
        assert_eq!(back.length_unit, unit);
        assert!(back.unit_from_header);
        assert_eq!(back.header.get("data.type").map(String::as_str), Some("1"));
        assert_eq!(back.table.s_m.len(), n);
        let max_err = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        assert!(
            max_err(&back.table.vertical_m, &t.vertical_m) <= bound,
            "{unit:?} z"
        );
        assert!(
            max_err(&back.table.lateral_m, &t.lateral_m) <= bound,
            "{unit:?} y"
        );
        // s to 1e-9 m; phi and g are written in mrad and mm: 5e-12 rad / m.
        assert!(max_err(&back.table.s_m, &t.s_m) <= 5e-10);
        assert!(max_err(&back.table.cross_level_rad, &t.cross_level_rad) <= 5e-12);
        assert!(max_err(&back.table.gauge_m, &t.gauge_m) <= 5e-12);
        // Writing what was read gives the same text (the format is a fixed point).
        assert_eq!(write_excitation(&back.table, &format).unwrap(), text);
    }
}

/// The dissertation's own file states no unit: read with the declared default, or refused.
#[test]
fn file_without_unit_needs_a_declared_default() {
    let text = "header.begin\r\ndata.type=1\r\ndata.par(1)=1.0\r\nheader.end\r\n\r\n\
                !s Delta-y Delta-z Delta-phi Delta-g\r\n0 0 0 0 0\r\n\
                0.01\t-0.00025889\t0.00678842\t0.00191452\t-0.18\r\n";
    let f = parse_excitation("sample.txt", text.as_bytes(), Some(LengthUnit::Mm)).unwrap();
    assert!(!f.unit_from_header);
    assert!((f.table.vertical_m[1] - 0.00678842e-3).abs() < 1e-18);
    assert!((f.table.cross_level_rad[1] - 0.00191452e-3).abs() < 1e-18);
    assert!((f.table.gauge_m[1] + 0.18e-3).abs() < 1e-18);
    let e = parse_excitation("sample.txt", text.as_bytes(), None).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::MissingLine);
    assert_eq!(e.line(), Some(1));
}

/// Bad files name the line.
#[test]
fn reader_errors() {
    let head = "header.begin\n! units: s [m], Delta-y [mm], Delta-z [mm]\nheader.end\n";
    let err = |t: &str| parse_excitation("x.txt", t.as_bytes(), None).unwrap_err();
    let e = err("data.type=1\n");
    assert_eq!((e.kind(), e.line()), (DataErrorKind::MissingLine, Some(1)));
    let e = err("header.begin\ndata.type=1\n0 0 0 0 0\n");
    assert_eq!(e.kind(), DataErrorKind::MissingLine);
    let e = err(&format!("{head}0 0 0 0\n"));
    assert_eq!(
        (e.kind(), e.line()),
        (DataErrorKind::MissingColumn, Some(4))
    );
    let e = err(&format!("{head}0 0 0 0 0\n0.01 0 x 0 0\n"));
    assert_eq!(
        (e.kind(), e.line(), e.column()),
        (DataErrorKind::NotANumber, Some(5), Some(8))
    );
    let e = err(&format!("{head}0.01 0 0 0 0\n0.01 0 0 0 0\n"));
    assert_eq!(
        (e.kind(), e.line()),
        (DataErrorKind::NotIncreasing, Some(5))
    );
    let e = err(&format!(
        "{head}!s Delta-z Delta-y Delta-phi Delta-g\n0 0 0 0 0\n"
    ));
    assert_eq!(e.kind(), DataErrorKind::UnexpectedColumn);
    let e =
        err("header.begin\n! units: s [m], Delta-y [in], Delta-z [in]\nheader.end\n0 0 0 0 0\n");
    assert_eq!((e.kind(), e.line()), (DataErrorKind::BadValue, Some(2)));
    let e = err(head);
    assert_eq!(e.kind(), DataErrorKind::Empty);
}

/// The writer refuses tables it cannot write faithfully.
#[test]
fn writer_errors() {
    let f = ExcitationFormat::default();
    assert_eq!(
        write_excitation(&ExcitationTable::default(), &f),
        Err(ExcitationError::Empty)
    );
    let mut t = sample_table();
    t.vertical_m[2] = f64::NAN;
    assert!(matches!(
        write_excitation(&t, &f),
        Err(ExcitationError::NotFinite {
            column: "Delta-z",
            row: 2,
            ..
        })
    ));
    let mut t = sample_table();
    t.s_m[3] = 0.035;
    assert!(matches!(
        write_excitation(&t, &f),
        Err(ExcitationError::Step { row: 2, .. })
    ));
    let mut t = sample_table();
    t.gauge_m.pop();
    assert!(matches!(
        write_excitation(&t, &f),
        Err(ExcitationError::Length {
            column: "Delta-g",
            ..
        })
    ));
    let bad = ExcitationFormat {
        step_m: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        write_excitation(&sample_table(), &bad),
        Err(ExcitationError::Format(_))
    ));
}
