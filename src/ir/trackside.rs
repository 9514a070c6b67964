//! Trackside measurements: rail-foot strain records of passing trains (dissertation §3.3.3,
//! FORMATS.md §4), analysed for axle peaks, train speed, axle spacing and the CV of the peaks
//! by gauge location (Table 22).

use super::schema::ranges::r;
use super::schema::{FieldSpec, Limit};
use super::{DataFile, FieldSpans, Vehicle};
use crate::syntax::Span;
use crate::units::Dim;
use serde::Serialize;

crate::schema! {
    /// Parameters of `strain_record(…)`.
    pub mod strain_record_schema ["strain_record"] "A rail-foot strain record of one train passage (FORMATS.md §4: `t_s` plus one column per channel in µm/m) and the allocation of its channels (`channel,position_m,kind,rail[,seat]`)." {
        FILE = FieldSpec::text("file").example("\"data/passage_1.csv\"").doc("the record (CSV)");
        ALLOCATION = FieldSpec::text("allocation").example("\"data/allocation.csv\"")
            .doc("where each channel's gauge sits (CSV)");
    }
}

crate::schema! {
    /// Parameters of `vibration_record(…)`.
    pub mod vibration_record_schema ["vibration_record"] "An accelerometer record (`t_s` plus one column per accelerometer in m/s², and for a hammer test the hammer's force in N): one-third-octave velocity levels from 8 Hz to 6.3 kHz as in the dissertation's §3.3.4." {
        FILE = FieldSpec::text("file").example("\"data/hammer_a.csv\"").doc("the record (CSV)");
        HAMMER = FieldSpec::text("hammer").example("\"force_n\"").optional("none: a train passage")
            .doc("the hammer's force column (N): levels are then per unit force");
        RESOLUTION = FieldSpec::quantity("resolution", Dim::FREQUENCY, Limit::Positive).example("1.25 Hz")
            .default_num(1.25, "1.25 Hz").doc("FFT bin width (rectangular window, 50 % overlap, §3.3.4)")
            .range(r(0.05, 50.0, "Hz", 1.0, "the 8 Hz band is 1.85 Hz wide: a finer bin than some Hz is needed"));
    }
}

crate::schema! {
    /// Fields of `trackside` blocks.
    pub mod trackside_schema ["trackside"] "A trackside strain-gauge array under passing trains: axle peaks per channel and train, train speed and axle spacing from the peak times, mean/sd/CV of the peaks by location (Table 22), and each channel's health." {
        RECORDS = FieldSpec::other("records", "a `strain_record(…)` or a list of them, one per train")
            .example("[strain_record(\"passage_1.csv\", allocation = \"allocation.csv\")]")
            .optional("none (then `vibration` is needed)").doc("the trains' strain records");
        VIBRATION = FieldSpec::other("vibration", "a `vibration_record(…)` or a list of them")
            .example("[vibration_record(\"hammer_a.csv\", hammer = \"force_n\")]")
            .optional("none").doc("accelerometer records (trains or hammer tests)");
        VEHICLE = FieldSpec::block("vehicle", "vehicle").example("locomotive_bobo").optional("none")
            .doc("the train, when known: its axle count is checked against the peaks found and its axle spacing compared with the measured one");
        AXLES = FieldSpec::count("axles", 1).example("4").optional("the vehicle's, else the most common peak count")
            .doc("axles per train").counts(1, 400, "a train has at most some hundred axles");
        THRESHOLD = FieldSpec::quantity("threshold", Dim::NONE, Limit::Fraction).example("30 %")
            .default_num(0.3, "30 %").doc("peak threshold, as a fraction of a channel's amplitude")
            .range(r(0.05, 0.9, "%", 0.01, "an axle peak stands well above the channel's noise and below its largest peak"));
        MIN_AXLE_INTERVAL = FieldSpec::quantity("min_axle_interval", Dim::TIME, Limit::Positive).example("10 ms")
            .default_num(0.01, "10 ms").doc("shortest time between two axle peaks on one channel")
            .range(r(1e-4, 1.0, "ms", 1e-3, "1.8 m of axle spacing at 650 km/h takes 10 ms"));
        YOUNGS_MODULUS = FieldSpec::quantity("youngs_modulus", Dim::PRESSURE, Limit::Positive).example("210000 N/mm^2")
            .default_num(2.1e11, "210000 N/mm^2").doc("rail steel's E, for σ = ε·E (FORMATS.md §4)")
            .range(r(1.5e11, 2.5e11, "N/mm^2", 1e6, "rail steels have E of about 2.1e5 N/mm²"));
    }
}

/// One `strain_record(…)`: a train passage and its channel allocation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrainRecordSource {
    /// The record.
    pub file: DataFile,
    /// The allocation.
    pub allocation: DataFile,
    /// The call.
    #[serde(skip)]
    pub span: Span,
}

/// One `vibration_record(…)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VibrationRecordSource {
    /// The record.
    pub file: DataFile,
    /// The hammer's force column, for a hammer test.
    pub hammer: Option<String>,
    /// FFT bin width, Hz.
    pub resolution: f64,
    /// The call.
    #[serde(skip)]
    pub span: Span,
}

/// A `trackside` block.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trackside {
    /// Block name.
    pub name: String,
    /// One strain record per train, in declaration order.
    pub records: Vec<StrainRecordSource>,
    /// Accelerometer records, in declaration order.
    pub vibration: Vec<VibrationRecordSource>,
    /// The train, when declared.
    pub vehicle: Option<Vehicle>,
    /// Axles per train, when declared (else the vehicle's wheelsets, else found).
    pub axles: Option<usize>,
    /// Peak threshold, fraction of the channel amplitude.
    pub threshold: f64,
    /// Shortest time between two axle peaks, s.
    pub min_axle_interval: f64,
    /// Young's modulus of the rail, Pa.
    pub youngs_modulus: f64,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

impl Trackside {
    /// The axle count the peaks are checked against: declared, else the vehicle's wheelsets.
    pub fn expected_axles(&self) -> Option<usize> {
        self.axles
            .or_else(|| self.vehicle.as_ref().map(|v| v.wheelsets.len()))
    }
}
