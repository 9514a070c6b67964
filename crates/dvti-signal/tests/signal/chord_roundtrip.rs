//! Chord round trip (issue 4): an ERRI-low realisation → forward chord model → LTI
//! reconstruction with the Tikhonov/Wiener floor, compared with the band-limited truth
//! (0.5–50 m). The numbers are printed (run with `--nocapture`) and bounded here; a report
//! snapshot can hold them through `roundtrip_error`.

use dvti_signal::*;

/// 2000 m of ERRI vertical low at 0.01 m with content from 0.2 to 200 m, so that the band
/// limit (0.5–50 m) actually removes something.
fn truth() -> Profile {
    let psd = ErriPsd::new(Direction::Vertical, Level::Low);
    let mut req = SynthesisRequest::new(2000.0, 0.01, 2024);
    req.options.band = WavelengthBand {
        shortest_m: 0.2,
        longest_m: 200.0,
    };
    synthesize(&psd, &req).unwrap().0
}

fn psd() -> ErriPsd {
    ErriPsd::new(Direction::Vertical, Level::Low)
}

#[test]
fn asymmetric_chord_round_trip() {
    let z = truth();
    let chord = Chord {
        rear_m: 1.0,
        front_m: 2.0,
    };
    let p = ReconstructParams::default();
    let near = roundtrip_error(&z, &chord, &p, 100.0).unwrap();
    let deep = roundtrip_error(&z, &chord, &p, 500.0).unwrap();
    let (pred, pred_rel) = predicted_floor_error(&psd(), &chord, &p).unwrap();
    println!(
        "chord 1+2 m, eps {}: interior (>100 m from ends) rms {:.3e} m, relative {:.4}; \
         deep (>500 m) relative {:.4}; floor prediction {:.3e} m, relative {:.4}",
        p.floor, near.rms_error_m, near.relative_error, deep.relative_error, pred, pred_rel
    );
    // Bound: 2 % band-limited relative error more than 100 m from the ends (measured 1.25 %).
    assert!(near.relative_error < 0.02, "{near:?}");
    // Deep inside, the error is the floor's residual: within 25 % of the prediction.
    assert!(
        (deep.relative_error / pred_rel - 1.0).abs() < 0.25,
        "{} vs {pred_rel}",
        deep.relative_error
    );
    // This chord has zeros at λ = 1 m and 0.5 m (both arms are whole multiples).
    let blind = &near.stats.blind_wavelengths_m;
    assert!(blind.iter().any(|l| (l - 1.0).abs() < 0.01), "{blind:?}");
    assert!((near.stats.max_inverse_gain - 1.0 / (2.0 * p.floor)).abs() < 1.0);
}

#[test]
fn symmetric_chord_blind_wavelengths_and_floor_tradeoff() {
    let z = truth();
    let chord = Chord::symmetric(1.25);
    // Symmetric chord: H = 1 − cos(Ωa) vanishes at λ = a/k: 1.25 m and 0.625 m in the band.
    let r = roundtrip_error(&z, &chord, &ReconstructParams::default(), 100.0).unwrap();
    let blind = &r.stats.blind_wavelengths_m;
    assert!(blind.iter().any(|l| (l - 1.25).abs() < 0.01), "{blind:?}");
    assert!(blind.iter().any(|l| (l - 0.625).abs() < 0.01), "{blind:?}");
    assert!(r.relative_error < 0.025, "{r:?}");
    // A large floor (ε = 0.01) biases long waves; measured error equals the prediction
    // within 10 % deep inside the record.
    let p = ReconstructParams {
        floor: 1e-2,
        ..Default::default()
    };
    let deep = roundtrip_error(&z, &chord, &p, 500.0).unwrap();
    let (_, pred_rel) = predicted_floor_error(&psd(), &chord, &p).unwrap();
    println!(
        "chord 1.25+1.25 m: eps 2e-3 relative {:.4} (>100 m); eps 1e-2 deep {:.4} vs predicted {:.4}",
        r.relative_error, deep.relative_error, pred_rel
    );
    assert!((deep.relative_error / pred_rel - 1.0).abs() < 0.10);
    assert!(pred_rel > 0.1, "a 1e-2 floor costs > 10 % here");
}

#[test]
fn white_noise_gain_matches_measured_noise() {
    // White versine noise of sd 5 µm (Table 7's 0.005 mm accuracy): the reconstruction's
    // noise sd must equal white_noise_gain × 5 µm within 15 % (the output noise sits at long
    // wavelengths, so 1800 m hold only a few hundred independent values: ±5 % spread).
    let z = truth();
    let chord = Chord {
        rear_m: 1.0,
        front_m: 2.0,
    };
    let v = versine(&z, &chord).unwrap();
    let sigma = 5e-6;
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let noisy: Vec<f64> = v
        .values
        .iter()
        .map(|x| x + sigma * 3f64.sqrt() * (2.0 * rng.random::<f64>() - 1.0))
        .collect();
    let vn = Profile::new(v.start_m, v.step_m, noisy).unwrap();
    let p = ReconstructParams::default();
    let (clean, stats) = reconstruct(&v, &chord, &p).unwrap();
    let (dirty, _) = reconstruct(&vn, &chord, &p).unwrap();
    let skip = 10_000;
    let m = clean.len() - 2 * skip;
    let d2: f64 = (skip..clean.len() - skip)
        .map(|i| (dirty.values[i] - clean.values[i]).powi(2))
        .sum::<f64>()
        / m as f64;
    let expected = stats.white_noise_gain * sigma;
    println!(
        "noise gain {:.3}: measured {:.3e} m, expected {:.3e} m",
        stats.white_noise_gain,
        d2.sqrt(),
        expected
    );
    assert!((d2.sqrt() / expected - 1.0).abs() < 0.15);
}

#[test]
fn unsupported_band_is_an_error() {
    let v = Profile::new(0.0, 0.3, vec![0.0; 1000]).unwrap();
    let e = reconstruct(&v, &Chord::symmetric(1.2), &ReconstructParams::default()).unwrap_err();
    assert!(e.to_string().contains("step ≤ 0.25 m"), "{e}");
    let short = Profile::new(0.0, 0.01, vec![0.0; 3000]).unwrap();
    let e = reconstruct(
        &short,
        &Chord::symmetric(1.0),
        &ReconstructParams::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("length ≥ 50 m"), "{e}");
}
