//! Bad input never panics: validation returns errors instead.

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::calibrate::least_squares::{calibrate_least_squares, LeastSquaresParams};
use dvti_fem::{CalibrationSetup, Mesh, PointLoad, Rail, SeatSupport, StaticSolver, Track};
use proptest::prelude::*;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1.0),
        Just(0.0),
        -1e3..1e3f64,
        any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Arbitrary points: Ok or Err, never a panic; an Ok set calibrates or errs cleanly.
    #[test]
    fn deflection_data_never_panics(
        raw in prop::collection::vec((any::<i64>(), any::<i64>(), any_f64(), any_f64(), any_f64()), 0..6),
        small in prop::collection::vec((0i64..12, 0i64..12, 0.0..3.0f64, -1e-3..3e-3f64), 1..20),
    ) {
        let pts = raw.iter().map(|&(l, m, o, d, w)| DeflectionPoint { loaded_seat: l, measured_seat: m, offset: o, deflection: d, wheel_load: w }).collect();
        let _ = DeflectionData::new(pts, 0.6);
        let pts: Vec<DeflectionPoint> = small.iter().map(|&(l, m, o, d)| DeflectionPoint { loaded_seat: 2 * l, measured_seat: 2 * m, offset: o, deflection: d, wheel_load: 1e5 }).collect();
        if let Ok(data) = DeflectionData::new(pts, 0.6) {
            let _ = calibrate_least_squares(&data, &CalibrationSetup::default(), &LeastSquaresParams { max_iterations: 5, ..Default::default() });
        }
    }

    /// Arbitrary track numbers: assembly/solve return Ok or Err, never panic.
    #[test]
    fn track_never_panics(
        spacing in any_f64(), n in 0usize..6, k in any_f64(), overhang in any_f64(),
        epb in 0usize..5, x in any_f64(), e in any_f64(),
    ) {
        let mut rail = Rail::r60e2();
        rail.youngs_modulus = if e.is_finite() && e.abs() > 1.0 { e.abs() * 1e9 } else { e };
        let t = Track {
            rail,
            seat_x: (0..n).map(|i| i as f64 * spacing).collect(),
            supports: vec![SeatSupport::two_springs(k, 1e8); n],
            overhang,
        };
        if let Ok(mut s) = StaticSolver::new(&t, &Mesh { elements_per_bay: epb, ..Mesh::default() }) {
            let _ = s.solve(&[PointLoad { x, force: 1e5 }]);
        }
    }
}
