//! Test helper: reads the real Benkelman CSV files of /work/shared/data (FORMATS.md §1) with
//! the `csv` crate. The production reader lives in the root crate; this one only serves the
//! physics tests of this crate.
#![allow(dead_code)]

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};

/// Directory of the measured data.
pub const DATA_DIR: &str = "/work/shared/data";

/// The four files with their wheel loads (N), from data/README.md / Table 17.
pub const FILES: [(&str, f64); 4] = [
    ("section3_field_side.csv", 100e3),
    ("section3_inside.csv", 85e3),
    ("section4_field_side.csv", 100e3),
    ("section4_inside.csv", 85e3),
];

/// Loads one file; deflections mm → m, wheel load from the argument (no 5th column there).
pub fn load(name: &str, wheel_load: f64) -> DeflectionData {
    let path = format!("{DATA_DIR}/{name}");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let body: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut reader = csv::Reader::from_reader(body.as_bytes());
    let mut points = Vec::new();
    for row in reader.records() {
        let row = row.unwrap();
        let f = |i: usize| row.get(i).unwrap().trim().to_string();
        points.push(DeflectionPoint {
            loaded_seat: f(0).parse().unwrap(),
            measured_seat: f(1).parse().unwrap(),
            offset: f(2).parse().unwrap(),
            deflection: f(3).parse::<f64>().unwrap() * 1e-3,
            wheel_load,
        });
    }
    DeflectionData::new(points, 0.6).unwrap()
}
