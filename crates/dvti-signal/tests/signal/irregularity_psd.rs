//! A long ERRI-low realisation checked against its target spectrum and band sd (issue 4).

use dvti_signal::*;

#[test]
fn erri_low_realisation_matches_target_psd_and_sd() {
    let psd = ErriPsd::new(Direction::Vertical, Level::Low);
    let band = WavelengthBand::default();
    // 2^21 samples at 0.1 m = 209.7 km (a 2·3·5-smooth length, so the FFT grid is exact).
    let n: usize = 1 << 21;
    let step = 0.1;
    let req = SynthesisRequest::new((n - 1) as f64 * step, step, 17);
    let (z, st) = synthesize(&psd, &req).unwrap();
    assert_eq!(z.len(), n);

    // sd vs √∫S dΩ over 0.5–50 m (closed form): the realisation's variance equals the
    // discrete sum Σ S·w by construction; both within 0.5 % of the integral.
    let target_sd = psd.band_variance(&band).sqrt();
    let pop_sd = (z.values.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    println!(
        "sd: realised {:.5e} m (sample), {:.5e} m (population), target {:.5e} m",
        st.realised_sd, pop_sd, target_sd
    );
    assert!((pop_sd / target_sd - 1.0).abs() < 0.005);
    assert!((st.realised_sd / target_sd - 1.0).abs() < 0.005);

    // Welch: Hann, 4096-sample (409.6 m) segments, 50 % overlap → 1023 averaged segments,
    // resolution ΔΩ = 0.01534 rad/m; every bin compared on its own (relative sd of each
    // estimate ≈ 1/√(1023·0.95) ≈ 3 %, but the random-phase/deterministic-amplitude synthesis
    // fluctuates less), over the band minus 3 bins at each edge, where the window's main lobe
    // straddles the edges of a band-limited signal.
    let wp = WelchParams {
        segment_len: 4096,
        overlap: 0.5,
        window: Window::Hann,
        detrend: Detrend::Mean,
    };
    let (s, ws) = welch(&z.values, 1.0 / step, &wp).unwrap();
    assert_eq!(ws.segments, 1023);
    let s = s.to_angular();
    let (lo, hi) = band.omega_range();
    let mut worst: f64 = 0.0;
    let mut bins = 0;
    for (w, d) in s.frequency.iter().zip(&s.density) {
        if *w >= lo + 3.0 * s.resolution && *w <= hi - 3.0 * s.resolution {
            worst = worst.max((d / psd.density(*w) - 1.0).abs());
            bins += 1;
        }
    }
    println!(
        "Welch vs ERRI low: worst deviation {:.2} % over {bins} bins",
        100.0 * worst
    );
    // Reference: the target S(Ω); tolerance 10 % per bin (issue 4). Measured: 3.25 %.
    assert!(bins > 800);
    assert!(worst < 0.10, "worst deviation {worst}");
}

#[test]
fn sum_of_cosines_realisation_matches_target_psd() {
    // 40 km at 0.1 m, 4000 cosines. Welch as above (Hann, 4096, 50 %: 194 segments); the
    // estimate is averaged over groups of 16 neighbouring bins (relative sd ≈ 2 %) and each
    // group must lie within 10 % of the target averaged the same way.
    let psd = ErriPsd::new(Direction::Vertical, Level::Low);
    let band = WavelengthBand::default();
    let mut req = SynthesisRequest::new(40_000.0, 0.1, 5);
    req.options.method = SynthesisMethod::SumOfCosines { components: 4000 };
    let (z, st) = synthesize(&psd, &req).unwrap();
    assert!(
        (st.realised_sd / psd.band_variance(&band).sqrt() - 1.0).abs() < 0.02,
        "{st:?}"
    );
    let wp = WelchParams {
        segment_len: 4096,
        ..Default::default()
    };
    let (s, _) = welch(&z.values, 10.0, &wp).unwrap();
    let s = s.to_angular();
    let (lo, hi) = band.omega_range();
    let idx: Vec<usize> = (0..s.frequency.len())
        .filter(|&k| {
            s.frequency[k] >= lo + 3.0 * s.resolution && s.frequency[k] <= hi - 3.0 * s.resolution
        })
        .collect();
    let mut worst: f64 = 0.0;
    for chunk in idx.chunks_exact(16) {
        let est: f64 = chunk.iter().map(|&k| s.density[k]).sum();
        let tgt: f64 = chunk.iter().map(|&k| psd.density(s.frequency[k])).sum();
        worst = worst.max((est / tgt - 1.0).abs());
    }
    println!(
        "sum of cosines: worst 16-bin deviation {:.2} %",
        100.0 * worst
    );
    assert!(worst < 0.10, "worst deviation {worst}");
}
