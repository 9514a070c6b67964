//! Sanity run in the layout of the dissertation's Tables 34/35: the Bo'Bo' locomotive at
//! 160 km/h over 350 m of a declared geometry stand-in (ERRI vertical shape scaled to the
//! measured sd 0.74 mm / 0.86 mm in the 0.5–50 m band, seeds 2012 / 2014 — the measured
//! section-4 geometry is not published), on rigid track (Model 2) and on a uniform modal
//! track (Model 4, geometry only). DLF = max/105 kN − 1 as the dissertation.
//!
//! The primary vertical damper is not published; by default there is none. Set
//! `DVTI_PRIMARY_DAMPER=<N·s/m per axle box>` to add a declared linear one (the damped modes
//! are then printed), e.g. 7000 gives bogie-pitch damping ≈ 3.9 % (Table 33: 2.84 %).
//!
//! `cargo run --release -p dvti-dyn --example table34_standin`

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use dvti_dyn::{
    embed_region, simulate, wheel_statistics, CosimParams, ModalTrack, ModalTrackParams,
    PostParams, Profile, RailInput, TrackLayout, TrackModel,
};
use dvti_fem::{Mesh, Rail, SeatSupport, SpringDamper};
use dvti_signal::{synthesize, ErriPsd, SynthesisRequest, WavelengthBand};
use std::sync::Arc;

const HALF_LENGTH: f64 = HALF_BOGIE_BASE + HALF_AXLE_BASE;

fn main() {
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    // Optional declared primary damper (N·s/m per axle box), env DVTI_PRIMARY_DAMPER.
    if let Some(c) = std::env::var("DVTI_PRIMARY_DAMPER")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
    {
        let extra: Vec<dvti_dyn::Element> = v
            .elements
            .iter()
            .filter(|e| e.name.starts_with("primary spring"))
            .map(|e| dvti_dyn::Element {
                name: e.name.replace("spring", "damper"),
                upper: e.upper,
                lower: e.lower,
                law: dvti_dyn::ElementLaw::Damper { damping: c },
            })
            .collect();
        v.elements.extend(extra);
        let (m, _) = dvti_dyn::vehicle_modes(&v, &Default::default()).unwrap();
        for d in &m.damped {
            println!(
                "  {:<18} {:6.2} Hz  ζ {:5.2} %",
                d.label,
                d.frequency_hz,
                100.0 * d.damping_ratio
            );
        }
    }
    let (start, dist) = (0.0, 350.0);
    let (from, to) = (
        start - HALF_LENGTH - 15.0,
        start + dist + HALF_LENGTH + 15.0,
    );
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
    let layout = TrackLayout {
        region: None,
        region_offset: 0.0,
        rail: Rail::r60e2(),
        uniform_support: seat,
        spacing: 0.6,
        overhang: 0.0,
    };
    let track = embed_region(&layout, from, to).unwrap();
    let modal = Arc::new(TrackModel::Modal(
        ModalTrack::build(
            &track,
            &Mesh::default(),
            &ModalTrackParams {
                n_modes: Some(150),
                ..Default::default()
            },
        )
        .unwrap()
        .0,
    ));
    println!(
        "{:<28} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7}",
        "case", "min kN", "max kN", "mean kN", "sd kN", "CV %", "DLF %"
    );
    for (year, sd, seed) in [("2012", 0.74e-3, 2012u64), ("2014", 0.86e-3, 2014u64)] {
        let band = WavelengthBand::default();
        let psd = ErriPsd::akff_standin(&band, sd).unwrap();
        let (p, _) = synthesize(&psd, &SynthesisRequest::new(to - from, 0.01, seed)).unwrap();
        let mut profile = Profile::from_signal(&p);
        profile.x0 += from;
        for (name, model) in [
            ("Model 2 rigid", Arc::new(TrackModel::Rigid)),
            ("Model 4 modal, geometry", modal.clone()),
        ] {
            let rails = vec![RailInput {
                track: model,
                offset: 0.0,
                irregularity: Some(profile.clone()),
            }];
            let params = CosimParams {
                start,
                distance: dist,
                dt: 1e-4,
                mirror_rails: true,
                ..Default::default()
            };
            let (out, _) = simulate(&v, &rails, &params).unwrap();
            let st = wheel_statistics(
                &out,
                &PostParams {
                    from_position: start + 20.0,
                    to_position: start + dist - 5.0,
                    static_load: Some(105e3),
                    ..Default::default()
                },
            )
            .unwrap();
            let s = &st[0];
            println!(
                "{:<28} {:>8.1} {:>8.1} {:>8.1} {:>8.2} {:>7.1} {:>7.1}",
                format!("{name} {year}"),
                s.min / 1e3,
                s.max / 1e3,
                s.mean / 1e3,
                s.sd / 1e3,
                s.cv_percent,
                s.dlf_percent
            );
        }
    }
    println!("dissertation Table 34 (Model 2): 2012 sd 6.25 kN, CV 6.0 %, DLF 17.0 %; 2014 sd 7.80 kN, CV 7.5 %, DLF 17.8 %");
    println!("dissertation Table 35 (Model 4 geometry only): CV 7.0 / 7.3 %, DLF 18.3 / 20.7 %");
}
