//! Thin wrappers over `realfft` for real signals: forward spectrum and normalised inverse.
//!
//! Conventions: `X_k = Σ_n x_n e^{-2πi kn/N}` (no scaling) and the inverse divides by `N`, so
//! `irfft(rfft(x)) == x` up to rounding.

use realfft::RealFftPlanner;
pub use rustfft::num_complex::Complex64;

/// Forward real FFT of `x` (length N ≥ 1): returns the N/2+1 non-negative-frequency bins.
pub fn rfft(x: &[f64]) -> Vec<Complex64> {
    let mut planner = RealFftPlanner::<f64>::new();
    rfft_with(&mut planner, x)
}

/// Forward real FFT with a caller-held planner (reuses twiddles across repeated sizes).
pub fn rfft_with(planner: &mut RealFftPlanner<f64>, x: &[f64]) -> Vec<Complex64> {
    if x.is_empty() {
        return Vec::new();
    }
    let r2c = planner.plan_fft_forward(x.len());
    let mut input = x.to_vec();
    let mut out = r2c.make_output_vec();
    // Buffer sizes come from the plan itself, so this cannot fail.
    if r2c.process(&mut input, &mut out).is_err() {
        out.iter_mut()
            .for_each(|c| *c = Complex64::new(f64::NAN, f64::NAN));
    }
    out
}

/// Inverse real FFT of a half spectrum (`n/2+1` bins) to `n` samples, scaled by `1/n`.
///
/// The imaginary parts of the DC bin (and of the Nyquist bin for even `n`) are ignored, as
/// they must be zero for a real signal.
pub fn irfft(spectrum: &[Complex64], n: usize) -> Vec<f64> {
    let mut planner = RealFftPlanner::<f64>::new();
    irfft_with(&mut planner, spectrum, n)
}

/// Inverse real FFT with a caller-held planner. Missing bins are treated as zero.
pub fn irfft_with(planner: &mut RealFftPlanner<f64>, spectrum: &[Complex64], n: usize) -> Vec<f64> {
    if n == 0 {
        return Vec::new();
    }
    let c2r = planner.plan_fft_inverse(n);
    let mut input = c2r.make_input_vec();
    for (dst, src) in input.iter_mut().zip(spectrum.iter()) {
        *dst = *src;
    }
    input[0].im = 0.0;
    if n.is_multiple_of(2) {
        if let Some(last) = input.last_mut() {
            last.im = 0.0;
        }
    }
    let mut out = c2r.make_output_vec();
    if c2r.process(&mut input, &mut out).is_err() {
        out.iter_mut().for_each(|v| *v = f64::NAN);
    }
    let scale = 1.0 / n as f64;
    out.iter_mut().for_each(|v| *v *= scale);
    out
}

/// Frequencies of the `n/2+1` bins of an `n`-point real FFT at sampling rate `fs`.
pub fn rfft_frequencies(n: usize, fs: f64) -> Vec<f64> {
    (0..n / 2 + 1).map(|k| k as f64 * fs / n as f64).collect()
}

/// Smallest length ≥ `n` whose only prime factors are 2, 3 and 5 (fast FFT sizes).
pub fn next_fast_len(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_even_and_odd_lengths() {
        for n in [1usize, 2, 7, 16, 33] {
            let x: Vec<f64> = (0..n).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
            let y = irfft(&rfft(&x), n);
            for (a, b) in x.iter().zip(&y) {
                assert!((a - b).abs() < 1e-12, "n = {n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn fast_len_has_small_factors() {
        assert_eq!(next_fast_len(15446), 15552); // 2^6·3^5
        assert_eq!(next_fast_len(1024), 1024);
        assert_eq!(next_fast_len(7), 8);
    }
}
