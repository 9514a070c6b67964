//! Table 17 (THESIS.md) from the real Benkelman files, and the section-4 mat / no-mat split.
//!
//! Tolerances: the table prints mm to 2 decimals and CV to 1 decimal; "within rounding" means
//! |ours − printed| ≤ 0.005 mm (0.05 %). Two printed sds (0.08 for both mat rows) are 0.074 in
//! the data, which also gives the printed CVs (3.4, 3.7 %): those sds are asserted to 0.01 mm.

use crate::common;

use dvti_fem::benkelman::{section4, table17_stats, SeatFilter, Table17Stats};

/// (n, max, min, mean, sd, CV %) as printed in Table 17.
type Row = (usize, f64, f64, f64, f64, f64);

fn mm(s: &Table17Stats) -> (usize, f64, f64, f64, f64, f64) {
    (
        s.n,
        s.max * 1e3,
        s.min * 1e3,
        s.mean * 1e3,
        s.sd * 1e3,
        s.cv_percent,
    )
}

/// Asserts the chosen fields within rounding; `sd_tol` relaxes the sd where noted.
fn check(name: &str, s: &Table17Stats, row: Row, fields: &str, sd_tol: f64, mean_tol: f64) {
    let ours = mm(s);
    println!(
        "{name}: ours n {} max {:.3} min {:.3} mean {:.3} sd {:.4} cv {:.2} | table {row:?}",
        ours.0, ours.1, ours.2, ours.3, ours.4, ours.5
    );
    if fields.contains('n') {
        assert_eq!(ours.0, row.0, "{name}: n");
    }
    if fields.contains('x') {
        assert!((ours.1 - row.1).abs() <= 0.005, "{name}: max");
    }
    if fields.contains('i') {
        assert!((ours.2 - row.2).abs() <= 0.005, "{name}: min");
    }
    if fields.contains('m') {
        assert!((ours.3 - row.3).abs() <= mean_tol, "{name}: mean");
    }
    if fields.contains('s') {
        assert!((ours.4 - row.4).abs() <= sd_tol, "{name}: sd");
    }
    if fields.contains('c') {
        // The mat rows print CV to 3.4/3.7 from unrounded data; the rounded values give 3.35/3.69.
        let cv_tol = if sd_tol > 0.005 { 0.06 } else { 0.05 + 1e-9 };
        assert!((ours.5 - row.5).abs() <= cv_tol, "{name}: cv");
    }
}

/// Section 3: every field of both rows, all 75 seats.
#[test]
fn section3_rows() {
    let f = common::load("section3_field_side.csv", 100e3);
    check(
        "s3 field",
        &table17_stats(&f, &SeatFilter::all()).unwrap(),
        (75, 1.25, 0.86, 1.05, 0.08, 7.8),
        "nximsc",
        0.005,
        0.005,
    );
    let i = common::load("section3_inside.csv", 85e3);
    check(
        "s3 inside",
        &table17_stats(&i, &SeatFilter::all()).unwrap(),
        (75, 1.05, 0.77, 0.90, 0.07, 7.9),
        "nximsc",
        0.005,
        0.005,
    );
}

/// Section 4, field side. Mat seats 1–13 reproduce every field (sd to 0.01 mm). No mat: the
/// printed n = 43 counts every seat from 15 to 99, but the printed max 1.29 and min 0.91 are
/// only reached without the three transition seats 15–19 (1.73, 1.17, 0.84 mm); on 21–99 the
/// sd (0.087 → 0.09) matches too. The printed mean 1.03 fits no subset of the data (seats
/// 21–99 give 1.109, and every no-mat seat within [0.91, 1.29] is in that set); the printed
/// CV 8.4 % is sd/1.03, i.e. follows the printed mean. We assert our values for those two.
#[test]
fn section4_field_side_split() {
    let d = common::load("section4_field_side.csv", 100e3);
    check(
        "s4 field mat",
        &table17_stats(&d, &section4::field_mat()).unwrap(),
        (7, 2.33, 2.10, 2.21, 0.08, 3.4),
        "nximsc",
        0.01,
        0.005,
    );
    let all_no_mat = table17_stats(&d, &SeatFilter::range(15, 99)).unwrap();
    assert_eq!(all_no_mat.n, 43);
    let s = table17_stats(&d, &section4::field_no_mat()).unwrap();
    check(
        "s4 field no mat",
        &s,
        (43, 1.29, 0.91, 1.03, 0.09, 8.4),
        "xis",
        0.005,
        0.005,
    );
    assert_eq!(s.n, 40);
    assert!((s.mean * 1e3 - 1.109).abs() < 0.0005 && (s.cv_percent - 7.83).abs() < 0.01);
    assert!(
        (100.0 * s.sd / 1.03e-3 - 8.4).abs() < 0.05,
        "printed CV follows the printed mean"
    );
}

/// Section 4, inside rail: 30 seats carry offset-0 values (2–20 every seat, then 24, 28, …,
/// 100), n = 7 + 23 as printed. With the zones (mat 2–14, transition 16–20, no mat 24–100) the
/// printed values need two more exclusions each, found from the data:
/// - mat: min 1.90 excludes seats 2 and 4 (1.71, 1.78 mm, the section end); seats 6–14 then
///   give max, min and CV; mean 2.006 (printed 2.00, asserted to 0.01 mm) and sd 0.074
///   (printed 0.08, as on the field side).
/// - no mat: max 1.10 / min 0.89 exclude seats 96 (1.19) and 68 (0.82); seats 24–100 without
///   them give mean 0.99 and sd 0.07, CV 7.1 % (printed 7.2).
///
/// The printed n (7, 23) are the zone sizes including the transition and excluded seats.
#[test]
fn section4_inside_split() {
    let d = common::load("section4_inside.csv", 85e3);
    assert_eq!(d.max_deflections().len(), 30);
    let zone_mat = table17_stats(&d, &section4::inside_mat()).unwrap();
    let zone_rest = table17_stats(&d, &SeatFilter::range(16, 100)).unwrap();
    assert_eq!((zone_mat.n, zone_rest.n), (7, 23));
    let mat = table17_stats(&d, &section4::inside_mat().excluding(&[2, 4])).unwrap();
    check(
        "s4 inside mat",
        &mat,
        (7, 2.10, 1.90, 2.00, 0.08, 3.7),
        "ximsc",
        0.01,
        0.01,
    );
    let no_mat = table17_stats(&d, &section4::inside_no_mat().excluding(&[68, 96])).unwrap();
    check(
        "s4 inside no mat",
        &no_mat,
        (23, 1.10, 0.89, 0.99, 0.07, 7.2),
        "xims",
        0.005,
        0.005,
    );
    assert!((no_mat.cv_percent - 7.2).abs() < 0.1);
    // The plain zone statistics, for the record (our split for calibration reports).
    let plain = table17_stats(&d, &section4::inside_no_mat()).unwrap();
    assert_eq!(plain.n, 20);
    assert!((plain.mean * 1e3 - 0.991).abs() < 0.0005);
}

/// Validation errors carry the index of the offending point.
#[test]
fn bad_points_are_rejected_with_their_index() {
    use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
    use dvti_fem::FemError;
    let p = |l: i64, m: i64, off: f64| DeflectionPoint {
        loaded_seat: l,
        measured_seat: m,
        offset: off,
        deflection: 1e-3,
        wheel_load: 1e5,
    };
    let idx = |r: Result<DeflectionData, FemError>| match r {
        Err(FemError::Data { index, .. }) => index,
        other => panic!("expected a data error, got {other:?}"),
    };
    assert_eq!(
        idx(DeflectionData::new(vec![p(1, 1, 0.0), p(3, 2, 0.3)], 0.6)),
        1
    ); // other rail
    assert_eq!(
        idx(DeflectionData::new(
            vec![p(1, 1, 0.0), p(3, 1, 0.6), p(3, 1, 0.6)],
            0.6
        )),
        2
    ); // duplicate
    assert_eq!(
        idx(DeflectionData::new(vec![p(1, 1, 0.0), p(5, 1, 0.6)], 0.6)),
        1
    ); // offset mismatch
    assert_eq!(
        idx(DeflectionData::new(vec![p(1, 1, -0.0), p(3, 3, -0.6)], 0.6)),
        1
    ); // negative
    assert_eq!(
        idx(DeflectionData::new(
            vec![p(2, 2, 0.0), p(4, 4, 0.0), p(5, 5, 0.0)],
            0.6
        )),
        2
    );
}
