//! Geometry stage on synthetic sources: ERRI realisations through the exec path, their
//! statistics against the spectrum's closed-form band integral, determinism, scaling, the
//! combinators (sum on different grids, cut, ramp) and the report's statistics table.

use dvti::exec::geometry::analysis::analyse;
use dvti::exec::geometry::{evaluate, evaluate_traced, spectrum, statistics, SourceStep};
use dvti::exec::{ExecError, StageCtx};
use dvti::ir::{Band, Geometry, GeometryKind, Spectrum};
use dvti::report::sections::geometry::{report, ReportOptions};
use dvti::solve::signal::{ErriPsd, SpectralDensity, WavelengthBand};
use dvti::syntax::Span;

/// ORE B176 / ERRI low vertical (THESIS.md).
fn erri_low() -> Spectrum {
    Spectrum {
        name: "erri_low_vertical".into(),
        a: 4.032e-7,
        omega_c: 0.8246,
        omega_r: 0.0206,
        target_sd: None,
        span: Span::default(),
        field_spans: Default::default(),
    }
}

fn g(kind: GeometryKind) -> Geometry {
    Geometry {
        kind,
        span: Span::default(),
        field_spans: Default::default(),
    }
}

fn psd(spectrum: Spectrum, length: f64, step: f64, seed: u64) -> Geometry {
    g(GeometryKind::Psd {
        spectrum,
        length,
        band: Band::default(),
        step,
        seed,
    })
}

fn message(e: &ExecError) -> String {
    match e {
        ExecError::Scenario(d) => format!("{}: {}", d.code, d.message),
        other => other.to_string(),
    }
}

/// √∫S dΩ over 0.5–50 m for ERRI low vertical from the closed form: 1.577 mm.
fn erri_low_band_sd() -> f64 {
    ErriPsd::new(
        dvti::solve::signal::Direction::Vertical,
        dvti::solve::signal::Level::Low,
    )
    .band_variance(&WavelengthBand::default())
    .sqrt()
}

/// A long ERRI-low realisation has the sd of the spectrum's band integral, and its Welch PSD
/// matches the spectrum (see `welch_matches_erri_low`). Reference:
/// √∫S dΩ over 0.5–50 m = 1.577 mm (closed form). Tolerance 1 %: the inverse-FFT synthesis
/// has deterministic amplitudes (only phases are random) and the FFT period exceeds the
/// record by a few samples at most, so the realised variance equals Σ S·ΔΩ up to that
/// truncation and the bin quadrature (observed: +0.08 % to +0.33 % for the three seeds).
#[test]
fn erri_low_realisation_has_band_sd() {
    let reference = erri_low_band_sd();
    assert!((reference - 1.577e-3).abs() < 0.001e-3, "{reference}");
    for seed in [1u64, 2012, 2014] {
        let mut ctx = StageCtx::default();
        let p = evaluate(&psd(erri_low(), 3000.0, 0.01, seed), &mut ctx).unwrap();
        assert_eq!(p.len(), 300_001);
        let sd = p.sd().unwrap();
        let rel = sd / reference - 1.0;
        eprintln!(
            "seed {seed}: sd {sd:.6e} vs {reference:.6e} ({:+.4} %)",
            rel * 100.0
        );
        assert!(rel.abs() < 0.01, "seed {seed}: sd {sd} vs {reference}");
        // The seed is recorded for the manifest, under a name that tells realisations apart.
        let key = format!(
            "geometry psd `erri_low_vertical` seed {seed}, 3000 m every 0.01 m, band 0.5–50 m"
        );
        assert_eq!(ctx.seeds, vec![(key, seed)]);
        assert_eq!(ctx.settings.len(), 1);
        welch_matches_erri_low(&p, seed);
    }
}

/// The report's Welch estimate of a 3000 m ERRI-low realisation matches the target spectrum
/// within 10 % in every octave of the band 0.02–2 1/m (mean of estimate / S_f over the
/// octave's bins; observed within 5 % on seven seeds), and integrates (Parseval) to the
/// profile's sd within 5 % (observed within 2 %).
fn welch_matches_erri_low(p: &dvti::solve::signal::Profile, seed: u64) {
    let erri = ErriPsd::new(
        dvti::solve::signal::Direction::Vertical,
        dvti::solve::signal::Level::Low,
    );
    let s = spectrum(
        p,
        &Band::default(),
        dvti::solve::signal::Direction::Vertical,
    )
    .unwrap();
    let mut f0: f64 = 0.02;
    while f0 < 2.0 {
        let f1 = (2.0 * f0).min(2.0);
        let ratios: Vec<f64> = s
            .wavenumber_per_m
            .iter()
            .zip(&s.density_mm2_m)
            .filter(|(f, _)| **f >= f0 && **f < f1)
            .map(|(f, d)| d * 1e-6 / erri.density_cyclic(*f))
            .collect();
        assert!(!ratios.is_empty());
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        eprintln!("seed {seed}, octave {f0:.2}–{f1:.2} 1/m: estimate / ERRI low = {mean:.3}");
        assert!(
            (mean - 1.0).abs() < 0.10,
            "seed {seed}, octave {f0}–{f1} 1/m: {mean}"
        );
        f0 = f1;
    }
    assert!(
        (s.ratio_to_erri_low - 1.0).abs() < 0.10,
        "{}",
        s.ratio_to_erri_low
    );
    let sd = p.sd().unwrap();
    assert!(
        (s.sd_from_psd_m / sd - 1.0).abs() < 0.05,
        "{} vs {sd}",
        s.sd_from_psd_m
    );
}

/// Same seed → bit-identical profile; a different seed → a different profile of the same sd
/// level (both within 1 % of √∫S, see above).
#[test]
fn realisations_are_deterministic_per_seed() {
    let run = |seed| {
        evaluate(
            &psd(erri_low(), 600.0, 0.01, seed),
            &mut StageCtx::default(),
        )
    };
    let a = run(101).unwrap();
    let b = run(101).unwrap();
    assert_eq!(a.values, b.values, "same seed must be bit-identical");
    assert_eq!(a.start_m, 0.0);
    let c = run(102).unwrap();
    assert_ne!(a.values, c.values);
    let differing = a
        .values
        .iter()
        .zip(&c.values)
        .filter(|(x, y)| x != y)
        .count();
    assert!(differing > a.len() * 99 / 100, "{differing} of {}", a.len());
}

/// `scale_sd` hits the target to rounding (reference: the target itself, 1e-12 relative), and
/// a stand-in spectrum with `sd = 0.91 mm` (the AKFF stand-in, Table 37 Y = 6) gives exactly
/// that sd.
#[test]
fn scale_sd_and_stand_in_hit_the_target() {
    for target in [0.20e-3, 0.82e-3, 1.77e-3] {
        let src = g(GeometryKind::ScaleSd {
            source: Box::new(psd(erri_low(), 600.0, 0.01, 7)),
            sd: target,
        });
        let (p, steps) = evaluate_traced(&src, &mut StageCtx::default()).unwrap();
        let sd = p.sd().unwrap();
        assert!((sd / target - 1.0).abs() < 1e-12, "{sd} vs {target}");
        assert!(matches!(steps.last(), Some(SourceStep::ScaleSd { .. })));
    }
    let mut akff = erri_low();
    akff.name = "akff_standin".into();
    akff.target_sd = Some(0.91e-3);
    let (p, steps) =
        evaluate_traced(&psd(akff, 600.0, 0.01, 106), &mut StageCtx::default()).unwrap();
    assert!((p.sd().unwrap() / 0.91e-3 - 1.0).abs() < 1e-12);
    match &steps[0] {
        SourceStep::Psd {
            scaled_to: Some((f, sd)),
            ..
        } => {
            assert_eq!(*sd, 0.91e-3);
            // The unscaled realisation has about the ERRI-low band sd, so f ≈ 0.91/1.58.
            assert!((f - 0.91 / 1.577).abs() < 0.1, "{f}");
        }
        other => panic!("{other:?}"),
    }
}

/// A band the sampling cannot hold is a scenario error that names the limit: a 0.3 m step
/// cannot represent 0.5 m waves (Nyquist: step ≤ 0.25 m), and a 40 m record cannot hold 50 m.
#[test]
fn unsupported_band_is_a_clear_error() {
    let e = evaluate(&psd(erri_low(), 500.0, 0.3, 1), &mut StageCtx::default()).unwrap_err();
    let m = message(&e);
    assert!(m.starts_with("dvti::band_not_supported"), "{m}");
    assert!(
        m.contains("shortest wavelength 0.5 m") && m.contains("step ≤ 0.25 m"),
        "{m}"
    );
    let e = evaluate(&psd(erri_low(), 40.0, 0.01, 1), &mut StageCtx::default()).unwrap_err();
    let m = message(&e);
    assert!(
        m.contains("longest wavelength 50 m") && m.contains("length ≥ 50 m"),
        "{m}"
    );
}

/// Sum on different grids is resampled onto the finest step over the overlap and equals
/// a(x) + b(x) at the samples both grids share (1e-15 m); cut keeps positions; ramp starts at
/// 0, is ½ half way and leaves the rest unchanged; a ramp longer than its source is an error.
#[test]
fn sum_cut_and_ramp() {
    let a = psd(erri_low(), 600.0, 0.01, 1);
    let b = psd(erri_low(), 500.0, 0.02, 2);
    let s = g(GeometryKind::Sum(vec![a.clone(), b.clone()]));
    let (p, steps) = evaluate_traced(&s, &mut StageCtx::default()).unwrap();
    assert_eq!(p.step_m, 0.01);
    assert_eq!(p.len(), 50_001);
    assert!(matches!(
        steps.last(),
        Some(SourceStep::Sum {
            resampled: true,
            parts: 2,
            ..
        })
    ));
    let pa = evaluate(&a, &mut StageCtx::default()).unwrap();
    let pb = evaluate(&b, &mut StageCtx::default()).unwrap();
    // On the coarse grid's samples the sum is exact: a(x) + b(x).
    for i in [0usize, 1234, 25_000] {
        let x = 2 * i; // index on the 0.01 m grid of a sample of b
        assert!((p.values[x] - (pa.values[x] + pb.values[i])).abs() < 1e-15);
    }
    // Same grid: no resampling, overlap only.
    let s2 = g(GeometryKind::Sum(vec![
        a.clone(),
        psd(erri_low(), 300.0, 0.01, 3),
    ]));
    let (p2, steps2) = evaluate_traced(&s2, &mut StageCtx::default()).unwrap();
    assert_eq!(p2.len(), 30_001);
    assert!(matches!(
        steps2.last(),
        Some(SourceStep::Sum {
            resampled: false,
            ..
        })
    ));

    let c = g(GeometryKind::Cut {
        source: Box::new(a.clone()),
        from: 100.0,
        to: 250.0,
    });
    let pc = evaluate(&c, &mut StageCtx::default()).unwrap();
    assert_eq!(pc.len(), 15_001);
    assert!((pc.start_m - 100.0).abs() < 1e-9);
    assert_eq!(pc.values[0], pa.values[10_000]);
    let out = g(GeometryKind::Cut {
        source: Box::new(a.clone()),
        from: 500.0,
        to: 700.0,
    });
    let m = message(&evaluate(&out, &mut StageCtx::default()).unwrap_err());
    assert!(m.contains("outside the profile"), "{m}");

    let r = g(GeometryKind::Ramp {
        source: Box::new(a.clone()),
        length: 20.0,
    });
    let pr = evaluate(&r, &mut StageCtx::default()).unwrap();
    assert_eq!(pr.values[0], 0.0);
    // Half way up the cosine ramp the weight is ½.
    assert!((pr.values[1000] - 0.5 * pa.values[1000]).abs() < 1e-18);
    assert_eq!(pr.values[2000..], pa.values[2000..]);
    let long = g(GeometryKind::Ramp {
        source: Box::new(a),
        length: 700.0,
    });
    let m = message(&evaluate(&long, &mut StageCtx::default()).unwrap_err());
    assert!(m.contains("ramp_too_long"), "{m}");
}

/// The statistics table of the 600 m section-4 stand-in (`scale_sd(psd(erri_low, seed 2012),
/// 0.74 mm)`, scenarios/sections.dvti), rounded as in the report. The sd column must read the
/// target 0.740 mm (Table 34's geometry sd for 2012); the moving 100 m sd spreads around it.
#[test]
fn statistics_table_snapshot() {
    let src = g(GeometryKind::ScaleSd {
        source: Box::new(psd(erri_low(), 600.0, 0.01, 2012)),
        sd: 0.74e-3,
    });
    let (p, steps) = evaluate_traced(&src, &mut StageCtx::default()).unwrap();
    let st = statistics(&p, 100.0).unwrap();
    assert!((st.sd_m - 0.74e-3).abs() < 1e-15);
    let m = st.moving_sd.as_ref().unwrap();
    assert!(m.min_m < st.sd_m * 1.05 && m.max_m > st.sd_m * 0.6, "{m:?}");
    assert_eq!(m.windows, 60_001 - 10_000);
    let opts = ReportOptions {
        seat_spacing_m: Some(0.6),
        steps,
        ..ReportOptions::default()
    };
    let analysis = analyse(&p, &opts.band, opts.direction, opts.window_m);
    let rep = report("section4_geometry_2012", &p, &analysis, &opts);
    let sec = &rep.sections[0];
    let table = sec
        .tables
        .iter()
        .find(|t| t.id.ends_with("_statistics"))
        .unwrap();
    let csv = dvti::report::render::table_csv(table).unwrap();
    insta::assert_snapshot!("statistics_table", csv);
    assert_eq!(sec.figures.len(), 2);
    for f in &sec.figures {
        f.validate_svg().unwrap();
    }
    // The PSD figure marks 1/a and 2/a for a = 0.6 m.
    let psd_svg = &sec.figures[0].svg;
    assert!(psd_svg.contains("1/a = 1.67 1/m") && psd_svg.contains("2/a = 3.33 1/m"));
    let spec = rep.data.spectrum.as_ref().unwrap();
    // Parseval: the estimate integrates to the Hann-weighted sd of its six 164 m segments,
    // which over 600 m differs from the whole record's sd by up to 7 % (observed on seven
    // seeds); tolerance 10 %.
    assert!(
        (spec.sd_from_psd_m / st.sd_m - 1.0).abs() < 0.10,
        "{} vs {}",
        spec.sd_from_psd_m,
        st.sd_m
    );
    let (name, text) = rep.excitation.as_ref().unwrap();
    assert_eq!(name, "geometry_section4_geometry_2012_excitation.txt");
    assert!(text.starts_with("header.begin\ndata.type=1\n"));
    assert_eq!(text.lines().count(), 6 + 60_001);
}
