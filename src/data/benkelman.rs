//! Benkelman-beam deflection lines (FORMATS.md §1).
//!
//! ```text
//! # comment lines first
//! loaded_seat,measured_seat,offset_m,deflection_mm[,wheel_load_kn]
//! 2,2,0.0,1.71
//! 2,4,0.6,1.24
//! ```
//!
//! Columns are found by name, in any order. Seat numbers of one rail step by 2, so a measured
//! seat lies on its loaded seat's rail exactly when the two differ by an even number. The
//! reader converts to SI: offset in m, deflection in m (positive downward), wheel load in N.
//! It tolerates a byte-order mark, CRLF line ends, blank lines and blanks around fields.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::error::{DataError, DataErrorKind, Problems};
use super::source::{is_blank, is_comment, split_fields, Field, SourceText};
use super::values::{closest, integer, number, plausible, shorten, Plausible};

/// Rail deflection under a Benkelman beam, mm (positive downward).
const DEFLECTION_RANGE: Plausible = Plausible {
    lo: -5.0,
    hi: 20.0,
    unit: "mm",
    why: "a rail deflection beyond about 20 mm under one wheel is not a track, and a rail \
          lifts at most a few tenths of a mm ahead of the wheel (the measured sections read \
          -0.06 … 2.3 mm)",
};

/// Distance of a reading from the loaded seat, m.
const OFFSET_RANGE: Plausible = Plausible {
    lo: 0.0,
    hi: 30.0,
    unit: "m",
    why: "a deflection line dies out within a few metres of the load (the measured lines \
          end at 4.8 m)",
};

/// Wheel load of a reading, kN.
const WHEEL_LOAD_RANGE: Plausible = Plausible {
    lo: 1.0,
    hi: 500.0,
    unit: "kN",
    why: "a 40 t axle, the heaviest in service, puts 196 kN on each wheel (the measurements: \
          85 and 100 kN)",
};

/// Seat numbers.
const SEAT_RANGE: Plausible = Plausible {
    lo: -2_000_000.0,
    hi: 2_000_000.0,
    unit: "",
    why: "seat numbers count the sleepers of a section; a rail's seats step by 2, so 2 000 000 \
          is 600 km of track (the measured sections number 1–150)",
};

/// One deflection reading: seat `measured_seat` read while the wheel stood on `loaded_seat`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeflectionRow {
    /// Seat under the quasi-static wheel (the dissertation's "Z" number).
    pub loaded_seat: i64,
    /// Seat whose rail deflection was read.
    pub measured_seat: i64,
    /// Distance of the measured seat from the loaded seat, m (≥ 0).
    pub offset_m: f64,
    /// Rail deflection, m, positive downward (the file holds mm).
    pub deflection_m: f64,
    /// Wheel load of this reading, N, when the file has a `wheel_load_kn` column.
    pub wheel_load_n: Option<f64>,
    /// 1-based line of the row in the file.
    pub line: usize,
}

/// A whole deflection-line file.
#[derive(Debug, Clone, Serialize)]
pub struct BenkelmanData {
    /// The file's display name.
    pub file: String,
    /// The `#` comment lines at the top, without the `#`.
    pub comments: Vec<String>,
    /// True when the file has a `wheel_load_kn` column (every row then has a load).
    pub has_wheel_load: bool,
    /// The readings in file order.
    pub rows: Vec<DeflectionRow>,
    #[serde(skip)]
    source: SourceText,
}

const LOADED: &str = "loaded_seat";
const MEASURED: &str = "measured_seat";
const OFFSET: &str = "offset_m";
const DEFLECTION: &str = "deflection_mm";
const WHEEL_LOAD: &str = "wheel_load_kn";
const KNOWN: [&str; 5] = [LOADED, MEASURED, OFFSET, DEFLECTION, WHEEL_LOAD];

impl BenkelmanData {
    /// A diagnostic on the line of row `index` (an index into [`Self::rows`]), for checks made
    /// later (e.g. by the FEM crate, which reports the index of an offending point).
    pub fn row_error(&self, index: usize, message: &str, help: Option<String>) -> DataError {
        match self.rows.get(index) {
            Some(row) => self.source.error(
                DataErrorKind::BadValue,
                self.source.line_span(row.line),
                message,
                "this row",
                help,
            ),
            None => DataError::without_location(DataErrorKind::BadValue, &self.file, message, help),
        }
    }

    /// The distinct loaded seats, ascending.
    pub fn loaded_seats(&self) -> Vec<i64> {
        let mut seats: Vec<i64> = self.rows.iter().map(|r| r.loaded_seat).collect();
        seats.sort_unstable();
        seats.dedup();
        seats
    }

    /// The distinct wheel loads in N, ascending (empty without a `wheel_load_kn` column).
    pub fn wheel_loads_n(&self) -> Vec<f64> {
        let mut loads: Vec<f64> = self.rows.iter().filter_map(|r| r.wheel_load_n).collect();
        loads.sort_by(f64::total_cmp);
        loads.dedup();
        loads
    }

    /// The readings with their wheel load fixed, as a calibration uses them:
    ///
    /// - without a `wheel_load_kn` column the scenario must state the load (`declared_n`), and
    ///   every row gets it;
    /// - with the column and no declared load, every row keeps its own load;
    /// - with the column and a declared load, only the rows at that load level are taken (one
    ///   file may hold several levels); no row at that level is an error listing the levels.
    pub fn rows_at_load(&self, declared_n: Option<f64>) -> Result<Vec<DeflectionRow>, DataError> {
        let fail = |message: String, help: String| {
            DataError::without_location(DataErrorKind::BadValue, &self.file, message, Some(help))
        };
        match (self.has_wheel_load, declared_n) {
            (_, Some(q)) if !(q.is_finite() && q > 0.0) => Err(fail(
                format!("declared wheel load {q} N is not positive"),
                "declare the wheel load of the measurement, e.g. `wheel_load = 100 kN`".into(),
            )),
            (false, None) => Err(fail(
                "the file has no `wheel_load_kn` column and no wheel load is declared".into(),
                "declare the load where the file is used, e.g. `wheel_load = 100 kN`".into(),
            )),
            (false, Some(q)) => Ok(self
                .rows
                .iter()
                .map(|r| DeflectionRow {
                    wheel_load_n: Some(q),
                    ..r.clone()
                })
                .collect()),
            (true, None) => Ok(self.rows.clone()),
            (true, Some(q)) => {
                let rows: Vec<DeflectionRow> = self
                    .rows
                    .iter()
                    .filter(|r| r.wheel_load_n.is_some_and(|l| (l - q).abs() <= 1e-6 * q))
                    .cloned()
                    .collect();
                if rows.is_empty() {
                    let levels: Vec<String> = self
                        .wheel_loads_n()
                        .iter()
                        .map(|l| format!("{} kN", crate::format::trimmed(l / 1e3, 3)))
                        .collect();
                    Err(fail(
                        format!(
                            "no reading at the declared wheel load {} kN",
                            crate::format::trimmed(q / 1e3, 3)
                        ),
                        format!("the file holds the load levels {}", levels.join(", ")),
                    ))
                } else {
                    Ok(rows)
                }
            }
        }
    }

    /// The decoded file text (for diagnostics made by callers).
    pub fn source(&self) -> &SourceText {
        &self.source
    }

    /// Refuses readings that a calibration cannot use although every value is plausible:
    /// no reading shows the rail going down, every reading is the same, or one loaded seat's
    /// deflection line is constant. `rows` are readings of this file (e.g. from
    /// [`Self::rows_at_load`]).
    pub fn check_calibratable(&self, rows: &[DeflectionRow]) -> Result<(), DataError> {
        let Some(first) = rows.first() else {
            return Ok(());
        };
        let mm = |m: f64| crate::format::fixed(m * 1e3, 2);
        let at = |row: &DeflectionRow, message: String, label: &str, help: &str| {
            self.source.error(
                DataErrorKind::Degenerate,
                self.source.line_span(row.line),
                message,
                label,
                Some(help.to_owned()),
            )
        };
        let max = rows
            .iter()
            .map(|r| r.deflection_m)
            .fold(f64::NEG_INFINITY, f64::max);
        if max <= 0.0 {
            return Err(at(
                first,
                format!(
                    "no reading shows the rail going down under the wheel (the largest \
                     deflection is {} mm)",
                    mm(max)
                ),
                "first reading",
                "a track that does not deflect under a wheel has no finite stiffness, so the \
                 calibration would put every seat at its bound; check the deflection column \
                 (mm, positive downward)",
            ));
        }
        if rows.len() > 1 && rows.iter().all(|r| r.deflection_m == first.deflection_m) {
            return Err(at(
                first,
                format!("every reading is {} mm", mm(first.deflection_m)),
                "first reading",
                "a deflection line falls off away from the load; a constant one carries no \
                 stiffness information (a stuck dial gauge, or a column filled down)",
            ));
        }
        let mut lines: BTreeMap<(i64, Option<u64>), Vec<&DeflectionRow>> = BTreeMap::new();
        for r in rows {
            let key = (r.loaded_seat, r.wheel_load_n.map(f64::to_bits));
            lines.entry(key).or_default().push(r);
        }
        for ((seat, _), line) in &lines {
            let d0 = line[0].deflection_m;
            if line.len() >= 3 && line.iter().all(|r| r.deflection_m == d0) {
                return Err(at(
                    line[0],
                    format!(
                        "the deflection line of loaded seat {seat} reads {} mm at all {} \
                         offsets",
                        mm(d0),
                        line.len()
                    ),
                    "first reading of the line",
                    "a deflection line falls off away from the load; a constant one carries no \
                     stiffness information (a stuck dial gauge, or a column filled down)",
                ));
            }
        }
        Ok(())
    }
}

/// Reads a deflection-line file from disk.
pub fn read_benkelman(path: &Path) -> Result<BenkelmanData, DataError> {
    parse_benkelman_source(SourceText::read(path, "a Benkelman CSV")?)
}

/// Parses deflection-line bytes; `name` is shown in diagnostics.
pub fn parse_benkelman(name: &str, bytes: &[u8]) -> Result<BenkelmanData, DataError> {
    parse_benkelman_source(SourceText::from_bytes(name, bytes))
}

struct Columns {
    loaded: usize,
    measured: usize,
    offset: usize,
    deflection: usize,
    wheel_load: Option<usize>,
    count: usize,
}

fn header_columns(
    src: &SourceText,
    fields: &[Field<'_>],
    line_end: usize,
) -> Result<Columns, DataError> {
    let mut problems = Problems::default();
    let mut found: BTreeMap<&str, usize> = BTreeMap::new();
    // Missing columns already explained by a misspelt one (did-you-mean) are not repeated.
    let mut explained: Vec<&str> = Vec::new();
    for (i, f) in fields.iter().enumerate() {
        let name = f.text.to_ascii_lowercase();
        match KNOWN.iter().find(|k| **k == name) {
            Some(k) => {
                if found.insert(k, i).is_some() {
                    problems.push(src.error(
                        DataErrorKind::DuplicateColumn,
                        f.span(),
                        format!("column `{k}` appears twice in the header"),
                        "second time",
                        Some("remove one of the two columns".into()),
                    ));
                }
            }
            None => {
                let help = match closest(f.text, &KNOWN) {
                    Some(k) => {
                        explained.push(k);
                        format!("did you mean `{k}`?")
                    }
                    None => format!("the columns are {}", KNOWN.join(", ")),
                };
                problems.push(src.error(
                    DataErrorKind::UnexpectedColumn,
                    f.span(),
                    format!("unexpected column `{}` in the header", shorten(f.text)),
                    "unknown column",
                    Some(help),
                ));
            }
        }
    }
    for k in [LOADED, MEASURED, OFFSET, DEFLECTION] {
        if !found.contains_key(k) && !explained.contains(&k) {
            problems.push(src.error(
                DataErrorKind::MissingColumn,
                (line_end, 0),
                format!("the header has no column `{k}`"),
                "header ends here",
                Some(format!(
                    "the header must be `{LOADED},{MEASURED},{OFFSET},{DEFLECTION}` \
                     (optionally `,{WHEEL_LOAD}`)"
                )),
            ));
        }
    }
    let get = |k: &str| found.get(k).copied().unwrap_or(0);
    let cols = Columns {
        loaded: get(LOADED),
        measured: get(MEASURED),
        offset: get(OFFSET),
        deflection: get(DEFLECTION),
        wheel_load: found.get(WHEEL_LOAD).copied(),
        count: fields.len(),
    };
    problems.finish(cols)
}

fn column_name(cols: &Columns, i: usize) -> &'static str {
    if i == cols.loaded {
        LOADED
    } else if i == cols.measured {
        MEASURED
    } else if i == cols.offset {
        OFFSET
    } else if i == cols.deflection {
        DEFLECTION
    } else {
        WHEEL_LOAD
    }
}

fn parse_benkelman_source(src: SourceText) -> Result<BenkelmanData, DataError> {
    let mut comments = Vec::new();
    let mut columns: Option<Columns> = None;
    let mut rows: Vec<DeflectionRow> = Vec::new();
    let mut problems = Problems::default();
    // Key: (loaded, measured, wheel load bits) → line of the first occurrence.
    let mut seen: BTreeMap<(i64, i64, Option<u64>), usize> = BTreeMap::new();

    for line in src.lines() {
        if problems.full() {
            break;
        }
        if is_comment(line.text) {
            if columns.is_none() {
                let body = line.text.trim_start().trim_start_matches('#');
                comments.push(body.trim().to_owned());
            }
            continue;
        }
        if is_blank(line.text) {
            continue;
        }
        let fields = split_fields(&line, ',');
        let Some(cols) = &columns else {
            let end = line.start + line.text.len();
            columns = Some(header_columns(&src, &fields, end)?);
            continue;
        };
        if fields.len() != cols.count {
            let end = line.start + line.text.trim_end().len();
            let (kind, msg, label) = if fields.len() < cols.count {
                let missing: Vec<&str> = (fields.len()..cols.count)
                    .map(|i| column_name(cols, i))
                    .collect();
                (
                    DataErrorKind::MissingColumn,
                    format!(
                        "row has {} values but the header has {} columns: `{}` is missing",
                        fields.len(),
                        cols.count,
                        missing.join("`, `")
                    ),
                    "row ends here",
                )
            } else {
                (
                    DataErrorKind::FieldCount,
                    format!(
                        "row has {} values but the header has {} columns",
                        fields.len(),
                        cols.count
                    ),
                    "extra value",
                )
            };
            let span = match fields.get(cols.count) {
                Some(extra) if fields.len() > cols.count => extra.span(),
                _ => (end, 0),
            };
            let mut help = "every row needs one value per header column, separated by `,`";
            // `1,24` split into two values is the classic German-spreadsheet decimal comma.
            let comma = fields.len() == cols.count + 1
                && fields.windows(2).any(|w| {
                    w[0].text.bytes().all(|c| c.is_ascii_digit() || c == b'-')
                        && !w[1].text.is_empty()
                        && w[1].text.bytes().all(|c| c.is_ascii_digit())
                });
            if comma {
                help = "one extra value often means a decimal comma (`1,24`): the decimal \
                        separator is `.`";
            }
            problems.push(src.error(kind, span, msg, label, Some(help.into())));
            continue;
        }
        match parse_row(&src, cols, &fields, line.number, &mut seen) {
            Ok(row) => rows.push(row),
            Err(e) => problems.push(e),
        }
    }

    if columns.is_none() {
        return Err(src.error(
            DataErrorKind::Empty,
            (src.text().len(), 0),
            "the file has no header line",
            "end of file",
            Some(format!(
                "after the `#` comments, the first line must be \
                 `{LOADED},{MEASURED},{OFFSET},{DEFLECTION}`"
            )),
        ));
    }
    if rows.is_empty() && !problems.any() {
        return Err(src.error(
            DataErrorKind::Empty,
            (src.text().len(), 0),
            "the file has a header but no data rows",
            "end of file",
            Some("add one row per deflection reading".into()),
        ));
    }
    let has_wheel_load = columns.as_ref().is_some_and(|c| c.wheel_load.is_some());
    let file = src.name().to_owned();
    problems.finish(()).map(|()| BenkelmanData {
        file,
        comments,
        has_wheel_load,
        rows,
        source: src,
    })
}

fn parse_row(
    src: &SourceText,
    cols: &Columns,
    fields: &[Field<'_>],
    line: usize,
    seen: &mut BTreeMap<(i64, i64, Option<u64>), usize>,
) -> Result<DeflectionRow, DataError> {
    // Indices are checked against the header's count by the caller; `get` keeps it panic-free.
    let field = |i: usize| {
        fields.get(i).copied().unwrap_or(Field {
            text: "",
            start: 0,
            end: 0,
        })
    };
    let (f_loaded, f_measured, f_offset, f_defl) = (
        field(cols.loaded),
        field(cols.measured),
        field(cols.offset),
        field(cols.deflection),
    );
    let loaded = integer(src, &f_loaded, LOADED)?;
    plausible(src, &f_loaded, LOADED, loaded as f64, &SEAT_RANGE)?;
    let measured = integer(src, &f_measured, MEASURED)?;
    plausible(src, &f_measured, MEASURED, measured as f64, &SEAT_RANGE)?;
    let offset = number(src, &f_offset, OFFSET)?;
    let deflection_mm = number(src, &f_defl, DEFLECTION)?;
    plausible(src, &f_defl, DEFLECTION, deflection_mm, &DEFLECTION_RANGE)?;
    let wheel_load_n = match cols.wheel_load {
        Some(i) => {
            let f = field(i);
            let kn = number(src, &f, WHEEL_LOAD)?;
            if kn <= 0.0 {
                return Err(src.error(
                    DataErrorKind::OutOfRange,
                    f.span(),
                    format!("wheel load {kn} kN is not positive"),
                    "must be > 0",
                    Some("the wheel load is in kN, e.g. `100`".into()),
                ));
            }
            plausible(src, &f, WHEEL_LOAD, kn, &WHEEL_LOAD_RANGE)?;
            Some(kn * 1e3)
        }
        None => None,
    };
    if offset < 0.0 {
        return Err(src.error(
            DataErrorKind::OutOfRange,
            f_offset.span(),
            format!("negative offset {offset} m"),
            "must be ≥ 0",
            Some(
                "offset_m is the distance from the loaded seat, always ≥ 0; the direction \
                 follows from the seat numbers"
                    .into(),
            ),
        ));
    }
    plausible(src, &f_offset, OFFSET, offset, &OFFSET_RANGE)?;
    if (measured - loaded).rem_euclid(2) != 0 {
        return Err(src.error(
            DataErrorKind::WrongRail,
            f_measured.span(),
            format!("measured seat {measured} is not on the rail of loaded seat {loaded}"),
            "other rail",
            Some(
                "seats of one rail step by 2 (odd numbers on one rail, even on the other), so \
                 a measured seat differs from its loaded seat by an even number"
                    .into(),
            ),
        ));
    }
    if (measured == loaded) != (offset == 0.0) {
        let msg = if measured == loaded {
            format!("the loaded seat {loaded} itself must be at offset 0, not {offset} m")
        } else {
            format!("seat {measured} differs from loaded seat {loaded} but has offset 0")
        };
        return Err(src.error(
            DataErrorKind::OutOfRange,
            f_offset.span(),
            msg,
            "inconsistent offset",
            Some("the offset is the distance between the measured and the loaded seat".into()),
        ));
    }
    let key = (loaded, measured, wheel_load_n.map(f64::to_bits));
    if let Some(first) = seen.get(&key) {
        return Err(src.error(
            DataErrorKind::DuplicateRow,
            src.line_span(line),
            format!(
                "duplicate reading: loaded seat {loaded}, measured seat {measured} already \
                 appears on line {first}"
            ),
            "second reading",
            Some("keep one reading per (loaded seat, measured seat) pair".into()),
        ));
    }
    seen.insert(key, line);
    Ok(DeflectionRow {
        loaded_seat: loaded,
        measured_seat: measured,
        offset_m: offset,
        deflection_m: deflection_mm * 1e-3,
        wheel_load_n,
        line,
    })
}
