//! VehicleModes stage through the exec path with the stdlib Bo'Bo' locomotive: the IR →
//! solver conversion (positions, `count` folding, series dampers) reproduces the closed-form
//! rigid-body frequencies of the declared parameters, and the Table 33 comparison carries the
//! dissertation's printed values.

use crate::dynamics_support as sup;

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Lower eigenfrequency (Hz) of the 2×2 problem [[a, b], [c, d]] (ω² eigenvalues).
fn lower(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let (tr, det) = (a + d, a * d - b * c);
    ((tr - (tr * tr - 4.0 * det).sqrt()) / 2.0).sqrt() / TWO_PI
}

/// stdlib/vehicles.dvti values (appendix 26 and the declared assumptions): per bogie two
/// secondary springs of 8.91e6 N/m; per wheelset two primary springs of 2.5e6 N/m.
const M_CAR: f64 = 48_000.0;
const I_CAR: f64 = 2_397_000.0;
const M_BOGIE: f64 = 14_800.0;
const I_BOGIE: f64 = 28_364.739;
const KS: f64 = 2.0 * 8.91e6;
const KW: f64 = 2.0 * 2.5e6;
const KP: f64 = 2.0 * KW;
const L: f64 = 4.95;
const A: f64 = 1.5;

fn scenario() -> String {
    format!(
        "{}
scenario modes {{
  model = rigid
  vehicle = locomotive_bobo
  speed = 100 km/h
  run_length = 40 m
  reports = [vehicle_modes]
}}
",
        sup::header(20)
    )
}

#[test]
fn table33_rows_match_the_closed_forms_of_the_declared_vehicle() {
    let m = sup::module(&scenario());
    let r = sup::run(&m, "modes").expect("runs");
    let modes = sup::vehicle_modes(&r);
    let row = |motion: &str| {
        modes
            .rows
            .iter()
            .find(|r| r.motion.starts_with(motion))
            .unwrap_or_else(|| panic!("row {motion}"))
    };
    // Fixed wheelsets, undamped (THESIS.md Table 33 is the comparison, not the reference):
    // symmetric bounce, antisymmetric car-body pitch, bogie pitch; relative 1e-9.
    let bounce = lower(
        2.0 * KS / M_CAR,
        -2.0 * KS / M_CAR,
        -KS / M_BOGIE,
        (KS + KP) / M_BOGIE,
    );
    let pitch = lower(
        2.0 * KS * L * L / I_CAR,
        -2.0 * KS * L / I_CAR,
        -KS * L / M_BOGIE,
        (KS + KP) / M_BOGIE,
    );
    let bogie_pitch = (2.0 * KW * A * A / I_BOGIE).sqrt() / TWO_PI;
    for (motion, reference) in [
        ("car body bounce", bounce),
        ("car body pitch", pitch),
        ("bogie frame pitch", bogie_pitch),
    ] {
        let got = row(motion).undamped_hz.expect("undamped mode");
        assert!(
            (got / reference - 1.0).abs() < 1e-9,
            "{motion}: {got} Hz vs closed form {reference} Hz"
        );
        println!("{motion}: {got:.4} Hz (closed form {reference:.4} Hz)");
    }
    // The comparison column is Table 33 as printed.
    let printed: Vec<(f64, f64)> = modes
        .rows
        .iter()
        .map(|r| (r.dissertation_hz, r.dissertation_damping_percent))
        .collect();
    assert_eq!(
        printed,
        vec![(2.36, 3.22), (1.65, 2.87), (20.38, 4.94), (4.57, 2.84)]
    );
    // Damped modes exist with positive damping (primary Cbz, secondary Csz with Km).
    for r in &modes.rows {
        let z = r.damping_percent.expect("damped mode");
        assert!(z > 0.0 && z < 100.0, "{}: ζ = {z} %", r.motion);
    }
    // The section states the unreachable bogie bounce with the stiffness it would need.
    let text: String = r
        .sections
        .iter()
        .flat_map(|s| s.paragraphs.iter().cloned())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        text.contains("bogie frame bounce") && text.contains("not reproduced"),
        "{text}"
    );
    // Static wheel load from the masses: 83.6 t · g / 8 = 102.5 kN (THESIS.md check).
    let q: f64 = modes.static_wheel_loads.iter().map(|(_, p)| p).sum::<f64>()
        / modes.static_wheel_loads.len() as f64;
    assert!((q - 83_600.0 * 9.81 / 8.0).abs() < 1.0, "{q}");
}
