//! Strict number parsing for the readers: finite decimal numbers with a `.` point, whole
//! numbers, and the diagnostics that explain what was found instead.

use super::error::{DataError, DataErrorKind};
use super::source::{Field, SourceText};

fn looks_like_decimal_comma(s: &str) -> bool {
    let mut parts = s.split(',');
    let (Some(a), Some(b), None) = (parts.next(), parts.next(), parts.next()) else {
        return false;
    };
    let a = a.strip_prefix(['-', '+']).unwrap_or(a);
    !a.is_empty()
        && !b.is_empty()
        && a.bytes().all(|c| c.is_ascii_digit())
        && b.bytes().all(|c| c.is_ascii_digit())
}

/// Parses a finite decimal number (`-1.68`, `0.01`, `4.032e-7`). Rejects `inf`, `NaN`, hex,
/// empty fields and a German decimal comma, each with its own help line.
pub fn parse_number(s: &str) -> Result<f64, (String, Option<String>)> {
    if s.is_empty() {
        return Err((
            "empty field where a number is expected".into(),
            Some("write the value, e.g. `0.00`; empty cells are not read as zero".into()),
        ));
    }
    let allowed = s
        .bytes()
        .all(|c| c.is_ascii_digit() || matches!(c, b'.' | b'-' | b'+' | b'e' | b'E'));
    let has_digit = s.bytes().any(|c| c.is_ascii_digit());
    if allowed && has_digit {
        if let Ok(v) = s.parse::<f64>() {
            if v.is_finite() {
                return Ok(v);
            }
            return Err((
                format!("`{}` is too large to be a measured value", shorten(s)),
                Some("check the exponent".into()),
            ));
        }
    }
    if looks_like_decimal_comma(s) {
        return Err((
            format!("`{}` uses a decimal comma", shorten(s)),
            Some(format!(
                "the decimal separator is `.`: write `{}`",
                shorten(&s.replace(',', "."))
            )),
        ));
    }
    Err((
        format!("`{}` is not a number", shorten(s)),
        Some("write a decimal number with `.` as the decimal point, e.g. `-1.68`".into()),
    ))
}

/// Parses a whole number (seat numbers, sample counts).
pub fn parse_integer(s: &str) -> Result<i64, (String, Option<String>)> {
    let digits = s.strip_prefix(['-', '+']).unwrap_or(s);
    if !digits.is_empty() && digits.bytes().all(|c| c.is_ascii_digit()) {
        return s.parse::<i64>().map_err(|_| {
            (
                format!("`{}` is too large", shorten(s)),
                Some("seat and sample numbers must fit in 64 bits".into()),
            )
        });
    }
    if let Ok(v) = parse_number(s) {
        return Err((
            format!("`{}` is not a whole number (read as {v})", shorten(s)),
            Some("seat numbers and counts are whole numbers, e.g. `12`".into()),
        ));
    }
    Err((
        format!("`{}` is not a whole number", shorten(s)),
        Some("write a whole number, e.g. `12`".into()),
    ))
}

/// A field as a message quotes it: at most 40 characters, escaped, `…` when cut
/// ([`crate::diag::text::excerpt`]).
pub fn shorten(s: &str) -> String {
    crate::diag::text::excerpt(s)
}

/// A finite number from `field`, or a diagnostic naming the column.
pub fn number(src: &SourceText, field: &Field<'_>, column: &str) -> Result<f64, DataError> {
    parse_number(field.text).map_err(|(msg, help)| {
        let kind = DataErrorKind::NotANumber;
        src.error(
            kind,
            field.span(),
            format!("{msg} in column `{}`", shorten(column)),
            "expected a number",
            help,
        )
    })
}

/// The plausible range of a data column, in the unit the file writes it in, and where the
/// range comes from. Readers reject values outside it at their field: a reading of 1e300 mm
/// is a broken file, not a track. The ranges are generous; they stop nonsense, not unusual
/// track.
#[derive(Debug, Clone, Copy)]
pub struct Plausible {
    /// Lowest plausible value, in `unit`.
    pub lo: f64,
    /// Highest plausible value, in `unit`.
    pub hi: f64,
    /// The column's unit as the file writes it (`mm`, `kN`, `m`).
    pub unit: &'static str,
    /// Where the range comes from (quoted in the help line).
    pub why: &'static str,
}

/// `value`, read from `field` of column `column`, if it lies in `range`; else a diagnostic
/// at the field with the range and its reason.
pub fn plausible(
    src: &SourceText,
    field: &Field<'_>,
    column: &str,
    value: f64,
    range: &Plausible,
) -> Result<f64, DataError> {
    if value >= range.lo && value <= range.hi {
        return Ok(value);
    }
    let show = |x: f64| crate::format::significant(x, 6);
    let unit = if range.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", range.unit)
    };
    Err(src.error(
        DataErrorKind::OutOfRange,
        field.span(),
        format!(
            "`{}` in column `{column}` is not a plausible value",
            shorten(field.text)
        ),
        format!("outside {} … {}{unit}", show(range.lo), show(range.hi)),
        Some(format!(
            "`{column}` must lie between {} and {}{unit}: {}",
            show(range.lo),
            show(range.hi),
            range.why
        )),
    ))
}

/// A number from `field` within `range` ([`number`], then [`plausible`]).
pub fn plausible_number(
    src: &SourceText,
    field: &Field<'_>,
    column: &str,
    range: &Plausible,
) -> Result<f64, DataError> {
    let v = number(src, field, column)?;
    plausible(src, field, column, v, range)
}

/// A whole number from `field`, or a diagnostic naming the column.
pub fn integer(src: &SourceText, field: &Field<'_>, column: &str) -> Result<i64, DataError> {
    parse_integer(field.text).map_err(|(msg, help)| {
        src.error(
            DataErrorKind::NotAnInteger,
            field.span(),
            format!("{msg} in column `{}`", shorten(column)),
            "expected a whole number",
            help,
        )
    })
}

/// The known name closest to `name` (by Jaro-Winkler similarity), for did-you-mean help.
pub fn closest<'a>(name: &str, known: &[&'a str]) -> Option<&'a str> {
    let lower = name.to_lowercase();
    known
        .iter()
        .map(|k| (strsim::jaro_winkler(&lower, &k.to_lowercase()), *k))
        .filter(|(score, _)| *score > 0.75)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, k)| k)
}

/// The sampling rate, Hz (1 / mean step), of a time column `t` (at least two samples,
/// increasing) whose sample `i` is on file line `lines[i]`: every step must lie within 1 % of
/// the median step (the column is printed with finite decimals), else an error at the first
/// row off the grid. `what` names the file's kind in the help ("record", "series").
pub fn uniform_sample_rate(
    src: &SourceText,
    t: &[f64],
    lines: &[usize],
    what: &str,
) -> Result<f64, DataError> {
    let n = t.len();
    // The median step is the nominal one; a gap or jitter shows against it, not against a
    // mean that the gap itself has shifted.
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let nominal = steps.get(steps.len() / 2).copied().unwrap_or(f64::NAN);
    for (i, w) in t.windows(2).enumerate() {
        let dt = w[1] - w[0];
        if (dt - nominal).abs() > 0.01 * nominal {
            let line = lines.get(i + 1).copied().unwrap_or(0);
            return Err(src.error(
                DataErrorKind::BadStep,
                src.line_span(line),
                format!(
                    "time step {} s differs from the nominal step {} s by more than 1 %",
                    crate::format::significant(dt, 6),
                    crate::format::significant(nominal, 6)
                ),
                "off the sampling grid",
                Some(format!(
                    "the {what} must be sampled at a constant rate; resample it or split it at \
                     the gap"
                )),
            ));
        }
    }
    let mean = (t[n - 1] - t[0]) / (n - 1) as f64;
    Ok(1.0 / mean)
}

/// A time-series header must start with the time column `t_s`: the error on the first field
/// otherwise (`help` says what the header of this format is). An empty header passes: the
/// callers report what is missing from it.
pub fn time_column_first(
    src: &SourceText,
    fields: &[Field<'_>],
    help: &str,
) -> Result<(), DataError> {
    match fields.first() {
        Some(f) if f.text != "t_s" => Err(src.error(
            DataErrorKind::MissingColumn,
            f.span(),
            format!(
                "the first column is `{}`, not the time column `t_s`",
                shorten(f.text)
            ),
            "expected `t_s`",
            Some(help.into()),
        )),
        _ => Ok(()),
    }
}
