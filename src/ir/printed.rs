//! The dissertation's printed values (THESIS.md), as typed tables a scenario names: Model 1
//! statistics per measured data set, simulation cases (Table 35) and study tables (Table 40).
//!
//! `stdlib/thesis.dvti` binds each data set's table by name (`let section4_inside =
//! printed("section4_inside")`), and a measurement declares the one it is compared with:
//! `benkelman("…csv", wheel_load = 85 kN, reference = thesis.section4_inside)`. The values are
//! shown beside computed ones, at the set's wheel load, never used as results; a measurement
//! that declares none is shown without comparison, whatever its file is called.

use crate::syntax::Span;
use serde::{Serialize, Serializer};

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

/// Table 30 for one rail: the number of differences > 0.01 mm between iterations n and n − 1
/// (n = 1…6), and which rail the dissertation printed it for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table30 {
    /// Differences per iteration.
    pub changes: [usize; 6],
    /// "left rail" (field side) or "right rail" (inside).
    pub rail: &'static str,
}

/// The printed values of one measured data set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintedSet {
    /// Its name in `printed("…")`.
    pub name: &'static str,
    /// The wheel load the values were printed for, kN.
    pub wheel_load_kn: f64,
    /// Table 17 rows by population.
    pub table17: &'static [(Population, Table17Row)],
    /// Table 30, when printed for this rail.
    pub table30: Option<Table30>,
    /// Whether this is the dissertation's own calibration case (§5.2), which Tables 27 and 31
    /// print the errors of.
    pub calibration_case: bool,
}

impl PrintedSet {
    /// The Table 17 row of `population`, when the data are at the set's wheel load (N).
    pub fn table17(&self, wheel_load: Option<f64>, population: Population) -> Option<Table17Row> {
        if !self.at_load(wheel_load) {
            return None;
        }
        self.table17
            .iter()
            .find(|(p, _)| *p == population)
            .map(|(_, r)| *r)
    }

    /// Whether `wheel_load` (N) is the set's.
    pub fn at_load(&self, wheel_load: Option<f64>) -> bool {
        wheel_load.is_some_and(|q| (q - self.wheel_load_kn * 1e3).abs() <= 1e-6 * q.abs())
    }
}

/// Every printed data set (THESIS.md, "Benkelman statistics" and "Model 1 calibration").
pub const SETS: &[PrintedSet] = &[
    // Table 17, section 3 (no sub-ballast mat), field side rail, 100 kN.
    PrintedSet {
        name: "section3_field_side",
        wheel_load_kn: 100.0,
        table17: &[(Population::All, (75, 1.25, 0.86, 1.05, 0.08, 7.8))],
        table30: None,
        calibration_case: false,
    },
    // Table 17, section 3, inside rail, 85 kN.
    PrintedSet {
        name: "section3_inside",
        wheel_load_kn: 85.0,
        table17: &[(Population::All, (75, 1.05, 0.77, 0.90, 0.07, 7.9))],
        table30: None,
        calibration_case: false,
    },
    // Table 17, section 4, field side rail, 100 kN (without / with sub-ballast mat); Table 30's
    // left column.
    PrintedSet {
        name: "section4_field_side",
        wheel_load_kn: 100.0,
        table17: &[
            (Population::NoMat, (43, 1.29, 0.91, 1.03, 0.09, 8.4)),
            (Population::Mat, (7, 2.33, 2.10, 2.21, 0.08, 3.4)),
        ],
        table30: Some(Table30 {
            changes: [335, 269, 192, 103, 17, 0],
            rail: "left rail",
        }),
        calibration_case: false,
    },
    // Table 17, section 4, inside rail, 85 kN: the dissertation's own calibration case (§5.2),
    // Table 30's right column, and Tables 27 and 31.
    PrintedSet {
        name: "section4_inside",
        wheel_load_kn: 85.0,
        table17: &[
            (Population::NoMat, (23, 1.10, 0.89, 0.99, 0.07, 7.2)),
            (Population::Mat, (7, 2.10, 1.90, 2.00, 0.08, 3.7)),
        ],
        table30: Some(Table30 {
            changes: [243, 131, 83, 69, 12, 0],
            rail: "right rail",
        }),
        calibration_case: true,
    },
];

/// Table 30, "total numbers" on each rail.
pub const TABLE30_TOTAL: usize = 450;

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

/// One case of a printed simulation table (Table 35): the cell `row` × `column` of the DLF
/// and CV, % (THESIS.md, "Dynamic results the project compares against").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintedCase {
    /// Its name in `printed("…")`.
    pub name: &'static str,
    /// The table, e.g. `Table 35`.
    pub table: &'static str,
    /// What the table shows, as its caption says.
    pub caption: &'static str,
    /// The row of the case, e.g. `geometry + stiffness`.
    pub row: &'static str,
    /// The column of the case, e.g. `2012`.
    pub column: &'static str,
    /// The printed DLF, %.
    pub dlf_percent: f64,
    /// The printed CV of the wheel load, %.
    pub cv_percent: f64,
}

const T35: &str = "Table 35";
const T35_CAPTION: &str = "Model 4, section 4, 160 km/h";

/// Every printed simulation case: Table 35's four cells (DLF and CV).
pub const CASES: &[PrintedCase] = &[
    PrintedCase {
        name: "table35_2012_geometry_only",
        table: T35,
        caption: T35_CAPTION,
        row: "geometry only",
        column: "2012",
        dlf_percent: 18.3,
        cv_percent: 7.0,
    },
    PrintedCase {
        name: "table35_2014_geometry_only",
        table: T35,
        caption: T35_CAPTION,
        row: "geometry only",
        column: "2014",
        dlf_percent: 20.7,
        cv_percent: 7.3,
    },
    PrintedCase {
        name: "table35_2012",
        table: T35,
        caption: T35_CAPTION,
        row: "geometry + stiffness",
        column: "2012",
        dlf_percent: 14.3,
        cv_percent: 6.0,
    },
    PrintedCase {
        name: "table35_2014",
        table: T35,
        caption: T35_CAPTION,
        row: "geometry + stiffness",
        column: "2014",
        dlf_percent: 19.9,
        cv_percent: 7.1,
    },
];

/// One row of Table 40: (XYZ, V km/h, DLF % with Y and Z, with Z = 0, with Y = 0).
pub type Table40Row = (&'static str, f64, f64, f64, f64);

/// A study's printed table: Table 40's hybrid runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintedStudy {
    /// Its name in `printed("…")`.
    pub name: &'static str,
    /// The table, e.g. `Table 40`.
    pub table: &'static str,
    /// The rows by XYZ code.
    pub rows: &'static [Table40Row],
}

impl PrintedStudy {
    /// The printed row of run `code`.
    pub fn row(&self, code: &str) -> Option<&'static Table40Row> {
        self.rows.iter().find(|r| r.0 == code)
    }
}

/// Every printed study table: Table 40 (hybrid runs, DLF %).
pub const STUDIES: &[PrintedStudy] = &[PrintedStudy {
    name: "table40",
    table: "Table 40",
    rows: &[
        ("611", 300.0, 11.1, 11.4, 8.6),
        ("522", 250.0, 25.2, 24.6, 6.3),
        ("333", 160.0, 19.5, 19.3, 5.0),
        ("244", 120.0, 74.6, 75.5, 7.0),
        ("154", 80.0, 76.7, 77.2, 13.6),
    ],
}];

/// Any printed values `printed("…")` names: a measured data set's, a simulation case's or a
/// study's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Printed {
    /// Model 1 values of a measured data set (`benkelman(…, reference = …)`).
    Set(&'static PrintedSet),
    /// One simulation case (`scenario { reference = … }`).
    Case(&'static PrintedCase),
    /// A study's table (`study { reference = … }`).
    Study(&'static PrintedStudy),
}

impl Printed {
    /// What kind of values these are, in words, for diagnostics.
    pub fn describe(&self) -> &'static str {
        match self {
            Printed::Set(_) => "a measured data set's printed values (for `benkelman(…)`)",
            Printed::Case(_) => "a printed simulation case (for a `scenario`)",
            Printed::Study(_) => "a printed study table (for a `study`)",
        }
    }
}

/// The printed values called `name`, of any kind.
pub fn lookup(name: &str) -> Option<Printed> {
    set(name)
        .map(Printed::Set)
        .or_else(|| CASES.iter().find(|c| c.name == name).map(Printed::Case))
        .or_else(|| STUDIES.iter().find(|s| s.name == name).map(Printed::Study))
}

/// Every name `printed("…")` accepts, in declaration order.
pub fn names() -> impl Iterator<Item = &'static str> + Clone {
    SETS.iter()
        .map(|s| s.name)
        .chain(CASES.iter().map(|c| c.name))
        .chain(STUDIES.iter().map(|s| s.name))
}

/// A scenario's declared comparison: `reference = thesis.table35_2012`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseReference {
    /// The printed case.
    pub case: &'static PrintedCase,
    /// Where `reference = …` is written.
    pub span: Span,
}

impl Serialize for CaseReference {
    /// As the case's name: the values are fixed by it.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.case.name)
    }
}

/// A study's declared comparison: `reference = thesis.table40`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyReference {
    /// The printed table.
    pub study: &'static PrintedStudy,
    /// Where `reference = …` is written.
    pub span: Span,
}

impl Serialize for StudyReference {
    /// As the table's name: the values are fixed by it.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.study.name)
    }
}

/// The printed set called `name`.
pub fn set(name: &str) -> Option<&'static PrintedSet> {
    SETS.iter().find(|s| s.name == name)
}

/// A measurement's declared comparison: `reference = thesis.section4_inside`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintedReference {
    /// The printed values.
    pub set: &'static PrintedSet,
    /// Where `reference = …` is written.
    pub span: Span,
}

impl Serialize for PrintedReference {
    /// As the set's name: the values are fixed by it.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.set.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every printed set is named where a scenario finds it: bound in stdlib/thesis.dvti and
    /// listed in the docs of `printed(…)`; each at a distinct name.
    #[test]
    fn every_set_is_bound_in_the_stdlib_and_documented() {
        let stdlib =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/stdlib/thesis.dvti"))
                .expect("stdlib/thesis.dvti");
        let doc = crate::ir::printed_schema::SET.doc;
        for s in SETS {
            let binding = format!("let {} = printed(\"{}\")", s.name, s.name);
            assert!(stdlib.contains(&binding), "thesis.dvti lacks `{binding}`");
            assert!(doc.contains(&format!("`{}`", s.name)), "{doc}");
            assert_eq!(set(s.name), Some(s));
        }
        for name in CASES
            .iter()
            .map(|c| c.name)
            .chain(STUDIES.iter().map(|s| s.name))
        {
            let binding = format!("let {name} = printed(\"{name}\")");
            assert!(stdlib.contains(&binding), "thesis.dvti lacks `{binding}`");
            assert!(doc.contains(&format!("`{name}`")), "{doc}");
        }
        let all: std::collections::BTreeSet<_> = names().collect();
        assert_eq!(all.len(), names().count(), "printed names are distinct");
        assert_eq!(SETS.iter().filter(|s| s.calibration_case).count(), 1);
    }

    #[test]
    fn a_set_is_printed_at_its_wheel_load_only() {
        let s = set("section4_inside").expect("the calibration case");
        assert!(s.at_load(Some(85e3)));
        assert!(!s.at_load(Some(100e3)) && !s.at_load(None));
        assert_eq!(
            s.table17(Some(85e3), Population::NoMat).map(|r| r.0),
            Some(23)
        );
        assert_eq!(s.table17(Some(100e3), Population::NoMat), None);
        assert_eq!(s.table17(Some(85e3), Population::All), None);
    }
}
