//! Physical plausibility ranges of scenario values.
//!
//! Dimension and sign checks ([`super::Limit`]) say whether a value can mean anything; these
//! ranges say whether it can describe a railway. They are generous on purpose: they reject
//! nonsense (`speed = 1e300 km/h`, a 1 km rail-seat spacing), not unusual track. Each range
//! says where it comes from; the diagnostic's help line quotes it.
//!
//! A value is looked up by the kind of its block or call and its field name, then by the field
//! name in any block (`"*"`), then by its dimension alone ([`by_dim`]), so every quantity the
//! language accepts has some bound. Whole numbers (counts) have their own table.

use crate::units::{format_number, Dim};

/// A plausible range, inclusive, in SI units, with the unit it is written in for messages.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Range {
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

const NONE: f64 = f64::NEG_INFINITY;
const MM: f64 = 1e-3;
const KMH: f64 = 1.0 / 3.6;
const KN: f64 = 1e3;
const KN_MM: f64 = 1e6;

const fn r(lo: f64, hi: f64, unit: &'static str, per: f64, why: &'static str) -> Range {
    Range {
        lo,
        hi,
        unit,
        per,
        why,
    }
}

const SPEED: Range = r(
    NONE,
    600.0 * KMH,
    "km/h",
    KMH,
    "the fastest train ever ran at 574.8 km/h (TGV V150, 2007)",
);
const WHEEL_LOAD: Range = r(
    1.0 * KN,
    500.0 * KN,
    "kN",
    KN,
    "a 40 t axle, the heaviest in service, puts 196 kN on each wheel",
);
const LAYER_STIFFNESS: Range = r(
    0.1 * KN_MM,
    10_000.0 * KN_MM,
    "kN/mm",
    KN_MM,
    "rail pads are 20–1000 kN/mm, mats and subgrade springs per seat softer; nothing under a rail seat is softer than 0.1 or stiffer than 10 000 kN/mm",
);
const LAYER_DAMPING: Range = r(
    NONE,
    1e7,
    "kN*s/m",
    1e3,
    "track layers damp 10–100 kN·s/m per seat (ballast 58.8 kN·s/m in the dissertation)",
);
const DEFLECTION: Range = r(
    NONE,
    20.0 * MM,
    "mm",
    MM,
    "a rail deflection beyond about 20 mm under one wheel is not a track (the measured sections deflect 0.7–2.3 mm)",
);
const SPACING: Range = r(
    0.1,
    5.0,
    "m",
    1.0,
    "sleepers lie 0.5–0.75 m apart; even slab-track bearers and bridge timbers stay within 0.1–5 m",
);
const IRREGULARITY_SD: Range = r(
    NONE,
    50.0 * MM,
    "mm",
    MM,
    "vertical irregularity of running track has an sd of about 0.5–3 mm; 50 mm is far beyond any track in service",
);
const POSITION: Range = r(
    -1000.0,
    1000.0,
    "m",
    1.0,
    "positions in the vehicle frame lie within a vehicle; no train is longer than 2 km",
);
const WHEEL_DEFECT_DEPTH: Range = r(
    NONE,
    20.0 * MM,
    "mm",
    MM,
    "wheels are taken out of service with flats or dips of a few mm; 20 mm is beyond any",
);
const SUSPENSION_STIFFNESS: Range = r(
    NONE,
    1e10,
    "N/m",
    1.0,
    "vehicle springs are 1e5–1e7 N/m per element; 1e10 N/m is stiffer than any spring",
);

/// Ranges of quantities by (block or call kind, field); kind `"*"` matches any block.
const QUANTITIES: &[(&str, &str, Range)] = &[
    // Rails: EN 13674 profiles and crane/light rails.
    (
        "rail",
        "youngs_modulus",
        r(50e9, 400e9, "N/mm^2", 1e6, "rail steels have E = 200–215 kN/mm²"),
    ),
    (
        "rail",
        "second_moment",
        r(1e-6, 1e-3, "cm^4", 1e-8, "60E2 has 3038 cm⁴; light rails have a few hundred, crane rails up to some 10 000 cm⁴"),
    ),
    (
        "rail",
        "mass_per_length",
        r(10.0, 200.0, "kg/m", 1.0, "60E2 weighs 60.21 kg/m; light rails 20, crane rails up to 150 kg/m"),
    ),
    (
        "rail",
        "area",
        r(1e-3, 3e-2, "cm^2", 1e-4, "60E2 has 76.70 cm²; rails lie within 10–300 cm²"),
    ),
    (
        "rail",
        "shear_modulus",
        r(20e9, 160e9, "N/mm^2", 1e6, "rail steels have G = 77–81 kN/mm²"),
    ),
    (
        "rail",
        "shear_coefficient",
        r(NONE, 1.0, "", 1.0, "Timoshenko's shear coefficient of a rail section is about 0.3–0.5 and at most 1"),
    ),
    // Support layers under one rail seat.
    ("pad", "stiffness", LAYER_STIFFNESS),
    ("under_sleeper_pad", "stiffness", LAYER_STIFFNESS),
    ("sub_ballast_mat", "stiffness", LAYER_STIFFNESS),
    ("subgrade", "stiffness", LAYER_STIFFNESS),
    ("ballast", "stiffness", LAYER_STIFFNESS),
    ("pad", "damping", LAYER_DAMPING),
    ("under_sleeper_pad", "damping", LAYER_DAMPING),
    ("sub_ballast_mat", "damping", LAYER_DAMPING),
    ("subgrade", "damping", LAYER_DAMPING),
    ("ballast", "damping", LAYER_DAMPING),
    (
        "ballast",
        "modulus",
        r(0.1e6, 10_000e6, "N/mm^2", 1e6, "ballast moduli are 10–500 N/mm² (the dissertation starts at 50 N/mm²)"),
    ),
    (
        "ballast",
        "thickness",
        r(0.05, 3.0, "mm", MM, "ballast beds are 250–500 mm deep"),
    ),
    (
        "ballast",
        "mass",
        r(NONE, 5000.0, "kg", 1.0, "the participating ballast mass per seat is some hundred kg"),
    ),
    (
        "ballast",
        "area",
        r(0.01, 2.0, "mm^2", 1e-6, "half a B70 sleeper bears on 273 000 mm²; loaded areas per seat lie within 10 000–2 000 000 mm²"),
    ),
    (
        "sleeper",
        "mass",
        r(10.0, 1000.0, "kg", 1.0, "half a concrete sleeper weighs about 150 kg, half a timber sleeper 40 kg"),
    ),
    (
        "sleeper",
        "area",
        r(0.01, 2.0, "mm^2", 1e-6, "half a B70 sleeper bears on 273 000 mm²; loaded areas per seat lie within 10 000–2 000 000 mm²"),
    ),
    // Track layout (also `zimmermann`'s spacing and the list form of `spacing`).
    ("*", "spacing", SPACING),
    (
        "track",
        "overhang",
        r(NONE, 100.0, "m", 1.0, "free rail beyond the end seats is a few metres at most"),
    ),
    // Stiffness sources and calibration.
    ("*", "wheel_load", WHEEL_LOAD),
    ("stand_in", "mean", DEFLECTION),
    ("stand_in", "sd", DEFLECTION),
    (
        "dissertation",
        "tolerance",
        r(1e-9, 1e-3, "mm", MM, "the data are rounded to 0.01 mm; a stop rule above 1 mm stops before fitting anything"),
    ),
    (
        "least_squares",
        "regularisation",
        r(NONE, 1.0, "mm^2", 1e-6, "the weight is set against squared deflections of about 1 mm² (default 0.001 mm²)"),
    ),
    // Scenario.
    ("*", "speed", SPEED),
    ("*", "speeds", SPEED),
    (
        "scenario",
        "time_step",
        r(1e-9, 0.01, "ms", 1e-3, "the wheel–rail contact needs steps below about 0.1 ms; 10 ms cannot resolve any track dynamics"),
    ),
    (
        "*",
        "simulation_frequency",
        r(1.0, 10e6, "Hz", 1.0, "outputs are sampled at 250 Hz–100 kHz (Table 37: 250–1000 Hz)"),
    ),
    (
        "scenario",
        "filter_cutoff",
        r(0.1, 100e3, "Hz", 1.0, "EN 14363 filters the wheel load at 20 Hz; vehicle–track dynamics end well below 100 kHz"),
    ),
    (
        "scenario",
        "track_position",
        r(NONE, 1e6, "km", 1e3, "no line a scenario models is longer than 1000 km"),
    ),
    (
        "scenario",
        "run_length",
        r(NONE, 1e6, "km", 1e3, "no line a scenario models is longer than 1000 km"),
    ),
    ("flat", "depth", WHEEL_DEFECT_DEPTH),
    // Vehicles.
    (
        "body",
        "mass",
        r(10.0, 1e6, "t", 1e3, "car bodies weigh 10–100 t, bogie frames a few t"),
    ),
    ("*", "x", POSITION),
    (
        "wheelset",
        "mass",
        r(10.0, 1e5, "kg", 1.0, "a wheelset weighs about 1–3 t"),
    ),
    (
        "wheelset",
        "wheel_radius",
        r(0.1, 1.5, "m", 1.0, "wheels range from 0.335 m (small freight wheels) to 2.3 m diameter (steam driving wheels)"),
    ),
    (
        "wheelset",
        "wheel_diameter",
        r(0.2, 3.0, "m", 1.0, "wheels range from 0.335 m (small freight wheels) to 2.3 m diameter (steam driving wheels)"),
    ),
    ("suspension", "stiffness", SUSPENSION_STIFFNESS),
    ("suspension", "mounting_stiffness", SUSPENSION_STIFFNESS),
    (
        "suspension",
        "damping",
        r(NONE, 1e8, "N*s/m", 1.0, "vehicle dampers are 1e3–1e5 N·s/m per element"),
    ),
    (
        "*",
        "velocity",
        r(-100.0, 100.0, "m/s", 1.0, "damper velocities stay within a few m/s"),
    ),
    (
        "hertz",
        "coefficient",
        r(1e-9, 1e-6, "", 1.0, "Hertz's G is 3.86e-8 m/N^(2/3) (at R = 1 m) for a worn wheel profile"),
    ),
    (
        "hertz",
        "radius_exponent",
        r(-2.0, 2.0, "", 1.0, "Hertz's G scales with R^-0.115 for a worn wheel profile"),
    ),
    (
        "linear_contact",
        "stiffness",
        r(1e6, 1e11, "GN/m", 1e9, "linearised wheel–rail contact is about 1–2 GN/m"),
    ),
    // Geometry.
    ("*", "sd", IRREGULARITY_SD),
    (
        "spectrum",
        "a",
        r(NONE, 1e-2, "m*rad", 1.0, "ORE B176 gives A = 2.1e-7–1.1e-6 m·rad"),
    ),
    (
        "spectrum",
        "omega_c",
        r(NONE, 100.0, "rad/m", 1.0, "ORE B176 gives Ωc = 0.8246 rad/m"),
    ),
    (
        "spectrum",
        "omega_r",
        r(NONE, 100.0, "rad/m", 1.0, "ORE B176 gives Ωr = 0.0206 rad/m"),
    ),
    (
        "psd",
        "step",
        r(1e-4, 10.0, "m", 1.0, "irregularity is sampled every 0.01–0.25 m"),
    ),
    (
        "*",
        "band",
        r(0.01, 10_000.0, "m", 1.0, "track irregularity is analysed over 0.5–70 m wavelengths (EN 13848: 3–200 m)"),
    ),
    (
        "chord",
        "behind",
        r(0.1, 100.0, "m", 1.0, "recording-wagon chords are a few metres (the dissertation: 2 m + 4 m)"),
    ),
    (
        "chord",
        "ahead",
        r(0.1, 100.0, "m", 1.0, "recording-wagon chords are a few metres (the dissertation: 2 m + 4 m)"),
    ),
    // Closed forms.
    ("*", "pad_stiffness", LAYER_STIFFNESS),
    ("*", "ballast_stiffness", LAYER_STIFFNESS),
    (
        "zimmermann",
        "sleeper_area",
        r(0.02, 4.0, "mm^2", 1e-6, "a B70 sleeper bears on 546 000 mm²"),
    ),
    (
        "db1993",
        "t",
        r(NONE, 10.0, "", 1.0, "DB 1993 uses t = 1–3 (68.3–99.7 %)"),
    ),
    (
        "*",
        "quality",
        r(NONE, 10.0, "", 1.0, "DB 1993's track quality factors n are 0.1–0.3"),
    ),
    (
        "min_length",
        "car_body_frequency",
        r(0.01, 100.0, "Hz", 1.0, "car bodies bounce and pitch at about 1 Hz"),
    ),
    (
        "min_length",
        "round_down_to",
        r(NONE, 10_000.0, "m", 1.0, "Table 6 rounds down to 50 m"),
    ),
    (
        "*",
        "frequencies",
        r(NONE, 100e3, "Hz", 1.0, "vehicle–track frequencies of interest end well below 100 kHz"),
    ),
    // Effects and loops.
    ("*", "max_gap", DEFLECTION),
    ("*", "initial_gap", DEFLECTION),
    ("*", "delta_ref", DEFLECTION),
    ("*", "max_depth", WHEEL_DEFECT_DEPTH),
    (
        "effect",
        "max_distance",
        r(NONE, 100.0, "m", 1.0, "a Benkelman beam's reference feet stand a few metres away"),
    ),
    (
        "effect",
        "distance_step",
        r(NONE, 10.0, "m", 1.0, "half the sleeper spacing is 0.3 m"),
    ),
    (
        "*",
        "lengths",
        r(NONE, 100.0, "m", 1.0, "dipped joints and local irregularities are 0.3–2 m long"),
    ),
    (
        "effect",
        "cv_block",
        r(NONE, 10.0, "s", 1.0, "cross-validation blocks are some ms of a wheel-load series"),
    ),
    (
        "loop",
        "resolution",
        r(NONE, 10.0 * MM, "mm", MM, "Benkelman readings are rounded to 0.01 mm"),
    ),
    (
        "loop",
        "extra_noise",
        r(NONE, 10.0 * MM, "mm", MM, "Benkelman readings are rounded to 0.01 mm"),
    ),
];

/// Ranges of whole numbers by (kind, field); kind `"*"` matches any block.
const COUNTS: &[(&str, &str, (u64, u64), &str)] = &[
    (
        "*",
        "seats",
        (1, 100_000),
        "100 000 seats are 60 km of track; a calibrated section has some tens",
    ),
    (
        "track",
        "boundary_seats",
        (0, 10_000),
        "the dissertation assumes 10 seats at each end",
    ),
    (
        "mesh",
        "elements_per_bay",
        (1, 1024),
        "the FEM solver accepts up to 1024 elements per bay; 4 already converge (§5.2.1)",
    ),
    (
        "scenario",
        "track_modes",
        (1, 20_000),
        "the dissertation keeps about 150 modes (§5.4); a track has one mode per seat",
    ),
    (
        "scenario",
        "filter_order",
        (1, 24),
        "the Butterworth filter is stable up to order 24; EN 14363 filtering uses order 4",
    ),
    (
        "*",
        "max_iterations",
        (1, 100_000),
        "the calibrations converge in 5–50 iterations",
    ),
    (
        "wheelset",
        "wheels",
        (1, 16),
        "a wheelset has two wheels; a planar model lumps them",
    ),
    (
        "suspension",
        "count",
        (1, 100),
        "a suspension stage has a few identical elements per position",
    ),
    (
        "*",
        "repeats",
        (1, 1000),
        "Table 6 uses 8 repeats of the wavelength",
    ),
    (
        "loop",
        "folds",
        (2, 1000),
        "cross-validation uses 5–10 folds",
    ),
    (
        "loop",
        "max_rounds",
        (1, 1000),
        "the greedy selection stops after a few rounds",
    ),
    (
        "effect",
        "screen_seats",
        (1, 100_000),
        "a section has some tens of seats",
    ),
    (
        "effect",
        "needs_load_levels",
        (1, 100),
        "Benkelman files hold one to a few load levels",
    ),
    (
        "effect",
        "starts",
        (1, 10_000),
        "a few starting points refine the profile minima",
    ),
    (
        "effect",
        "harmonics",
        (1, 10_000),
        "the wheel-flat test uses some tens of harmonics",
    ),
    (
        "effect",
        "depth_steps",
        (1, 10_000),
        "golden-section searches take some tens of steps",
    ),
    (
        "effect",
        "position_grid",
        (1, 1_000_000),
        "the position screens try some hundred positions",
    ),
];

/// The bound of a quantity with no range of its own: a value of this dimension beyond it is
/// nonsense whatever the field (a length beyond 1000 km, a force beyond 10 MN).
fn by_dim(dim: Dim) -> Range {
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

/// The plausible range of quantity `field` of a `kind` block with dimension `dim`.
pub(crate) fn quantity(kind: &str, field: &str, dim: Dim) -> Range {
    let find = |k: &str| {
        QUANTITIES
            .iter()
            .find(|(rk, rf, _)| *rk == k && *rf == field)
            .map(|(_, _, r)| *r)
    };
    find(kind)
        .or_else(|| find("*"))
        .unwrap_or_else(|| by_dim(dim))
}

/// The plausible range of whole number `field` of a `kind` block, if it has one, with its
/// reason.
pub(crate) fn count(kind: &str, field: &str) -> Option<((u64, u64), &'static str)> {
    let find = |k: &str| {
        COUNTS
            .iter()
            .find(|(rk, rf, _, _)| *rk == k && *rf == field)
            .map(|(_, _, r, why)| (*r, *why))
    };
    find(kind).or_else(|| find("*"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specific_ranges_win_over_generic_ones() {
        let pad = quantity("pad", "stiffness", Dim::STIFFNESS);
        assert!(pad.contains(500e6) && !pad.contains(1e11));
        let spring = quantity("suspension", "stiffness", Dim::STIFFNESS);
        assert!(spring.contains(2.5e6));
        let other = quantity("whatever", "length", Dim::LENGTH);
        assert!(other.contains(-10.0) && !other.contains(1e7));
        assert_eq!(SPEED.describe(), "be at most 600 km/h");
        assert_eq!(count("stand_in", "seats").map(|c| c.0), Some((1, 100_000)));
    }
}
