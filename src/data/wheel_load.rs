//! Measured (or exported) wheel-load time series, the loop's dynamic measurement.
//!
//! A CSV with `#` comment lines allowed before and between rows, a header whose first column
//! is the time `t_s` (s, uniformly sampled, strictly increasing) and then named columns of
//! numbers; wheel loads are in kN in columns `<wheel>_kn` (the dvti export also writes
//! `x_m` and `<wheel>_raw_kn`, unfiltered). A file with a single load column may call it
//! `wheel_load_kn`. `wheel_load_series(file, wheel = "ws1.right", filtered = false)` picks
//! `ws1.right_raw_kn`; with `filtered = true` (default) `ws1.right_kn`.

use std::path::Path;

use dvti_loop::effects::dynamic::{too_few_wheel_load_samples, MIN_WHEEL_LOAD_SAMPLES};
use serde::Serialize;

use super::error::{DataError, DataErrorKind, Problems};
use super::source::{is_blank, is_comment, split_fields, Field, SourceText};
use super::values::{
    closest, number, plausible, time_column_first, uniform_sample_rate, Plausible,
};

/// A measured wheel load, kN (compression positive).
const LOAD_RANGE: Plausible = Plausible {
    lo: -200.0,
    hi: 2000.0,
    unit: "kN",
    why: "dynamic wheel loads reach 2–4 times the static load (some 500 kN under wheel \
          flats); a filtered series may dip slightly below zero where a wheel lifts",
};

/// One wheel's load series from a file.
#[derive(Debug, Clone, Serialize)]
pub struct WheelLoadData {
    /// The file's display name.
    pub file: String,
    /// The column read.
    pub column: String,
    /// Sample rate, Hz (1 / mean step).
    pub sample_rate_hz: f64,
    /// Wheel load per sample, N (compression positive).
    pub load_n: Vec<f64>,
}

/// Reads `path` and takes the load of `wheel` (see the module doc for the column rule).
pub fn read_wheel_load(
    path: &Path,
    wheel: &str,
    filtered: bool,
) -> Result<WheelLoadData, DataError> {
    parse(SourceText::read(path, "a wheel-load CSV")?, wheel, filtered)
}

/// Parses bytes; `name` is shown in diagnostics.
pub fn parse_wheel_load(
    name: &str,
    bytes: &[u8],
    wheel: &str,
    filtered: bool,
) -> Result<WheelLoadData, DataError> {
    parse(SourceText::from_bytes(name, bytes), wheel, filtered)
}

fn parse(src: SourceText, wheel: &str, filtered: bool) -> Result<WheelLoadData, DataError> {
    let mut problems = Problems::default();
    let mut header: Option<(usize, String, usize)> = None; // (column, name, field count)
    let mut t = Vec::new();
    let mut load = Vec::new();
    let mut lines = Vec::new();
    for line in src.lines() {
        if problems.full() {
            break;
        }
        if is_comment(line.text) || is_blank(line.text) {
            continue;
        }
        let fields = split_fields(&line, ',');
        let Some((col, name, width)) = &header else {
            header = Some(select_column(&src, &fields, wheel, filtered)?);
            continue;
        };
        if fields.len() != *width {
            let span = fields
                .get(*width)
                .map_or((line.start + line.text.len(), 0), Field::span);
            problems.push(src.error(
                DataErrorKind::FieldCount,
                span,
                format!(
                    "row has {} values, the header has {width} columns",
                    fields.len()
                ),
                "here",
                Some("each row holds the time in s and one number per column".into()),
            ));
            continue;
        }
        let (Some(tf), Some(vf)) = (fields.first(), fields.get(*col)) else {
            continue;
        };
        let kn = number(&src, vf, name).and_then(|v| plausible(&src, vf, name, v, &LOAD_RANGE));
        let (ti, vi) = match (number(&src, tf, "t_s"), kn) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(e), _) | (_, Err(e)) => {
                problems.push(e);
                continue;
            }
        };
        if let Some(&prev) = t.last() {
            if ti <= prev {
                problems.push(src.error(
                    DataErrorKind::NotIncreasing,
                    tf.span(),
                    format!("time {ti} s does not increase (previous {prev} s)"),
                    "not increasing",
                    Some("t_s must increase strictly from row to row".into()),
                ));
                continue;
            }
        }
        t.push(ti);
        load.push(vi * 1e3);
        lines.push(line.number);
    }
    let Some((_, column, _)) = header else {
        return Err(DataError::without_location(
            DataErrorKind::Empty,
            src.name(),
            "the wheel-load file has no header line",
            Some("the first line must be `t_s,<wheel>_kn,…`".into()),
        ));
    };
    if problems.any() {
        return Err(problems.into_error(|| {
            DataError::without_location(DataErrorKind::Empty, src.name(), "bad rows", None)
        }));
    }
    if t.len() < MIN_WHEEL_LOAD_SAMPLES {
        return Err(DataError::without_location(
            DataErrorKind::Empty,
            src.name(),
            too_few_wheel_load_samples(t.len()),
            Some("add one row per sample: the time in s, then the loads in kN".into()),
        ));
    }
    let rate = uniform_sample_rate(&src, &t, &lines, "series")?;
    Ok(WheelLoadData {
        file: src.name().to_owned(),
        column,
        sample_rate_hz: rate,
        load_n: load,
    })
}

/// The header's time column and the wheel's load column: (index, name, field count).
fn select_column(
    src: &SourceText,
    fields: &[Field<'_>],
    wheel: &str,
    filtered: bool,
) -> Result<(usize, String, usize), DataError> {
    time_column_first(
        src,
        fields,
        "the header is `t_s,<wheel>_kn,…` (time in s, loads in kN)",
    )?;
    let want = if filtered {
        format!("{wheel}_kn")
    } else {
        format!("{wheel}_raw_kn")
    };
    let names: Vec<&str> = fields.iter().map(|f| f.text).collect();
    if let Some(i) = names.iter().position(|n| *n == want) {
        return Ok((i, want, fields.len()));
    }
    let loads: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| n.ends_with("_kn"))
        .collect();
    if loads == ["wheel_load_kn"] {
        if let Some(i) = names.iter().position(|n| *n == "wheel_load_kn") {
            return Ok((i, "wheel_load_kn".into(), fields.len()));
        }
    }
    let end = fields.last().map_or(0, |f| f.end);
    let help = match closest(&want, &loads) {
        Some(c) => format!(
            "did you mean the column `{c}`? The load columns are {}",
            loads.join(", ")
        ),
        None if loads.is_empty() => "add a load column `<wheel>_kn` (kN)".into(),
        None => format!("the load columns are {}", loads.join(", ")),
    };
    Err(src.error(
        DataErrorKind::MissingColumn,
        (end, 0),
        format!("no column `{want}` for wheel \"{wheel}\""),
        "header ends here",
        Some(help),
    ))
}
