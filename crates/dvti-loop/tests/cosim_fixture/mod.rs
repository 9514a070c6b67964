//! The co-simulation set-up shared by the dynamic-loop tests and the benchmark: the Bo'Bo'
//! locomotive's leading right wheel at 20 m/s over 20 m of modal ballasted track, wheel-load
//! series at 16 kHz, 0.5 kN noise. The including crate declares `mod loco;` (dvti-dyn's
//! locomotive fixture) before this module.
#![allow(dead_code)]

use crate::loco::{HALF_AXLE_BASE, HALF_BOGIE_BASE};
use dvti_dyn::{CosimParams, ModalTrack, ModalTrackParams, Profile, RailInput, TrackModel};
use dvti_fem::{Mesh, Rail, SeatSupport, SpringDamper, Track};
use std::sync::Arc;

/// Speed (m/s), sample rate (Hz), run length (m), noise sd (N).
pub const SPEED: f64 = 20.0;
pub const FS: f64 = 16000.0;
pub const DIST: f64 = 20.0;
pub const NOISE: f64 = 500.0;
/// Leading wheelset in the vehicle frame (m).
pub const LEAD: f64 = HALF_BOGIE_BASE + HALF_AXLE_BASE;
/// The measured wheel.
pub const WHEEL: &str = "ws1.right";

/// Modal ballasted track (declared values: pad 500 MN/m + 50 kN·s/m, half sleeper 150 kg,
/// ballast 100 MN/m + 60 kN·s/m, seats every 0.6 m, 5 % modal damping) under the whole run.
pub fn ballasted_modal_track() -> ModalTrack {
    let seat = SeatSupport {
        pad: SpringDamper {
            stiffness: 500e6,
            damping: 5e4,
        },
        sleeper_mass: 150.0,
        under_sleeper_pad: None,
        ballast: SpringDamper {
            stiffness: 100e6,
            damping: 6e4,
        },
        ballast_mass: 0.0,
        sub_ballast_mat: None,
        subgrade: None,
    };
    let (from, length) = (-LEAD - 3.0, DIST + 2.0 * LEAD + 6.0);
    let n = (length / 0.6).ceil() as usize + 1;
    let mut t = Track::uniform(Rail::r60e2(), seat, 0.6, n, 0.0).expect("track");
    for x in &mut t.seat_x {
        *x += from;
    }
    ModalTrack::build(&t, &Mesh::default(), &ModalTrackParams::default())
        .expect("modal track")
        .0
}

/// That track as the one simulated rail, with an optional rail irregularity.
pub fn rails_with(irregularity: Option<Profile>) -> Vec<RailInput> {
    vec![RailInput {
        track: Arc::new(TrackModel::Modal(ballasted_modal_track())),
        offset: 0.0,
        irregularity,
    }]
}

/// Run parameters at step `dt` (mirrored rails, unfiltered wheel force).
pub fn run_params(dt: f64) -> CosimParams {
    CosimParams {
        speed: SPEED,
        start: 0.0,
        distance: DIST,
        dt,
        mirror_rails: true,
        filter_wheel_force: false,
        ..Default::default()
    }
}

/// Samples of the series: DIST m at FS.
pub fn n_samples() -> usize {
    (DIST / SPEED * FS).round() as usize + 1
}
