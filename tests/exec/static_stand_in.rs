//! Declared statistical stand-ins (Table 37's Z = 1, 3, 4 series: sd 0.07, 0.20, 0.75 mm,
//! mean 1.05 mm at 105 kN, 75 seats): the FEM's static maximum deflections reproduce the
//! declared sd within 2 % and the mean within 0.01 %, deterministically for a seed.

use crate::static_support as sup;
use crate::static_support::run;
use dvti::exec::stiffness::calibrated_track;
use dvti::exec::StageCtx;
use dvti::ir::{StiffnessKind, StiffnessSource, Track};
use dvti::syntax::Span;

fn stand_in(sd_mm: f64, seed: u64, wheel_load: Option<f64>) -> Track {
    Track {
        name: format!("z_{seed}"),
        stiffness: Some(StiffnessSource {
            reference: None,
            kind: StiffnessKind::StandIn {
                sd: sd_mm * 1e-3,
                mean: 1.05e-3,
                seats: 75,
                seed,
                wheel_load,
            },
            span: Span::default(),
            field_spans: Default::default(),
        }),
        ..sup::ballasted()
    }
}

/// Sample mean and sd (n − 1) of the maximum deflection, recomputed here by independent
/// static solves on the returned track (wheel over each section seat).
fn recomputed(t: &dvti::solve::fem::Track, n_boundary: usize) -> (f64, f64) {
    let mut solver =
        dvti::solve::fem::StaticSolver::new(t, &dvti::solve::fem::Mesh::default()).unwrap();
    let w: Vec<f64> = (n_boundary..t.n_seats() - n_boundary)
        .map(|j| {
            let s = solver
                .solve(&[dvti::solve::fem::PointLoad {
                    x: t.seat_x[j],
                    force: 105e3,
                }])
                .unwrap();
            s.seat_deflection[j]
        })
        .collect();
    let n = w.len() as f64;
    let mean = w.iter().sum::<f64>() / n;
    let sd = (w.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (mean, sd)
}

#[test]
fn table37_stand_ins_reproduce_the_declared_sd() {
    for (sd_mm, seed) in [(0.07, 201), (0.20, 203), (0.75, 204)] {
        let track = stand_in(sd_mm, seed, None);
        let mut ctx = StageCtx::default();
        let out = run(&track, Some(105e3), &[], &mut ctx).unwrap();
        let s = out.stand_in.as_ref().unwrap();
        assert!(
            (s.sd / (sd_mm * 1e-3) - 1.0).abs() < 0.02,
            "sd {} for {sd_mm}",
            s.sd
        );
        assert!((s.mean / 1.05e-3 - 1.0).abs() < 1e-4, "mean {}", s.mean);
        // Independent check on the returned track (with masses and dampers, which a static
        // solve ignores): same statistics.
        let (mean, sd) = recomputed(&out.track, 10);
        assert!(
            (sd / (sd_mm * 1e-3) - 1.0).abs() < 0.02,
            "recomputed sd {sd}"
        );
        assert!(
            (mean / 1.05e-3 - 1.0).abs() < 1e-4,
            "recomputed mean {mean}"
        );
        assert!(ctx
            .seeds
            .contains(&(format!("stiffness.z_{seed}.stand_in"), seed)));
        assert_eq!(out.track.n_seats(), 95);
        println!(
            "Z sd {sd_mm} mm: σ = {:.4}, median ballast {:.2} kN/mm, min {:.3} max {:.3} mm, {} evaluations",
            s.log_sd,
            s.median_ballast / 1e6,
            s.min * 1e3,
            s.max * 1e3,
            s.evaluations
        );
    }
}

#[test]
fn stand_ins_are_deterministic_per_seed() {
    let draw = |seed: u64| {
        let (t, _) = calibrated_track(
            &stand_in(0.20, seed, Some(105e3)),
            None,
            &mut StageCtx::default(),
        )
        .unwrap();
        t.supports
            .iter()
            .map(|s| s.ballast.stiffness.to_bits())
            .collect::<Vec<u64>>()
    };
    assert_eq!(draw(7), draw(7), "same seed, bit-identical");
    assert_ne!(draw(7), draw(8), "different seeds differ");
}

#[test]
fn the_normals_are_standardised() {
    let z = dvti::exec::stiffness::stand_in::standard_normals(42, 75);
    let mean = z.iter().sum::<f64>() / 75.0;
    let sd = (z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 74.0).sqrt();
    assert!(mean.abs() < 1e-12 && (sd - 1.0).abs() < 1e-12);
}

#[test]
fn a_stand_in_needs_a_wheel_load() {
    let e = calibrated_track(&stand_in(0.07, 1, None), None, &mut StageCtx::default()).unwrap_err();
    assert!(e.to_string().contains("wheel load"), "{e}");
}

#[test]
fn the_report_labels_the_stand_in() {
    let out = run(
        &stand_in(0.07, 201, None),
        Some(105e3),
        &[],
        &mut StageCtx::default(),
    )
    .unwrap();
    let s = &out.sections[0];
    assert!(s.paragraphs[0].starts_with("DECLARED STAND-IN"));
    assert_eq!(s.tables.len(), 2);
    assert_eq!(s.figures.len(), 2);
    insta::assert_snapshot!("stand_in_z1", sup::csv(&s.tables[0]));
}
