//! Physical plausibility ranges of scenario values, and the ranges several fields share.
//!
//! Dimension and sign checks ([`super::Limit`]) say whether a value can mean anything; these
//! ranges say whether it can describe a railway. They are generous on purpose: they reject
//! nonsense (`speed = 1e300 km/h`, a 1 km rail-seat spacing), not unusual track. Each range
//! says where it comes from; the diagnostic's help line quotes it. A field's range is part of
//! its [`super::FieldSpec`]; a quantity without one is bounded by its dimension ([`by_dim`]),
//! so every quantity the language accepts has some bound.

use crate::units::{format_number, Dim};

/// A plausible range, inclusive, in SI units, with the unit it is written in for messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end, SI (`f64::NEG_INFINITY`: none beyond the field's sign limit).
    pub lo: f64,
    /// Upper end, SI.
    pub hi: f64,
    /// Unit the range is shown in (`km/h`); empty for plain numbers.
    pub unit: &'static str,
    /// SI value of one `unit`.
    pub per: f64,
    /// Where the range comes from (quoted in the help line).
    pub why: &'static str,
}

impl Range {
    /// True when `x` (SI) lies in the range.
    pub fn contains(&self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }

    /// `x` (SI) in the range's unit: `600 km/h`.
    pub fn show(&self, x: f64) -> String {
        let v = format_number(x / self.per);
        if self.unit.is_empty() {
            v
        } else {
            format!("{v} {}", self.unit)
        }
    }

    /// "lie between 1 kN and 500 kN", "be at most 600 km/h" (what a value must do).
    pub fn describe(&self) -> String {
        if self.lo == f64::NEG_INFINITY {
            format!("be at most {}", self.show(self.hi))
        } else {
            format!(
                "lie between {} and {}",
                self.show(self.lo),
                self.show(self.hi)
            )
        }
    }
}

/// No lower end beyond the sign limit.
pub const NONE: f64 = f64::NEG_INFINITY;
/// SI value of one unit.
pub const MM: f64 = 1e-3;
/// SI value of one unit.
pub const KMH: f64 = 1.0 / 3.6;
/// SI value of one unit.
pub const KN: f64 = 1e3;
/// SI value of one unit.
pub const KN_MM: f64 = 1e6;

/// A range from `lo` to `hi` (SI), shown in `unit` (`per` SI each), from `why`.
pub const fn r(lo: f64, hi: f64, unit: &'static str, per: f64, why: &'static str) -> Range {
    Range {
        lo,
        hi,
        unit,
        per,
        why,
    }
}

/// A range several fields share.
pub const SPEED: Range = r(
    NONE,
    600.0 * KMH,
    "km/h",
    KMH,
    "the fastest train ever ran at 574.8 km/h (TGV V150, 2007)",
);
/// A range several fields share.
pub const WHEEL_LOAD: Range = r(
    1.0 * KN,
    500.0 * KN,
    "kN",
    KN,
    "a 40 t axle, the heaviest in service, puts 196 kN on each wheel",
);
/// A range several fields share.
pub const LAYER_STIFFNESS: Range = r(
    0.1 * KN_MM,
    10_000.0 * KN_MM,
    "kN/mm",
    KN_MM,
    "rail pads are 20–1000 kN/mm, mats and subgrade springs per seat softer; nothing under a rail seat is softer than 0.1 or stiffer than 10 000 kN/mm",
);
/// A range several fields share.
pub const LAYER_DAMPING: Range = r(
    NONE,
    1e7,
    "kN*s/m",
    1e3,
    "track layers damp 10–100 kN·s/m per seat (ballast 58.8 kN·s/m in the dissertation)",
);
/// A range several fields share.
pub const DEFLECTION: Range = r(
    NONE,
    20.0 * MM,
    "mm",
    MM,
    "a rail deflection beyond about 20 mm under one wheel is not a track (the measured sections deflect 0.7–2.3 mm)",
);
/// A range several fields share.
pub const SPACING: Range = r(
    0.1,
    5.0,
    "m",
    1.0,
    "sleepers lie 0.5–0.75 m apart; even slab-track bearers and bridge timbers stay within 0.1–5 m",
);
/// A range several fields share.
pub const IRREGULARITY_SD: Range = r(
    NONE,
    50.0 * MM,
    "mm",
    MM,
    "vertical irregularity of running track has an sd of about 0.5–3 mm; 50 mm is far beyond any track in service",
);
/// A range several fields share.
pub const POSITION: Range = r(
    -1000.0,
    1000.0,
    "m",
    1.0,
    "positions in the vehicle frame lie within a vehicle; no train is longer than 2 km",
);
/// A range several fields share.
pub const WHEEL_DEFECT_DEPTH: Range = r(
    NONE,
    20.0 * MM,
    "mm",
    MM,
    "wheels are taken out of service with flats or dips of a few mm; 20 mm is beyond any",
);
/// A range several fields share.
pub const SUSPENSION_STIFFNESS: Range = r(
    NONE,
    1e10,
    "N/m",
    1.0,
    "vehicle springs are 1e5–1e7 N/m per element; 1e10 N/m is stiffer than any spring",
);

/// A plausible range of whole numbers, inclusive, with where it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CountRange {
    /// Lowest plausible value.
    pub lo: u64,
    /// Highest plausible value.
    pub hi: u64,
    /// Where the range comes from (quoted in the help line).
    pub why: &'static str,
}

/// The bound of a quantity with no range of its own: a value of this dimension beyond it is
/// nonsense whatever the field (a length beyond 1000 km, a force beyond 10 MN).
pub fn by_dim(dim: Dim) -> Range {
    let any = |hi: f64, unit: &'static str, per: f64, why: &'static str| r(-hi, hi, unit, per, why);
    match dim {
        d if d == Dim::LENGTH => any(
            1e6,
            "km",
            1e3,
            "no line a scenario models is longer than 1000 km",
        ),
        d if d == Dim::SPEED => any(600.0 * KMH, "km/h", KMH, SPEED.why),
        d if d == Dim::FORCE => any(
            10e6,
            "kN",
            KN,
            "no force in vehicle–track interaction reaches 10 MN",
        ),
        d if d == Dim::MASS => any(1e6, "t", 1e3, "no vehicle part weighs 1000 t"),
        d if d == Dim::STIFFNESS => any(
            1e12,
            "kN/mm",
            KN_MM,
            "1e12 N/m is stiffer than a steel block",
        ),
        d if d == Dim::DAMPING => any(
            1e10,
            "kN*s/m",
            1e3,
            "no damper in a vehicle or track reaches 1e10 N·s/m",
        ),
        d if d == Dim::PRESSURE => any(
            1e13,
            "N/mm^2",
            1e6,
            "steel has E = 210 kN/mm²; diamond 1200 kN/mm²",
        ),
        d if d == Dim::TIME => any(1e6, "s", 1.0, "no run lasts 11 days"),
        d if d == Dim::FREQUENCY => any(
            10e6,
            "Hz",
            1.0,
            "vehicle–track dynamics end well below 10 MHz",
        ),
        d if d == Dim::AREA => any(
            100.0,
            "m^2",
            1.0,
            "no loaded area of a track part reaches 100 m²",
        ),
        d if d == Dim::SECOND_MOMENT => {
            any(1.0, "m^4", 1.0, "no rail or beam section reaches 1 m⁴")
        }
        d if d == Dim::MASS_PER_LENGTH => any(1e5, "kg/m", 1.0, "no rail weighs 100 t/m"),
        d if d == Dim::INERTIA => any(
            1e9,
            "kg*m^2",
            1.0,
            "a car body's pitch inertia is about 2.4e6 kg·m²",
        ),
        d if d == Dim::WAVENUMBER => any(
            1e4,
            "rad/m",
            1.0,
            "wavenumbers of track irregularity are below 100 rad/m",
        ),
        d if d == Dim::SPECTRUM_CONSTANT => {
            any(1.0, "m*rad", 1.0, "ORE B176 gives A = 2.1e-7–1.1e-6 m·rad")
        }
        d if d.is_none() => any(
            1e9,
            "",
            1.0,
            "no dimensionless setting of the model reaches 1e9",
        ),
        _ => any(
            1e15,
            "",
            1.0,
            "beyond 1e15 SI units no value describes a railway",
        ),
    }
}
