//! Closed-form analyses a scenario can ask for (their formulas run in `exec`).

use super::schema::ranges::{self as rg, r, LAYER_STIFFNESS, NONE};
use super::schema::{FieldSpec, Limit, Range, Symbolic};
use super::FieldSpans;
use super::Rail;
use crate::syntax::Span;
use crate::units::Dim;
use serde::Serialize;

crate::symbols!(TrackQuality {
    "very_good" => VeryGood,
    "good" => Good,
    "bad" => Bad,
    "very_bad" => VeryBad,
});

crate::symbols!(TrainKind {
    "passenger" => Passenger,
    "freight" => Freight,
});

/// How to write the speeds of a closed form.
const SPEEDS_EXAMPLE: &str = "[160 km/h, 250 km/h, 300 km/h]";

crate::schema! {
    /// Fields of `zimmermann` blocks (Table 1).
    pub mod zimmermann_schema ["zimmermann"] "Zimmermann's closed form; `case` blocks take their defaults from the block." {
        RAIL = FieldSpec::block("rail", "rail").example("r60e2").doc("the rail");
        SPACING = FieldSpec::quantity("spacing", Dim::LENGTH, Limit::Positive).example("600 mm")
            .doc("seat spacing").range(rg::SPACING);
        WHEEL_LOAD = FieldSpec::quantity("wheel_load", Dim::FORCE, Limit::Positive).example("100 kN")
            .doc("wheel load").range(rg::WHEEL_LOAD);
        SLEEPER_AREA = FieldSpec::quantity("sleeper_area", Dim::AREA, Limit::Positive).example("546000 mm^2")
            .optional("none").doc("sleeper bearing area (for the ballast pressure)")
            .range(r(0.02, 4.0, "mm^2", 1e-6, "a B70 sleeper bears on 546 000 mm²"));
        PAD_STIFFNESS = FieldSpec::quantity("pad_stiffness", Dim::STIFFNESS, Limit::Positive)
            .example("40 kN/mm").optional("set in each case").doc("pad stiffness").range(LAYER_STIFFNESS);
        BALLAST_STIFFNESS = FieldSpec::quantity("ballast_stiffness", Dim::STIFFNESS, Limit::Positive)
            .example("125 kN/mm").optional("set in each case").doc("ballast stiffness").range(LAYER_STIFFNESS);
    }
}

crate::schema! {
    /// Fields of a `zimmermann` block's `case` blocks.
    pub mod zimmermann_case_schema ["case"] "One row of a Zimmermann table." {
        LABEL = FieldSpec::text("label").example("\"soft pad\"").optional("the case's name").doc("row label");
        PAD_STIFFNESS = zimmermann_schema::PAD_STIFFNESS.optional("the block's");
        BALLAST_STIFFNESS = zimmermann_schema::BALLAST_STIFFNESS.optional("the block's");
    }
}

crate::schema! {
    /// Fields of `db1993` blocks (Table 2).
    pub mod db1993_schema ["db1993"] "The DB 1993 dynamic factor, one `case` block per row." {
        T = FieldSpec::quantity("t", Dim::NONE, Limit::Positive).example("3").default_num(3.0, "3")
            .doc("statistical safety factor t").range(r(NONE, 10.0, "", 1.0, "DB 1993 uses t = 1–3 (68.3–99.7 %)"));
        TRAIN = FieldSpec::symbol("train", TrainKind::NAMES).default_symbol("passenger").doc("train type");
        WHEEL_LOAD = FieldSpec::quantity("wheel_load", Dim::FORCE, Limit::Positive).example("105 kN")
            .optional("none").doc("wheel load, for forces in the table").range(rg::WHEEL_LOAD);
    }
}

/// Where the plausible track quality factors come from.
const QUALITY: Range = r(
    NONE,
    10.0,
    "",
    1.0,
    "DB 1993's track quality factors n are 0.1–0.3",
);

crate::schema! {
    /// Fields of a `db1993` block's `case` blocks.
    pub mod db1993_case_schema ["case"] "One row of a DB 1993 table." {
        LABEL = FieldSpec::text("label").example("\"soft pad\"").optional("the case's name").doc("row label");
        SPEED = FieldSpec::quantity("speed", Dim::SPEED, Limit::Positive).example("160 km/h")
            .doc("speed").range(rg::SPEED);
        QUALITY = FieldSpec::other("quality", "`very_good` | `good` | `bad` | `very_bad` | a factor n")
            .example("very_good").doc("track quality");
    }
}

/// A `db1993` case's quality written as the factor n (`quality = 0.10`).
pub const DB1993_QUALITY_N: FieldSpec = FieldSpec::quantity("quality", Dim::NONE, Limit::Positive)
    .example("0.10")
    .range(QUALITY);

crate::schema! {
    /// Fields of `limit_curve` blocks (§6.4).
    pub mod limit_curve_schema ["limit_curve"] "The §6.4 limit curve (straight track, 60–300 km/h)." {
        WHEEL_LOAD = FieldSpec::quantity("wheel_load", Dim::FORCE, Limit::Positive).example("105 kN")
            .optional("none").doc("wheel load").range(rg::WHEEL_LOAD);
        SPEEDS = FieldSpec::quantity("speeds", Dim::SPEED, Limit::Positive).example(SPEEDS_EXAMPLE).list("160 km/h")
            .doc("speeds of the rows").range(rg::SPEED);
    }
}

crate::schema! {
    /// Fields of `min_length` blocks (Table 6).
    pub mod min_length_schema ["min_length"] "The minimum measured length per speed (Table 6)." {
        CAR_BODY_FREQUENCY = FieldSpec::quantity("car_body_frequency", Dim::FREQUENCY, Limit::Positive)
            .example("1 Hz").doc("car-body eigenfrequency")
            .range(r(0.01, 100.0, "Hz", 1.0, "car bodies bounce and pitch at about 1 Hz"));
        REPEATS = FieldSpec::count("repeats", 1).example("8").doc("repeats of the wavelength")
            .counts(1, 1000, "Table 6 uses 8 repeats of the wavelength");
        ROUND_DOWN_TO = FieldSpec::quantity("round_down_to", Dim::LENGTH, Limit::Positive).example("50 m")
            .doc("rounding step").range(r(NONE, 10_000.0, "m", 1.0, "Table 6 rounds down to 50 m"));
        SPEEDS = limit_curve_schema::SPEEDS;
    }
}

crate::schema! {
    /// Fields of `wavelength` blocks (Table 42).
    pub mod wavelength_schema ["wavelength"] "Wavelengths λ = V/f excited at each speed (Table 42)." {
        FREQUENCIES = FieldSpec::quantity("frequencies", Dim::FREQUENCY, Limit::Positive)
            .example("[4.5 Hz, 20 Hz]").list("4.5 Hz").doc("frequencies")
            .range(r(NONE, 100e3, "Hz", 1.0, "vehicle–track frequencies of interest end well below 100 kHz"));
        SPEEDS = limit_curve_schema::SPEEDS;
    }
}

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
