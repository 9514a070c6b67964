//! Closed-form analyses a scenario can ask for (their formulas run in `exec`).

use super::FieldSpans;
use super::Rail;
use crate::syntax::Span;
use serde::Serialize;

/// One analysis block of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The block's name (or its kind when unnamed).
    pub name: String,
    /// What to compute.
    pub kind: AnalysisKind,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// The closed forms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum AnalysisKind {
    /// Zimmermann's beam on elastic foundation (Table 1).
    Zimmermann(Zimmermann),
    /// DB 1993 empirical maximum wheel load (Table 2, Table 41).
    Db1993(Db1993),
    /// The §6.4 limit curve max Q = Q·(1 + (V² + 128000)/625000), V in km/h.
    LimitCurve(LimitCurve),
    /// Minimum measurement length (Table 6).
    MinLength(MinLength),
    /// Wavelength excited by a vehicle frequency, λ = V/f (Table 42).
    Wavelength(Wavelength),
}

/// One column of a Zimmermann table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZimmermannCase {
    /// Column heading.
    pub label: String,
    /// Pad stiffness c_pad, N/m.
    pub pad_stiffness: f64,
    /// Ballast stiffness c_ballast, N/m (in series with the pad: C = 1/(1/c_pad + 1/c_ballast)).
    pub ballast_stiffness: f64,
    /// The case block.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// Zimmermann: L = (4EI·a/C)^¼, y0 = Q·a/(2·C·L), S = Q·a/(2L), p = S/(F/2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zimmermann {
    /// The rail (E and I are used).
    pub rail: Rail,
    /// Sleeper spacing a, m.
    pub spacing: f64,
    /// Static wheel load Q, N.
    pub wheel_load: f64,
    /// Contact area F of the whole sleeper, m² (p uses half of it per rail); `None`: no p row.
    pub sleeper_area: Option<f64>,
    /// Columns.
    pub cases: Vec<ZimmermannCase>,
}

/// Track quality classes of DB 1993 with their factor n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TrackQuality {
    /// n = 0.10
    VeryGood,
    /// n = 0.15
    Good,
    /// n = 0.20
    Bad,
    /// n = 0.25
    VeryBad,
}

impl TrackQuality {
    /// The factor n.
    pub fn n(self) -> f64 {
        match self {
            TrackQuality::VeryGood => 0.10,
            TrackQuality::Good => 0.15,
            TrackQuality::Bad => 0.20,
            TrackQuality::VeryBad => 0.25,
        }
    }
}

/// Train type for the DB 1993 speed factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TrainKind {
    /// φ = 1 + (V − 60)/380 for V > 60 km/h.
    Passenger,
    /// φ = 1 + (V − 60)/160 for V > 60 km/h.
    Freight,
}

/// One row of a DB 1993 table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Db1993Case {
    /// Row label (e.g. the XYZ code `611`).
    pub label: String,
    /// Speed, m/s.
    pub speed: f64,
    /// Track quality factor n.
    pub n: f64,
    /// The class n came from, if written as a class.
    pub quality: Option<TrackQuality>,
    /// The case block.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// DB 1993: max Q = Q·(1 + t·n·φ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Db1993 {
    /// Confidence factor t (default 3, 99.7 %).
    pub t: f64,
    /// Train type (default passenger).
    pub train: TrainKind,
    /// Static wheel load Q, N; `None`: only the factors and DLF are reported.
    pub wheel_load: Option<f64>,
    /// Rows.
    pub cases: Vec<Db1993Case>,
}

/// The §6.4 limit curve, evaluated at the given speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitCurve {
    /// Static wheel load, N; `None`: only the factor is reported.
    pub wheel_load: Option<f64>,
    /// Speeds, m/s (valid 60–300 km/h).
    pub speeds: Vec<f64>,
}

/// Minimum measurement length: λ = V/f, length = repeats·λ rounded down.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinLength {
    /// Car-body frequency f, Hz (the dissertation: 1 Hz).
    pub car_body_frequency: f64,
    /// Wavelength repeats (the dissertation: 8).
    pub repeats: u32,
    /// Rounding step, m (the dissertation rounds down to 50 m).
    pub round_down_to: f64,
    /// Speeds, m/s.
    pub speeds: Vec<f64>,
}

/// λ = V/f for every speed and frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Wavelength {
    /// Frequencies, Hz.
    pub frequencies: Vec<f64>,
    /// Speeds, m/s.
    pub speeds: Vec<f64>,
}
