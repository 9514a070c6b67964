//! DB 1993 empirical maximum wheel load (the dissertation's §2.3.1, Table 2):
//!
//! max Q = Q·(1 + t·n·φ)
//!
//! - t: confidence factor, 3 for 99.7 % (used for rail stresses and slab design);
//! - n: track quality factor, 0.10 very good … 0.25 very bad;
//! - φ: speed factor, for V > 60 km/h φ = 1 + (V − 60)/380 (passenger trains) or
//!   1 + (V − 60)/160 (freight trains), V in km/h.
//!
//! The dynamic loading factor of Table 41 is the increment t·n·φ (49.0 % at 300 km/h with
//! n = 0.10); the text also quotes the whole factor 1 + t·n·φ (1.489).
//!
//! **Below 60 km/h** the source gives φ only "for V > 60 km/h". Both expressions equal 1 at
//! 60 km/h, so dvti uses φ = 1 for 0 ≤ V ≤ 60 km/h: no speed increment, the quality term t·n
//! alone. A negative speed is an error.

use serde::Serialize;

use super::{finite, AnalyticError};

/// t for a 99.7 % confidence level.
pub const T_99_7: f64 = 3.0;

const FORMULA: &str = "DB 1993 maximum wheel load";

/// The track quality classes of Table 2 with their factor n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TrackQuality {
    /// New or rehabilitated main lines: n = 0.10.
    VeryGood,
    /// Trunk and commuter lines: n = 0.15.
    Good,
    /// Other main lines: n = 0.20.
    Bad,
    /// Other and local tracks: n = 0.25.
    VeryBad,
}

impl TrackQuality {
    /// The track quality factor n.
    pub fn n(self) -> f64 {
        match self {
            Self::VeryGood => 0.10,
            Self::Good => 0.15,
            Self::Bad => 0.20,
            Self::VeryBad => 0.25,
        }
    }
}

/// Which speed-factor expression applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TrainType {
    /// φ = 1 + (V − 60)/380.
    Passenger,
    /// φ = 1 + (V − 60)/160.
    Freight,
}

/// The speed factor φ for `speed_kmh` (φ = 1 for V ≤ 60 km/h, see the module note).
pub fn speed_factor(speed_kmh: f64, train: TrainType) -> Result<f64, AnalyticError> {
    let v = finite(FORMULA, "speed", speed_kmh)?;
    if v < 0.0 {
        return Err(AnalyticError::OutOfRange {
            formula: FORMULA,
            name: "speed",
            value: v,
            unit: "km/h",
            range: "V ≥ 0",
        });
    }
    let divisor = match train {
        TrainType::Passenger => 380.0,
        TrainType::Freight => 160.0,
    };
    Ok(if v <= 60.0 {
        1.0
    } else {
        1.0 + (v - 60.0) / divisor
    })
}

/// Inputs of the DB 1993 estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Db1993 {
    /// Static wheel load Q, N (> 0).
    pub static_wheel_load_n: f64,
    /// Speed V, km/h (≥ 0).
    pub speed_kmh: f64,
    /// Confidence factor t (> 0); 3 for 99.7 %, see [`T_99_7`].
    pub t: f64,
    /// Track quality factor n (> 0), see [`TrackQuality::n`].
    pub n: f64,
    /// Passenger or freight speed factor.
    pub train: TrainType,
}

impl Default for Db1993 {
    /// The Table 2 worked example at 160 km/h: Q = 105 kN, t = 3, n = 0.10, passenger.
    fn default() -> Self {
        Self {
            static_wheel_load_n: 105e3,
            speed_kmh: 160.0,
            t: T_99_7,
            n: TrackQuality::VeryGood.n(),
            train: TrainType::Passenger,
        }
    }
}

impl Db1993 {
    /// Checks every input is finite and in its domain.
    pub fn validate(&self) -> Result<(), AnalyticError> {
        let positive = |name: &'static str, v: f64, unit: &'static str| {
            finite(FORMULA, name, v)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(AnalyticError::OutOfRange {
                    formula: FORMULA,
                    name,
                    value: v,
                    unit,
                    range: "values > 0",
                })
            }
        };
        positive("static wheel load", self.static_wheel_load_n, "N")?;
        positive("t", self.t, "")?;
        positive("n", self.n, "")?;
        speed_factor(self.speed_kmh, self.train).map(|_| ())
    }
}

/// Result of the DB 1993 estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Db1993Result {
    /// Speed factor φ.
    pub phi: f64,
    /// Dynamic loading factor as an increment, t·n·φ (0.49 = 49 %).
    pub dlf: f64,
    /// Whole dynamic factor 1 + t·n·φ (max Q / Q).
    pub dynamic_factor: f64,
    /// max Q, N.
    pub max_wheel_load_n: f64,
}

/// max Q = Q·(1 + t·n·φ).
pub fn db1993(input: &Db1993) -> Result<Db1993Result, AnalyticError> {
    input.validate()?;
    let phi = speed_factor(input.speed_kmh, input.train)?;
    let dlf = input.t * input.n * phi;
    Ok(Db1993Result {
        phi,
        dlf,
        dynamic_factor: 1.0 + dlf,
        max_wheel_load_n: input.static_wheel_load_n * (1.0 + dlf),
    })
}
