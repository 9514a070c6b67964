use super::*;
use crate::modal_track::{ModalTrack, ModalTrackParams};
use dvti_fem::{assemble, Mesh, Rail, SeatSupport, Track};

/// Released from a static deflection without damping, the average-acceleration scheme
/// conserves ½vᵀMv + ½uᵀKu exactly (to rounding, 1e-10 relative) for the modal and the
/// full FEM track, once the load is gone (during the release step the trapezoidal rule
/// lets the vanishing load do work, so the reference is taken after it).
#[test]
fn undamped_free_vibration_conserves_energy() {
    let track = Track::uniform(
        Rail::r60e2(),
        SeatSupport::dissertation_ballasted(500e6, 110e6),
        0.6,
        30,
        0.3,
    )
    .unwrap();
    let a = assemble(&track, &Mesh::default()).unwrap();
    let (modal, _) = ModalTrack::from_assembled(
        &a,
        &ModalTrackParams {
            damping_ratio: 0.0,
            residual_flexibility: false,
            ..Default::default()
        },
    )
    .unwrap();
    let models = [
        TrackModel::Modal(modal),
        TrackModel::Fem(
            FemTrack::new(
                a,
                FemTrackParams {
                    damping: FemDamping::None,
                    ..Default::default()
                },
            )
            .unwrap(),
        ),
    ];
    for model in &models {
        let mut s = RailState::new(model).unwrap();
        s.set_static(&[8.1], &[1e5]).unwrap();
        s.set_step(Newmark::new(1e-4, 0.25, 0.5)).unwrap();
        let (mut w, mut g) = (vec![0.0; 1], vec![0.0; 1]);
        s.predict(&[8.1], &mut w, &mut g).unwrap();
        s.commit(&[0.0]).unwrap();
        let e0 = s.energy();
        let mut max_dev = 0.0f64;
        for _ in 0..500 {
            s.predict(&[8.1], &mut w, &mut g).unwrap();
            s.commit(&[0.0]).unwrap();
            max_dev = max_dev.max((s.energy() - e0).abs());
        }
        println!(
            "{}: E0 = {e0:.6e} J, max deviation {max_dev:.3e} J",
            model.kind()
        );
        assert!(
            e0 > 0.0 && max_dev < 1e-10 * e0,
            "{}: {max_dev} of {e0}",
            model.kind()
        );
    }
}
