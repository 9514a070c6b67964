//! Determinism, serialisation and bad input: the same data give a bit-identical report;
//! the report serialises; tiny or degenerate data sets never panic and say per candidate why
//! they cannot be identified; invalid settings are errors that name the parameter.

use crate::common;

use common::*;
use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_loop::effects::{registry, Candidate, SettingValue};
use dvti_loop::measured::NoiseModel;
use dvti_loop::report::RowStatus;
use dvti_loop::select::{run_loop, LoopParams, LoopSetup};
use dvti_loop::LoopError;
use proptest::prelude::*;

/// Two runs on the same data give byte-identical JSON reports (no clock, no hash order).
#[test]
fn same_input_same_report() {
    let t = Truth::section(
        vec![50e3, 100e3],
        TruthEffect::Voids(vec![(30, 0.4e-3)]),
        21,
    );
    let d = parse(&csv_text(&t), 100e3);
    let p = LoopParams {
        noise: NoiseModel {
            resolution: 1e-5,
            extra_sd: EXTRA_NOISE,
        },
        ..Default::default()
    };
    let run = || {
        let (r, _) = run_loop(&d, &LoopSetup::default(), &Candidate::static_library(), &p).unwrap();
        serde_json::to_string(&r).unwrap()
    };
    let (a, b) = (run(), run());
    assert!(a.len() > 10_000, "report has content");
    assert_eq!(a, b);
}

/// Three seats with lines of two values: shear, bending and instrument need ≥ 3 offsets,
/// voids and progression ≥ 2 load levels; every row says why, nothing panics.
#[test]
fn too_sparse_data_say_why() {
    let mut pts = Vec::new();
    for l in 0..3i64 {
        for k in 0..2i64 {
            if l + k < 3 {
                pts.push(DeflectionPoint {
                    loaded_seat: 1 + 2 * l,
                    measured_seat: 1 + 2 * (l + k),
                    offset: 0.6 * k as f64,
                    deflection: if k == 0 { 1.0e-3 } else { 0.6e-3 },
                    wheel_load: 100e3,
                });
            }
        }
    }
    let d = DeflectionData::new(pts, 0.6).unwrap();
    let (r, _) = run_loop(
        &d,
        &LoopSetup::default(),
        &Candidate::static_library(),
        &LoopParams::default(),
    )
    .unwrap();
    assert!(r.chosen.is_empty());
    for round in &r.rounds {
        for row in &round.rows {
            assert_eq!(row.status, RowStatus::NotIdentifiable, "{}", row.candidate);
            assert!(
                row.note.starts_with("not identifiable: needs"),
                "{}",
                row.note
            );
        }
    }
}

/// Invalid settings are errors naming the parameter.
#[test]
fn invalid_settings_are_named() {
    let t = Truth::section(vec![100e3], TruthEffect::None, 22);
    let d = parse(&csv_text(&t), 100e3);
    let bad = LoopParams {
        folds: 1,
        ..Default::default()
    };
    let e = run_loop(
        &d,
        &LoopSetup::default(),
        &Candidate::static_library(),
        &bad,
    )
    .unwrap_err();
    assert!(matches!(e, LoopError::Param { name: "folds", .. }), "{e}");
    // Built unchecked as the language does, so that the loop's own validation is tested.
    let settings = dvti_loop::effects::Settings::defaults(dvti_loop::effects::void::SETTINGS)
        .with("max_gap", SettingValue::Number(-1.0));
    let bad_cand = [registry::build_unchecked("voided_sleeper", "support_gap", settings).unwrap()];
    let e = run_loop(&d, &LoopSetup::default(), &bad_cand, &LoopParams::default()).unwrap_err();
    assert!(e.to_string().contains("void.max_gap"), "{e}");
    // The checked constructor refuses it as well, naming the setting.
    let e = registry::candidate("voided_sleeper", &[("max_gap", SettingValue::Number(-1.0))])
        .unwrap_err();
    assert!(e.to_string().contains("void.max_gap"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Arbitrary small data sets (any deflections, one or two loads, short lines) never
    /// panic: the loop returns a report or an error.
    #[test]
    fn arbitrary_small_data_never_panic(
        n in 2usize..7,
        len in 1usize..4,
        values in prop::collection::vec(-2.0f64..3.0, 60),
        two in any::<bool>(),
    ) {
        let mut pts = Vec::new();
        let mut v = values.iter().cycle();
        for (q, load) in [80e3, 120e3].iter().enumerate() {
            if q == 1 && !two {
                continue;
            }
            for l in 0..n as i64 {
                for k in 0..len as i64 {
                    if l + k < n as i64 {
                        pts.push(DeflectionPoint {
                            loaded_seat: 2 + 2 * l,
                            measured_seat: 2 + 2 * (l + k),
                            offset: 0.6 * k as f64,
                            deflection: v.next().copied().unwrap_or(0.0) * 1e-3,
                            wheel_load: *load,
                        });
                    }
                }
            }
        }
        let d = DeflectionData::new(pts, 0.6).unwrap();
        let r = run_loop(&d, &LoopSetup::default(), &Candidate::static_library(), &LoopParams::default());
        if let Ok((rep, _)) = r {
            prop_assert!(rep.after.rms.is_finite());
        }
    }
}
