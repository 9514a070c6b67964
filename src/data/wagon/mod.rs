//! Track-recording-wagon export, the "CLS" wagon's spreadsheet export (FORMATS.md §2).
//!
//! ```text
//! Datei;C:\...\obb11lr.CLS          ← header block: `key;value`, German keys
//! Gleis;Leftrail
//! Start-KM;0
//! 15446;Position;Pfeilhöhe;Spur;Querhöhe;Verwindung;A1;A2;Gradient;Radius
//! @
//! 1;0;-1.68;1436.57;2.88;0.26;-29.5;30.5;0.546;>5000
//! ```
//!
//! The line before `@` holds the sample count and the column names; each data row starts with
//! its sample number. Fields are separated by `;` or a tab, the decimal point is `.`. Every
//! value is converted to SI on reading: mm → m for the chord signals, gauge, cross level and
//! twist; ‰ → m/m for the gradient. Radius may be text such as `>5000`, kept as [`Radius`].
//!
//! Decisions (documented because the format leaves them open):
//! - Column names match without case or umlaut spelling (`Pfeilhöhe`, `Pfeilhoehe`), and
//!   `Spurweite` is accepted for `Spur`. All nine columns are required; an unknown column is an
//!   error with a did-you-mean.
//! - A sample count that differs from the number of data rows is an **error**: it means a
//!   truncated or edited export, and a silently shorter profile would shift every later
//!   position-dependent result.
//! - Sample numbers must count up by one and positions must increase strictly.
//! - Files that are not UTF-8 are read as Windows-1252, the export's usual encoding.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

mod parse;

use super::error::DataError;
use super::source::SourceText;
use super::values::parse_number;

/// A Radius cell: a number, a bound such as `>5000`, or other text.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Radius {
    /// A radius in m (the sign gives the curve's direction, as the wagon writes it).
    Value(f64),
    /// `>R`: larger than R m (practically straight track).
    GreaterThan(f64),
    /// `<R`: smaller than R m.
    LessThan(f64),
    /// Any other text, kept as written.
    Text(String),
    /// An empty cell.
    Missing,
}

impl Radius {
    fn parse(s: &str) -> Self {
        if s.is_empty() {
            return Self::Missing;
        }
        if let Some(rest) = s.strip_prefix('>') {
            if let Ok(v) = parse_number(rest.trim()) {
                return Self::GreaterThan(v);
            }
        }
        if let Some(rest) = s.strip_prefix('<') {
            if let Ok(v) = parse_number(rest.trim()) {
                return Self::LessThan(v);
            }
        }
        match parse_number(s) {
            Ok(v) => Self::Value(v),
            Err(_) => Self::Text(s.to_owned()),
        }
    }
}

/// The header block. Known keys are typed; every other key is kept in `other`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct WagonHeader {
    /// `Datei`: the wagon's own file name.
    pub file: Option<String>,
    /// `Gleis`: which rail or track was recorded (e.g. `Leftrail`).
    pub track: Option<String>,
    /// `Datum`: recording date as written (e.g. `22.07.2014`).
    pub date: Option<String>,
    /// `Zeit`: recording time as written.
    pub time: Option<String>,
    /// `Bediener`: operator.
    pub operator: Option<String>,
    /// `Start-KM`: chainage of position 0, km as written in the file.
    pub start_km: Option<f64>,
    /// Every other `key;value` line, in key order.
    pub other: BTreeMap<String, String>,
}

/// The wagon channels a geometry source can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum WagonChannel {
    /// `Pfeilhöhe`: horizontal versine (lateral chord measure).
    Pfeilhoehe,
    /// `Spur`: gauge.
    Spur,
    /// `Querhöhe`: cross level (cant).
    Querhoehe,
    /// `Verwindung`: twist.
    Verwindung,
    /// `A1`: vertical chord measure, left rail.
    A1,
    /// `A2`: vertical chord measure, right rail.
    A2,
    /// `Gradient`.
    Gradient,
}

impl WagonChannel {
    /// Every channel, in file order.
    pub const ALL: [WagonChannel; 7] = [
        Self::Pfeilhoehe,
        Self::Spur,
        Self::Querhoehe,
        Self::Verwindung,
        Self::A1,
        Self::A2,
        Self::Gradient,
    ];

    /// The channel's column name as the wagon writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pfeilhoehe => "Pfeilhöhe",
            Self::Spur => "Spur",
            Self::Querhoehe => "Querhöhe",
            Self::Verwindung => "Verwindung",
            Self::A1 => "A1",
            Self::A2 => "A2",
            Self::Gradient => "Gradient",
        }
    }

    /// Looks a channel up by its column name (any case, `oe` for `ö`).
    pub fn from_name(name: &str) -> Option<Self> {
        match fold(name).as_str() {
            "pfeilhoehe" => Some(Self::Pfeilhoehe),
            "spur" | "spurweite" => Some(Self::Spur),
            "querhoehe" => Some(Self::Querhoehe),
            "verwindung" => Some(Self::Verwindung),
            "a1" => Some(Self::A1),
            "a2" => Some(Self::A2),
            "gradient" => Some(Self::Gradient),
            _ => None,
        }
    }
}

/// A whole wagon export in SI units, one entry per sample in every column.
#[derive(Debug, Clone, Serialize)]
pub struct WagonData {
    /// The file's display name.
    pub file: String,
    /// The header block.
    pub header: WagonHeader,
    /// Sample numbers as written (consecutive).
    pub sample: Vec<i64>,
    /// `Position`: running distance, m.
    pub position_m: Vec<f64>,
    /// `Pfeilhöhe`: horizontal versine, m (file: mm). A chord signal, not absolute geometry.
    pub lateral_versine_m: Vec<f64>,
    /// `Spur`: gauge, m (file: mm).
    pub gauge_m: Vec<f64>,
    /// `Querhöhe`: cross level, m (file: mm).
    pub cross_level_m: Vec<f64>,
    /// `Verwindung`: twist, m (file: mm).
    pub twist_m: Vec<f64>,
    /// `A1`: vertical chord measure, left rail, m (file: mm). A chord signal.
    pub chord_a1_m: Vec<f64>,
    /// `A2`: vertical chord measure, right rail, m (file: mm). A chord signal.
    pub chord_a2_m: Vec<f64>,
    /// `Gradient`: m/m (file: ‰).
    pub gradient: Vec<f64>,
    /// `Radius`, m, or text.
    pub radius: Vec<Radius>,
    /// 1-based file line of each sample.
    pub line: Vec<usize>,
}

impl WagonData {
    /// The samples of one channel, in SI (m, or m/m for the gradient).
    pub fn channel(&self, c: WagonChannel) -> &[f64] {
        match c {
            WagonChannel::Pfeilhoehe => &self.lateral_versine_m,
            WagonChannel::Spur => &self.gauge_m,
            WagonChannel::Querhoehe => &self.cross_level_m,
            WagonChannel::Verwindung => &self.twist_m,
            WagonChannel::A1 => &self.chord_a1_m,
            WagonChannel::A2 => &self.chord_a2_m,
            WagonChannel::Gradient => &self.gradient,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.position_m.len()
    }

    /// True when the file has no samples (never, for a file that read without error).
    pub fn is_empty(&self) -> bool {
        self.position_m.is_empty()
    }

    /// Mean position step, m (`None` with fewer than two samples).
    pub fn mean_step_m(&self) -> Option<f64> {
        let n = self.position_m.len();
        (n >= 2).then(|| (self.position_m[n - 1] - self.position_m[0]) / (n - 1) as f64)
    }

    /// Largest deviation of any step from the mean step, m (0 for a uniform grid).
    pub fn max_step_deviation_m(&self) -> f64 {
        let Some(mean) = self.mean_step_m() else {
            return 0.0;
        };
        self.position_m
            .windows(2)
            .map(|w| (w[1] - w[0] - mean).abs())
            .fold(0.0, f64::max)
    }
}

/// Reads a wagon export from disk.
pub fn read_wagon(path: &Path) -> Result<WagonData, DataError> {
    parse::parse_wagon_source(SourceText::read(path, "a track-recording-wagon export")?)
}

/// Parses wagon-export bytes; `name` is shown in diagnostics.
pub fn parse_wagon(name: &str, bytes: &[u8]) -> Result<WagonData, DataError> {
    parse::parse_wagon_source(SourceText::from_bytes(name, bytes))
}

/// Lower case, umlauts spelt out, blanks removed.
fn fold(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for c in name.chars().flat_map(char::to_lowercase) {
        match c {
            'ä' => out.push_str("ae"),
            'ö' => out.push_str("oe"),
            'ü' => out.push_str("ue"),
            'ß' => out.push_str("ss"),
            c if c.is_whitespace() => {}
            c => out.push(c),
        }
    }
    out
}
