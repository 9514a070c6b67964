//! Both calibrators on the real Benkelman files and on synthetic data with known stiffness.
//!
//! What agreement to expect with the dissertation (Tables 27–31, section 4 inside rail,
//! 85 kN): our FEM is a beam on springs, not ANSYS volume elements, our pad is an assumption
//! (500 kN/mm) and the boundary seats' "assumed values" are not given, so the numbers cannot
//! coincide. What must carry over is the behaviour: the same order of magnitude of initial
//! errors near the mat transition (seats 10–16), weighting factors of the same shape, a
//! monotonically falling count of changes reaching 0 after a similar number of iterations
//! (dissertation: 6), 450 compared values, final residuals at seats 10–20 of about ±0.1 mm
//! with the largest at seat 10, 0.6 m (the dissertation's "measurement error", 0.17 mm).

use crate::common;

use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::calibrate::dissertation::{calibrate_dissertation, DissertationParams};
use dvti_fem::calibrate::least_squares::{calibrate_least_squares, LeastSquaresParams};
use dvti_fem::calibrate::{Bound, SectionSeats};
use dvti_fem::{CalibrationSetup, FemError, Mesh, PointLoad, SeatSupport, StaticSolver, Track};

fn mm(v: f64) -> f64 {
    v * 1e3
}

#[test]
fn dissertation_procedure_on_section4_inside() {
    let d = common::load("section4_inside.csv", 85e3);
    let c = calibrate_dissertation(
        &d,
        &CalibrationSetup::default(),
        &DissertationParams::default(),
    )
    .unwrap();
    let det = c.dissertation.as_ref().unwrap();
    // Convergence like Table 30: counts fall monotonically to 0 within 4–8 iterations.
    assert!(c.converged, "{}", c.reason);
    assert!(
        (4..=8).contains(&c.stats.iterations),
        "iterations {}",
        c.stats.iterations
    );
    assert!(
        det.changes.windows(2).all(|w| w[1] <= w[0]),
        "{:?}",
        det.changes
    );
    assert_eq!(det.changes.last(), Some(&0));
    assert_eq!(det.compared_values, 450);
    // Table 28: 1.00, 0.73, 0.38, 0.12, 0 … (ours from our initial run).
    let f = &det.weights;
    assert!((f[0] - 1.0).abs() < 1e-12);
    assert!(
        (f[1] - 0.73).abs() < 0.06 && (f[2] - 0.38).abs() < 0.12 && (f[3] - 0.12).abs() < 0.1,
        "{f:?}"
    );
    assert!(f[4..].iter().all(|&v| v < 0.02), "{f:?}");
    // Table 27: initial errors at the transition seats 10–16 of order 0.1–0.5 mm, positive
    // (measured deeper than simulated) at offset 0 of seats 12–16.
    let row = |t: &dvti_fem::calibrate::dissertation::SeatOffsetTable, s: i64| {
        t.rows.iter().find(|r| r.0 == s).unwrap().1.clone()
    };
    let initial_max = (10..=16)
        .step_by(2)
        .flat_map(|s| row(&det.initial_errors, s))
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        (0.1e-3..0.5e-3).contains(&initial_max),
        "initial max {}",
        mm(initial_max)
    );
    for s in [12, 14, 16] {
        assert!(
            row(&det.initial_errors, s)[0].unwrap() > 0.05e-3,
            "seat {s}"
        );
    }
    // Table 31: final residuals at seats 10–20 within ±0.17 mm, the largest at seat 10, 0.6 m.
    let mut worst = (0.0f64, 0i64, 0usize);
    for s in (10..=20).step_by(2) {
        for (i, v) in row(&det.final_errors, s).iter().enumerate() {
            if let Some(v) = v {
                if v.abs() > worst.0 {
                    worst = (v.abs(), s, i);
                }
            }
        }
    }
    assert!(worst.0 < 0.17e-3, "final worst {worst:?}");
    assert_eq!(
        (worst.1, worst.2),
        (10, 1),
        "largest final error where the dissertation has it"
    );
    assert!(c.rms_residual < c.history[0].rms);
    println!("section4 inside, dissertation: {} iterations, changes {:?}, rms {:.4} → {:.4} mm, max {:.3} mm", c.stats.iterations, det.changes, mm(c.history[0].rms), mm(c.rms_residual), mm(c.max_abs_residual));
}

/// Dissertation procedure on the other files: section 3 converges quickly; section 4 field
/// side does not (the change count stalls at ~10 around the mat transition), which must come
/// back as Ok, labelled, with the best iterate.
#[test]
fn dissertation_procedure_other_files() {
    for (name, q) in common::FILES {
        let d = common::load(name, q);
        let c = calibrate_dissertation(
            &d,
            &CalibrationSetup::default(),
            &DissertationParams::default(),
        )
        .unwrap();
        let best = c
            .history
            .iter()
            .map(|h| h.rms)
            .fold(f64::INFINITY, f64::min);
        println!(
            "{name}: converged {} after {} ({}), rms {:.4} max {:.3} mm",
            c.converged,
            c.stats.iterations,
            c.reason,
            mm(c.rms_residual),
            mm(c.max_abs_residual)
        );
        if name.starts_with("section3") {
            assert!(c.converged && c.stats.iterations <= 8);
            assert!(c.rms_residual < 0.027e-3 && c.max_abs_residual < 0.12e-3);
        }
        if name == "section4_field_side.csv" {
            assert!(!c.converged && c.reason.contains("best iterate"));
            assert!(
                (c.rms_residual - best).abs() < 1e-12,
                "best iterate returned"
            );
        }
    }
}

/// Least squares on all four files: RMS and max bounds (ours, from the runs, with ~5 %
/// margin), RMS below the dissertation procedure's on the same model, convergence.
/// Reference: a per-seat linear fit reaches 0.025 mm RMS on section 3 field side; the
/// rounding floor is 0.003 mm.
#[test]
fn least_squares_on_real_files() {
    let bounds = [
        (0.0250, 0.125),
        (0.0260, 0.115),
        (0.0360, 0.205),
        (0.0310, 0.140),
    ];
    for ((name, q), (rms_bound, max_bound)) in common::FILES.into_iter().zip(bounds) {
        let d = common::load(name, q);
        let setup = CalibrationSetup::default();
        let ls = calibrate_least_squares(&d, &setup, &LeastSquaresParams::default()).unwrap();
        let diss = calibrate_dissertation(&d, &setup, &DissertationParams::default()).unwrap();
        println!(
            "{name}: LS rms {:.4} max {:.3} mm ({} it, {} rejected, {} solves) | dissertation rms {:.4} max {:.3} mm | flagged {:?}",
            mm(ls.rms_residual), mm(ls.max_abs_residual), ls.stats.iterations, ls.stats.rejected, ls.stats.solves,
            mm(diss.rms_residual), mm(diss.max_abs_residual), ls.flagged_seats()
        );
        assert!(ls.converged, "{name}: {}", ls.reason);
        assert!(mm(ls.rms_residual) < rms_bound, "{name}: rms");
        assert!(mm(ls.max_abs_residual) < max_bound, "{name}: max");
        assert!(
            ls.rms_residual < diss.rms_residual,
            "{name}: LS must beat the dissertation RMS"
        );
        assert_eq!(ls.points.len(), d.points.len());
        assert_eq!(ls.seats.len(), d.n_rail_seats());
        // Stiffness change of section 4 visible: mat seats far softer than the rest.
        if name.starts_with("section4") {
            let mean = |s: &[dvti_fem::calibrate::CalibratedSeat]| {
                s.iter().map(|x| x.total_stiffness).sum::<f64>() / s.len() as f64
            };
            let (mat, rest) = (mean(&ls.seats[..6]), mean(&ls.seats[12..]));
            assert!(mat < 0.6 * rest, "{name}: mat {mat} vs {rest}");
        }
    }
}

/// Seats of a synthetic rail: E (Pa) per core seat from a fixed pseudo-random sequence,
/// log-uniform within ±35 % around 40 MPa.
fn synthetic_moduli(n: usize) -> Vec<f64> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            40e6 * (0.3 * (2.0 * u - 1.0)).exp()
        })
        .collect()
}

/// Full deflection lines (offsets 0..=8 toward higher seats) of a rail whose seats have the
/// given moduli, from an independent model (4 elements per bay), optionally rounded to
/// 0.01 mm like the real files.
fn synthetic_data(moduli: &[f64], boundary: f64, round: bool) -> DeflectionData {
    let setup = CalibrationSetup::default();
    let seat = |e: f64| {
        let mut s = SeatSupport::dissertation_ballasted(setup.template.pad.stiffness, e);
        s.sleeper_mass = 0.0;
        s
    };
    let core: Vec<SeatSupport> = moduli.iter().map(|&e| seat(e)).collect();
    let t = Track::with_boundary_seats(setup.rail, 0.6, core, 10, seat(boundary), 0.0).unwrap();
    let mut solver = StaticSolver::new(&t, &Mesh::default()).unwrap();
    let mut points = Vec::new();
    for l in 0..moduli.len() {
        let sol = solver
            .solve(&[PointLoad {
                x: t.seat_x[l + 10],
                force: 1e5,
            }])
            .unwrap();
        for i in 0..=8usize {
            if l + i < moduli.len() {
                let w = sol.seat_deflection[l + 10 + i];
                points.push(DeflectionPoint {
                    loaded_seat: 2 + 2 * l as i64,
                    measured_seat: 2 + 2 * (l + i) as i64,
                    offset: 0.6 * i as f64,
                    deflection: if round { (w * 1e5).round() / 1e5 } else { w },
                    wheel_load: 1e5,
                });
            }
        }
    }
    DeflectionData::new(points, 0.6).unwrap()
}

/// Noise-free synthetic data: the least-squares fit recovers every seat's modulus within
/// 0.1 % and the residual vanishes (< 1e-6 mm). With 0.01 mm rounding the moduli come back
/// within 10 % RMS (log) and the residual RMS is at the rounding level (≤ 0.004 mm).
#[test]
fn least_squares_recovers_known_stiffness() {
    let truth = synthetic_moduli(75);
    let params = LeastSquaresParams {
        regularization: 0.0,
        ..Default::default()
    };
    let c = calibrate_least_squares(
        &synthetic_data(&truth, 40e6, false),
        &CalibrationSetup::default(),
        &params,
    )
    .unwrap();
    let worst = c
        .seats
        .iter()
        .zip(&truth)
        .map(|(s, e)| (s.implied_modulus / e - 1.0).abs())
        .fold(0.0, f64::max);
    println!(
        "noise-free: worst modulus error {worst:.2e}, rms {:.2e} mm, {} iterations",
        mm(c.rms_residual),
        c.stats.iterations
    );
    assert!(c.converged && worst < 1e-3 && mm(c.rms_residual) < 1e-6);

    let c = calibrate_least_squares(
        &synthetic_data(&truth, 40e6, true),
        &CalibrationSetup::default(),
        &params,
    )
    .unwrap();
    let log_rms = (c
        .seats
        .iter()
        .zip(&truth)
        .map(|(s, e)| (s.implied_modulus / e).ln().powi(2))
        .sum::<f64>()
        / truth.len() as f64)
        .sqrt();
    println!(
        "rounded: log rms modulus error {log_rms:.3}, residual rms {:.4} mm",
        mm(c.rms_residual)
    );
    assert!(log_rms < 0.10 && mm(c.rms_residual) < 0.004);
}

/// A seat that needs a stiffness below the lower bound is flagged (and reported via
/// `flagged_seats`); an iteration limit gives Ok(converged = false) with the reason.
#[test]
fn bounds_flags_and_non_convergence() {
    let mut truth = synthetic_moduli(30);
    truth[12] = 2e6; // a 2 MPa seat: k ≈ 1.8 MN/m
    let data = synthetic_data(&truth, 40e6, false);
    let params = LeastSquaresParams {
        lower_bound: 5e6,
        regularization: 0.0,
        ..Default::default()
    };
    let c = calibrate_least_squares(&data, &CalibrationSetup::default(), &params).unwrap();
    assert_eq!(c.flagged_seats(), vec![2 + 2 * 12]);
    assert_eq!(c.seats[12].at_bound, Some(Bound::Lower));

    let short = LeastSquaresParams {
        max_iterations: 2,
        ..Default::default()
    };
    let c = calibrate_least_squares(
        &common::load("section4_inside.csv", 85e3),
        &CalibrationSetup::default(),
        &short,
    )
    .unwrap();
    assert!(
        !c.converged && c.reason.contains("best iterate"),
        "{}",
        c.reason
    );
    assert!(c.rms_residual <= c.history[0].rms);
}

/// Data whose seats do not fit the declared section are an error naming the point.
#[test]
fn data_outside_section_is_an_error() {
    let d = common::load("section3_field_side.csv", 100e3);
    let setup = CalibrationSetup {
        section: Some(SectionSeats {
            first: 1,
            last: 101,
        }),
        ..Default::default()
    };
    match calibrate_least_squares(&d, &setup, &LeastSquaresParams::default()) {
        Err(FemError::Data { index, what }) => {
            assert_eq!(d.points[index].loaded_seat, 103);
            assert!(what.contains("103"), "{what}");
        }
        other => panic!(
            "expected a data error, got {:?}",
            other.map(|c| c.rms_residual)
        ),
    }
}

/// Same inputs → bit-identical outputs (both calibrators, twice).
#[test]
fn calibration_is_deterministic() {
    let d = common::load("section4_field_side.csv", 100e3);
    let setup = CalibrationSetup::default();
    let a = calibrate_least_squares(&d, &setup, &LeastSquaresParams::default()).unwrap();
    let b = calibrate_least_squares(&d, &setup, &LeastSquaresParams::default()).unwrap();
    assert_eq!(a, b);
    let a = calibrate_dissertation(&d, &setup, &DissertationParams::default()).unwrap();
    let b = calibrate_dissertation(&d, &setup, &DissertationParams::default()).unwrap();
    assert_eq!(a, b);
}

/// The calibrated track handed to later stages reproduces the calibration's simulated
/// deflections in an independent static solve (with masses, 4 elements per bay): 1e-9 mm.
#[test]
fn calibrated_track_reproduces_simulated_deflections() {
    let d = common::load("section4_inside.csv", 85e3);
    let setup = CalibrationSetup::default();
    let c = calibrate_least_squares(&d, &setup, &LeastSquaresParams::default()).unwrap();
    let t = c.track(&setup, 0.3).unwrap();
    assert_eq!(t.n_seats(), c.seats.len() + 2 * c.n_boundary);
    let mut s = StaticSolver::new(&t, &Mesh::default()).unwrap();
    for p in c.points.iter().step_by(7) {
        let l = c.n_boundary + d.rail_index(p.loaded_seat).unwrap();
        let m = c.n_boundary + d.rail_index(p.measured_seat).unwrap();
        let sol = s
            .solve(&[PointLoad {
                x: t.seat_x[l],
                force: p.wheel_load,
            }])
            .unwrap();
        assert!(
            (sol.seat_deflection[m] - p.simulated).abs() < 1e-12,
            "seat {}",
            p.measured_seat
        );
    }
}
