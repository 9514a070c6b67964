//! The loop on the real Benkelman files of /work/shared/data (rounding noise only, 0.01 mm
//! ⇒ sd 0.0029 mm). It prints what it finds; it asserts only what is robust: it terminates
//! with a report, every candidate appears in every scored round's evidence table, the
//! load-dependent candidates are "not identifiable" (one load level per file), every chosen
//! effect met the stated margin when it was added, the error never grows, and the loop's
//! base fit reproduces dvti-fem's least-squares calibration (same objective) within 1 %.

use crate::common;

use dvti_loop::effects::Candidate;
use dvti_loop::report::RowStatus;
use dvti_loop::select::{run_loop, LoopParams, LoopSetup};

const FILES: [(&str, f64); 4] = [
    ("section3_field_side.csv", 100e3),
    ("section3_inside.csv", 85e3),
    ("section4_field_side.csv", 100e3),
    ("section4_inside.csv", 85e3),
];

#[test]
fn loop_on_the_real_files() {
    let params = LoopParams::default();
    for (name, load) in FILES {
        let d = common::real(name, load);
        let t0 = std::time::Instant::now();
        let (r, stats) = run_loop(
            &d,
            &LoopSetup::default(),
            &Candidate::static_library(),
            &params,
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name}: base RMS {:.4} mm (dvti-fem LS {:.4} mm), noise {:.4} mm; {} rounds in {:.2?} ({} fits, {} CV fits)",
            r.base.loop_rms * 1e3,
            r.base.fem_rms * 1e3,
            r.noise_sd * 1e3,
            r.rounds.len(),
            t0.elapsed(),
            stats.fits,
            stats.cv_fits
        );
        for round in &r.rounds {
            let flagged: Vec<&str> = round
                .structure
                .tests
                .iter()
                .filter(|t| t.structured)
                .map(|t| t.name.as_str())
                .collect();
            println!("  round {}: structured by {flagged:?}", round.round);
            for row in &round.rows {
                println!(
                    "    {:24} {:?} rms {} {} {}",
                    row.candidate,
                    row.status,
                    row.rms.map_or("-".into(), |v| format!("{:.4} mm", v * 1e3)),
                    row.parameters
                        .iter()
                        .map(|p| format!(
                            "{}={:.4} [{:.4}, {:.4}] {}",
                            p.name, p.value, p.lower, p.upper, p.unit
                        ))
                        .collect::<Vec<_>>()
                        .join(", "),
                    row.verdict
                );
                assert!(
                    row.cv_rms.is_none() || row.status == RowStatus::Fitted,
                    "held-out error only for fitted rows"
                );
            }
            println!("    → {}", round.decision);
            if !round.rows.is_empty() {
                assert_eq!(
                    round.rows.len(),
                    Candidate::static_library().len(),
                    "{name}: every candidate has a row"
                );
                for n in ["voided_sleeper", "progressive_stiffness"] {
                    let row = round.rows.iter().find(|x| x.candidate == n).unwrap();
                    assert_eq!(row.status, RowStatus::NotIdentifiable, "{name}: {n}");
                }
            }
            if let Some(acc) = &round.accepted {
                let row = round.rows.iter().find(|x| &x.candidate == acc).unwrap();
                assert!(row.meets_margin);
                assert!(row.cv_reduction.unwrap() >= r.margin.min_cv_reduction);
                assert!(row.delta_bic.unwrap() <= r.margin.max_delta_bic);
            }
        }
        println!(
            "  final: {:?}; RMS {:.4} → {:.4} mm (×{:.2}), max {:.3} → {:.3} mm; {}",
            r.chosen
                .iter()
                .map(|c| c.candidate.as_str())
                .collect::<Vec<_>>(),
            r.before.rms * 1e3,
            r.after.rms * 1e3,
            r.reduction_factor,
            r.before.max_abs * 1e3,
            r.after.max_abs * 1e3,
            r.stopped
        );
        assert!(
            r.after.rms <= r.before.rms * (1.0 + 1e-9),
            "{name}: error grew"
        );
        assert!(
            (r.base.loop_rms / r.base.fem_rms - 1.0).abs() < 0.01,
            "{name}: base refit {} vs dvti-fem {}",
            r.base.loop_rms,
            r.base.fem_rms
        );
        assert_eq!(r.n_points, d.points.len());
    }
}
