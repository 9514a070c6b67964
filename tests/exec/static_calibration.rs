//! Model 1 through the exec path: the real section-4 inside-rail file (the dissertation's own
//! calibration case, §5.2) with both calibrators, bad input, and the report parts.
//!
//! Expected agreement with the dissertation (Tables 27–31): our FEM is a beam on springs with
//! an assumed 500 kN/mm pad, not ANSYS volume elements, so numbers cannot coincide; the
//! behaviour must carry over (see crates/dvti-fem/tests/calibration.rs): convergence of the
//! §5.2.3 procedure in 4–8 iterations (dissertation: 6), 450 compared values, final residuals
//! at seats 10–20 below 0.17 mm with the largest at seat 10, 0.6 m; least squares below the
//! procedure's RMS.

use crate::static_support as sup;
use crate::static_support::run;
use dvti::exec::stiffness::calibrated_track;
use dvti::exec::StageCtx;
use dvti::ir::Report;

fn table<'a>(s: &'a [dvti::report::Section], id: &str) -> &'a dvti::report::Table {
    s.iter()
        .flat_map(|s| &s.tables)
        .find(|t| t.id == id)
        .unwrap_or_else(|| panic!("no table {id}"))
}

#[test]
fn section4_inside_dissertation_procedure() {
    let track = sup::calibrated("section4_inside.csv", 85e3, sup::dissertation());
    let mut ctx = StageCtx::default();
    let out = run(&track, None, &[], &mut ctx).unwrap();
    let c = out.calibration.as_ref().unwrap();
    let det = c.dissertation.as_ref().unwrap();
    // Table 30: converges, counts fall to 0, 450 compared values (50 seats × 9 offsets).
    assert!(c.converged, "{}", c.reason);
    assert!(
        (4..=8).contains(&c.stats.iterations),
        "{}",
        c.stats.iterations
    );
    assert_eq!(det.changes.last(), Some(&0));
    assert_eq!(det.compared_values, 450);
    // Table 31: seats 10–20 within ±0.17 mm after the last iteration.
    for (seat, values) in &det.final_errors.rows {
        if (10..=20).contains(seat) {
            for v in values.iter().flatten() {
                assert!(v.abs() < 0.17e-3, "seat {seat}: {v}");
            }
        }
    }
    // The track for the dynamics stage: 50 section + 2 × 10 boundary seats at 0.6 m.
    assert_eq!(out.track.n_seats(), 70);
    assert!((out.track.seat_x[11] - out.track.seat_x[10] - 0.6).abs() < 1e-12);
    // Inputs and settings recorded for the manifest.
    assert_eq!(ctx.inputs.len(), 1);
    assert!(ctx
        .settings
        .iter()
        .any(|(n, _)| n == "stiffness.section4_inside.calibration"));
    // The rounded summary and the Table 30 layout (with the printed right-rail counts).
    insta::assert_snapshot!(
        "section4_inside_dissertation_summary",
        sup::csv(table(&out.sections, "section4_inside_summary"))
    );
    insta::assert_snapshot!(
        "section4_inside_dissertation_table30",
        sup::csv(table(&out.sections, "section4_inside_iterations"))
    );
    // Every report part is there.
    for id in [
        "section4_inside_table17",
        "section4_inside_seats",
        "section4_inside_initial_errors",
        "section4_inside_table27",
        "section4_inside_final_errors",
        "section4_inside_table31",
        "section4_inside_lines",
    ] {
        table(&out.sections, id);
    }
    let figures: Vec<&str> = out
        .sections
        .iter()
        .flat_map(|s| &s.figures)
        .map(|f| f.id.as_str())
        .collect();
    for id in [
        "section4_inside_stiffness",
        "section4_inside_residuals",
        "section4_inside_line_10",
        "section4_inside_line_12",
    ] {
        assert!(figures.contains(&id), "{id} in {figures:?}");
    }
    assert_eq!(out.data[0].0, "section4_inside_calibration");
}

#[test]
fn section4_inside_least_squares_beats_the_procedure() {
    let ls = sup::calibrated("section4_inside.csv", 85e3, sup::least_squares());
    let ds = sup::calibrated("section4_inside.csv", 85e3, sup::dissertation());
    let mut ctx = StageCtx::default();
    let reports = [Report::Calibration];
    let a = run(&ls, None, &reports, &mut ctx).unwrap();
    let b = run(&ds, None, &reports, &mut ctx).unwrap();
    let (a, b) = (a.calibration.unwrap(), b.calibration.unwrap());
    assert!(a.converged, "{}", a.reason);
    assert!(
        a.rms_residual < b.rms_residual,
        "{} vs {}",
        a.rms_residual,
        b.rms_residual
    );
    assert!(a.max_abs_residual < b.max_abs_residual);
    println!(
        "section4 inside: LS rms {:.4} max {:.3} mm; dissertation rms {:.4} max {:.3} mm",
        a.rms_residual * 1e3,
        a.max_abs_residual * 1e3,
        b.rms_residual * 1e3,
        b.max_abs_residual * 1e3
    );
}

/// The section-4 stiffness change is visible in the calibrated seats: the mat seats (2–14)
/// are softer than the seats without mat (22–100) by more than a factor 2.
#[test]
fn calibrated_stiffness_shows_the_mat() {
    let track = sup::calibrated("section4_inside.csv", 85e3, sup::least_squares());
    let (t, c) = calibrated_track(&track, None, &mut StageCtx::default()).unwrap();
    let c = c.unwrap();
    let mean = |lo: i64, hi: i64| {
        let v: Vec<f64> = c
            .seats
            .iter()
            .filter(|s| (lo..=hi).contains(&s.seat))
            .map(|s| s.total_stiffness)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (mat, no_mat) = (mean(2, 14), mean(22, 100));
    assert!(no_mat > 2.0 * mat, "mat {mat} vs no mat {no_mat}");
    // The dynamics track carries the declared masses and pad damping.
    assert_eq!(t.supports[15].sleeper_mass, 150.0);
    assert_eq!(t.supports[15].pad.damping, 50e3);
}

/// Section 4 field side: the dissertation's procedure stalls at the mat transition (the FEM
/// crate's finding); the stage returns the best iterate, labelled as such in the report.
#[test]
fn non_convergence_is_labelled_best_iterate() {
    let track = sup::calibrated("section4_field_side.csv", 100e3, sup::dissertation());
    let out = run(
        &track,
        None,
        &[Report::Calibration],
        &mut StageCtx::default(),
    )
    .unwrap();
    let c = out.calibration.as_ref().unwrap();
    assert!(!c.converged);
    let s = &out.sections[0];
    assert!(
        s.title.contains("BEST ITERATE, NOT CONVERGED"),
        "{}",
        s.title
    );
    assert!(s
        .paragraphs
        .iter()
        .any(|p| p.starts_with("Best iterate, not converged")));
    let summary = sup::csv(table(&out.sections, "section4_field_side_summary"));
    assert!(
        summary.contains("status,\"best iterate, not converged\""),
        "{summary}"
    );
    // The best iterate is the one with the lowest RMS of the history.
    let best = c
        .history
        .iter()
        .map(|h| h.rms)
        .fold(f64::INFINITY, f64::min);
    assert!((c.rms_residual - best).abs() < 1e-12);
}

/// A reading no positive stiffness can explain (10 mm among 1 mm seats) drives its seat to
/// the least-squares bound; the seat is flagged as a likely measurement error.
#[test]
fn a_seat_at_a_bound_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("outlier.csv");
    let mut text = String::from("loaded_seat,measured_seat,offset_m,deflection_mm\n");
    for seat in (2..=30).step_by(2) {
        let d0 = if seat == 16 { 10.0 } else { 1.0 };
        for (k, d) in [(0, d0), (1, 0.7), (2, 0.3), (3, 0.05)] {
            text.push_str(&format!(
                "{seat},{},{:.1},{d}\n",
                seat + 2 * k,
                0.6 * k as f64
            ));
        }
    }
    std::fs::write(&path, text).unwrap();
    let track = dvti::ir::Track {
        name: "outlier".into(),
        stiffness: Some(sup::benkelman(&path.to_string_lossy(), Some(85e3))),
        calibration: Some(sup::least_squares()),
        ..sup::ballasted()
    };
    let out = run(
        &track,
        None,
        &[Report::Calibration],
        &mut StageCtx::default(),
    )
    .unwrap();
    let c = out.calibration.as_ref().unwrap();
    // The outlier's seat and, to carry 10 mm through the rail, its direct neighbours.
    let flagged = c.flagged_seats();
    assert!(flagged.contains(&16), "{flagged:?}");
    assert!(flagged.iter().all(|s| (14..=18).contains(s)), "{flagged:?}");
    let s = &out.sections[0];
    assert!(
        s.paragraphs
            .iter()
            .any(|p| p.contains("likely measurement errors") && p.contains("16")),
        "{:?}",
        s.paragraphs
    );
    let seats = sup::csv(table(&out.sections, "outlier_seats"));
    assert!(seats.contains("bound: likely measurement error"), "{seats}");
}
