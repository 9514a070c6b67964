//! Accelerometer records of track vibration, under trains or under an impulse hammer
//! (dissertation §3.3.4).
//!
//! A CSV with `#` comment lines allowed, a header whose first column is the time `t_s` (s, at a
//! constant rate) and then one column per accelerometer in m/s²; a hammer test adds the hammer's
//! force column in N, named by `vibration_record(…, hammer = "<column>")`. Every cell must hold a
//! number: an accelerometer record has no dropouts to bridge (a spectrum of a bridged gap would
//! be a spectrum of the bridge).

use std::path::Path;

use serde::Serialize;

use super::error::{DataError, DataErrorKind, Problems};
use super::source::{is_blank, is_comment, split_fields, Field, SourceText};
use super::values::{
    closest, number, plausible, shorten, time_column_first, uniform_sample_rate, Plausible,
};

/// Track acceleration, m/s².
const ACCELERATION_RANGE: Plausible = Plausible {
    lo: -2e4,
    hi: 2e4,
    unit: "m/s²",
    why: "rail accelerations under wheel impacts reach some hundred g; sleepers and ballast \
          far less",
};

/// Hammer force, N.
const FORCE_RANGE: Plausible = Plausible {
    lo: -1e4,
    hi: 1e6,
    unit: "N",
    why: "an impulse hammer on a rail head peaks at some ten to a few hundred kN",
};

/// A vibration record: one time base, accelerations per channel, the hammer force if any.
#[derive(Debug, Clone, Serialize)]
pub struct VibrationRecord {
    /// The file's display name.
    pub file: String,
    /// Sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// Accelerometer channel names in column order (the hammer column excluded).
    pub channels: Vec<String>,
    /// Acceleration per channel and sample, m/s².
    pub acceleration: Vec<Vec<f64>>,
    /// The hammer force per sample, N, when the record names a hammer column.
    pub hammer_n: Option<Vec<f64>>,
}

/// Reads a vibration record; `hammer` names the force column of a hammer test.
pub fn read_vibration_record(
    path: &Path,
    hammer: Option<&str>,
) -> Result<VibrationRecord, DataError> {
    parse(SourceText::read(path, "a vibration record")?, hammer)
}

/// Parses bytes; `name` is shown in diagnostics.
pub fn parse_vibration_record(
    name: &str,
    bytes: &[u8],
    hammer: Option<&str>,
) -> Result<VibrationRecord, DataError> {
    parse(SourceText::from_bytes(name, bytes), hammer)
}

/// The header: column names after `t_s` and the index of the hammer column among them.
struct Header {
    names: Vec<String>,
    hammer: Option<usize>,
}

fn parse(src: SourceText, hammer: Option<&str>) -> Result<VibrationRecord, DataError> {
    let mut problems = Problems::default();
    let mut header: Option<Header> = None;
    let (mut t, mut lines) = (Vec::new(), Vec::new());
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for line in src.lines() {
        if problems.full() {
            break;
        }
        if is_comment(line.text) || is_blank(line.text) {
            continue;
        }
        let fields = split_fields(&line, ',');
        let Some(h) = &header else {
            let h = read_header(&src, &fields, hammer)?;
            columns = vec![Vec::new(); h.names.len()];
            header = Some(h);
            continue;
        };
        if fields.len() != h.names.len() + 1 {
            let span = fields
                .get(h.names.len() + 1)
                .map_or((line.start + line.text.len(), 0), Field::span);
            problems.push(src.error(
                DataErrorKind::FieldCount,
                span,
                format!(
                    "row has {} values, the header has {} columns",
                    fields.len(),
                    h.names.len() + 1
                ),
                "here",
                Some("each row holds the time in s and one number per column".into()),
            ));
            continue;
        }
        match row(&src, h, &fields) {
            Ok((ti, values)) => {
                t.push(ti);
                lines.push(line.number);
                columns.iter_mut().zip(values).for_each(|(c, v)| c.push(v));
            }
            Err(e) => problems.push(e),
        }
    }
    let Some(h) = header else {
        return Err(DataError::without_location(
            DataErrorKind::Empty,
            src.name(),
            "the vibration record has no header line",
            Some(
                "the first line must be `t_s,<channel>,…` (time in s, accelerations in m/s²)"
                    .into(),
            ),
        ));
    };
    if problems.any() {
        return Err(problems.into_error(|| {
            DataError::without_location(DataErrorKind::Empty, src.name(), "bad rows", None)
        }));
    }
    if t.len() < 2 {
        return Err(DataError::without_location(
            DataErrorKind::Empty,
            src.name(),
            "the vibration record holds fewer than two samples",
            Some("add one row per sample: the time in s, then the accelerations".into()),
        ));
    }
    let rate = uniform_sample_rate(&src, &t, &lines, "record")?;
    let hammer_n = h.hammer.map(|i| columns[i].clone());
    let (channels, acceleration) = h
        .names
        .into_iter()
        .zip(columns)
        .enumerate()
        .filter(|(i, _)| Some(*i) != h.hammer)
        .map(|(_, nc)| nc)
        .unzip();
    Ok(VibrationRecord {
        file: src.name().to_owned(),
        sample_rate_hz: rate,
        channels,
        acceleration,
        hammer_n,
    })
}

fn read_header(
    src: &SourceText,
    fields: &[Field<'_>],
    hammer: Option<&str>,
) -> Result<Header, DataError> {
    let help = "the header is `t_s,<channel>,…` (time in s, accelerations in m/s², a hammer \
                force in N)";
    time_column_first(src, fields, help)?;
    let names: Vec<String> = fields.iter().skip(1).map(|f| f.text.to_owned()).collect();
    let end = fields.last().map_or(0, |f| f.end);
    let hammer = match hammer {
        None => None,
        Some(col) => match names.iter().position(|n| n == col) {
            Some(i) => Some(i),
            None => {
                let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                return Err(src.error(
                    DataErrorKind::MissingColumn,
                    (end, 0),
                    format!("the record has no hammer column `{}`", shorten(col)),
                    "header ends here",
                    Some(match closest(col, &refs) {
                        Some(c) => format!("did you mean `{c}`?"),
                        None => format!("the columns are {}", refs.join(", ")),
                    }),
                ));
            }
        },
    };
    if names.is_empty() || (hammer.is_some() && names.len() < 2) {
        return Err(src.error(
            DataErrorKind::MissingColumn,
            (end, 0),
            "the vibration record has no accelerometer column",
            "header ends here",
            Some(help.into()),
        ));
    }
    Ok(Header { names, hammer })
}

/// One data row: the time and every column's value (SI), checked for plausibility.
fn row(src: &SourceText, h: &Header, fields: &[Field<'_>]) -> Result<(f64, Vec<f64>), DataError> {
    let t = number(src, &fields[0], "t_s")?;
    let mut values = Vec::with_capacity(h.names.len());
    for (i, (f, name)) in fields[1..].iter().zip(&h.names).enumerate() {
        let range = if Some(i) == h.hammer {
            &FORCE_RANGE
        } else {
            &ACCELERATION_RANGE
        };
        let v = number(src, f, name).and_then(|v| plausible(src, f, name, v, range))?;
        values.push(v);
    }
    Ok((t, values))
}
