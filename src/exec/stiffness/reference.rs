//! The dissertation's printed Model 1 values (THESIS.md), each citing its table. They are
//! shown beside computed values as a comparison, only for the data set they belong to
//! (matched by file name and wheel load), never used as results.

/// One row of Table 17: (n, max mm, min mm, mean mm, sd mm, CV %).
pub type Table17Row = (usize, f64, f64, f64, f64, f64);

/// Which part of a file a Table 17 row covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Population {
    /// Every seat of the file (section 3).
    All,
    /// Section 4 without sub-ballast mat.
    NoMat,
    /// Section 4 with sub-ballast mat.
    Mat,
}

/// Table 17 (Benkelman statistics, sections 3 and 4): (file name, wheel load kN, population,
/// printed row).
pub const TABLE17: [(&str, f64, Population, Table17Row); 6] = [
    (
        "section3_field_side.csv",
        100.0,
        Population::All,
        (75, 1.25, 0.86, 1.05, 0.08, 7.8),
    ),
    (
        "section3_inside.csv",
        85.0,
        Population::All,
        (75, 1.05, 0.77, 0.90, 0.07, 7.9),
    ),
    (
        "section4_field_side.csv",
        100.0,
        Population::NoMat,
        (43, 1.29, 0.91, 1.03, 0.09, 8.4),
    ),
    (
        "section4_inside.csv",
        85.0,
        Population::NoMat,
        (23, 1.10, 0.89, 0.99, 0.07, 7.2),
    ),
    (
        "section4_field_side.csv",
        100.0,
        Population::Mat,
        (7, 2.33, 2.10, 2.21, 0.08, 3.4),
    ),
    (
        "section4_inside.csv",
        85.0,
        Population::Mat,
        (7, 2.10, 1.90, 2.00, 0.08, 3.7),
    ),
];

/// The dissertation's own calibration case (§5.2): section 4, inside ("right") rail, 85 kN.
pub const CALIBRATION_FILE: (&str, f64) = ("section4_inside.csv", 85.0);
/// The same section's field side ("left") rail, 100 kN (Table 30's left column).
pub const LEFT_RAIL_FILE: (&str, f64) = ("section4_field_side.csv", 100.0);

/// Table 27, errors after the initial condition (measured − simulated, mm) at offsets
/// 0, 0.6, 1.2, 1.8, 2.4 m, and the measured maximum (mm): (seat, errors, measured max).
pub const TABLE27: [(i64, [f64; 5], f64); 6] = [
    (10, [0.26, 0.47, 0.21, 0.07, 0.06], 2.04),
    (12, [0.36, 0.31, 0.14, 0.08, 0.02], 2.10),
    (14, [0.45, 0.18, 0.07, 0.00, 0.00], 1.98),
    (16, [0.27, 0.01, 0.01, 0.00, -0.02], 1.44),
    (18, [0.00, 0.00, 0.00, 0.00, 0.00], 0.84),
    (20, [0.01, 0.00, 0.04, 0.00, 0.01], 0.74),
];

/// Table 30, number of differences > 0.01 mm between iterations n and n − 1 (n = 1…6), left
/// (field side) and right (inside) rail of section 4, and the values compared per iteration.
pub const TABLE30_LEFT: [usize; 6] = [335, 269, 192, 103, 17, 0];
/// Table 30, right (inside) rail.
pub const TABLE30_RIGHT: [usize; 6] = [243, 131, 83, 69, 12, 0];
/// Table 30, "total numbers" on each rail.
pub const TABLE30_TOTAL: usize = 450;

/// Table 31, errors after the 6th iteration (measured − simulated, mm) at offsets
/// 0, 0.6, …, 4.8 m: (seat, errors).
pub const TABLE31: [(i64, [f64; 9]); 6] = [
    (
        10,
        [-0.04, 0.17, -0.04, -0.08, 0.01, 0.03, 0.00, 0.00, 0.00],
    ),
    (
        12,
        [-0.01, -0.05, -0.10, -0.01, 0.02, 0.00, 0.01, 0.00, 0.01],
    ),
    (
        14,
        [0.05, -0.11, -0.04, 0.00, 0.00, -0.01, 0.00, 0.01, 0.00],
    ),
    (16, [0.05, -0.07, 0.01, 0.00, 0.00, 0.00, 0.01, 0.00, 0.00]),
    (18, [-0.01, 0.01, 0.00, 0.00, 0.00, 0.01, 0.00, 0.00, 0.00]),
    (20, [0.00, 0.00, -0.01, 0.00, 0.01, 0.00, 0.02, 0.00, 0.00]),
];

/// Whether a file (by name) at a wheel load (N) is the data set `set` = (name, kN).
pub fn is_data_set(name: &str, wheel_load: Option<f64>, set: (&str, f64)) -> bool {
    name == set.0 && wheel_load.is_some_and(|q| (q - set.1 * 1e3).abs() <= 1e-6 * q.abs())
}

/// The printed Table 17 row for a file, wheel load (N) and population.
pub fn table17(name: &str, wheel_load: Option<f64>, population: Population) -> Option<Table17Row> {
    TABLE17
        .iter()
        .find(|(n, q, p, _)| *p == population && is_data_set(name, wheel_load, (n, *q)))
        .map(|r| r.3)
}
