//! The FEM (rail on discrete seats) against Zimmermann's closed form (THESIS.md Table 1:
//! 60E2, a = 0.6 m, Q = 100 kN, pad 40 or 500 kN/mm in series with 125 kN/mm ballast), and
//! convergence in element size.
//!
//! What agreement to expect: Zimmermann smears the seats into a continuous Winkler bed. The
//! discrete model matches its y0 and S closely, but the rail moment feels the discrete seats:
//! at a/L ≈ 0.7–1 the moment over a seat is 9–17 % below QL/4 and mid-bay 5–9 % above. That is
//! physics, not discretisation error; it vanishes as the seats get closer (a → 0 at constant
//! C/a), which the continuous-limit test below shows within 2 %.

use dvti_fem::{
    series, zimmermann, BeamTheory, Mesh, PointLoad, Rail, SeatSupport, StaticSolver, Track,
    Zimmermann, ZimmermannInput,
};

const A: f64 = 0.6;
const Q: f64 = 100e3;
/// Half-length of the model in metres: influence is below 1e-9 of y0 beyond ~25 L.
const HALF_LENGTH: f64 = 30.0;
const PADS: [f64; 2] = [40e6, 500e6];
const BALLAST: f64 = 125e6;

/// A long track with seat spacing `a` and per-seat stiffness `c`, and the x of its middle seat.
fn long_track(a: f64, c: f64) -> (Track, f64) {
    let n = (2.0 * HALF_LENGTH / a).round() as usize + 1;
    // Keep the soft-pad Table 1 ratio of pad to ballast, scaled so the series is c.
    let scale = c / series(PADS[0], BALLAST);
    let support = SeatSupport::two_springs(PADS[0] * scale, BALLAST * scale);
    let t = Track::uniform(Rail::r60e2(), support, a, n, 0.3).unwrap();
    let mid = t.seat_x[n / 2];
    (t, mid)
}

fn table1_track(pad: f64) -> (Track, f64) {
    let n = (2.0 * HALF_LENGTH / A).round() as usize + 1;
    let t = Track::uniform(
        Rail::r60e2(),
        SeatSupport::two_springs(pad, BALLAST),
        A,
        n,
        0.3,
    )
    .unwrap();
    let mid = t.seat_x[n / 2];
    (t, mid)
}

fn closed_form(c: f64, a: f64) -> Zimmermann {
    zimmermann(ZimmermannInput {
        bending_stiffness: Rail::r60e2().bending_stiffness(),
        spacing: a,
        support_stiffness: c,
        wheel_load: Q,
    })
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// y0 (load over a seat and mid-bay) and S (load over a seat) within 2 % of Zimmermann, for
/// both Table 1 pads; the seat deflections follow the Winkler line within 2 % of y0; the
/// reactions balance the load.
#[test]
fn deflection_and_seat_load_match_zimmermann() {
    for pad in PADS {
        let (t, mid) = table1_track(pad);
        let z = closed_form(series(pad, BALLAST), A);
        let mut s = StaticSolver::new(&t, &Mesh::default()).unwrap();
        for offset in [0.0, A / 2.0] {
            let sol = s
                .solve(&[PointLoad {
                    x: mid + offset,
                    force: Q,
                }])
                .unwrap();
            let y0 = s.deflection_at(&sol.u, mid + offset).unwrap();
            assert!(
                rel(y0, z.max_deflection) < 0.02,
                "pad {pad}: y0 {y0} vs {}",
                z.max_deflection
            );
            assert!(rel(sol.total_reaction, Q) < 1e-9);
            if offset == 0.0 {
                let smax = sol.seat_load.iter().copied().fold(0.0, f64::max);
                assert!(
                    rel(smax, z.max_seat_load) < 0.02,
                    "pad {pad}: S {smax} vs {}",
                    z.max_seat_load
                );
                for (x, w) in sol.seat_x.iter().zip(&sol.seat_deflection) {
                    let dz = (w - z.deflection(x - mid)).abs();
                    assert!(
                        dz < 0.02 * z.max_deflection,
                        "pad {pad}: line at {x}: {w} vs winkler"
                    );
                }
            }
        }
    }
}

/// The rail moment under the load. At a = 0.6 m the discrete-seat effect is asserted with its
/// measured size (over a seat 5–20 % below QL/4, mid-bay 2–12 % above); in the continuous
/// limit (a = 0.6/8 at the same C/a) both are within 2 % of QL/4, and the deviation shrinks
/// monotonically as a shrinks.
#[test]
fn moment_matches_zimmermann_in_the_continuous_limit() {
    for pad in PADS {
        let c = series(pad, BALLAST);
        let z = closed_form(c, A);
        let (t, mid) = table1_track(pad);
        let mut s = StaticSolver::new(&t, &Mesh::default()).unwrap();
        let over = s
            .solve(&[PointLoad { x: mid, force: Q }])
            .unwrap()
            .load_moment[0];
        let between = s
            .solve(&[PointLoad {
                x: mid + A / 2.0,
                force: Q,
            }])
            .unwrap()
            .load_moment[0];
        let (d_over, d_between) = (over / z.max_moment - 1.0, between / z.max_moment - 1.0);
        assert!(
            (-0.20..-0.05).contains(&d_over),
            "pad {pad}: over-seat M {over} vs {}",
            z.max_moment
        );
        assert!(
            (0.02..0.12).contains(&d_between),
            "pad {pad}: mid-bay M {between}"
        );

        let mut last = f64::INFINITY;
        for refine in [1usize, 2, 4, 8] {
            let a = A / refine as f64;
            let (t, mid) = long_track(a, c * a / A);
            let mut s = StaticSolver::new(&t, &Mesh::default()).unwrap();
            let mut worst: f64 = 0.0;
            for offset in [0.0, a / 2.0] {
                let m = s
                    .solve(&[PointLoad {
                        x: mid + offset,
                        force: Q,
                    }])
                    .unwrap()
                    .load_moment[0];
                worst = worst.max(rel(m, z.max_moment));
            }
            assert!(worst < last, "pad {pad}: deviation must shrink with a");
            last = worst;
        }
        assert!(
            last < 0.02,
            "pad {pad}: continuous-limit M deviation {last}"
        );
    }
}

/// Convergence in element size: a load at a/3 from a seat (not a node for elements_per_bay
/// = 1, 2, 4, 8, 16; always at ξ = 1/3 or 2/3 of its element). The moment under it from
/// element curvature converges to the reference (48 elements per bay, node at the load: exact
/// for Euler–Bernoulli) with error ∝ h: each halving must at least cut the error by 1.6.
/// The deflection under the load converges too. At 16 elements per bay M is within
/// 2 % and w within 0.5 % (Timoshenko: shear kink under the load; EB: 3e-6).
#[test]
fn moment_under_load_converges_with_element_size() {
    for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
        let (t, mid) = table1_track(PADS[0]);
        let x = mid + A / 3.0;
        let solve = |epb: usize| {
            let mut s = StaticSolver::new(
                &t,
                &Mesh {
                    elements_per_bay: epb,
                    theory,
                },
            )
            .unwrap();
            let sol = s.solve(&[PointLoad { x, force: Q }]).unwrap();
            (sol.load_moment[0], s.deflection_at(&sol.u, x).unwrap())
        };
        let (m_ref, w_ref) = solve(48);
        let mut last = (f64::INFINITY, f64::INFINITY);
        for epb in [1usize, 2, 4, 8, 16] {
            let (m, w) = solve(epb);
            let err = (rel(m, m_ref), rel(w, w_ref));
            assert!(
                err.0 < last.0 / 1.6,
                "{theory:?} epb {epb}: M error {} after {}",
                err.0,
                last.0
            );
            assert!(
                err.1 <= last.1,
                "{theory:?} epb {epb}: w error {} after {}",
                err.1,
                last.1
            );
            last = err;
        }
        assert!(last.0 < 0.02 && last.1 < 5e-3, "{theory:?}: {last:?}");
    }
}

/// Timoshenko tends to Euler–Bernoulli as the shear stiffness grows (G × 1e6: deflection
/// within 1e-5 relative), and with the real 60E2 shear stiffness it is softer.
#[test]
fn timoshenko_limits() {
    let (t, mid) = table1_track(PADS[1]);
    let mut stiff = t.clone();
    stiff.rail.shear_modulus *= 1e6;
    let y = |track: &Track, theory| {
        let mut s = StaticSolver::new(
            track,
            &Mesh {
                elements_per_bay: 4,
                theory,
            },
        )
        .unwrap();
        s.solve(&[PointLoad { x: mid, force: Q }])
            .unwrap()
            .seat_deflection[t.n_seats() / 2]
    };
    let eb = y(&t, BeamTheory::EulerBernoulli);
    assert!(rel(y(&stiff, BeamTheory::Timoshenko), eb) < 1e-5);
    assert!(y(&t, BeamTheory::Timoshenko) > eb);
}

/// Several wheel loads at once superpose (linearity), and loads outside the rail are errors.
#[test]
fn superposition_and_bad_loads() {
    let (t, mid) = table1_track(PADS[0]);
    let mut s = StaticSolver::new(&t, &Mesh::default()).unwrap();
    let a = PointLoad {
        x: mid - 1.5,
        force: Q,
    };
    let b = PointLoad {
        x: mid + 1.1,
        force: 0.7 * Q,
    };
    let both = s.solve(&[a, b]).unwrap();
    let (sa, sb) = (s.solve(&[a]).unwrap(), s.solve(&[b]).unwrap());
    for i in 0..both.seat_load.len() {
        assert!((both.seat_load[i] - sa.seat_load[i] - sb.seat_load[i]).abs() < 1e-6);
    }
    assert!(s
        .solve(&[PointLoad {
            x: t.end() + 0.01,
            force: Q
        }])
        .is_err());
    assert!(s
        .solve(&[PointLoad {
            x: mid,
            force: f64::NAN
        }])
        .is_err());
}
