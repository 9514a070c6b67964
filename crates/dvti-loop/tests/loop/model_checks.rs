//! The loop's static model against dvti-fem's solver (linear case) and its adjoint
//! sensitivities against finite differences (every parameter kind, linear and nonlinear).

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::seat_fem::FemParam;
use dvti_fem::seat_fem::{Instrument, StaticModel};
use dvti_fem::{Mesh, PointLoad, Rail, SeatSupport, StaticSolver, Track};
use dvti_loop::evaluate::Evaluator;
use dvti_loop::measured::Prepared;

/// 20 seats (Z 1, 3, …), lines of 6 values toward higher seats, at 50 and 100 kN.
fn data() -> DeflectionData {
    let mut pts = Vec::new();
    for q in [50e3, 100e3] {
        for l in 0..20i64 {
            for i in 0..6i64 {
                if l + i < 20 {
                    pts.push(DeflectionPoint {
                        loaded_seat: 1 + 2 * l,
                        measured_seat: 1 + 2 * (l + i),
                        offset: 0.6 * i as f64,
                        deflection: 1e-3,
                        wheel_load: q,
                    });
                }
            }
        }
    }
    DeflectionData::new(pts, 0.6).unwrap()
}

fn model(prep: &Prepared) -> StaticModel {
    let n = prep.n_seats();
    // Boundary blocks (5 seats per end) share one value, as the fits assume.
    let b: Vec<f64> = (0..n)
        .map(|i| 4e7 * (1.0 + 0.3 * (i.clamp(5, n - 6) as f64 * 0.7).sin()))
        .collect();
    StaticModel::linear(Rail::r60e2(), prep.seat_x(), 5e8, b)
}

/// Linear, massless case: the loop's model equals dvti-fem's StaticSolver (pad and below-pad
/// springs in series, 4 elements per bay) to 1e-9 relative at every reading.
#[test]
fn linear_model_matches_fem_solver() {
    let d = data();
    let prep = Prepared::new(&d, 5).unwrap();
    let m = model(&prep);
    let supports: Vec<SeatSupport> = m
        .below_pad
        .iter()
        .map(|&b| SeatSupport::two_springs(m.pad_stiffness, b))
        .collect();
    let track = Track {
        rail: m.rail,
        seat_x: m.seat_x.clone(),
        supports,
        overhang: 0.0,
    };
    let mut solver = StaticSolver::new(&track, &Mesh::default()).unwrap();
    let mut ev = Evaluator::new(&prep, &m);
    let e = ev.evaluate(&m, &[], false).unwrap();
    let mut worst = 0.0f64;
    for (p, sim) in prep.points.iter().zip(&e.predicted) {
        let sol = solver
            .solve(&[PointLoad {
                x: m.seat_x[p.load],
                force: p.force,
            }])
            .unwrap();
        let w = sol.seat_deflection[p.read];
        worst = worst.max((sim - w).abs() / sol.seat_deflection[p.load].abs());
    }
    assert!(worst < 1e-9, "worst relative difference {worst:e}");
}

/// Every sensitivity equals a central finite difference of the readings (mm), to 1e-5 of
/// the column's largest entry, for a model with every effect active (general nonlinear
/// path), with gaps only (low-rank updates of the linear factorisation) and for the linear
/// path.
#[test]
fn sensitivities_match_finite_differences() {
    let d = data();
    let prep = Prepared::new(&d, 5).unwrap();
    let mut nonlinear = model(&prep);
    nonlinear.gap[12] = 0.35e-3;
    nonlinear.gap[17] = 0.9e-3;
    nonlinear.progressive = 0.6;
    nonlinear.shear = 6e7;
    nonlinear.ei_factor = 1.2;
    nonlinear.instrument = Some(Instrument {
        weight: 0.4,
        distance: -1.3,
        direction: 1.0,
    });
    let mut gaps_only = nonlinear.clone();
    gaps_only.progressive = 0.0;
    let mut linear = model(&prep);
    linear.shear = 3e7;
    linear.instrument = Some(Instrument {
        weight: 0.3,
        distance: 2.1,
        direction: 1.0,
    });
    let n = prep.n_seats();
    let mut params = vec![
        FemParam::BlockLnStiffness { first: 0, last: 4 },
        FemParam::SeatLnStiffness(7),
        FemParam::SeatLnStiffness(12),
        FemParam::SeatLnStiffness(20),
        FemParam::BlockLnStiffness {
            first: n - 5,
            last: n - 1,
        },
        FemParam::ShearLn,
        FemParam::EiLn,
        FemParam::InstrumentWeight,
        FemParam::InstrumentDistance,
    ];
    for (label, m, extra) in [
        (
            "linear",
            linear,
            vec![FemParam::GapMm(9), FemParam::Progressive],
        ),
        (
            "gaps only (low-rank path)",
            gaps_only,
            vec![
                FemParam::GapMm(12),
                FemParam::GapMm(17),
                FemParam::Progressive,
            ],
        ),
        (
            "nonlinear",
            nonlinear,
            vec![
                FemParam::GapMm(12),
                FemParam::GapMm(17),
                FemParam::Progressive,
            ],
        ),
    ] {
        let mut ps = params.clone();
        ps.extend(extra);
        let mut ev = Evaluator::new(&prep, &m);
        let e = ev.evaluate(&m, &ps, true).unwrap();
        for (q, kind) in ps.iter().enumerate() {
            let h = 1e-6;
            let v = kind.get(&m);
            let mut up = m.clone();
            kind.set(&mut up, v + h);
            let mut down = m.clone();
            kind.set(&mut down, v - h);
            // A gap at 0 has a one-sided derivative: forward difference.
            let one_sided = matches!(kind, FemParam::GapMm(_)) && v == 0.0;
            if one_sided {
                down = m.clone();
            }
            let eu = ev.evaluate(&up, &ps, false).unwrap().predicted;
            let ed = ev.evaluate(&down, &ps, false).unwrap().predicted;
            let denom = if one_sided { h } else { 2.0 * h };
            let col: Vec<f64> = (0..prep.points.len())
                .map(|i| e.jacobian[i * ps.len() + q])
                .collect();
            let scale = col.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(scale > 0.0, "{label} {kind:?}: zero column");
            for i in 0..prep.points.len() {
                let fd = (eu[i] - ed[i]) * 1e3 / denom;
                assert!(
                    (fd - col[i]).abs() < 1e-5 * scale,
                    "{label} {kind:?} point {i}: fd {fd} vs {}",
                    col[i]
                );
            }
        }
        params = params.clone();
    }
}

/// The low-rank (Woodbury) path for gaps and the general per-case Newton path agree: a
/// progressive coefficient of 1e-300 sends the same model down the general path.
#[test]
fn low_rank_gap_path_matches_general_path() {
    let d = data();
    let prep = Prepared::new(&d, 5).unwrap();
    let mut m = model(&prep);
    m.gap[9] = 0.2e-3;
    m.gap[14] = 0.6e-3;
    m.gap[15] = 0.05e-3;
    m.shear = 2e7;
    let mut general = m.clone();
    general.progressive = 1e-300;
    let mut ev = Evaluator::new(&prep, &m);
    let a = ev.evaluate(&m, &[], false).unwrap().predicted;
    let mut ev2 = Evaluator::new(&prep, &m);
    let b = ev2.evaluate(&general, &[], false).unwrap().predicted;
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-10 * scale, "{x} vs {y}");
    }
}
