//! A constant load moving over a long, nearly continuously supported uniform track against
//! the undamped Winkler-beam solution w₀ = P·β/(2k·√(1 − α²)) (THESIS.md), α = 0.3 and 0.6.

use dvti_dyn::{
    simulate_moving_loads, ModalTrack, ModalTrackParams, MovingLoad, MovingLoadParams, TrackModel,
    WinklerBeam,
};
use dvti_fem::{Mesh, Rail, SeatSupport, Track};

/// Track: 60E2 rail on massless seats every 0.6 m of 0.3 MN/m (pad and ballast 0.6 MN/m in
/// series), a soft foundation k = 0.5 MN/m² chosen so that v_cr = (4kEI/m²)^¼ ≈ 243 m/s and
/// β·a ≈ 0.22 (nearly continuous: the decay length 1/β = 2.7 m spans 4.5 bays).
fn soft_track(n: usize) -> Track {
    Track::uniform(
        Rail::r60e2(),
        SeatSupport::two_springs(0.6e6, 0.6e6),
        0.6,
        n,
        0.0,
    )
    .unwrap()
}

/// The load ramps up over 0.5 s (7 periods of the 14.5 Hz cut-on frequency, so no start
/// transient), then travels 0.6 s more; the deflection under the load averaged over the last
/// 0.3 s (whole bays) is compared with w₀. Modal damping 1 % (the analytic solution is
/// undamped; at α ≤ 0.6 the effect of 1 % damping on w₀ is of order ζ², negligible).
/// Tolerance 3 % (the brief's); the errors are printed.
#[test]
fn moving_load_matches_winkler_at_alpha_03_and_06() {
    let track = soft_track(430);
    let rail = Rail::r60e2();
    let beam = WinklerBeam {
        ei: rail.bending_stiffness(),
        mass_per_length: rail.mass_per_length,
        foundation: 0.3e6 / 0.6,
    };
    let vcr = beam.critical_speed();
    println!("v_cr = {vcr:.1} m/s, β = {:.3} 1/m", beam.beta());
    let (modal, stats) = ModalTrack::build(
        &track,
        &Mesh::default(),
        &ModalTrackParams {
            damping_ratio: 0.01,
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "{} modes, {:.1} – {:.1} Hz",
        stats.n_modes,
        modal.frequencies_hz[0],
        modal.frequencies_hz[stats.n_modes - 1]
    );
    let model = TrackModel::Modal(modal);
    let p = 10e3;
    for alpha in [0.3, 0.6] {
        let v = alpha * vcr;
        let params = MovingLoadParams {
            speed: v,
            dt: 2e-4,
            duration: 1.1,
            ramp_time: 0.5,
        };
        let x0 = 30.0;
        assert!(x0 + v * params.duration < 258.0 - 30.0, "track too short");
        let out = simulate_moving_loads(&model, &[MovingLoad { x0, force: p }], &params).unwrap();
        let from = out.time.iter().position(|&t| t >= 0.8).unwrap();
        let w = &out.under_load[0][from..];
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        let exact = beam.deflection_under_load(p, v).unwrap();
        let err = mean / exact - 1.0;
        println!(
            "α = {alpha}: w = {:.4} mm, analytic {:.4} mm, error {:+.2} %",
            1e3 * mean,
            1e3 * exact,
            100.0 * err
        );
        assert!(err.abs() < 0.03, "α = {alpha}: error {err}");
    }
    // And the static limit (α → 0) agrees too.
    let out = simulate_moving_loads(
        &model,
        &[MovingLoad {
            x0: 100.0,
            force: p,
        }],
        &MovingLoadParams {
            speed: 0.0,
            dt: 1e-3,
            duration: 0.01,
            ramp_time: 0.0,
        },
    )
    .unwrap();
    let w0 = beam.deflection_under_load(p, 0.0).unwrap();
    let err = out.under_load[0][0] / w0 - 1.0;
    println!("static: error {:+.2} %", 100.0 * err);
    assert!(err.abs() < 0.03);
}
