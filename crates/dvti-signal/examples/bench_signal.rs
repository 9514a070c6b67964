//! Benchmark: `cargo run --release -p dvti-signal --example bench_signal`.
//!
//! - chord reconstruction of 15 446 samples (the size of a real wagon file, 0.01 m step);
//! - Welch PSD of 2^20 samples (Hann, 4096-point segments, 50 % overlap);
//! - for scale: ESD and EN 14363 filtfilt of 2^20 samples, an ERRI synthesis of 2^20 samples.
//!
//! Times are the median of repeated runs (wall clock); the lead records them in the report.

use dvti_signal::*;
use std::time::Instant;

fn median_time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let t = Instant::now();
        let out = f();
        times.push(t.elapsed().as_secs_f64());
        last = Some(out);
    }
    times.sort_by(f64::total_cmp);
    let out = match last {
        Some(o) => o,
        None => f(),
    };
    (times[times.len() / 2], out)
}

fn main() -> Result<()> {
    let psd = ErriPsd::new(Direction::Vertical, Level::Low);
    // A versine record of 15 446 samples at 0.01 m (154.45 m); the chord's arms (1 m + 2 m)
    // need 300 more profile samples.
    let chord = Chord {
        rear_m: 1.0,
        front_m: 2.0,
    };
    let (z, _) = synthesize(
        &psd,
        &SynthesisRequest::new((15_446 + 300 - 1) as f64 * 0.01, 0.01, 1),
    )?;
    let v = versine(&z, &chord)?;
    assert_eq!(v.len(), 15_446);
    let params = ReconstructParams::default();
    let (t_rec, out) = median_time(21, || reconstruct(&v, &chord, &params));
    let (rec, stats) = out?;
    println!(
        "reconstruct {} samples: {:.3} ms (FFT length {}, pad {} each side), output sd {:.3} mm",
        v.len(),
        1e3 * t_rec,
        stats.fft_len,
        stats.pad_samples,
        1e3 * rec.sd()?
    );

    let n = 1usize << 20;
    let (big, _) = synthesize(&psd, &SynthesisRequest::new((n - 1) as f64 * 0.01, 0.01, 2))?;
    let wp = WelchParams {
        segment_len: 4096,
        ..Default::default()
    };
    let (t_welch, out) = median_time(11, || welch(&big.values, 100.0, &wp));
    let (_, ws) = out?;
    println!(
        "Welch PSD of 2^20 samples ({} segments of 4096): {:.2} ms",
        ws.segments,
        1e3 * t_welch
    );

    let (t_esd, out) = median_time(11, || {
        energy_spectral_density(&big.values, 100.0, Detrend::Mean)
    });
    out?;
    println!("ESD of 2^20 samples: {:.2} ms", 1e3 * t_esd);

    let force: Vec<f64> = big.values.iter().map(|x| 105e3 + 1e7 * x).collect();
    let (t_filt, out) = median_time(11, || en14363_wheel_force(&force, 2000.0));
    out?;
    println!(
        "EN 14363 filtfilt (4th order, 20 Hz) of 2^20 samples: {:.2} ms",
        1e3 * t_filt
    );

    let (t_syn, out) = median_time(5, || {
        synthesize(&psd, &SynthesisRequest::new((n - 1) as f64 * 0.01, 0.01, 3))
    });
    out?;
    println!(
        "ERRI synthesis (inverse FFT) of 2^20 samples: {:.2} ms",
        1e3 * t_syn
    );
    Ok(())
}
