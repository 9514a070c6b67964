//! Pre-processing of strain channels for [`crate::strain`]: dropout bridging, baseline,
//! running median (spike removal), moving average, channel health, peak detection and
//! sub-sample refinement.

use crate::strain::{ChannelStatus, PeakParams, StrainChannel};

pub(crate) struct Prepared {
    /// Baseline-free signal with spike samples replaced by the running median.
    pub(crate) clean: Vec<f64>,
    /// Running median + moving average of `clean`, used to detect and time peaks.
    pub(crate) smooth: Vec<f64>,
    pub(crate) status: ChannelStatus,
    pub(crate) spikes: usize,
    pub(crate) dropouts: usize,
    pub(crate) noise_ratio: f64,
    pub(crate) amplitude: f64,
}

pub(crate) fn median_of(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m
}

fn running_median(x: &[f64], window: usize) -> Vec<f64> {
    let h = window / 2;
    let n = x.len();
    let mut buf = Vec::with_capacity(window);
    (0..n)
        .map(|i| {
            buf.clear();
            buf.extend_from_slice(&x[i.saturating_sub(h)..(i + h + 1).min(n)]);
            median_of(&mut buf)
        })
        .collect()
}

fn moving_average(x: &[f64], window: usize) -> Vec<f64> {
    let n = x.len();
    let h = window / 2;
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + x[i];
    }
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(h), (i + window - h).min(n));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// Bridges non-finite samples by linear interpolation between the neighbouring finite
/// samples (constant beyond the first/last finite one); returns the count bridged.
fn bridge_gaps(x: &mut [f64]) -> usize {
    let good: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
    let bad = x.len() - good.len();
    if bad == 0 || good.is_empty() {
        return bad;
    }
    let mut g = 0usize; // index into `good` of the last finite sample at or before i
    for i in 0..x.len() {
        while g + 1 < good.len() && good[g + 1] <= i {
            g += 1;
        }
        if x[i].is_finite() {
            continue;
        }
        let (a, b) = (good[g], good.get(g + 1).copied());
        x[i] = match b {
            _ if a > i => x[a],
            Some(b) => x[a] + (i - a) as f64 / (b - a) as f64 * (x[b] - x[a]),
            None => x[a],
        };
    }
    bad
}

pub(crate) fn prepare(ch: &StrainChannel, p: &PeakParams) -> Prepared {
    let n = ch.strain.len();
    let mut x = ch.strain.clone();
    let dropouts = bridge_gaps(&mut x);
    if dropouts * 5 > n || n < 3 {
        return Prepared {
            clean: vec![0.0; n],
            smooth: vec![0.0; n],
            status: ChannelStatus::Dead,
            spikes: 0,
            dropouts,
            noise_ratio: f64::INFINITY,
            amplitude: 0.0,
        };
    }
    let nb = ((p.baseline_fraction * n as f64) as usize).max(1);
    let mut ends: Vec<f64> = x[..nb].iter().chain(&x[n - nb..]).copied().collect();
    let baseline = median_of(&mut ends);
    x.iter_mut().for_each(|v| *v -= baseline);
    let med = running_median(&x, p.median_window);
    let resid: Vec<f64> = x.iter().zip(&med).map(|(a, b)| a - b).collect();
    let mut absr: Vec<f64> = resid.iter().map(|r| r.abs()).collect();
    let sigma = 1.4826 * median_of(&mut absr);
    let smooth = moving_average(&med, p.smooth_window);
    let amplitude = smooth.iter().copied().fold(0.0, f64::max);
    // A spike is an isolated excursion far outside the noise and comparable to the signal.
    let spike_level = (8.0 * sigma).max(0.2 * amplitude);
    let spikes = if amplitude > 0.0 {
        resid.iter().filter(|r| r.abs() > spike_level).count()
    } else {
        0
    };
    let noise_ratio = if amplitude > 0.0 {
        sigma / amplitude
    } else {
        f64::INFINITY
    };
    let clean: Vec<f64> = x
        .iter()
        .zip(&med)
        .map(|(v, m)| if (v - m).abs() > spike_level { *m } else { *v })
        .collect();
    let status = if noise_ratio > p.noisy_fraction {
        ChannelStatus::Noisy
    } else if spikes > 0 {
        ChannelStatus::Spiky
    } else {
        ChannelStatus::Good
    };
    Prepared {
        clean,
        smooth,
        status,
        spikes,
        dropouts,
        noise_ratio,
        amplitude,
    }
}

/// Parabolic refinement of a maximum at sample `i`: (offset in samples, peak value).
pub(crate) fn refine(s: &[f64], i: usize) -> (f64, f64) {
    if i == 0 || i + 1 >= s.len() {
        return (0.0, s[i]);
    }
    let (a, b, c) = (s[i - 1], s[i], s[i + 1]);
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return (0.0, b);
    }
    let d = (0.5 * (a - c) / den).clamp(-0.5, 0.5);
    (d, b - 0.25 * (a - c) * d)
}

/// Local maxima above `threshold`, at least `min_sep` samples apart (highest kept), in time
/// order.
pub(crate) fn find_peaks(s: &[f64], threshold: f64, min_sep: usize) -> Vec<usize> {
    let n = s.len();
    let mut cand: Vec<usize> = (1..n.saturating_sub(1))
        .filter(|&i| s[i] > threshold && s[i] >= s[i - 1] && s[i] > s[i + 1])
        .collect();
    cand.sort_by(|&a, &b| s[b].total_cmp(&s[a]).then(a.cmp(&b)));
    let mut kept: Vec<usize> = Vec::new();
    for c in cand {
        if kept.iter().all(|&k| k.abs_diff(c) >= min_sep) {
            kept.push(c);
        }
    }
    kept.sort_unstable();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_bridged_linearly_and_spikes_removed() {
        let mut x = vec![f64::NAN, 1.0, f64::NAN, f64::NAN, 4.0, f64::NAN];
        assert_eq!(bridge_gaps(&mut x), 4);
        assert_eq!(x, vec![1.0, 1.0, 2.0, 3.0, 4.0, 4.0]);
        // A single-sample spike disappears under a 5-point running median; a ramp survives.
        let mut y: Vec<f64> = (0..20).map(|i| i as f64).collect();
        y[10] = 1000.0;
        let m = running_median(&y, 5);
        assert_eq!(m[10], 11.0);
        assert_eq!(m[5], 5.0);
        // Parabolic refinement recovers the vertex of a sampled parabola.
        let p: Vec<f64> = (0..5).map(|i| 1.0 - (i as f64 - 2.3).powi(2)).collect();
        let (d, v) = refine(&p, 2);
        assert!((d - 0.3).abs() < 1e-12 && (v - 1.0).abs() < 1e-12);
    }
}
