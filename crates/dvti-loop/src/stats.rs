//! Distribution functions for the structure tests (no dependency): normal, χ², Student t,
//! gamma, the runs-test moments, Holm's step-down correction and robust location/scale.
//! Incomplete gamma and beta by series and continued fractions (Numerical Recipes §6.2, 6.4).

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; ~1e-15 relative).
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised upper incomplete gamma Q(a, x) = Γ(a, x)/Γ(a).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if a.is_nan() || a <= 0.0 || x.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if x.is_infinite() {
        return 0.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        // Series for P.
        let (mut ap, mut sum, mut del) = (a, 1.0 / a, 1.0 / a);
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - sum * (-x + a * x.ln() - gln).exp()).clamp(0.0, 1.0)
    } else {
        // Continued fraction for Q (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        ((-x + a * x.ln() - gln).exp() * h).clamp(0.0, 1.0)
    }
}

/// P(χ²_k ≥ x).
pub fn chi2_sf(x: f64, k: f64) -> f64 {
    gamma_q(0.5 * k, 0.5 * x)
}

/// P(Z ≥ z) for a standard normal Z.
pub fn normal_sf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    // erfc(t) = Q(½, t²) for t ≥ 0.
    let t = z / std::f64::consts::SQRT_2;
    if t >= 0.0 {
        0.5 * gamma_q(0.5, t * t)
    } else {
        1.0 - 0.5 * gamma_q(0.5, t * t)
    }
}

/// Regularised incomplete beta I_x(a, b).
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if a.is_nan() || b.is_nan() || a <= 0.0 || b <= 0.0 || x.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    let tiny = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = 1.0 + aa / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = 1.0 + aa / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// Two-sided p-value of Student's t with ν degrees of freedom: P(|T| ≥ |t|).
pub fn t_two_sided(t: f64, nu: f64) -> f64 {
    if nu.is_nan() || nu <= 0.0 || t.is_nan() {
        return f64::NAN;
    }
    beta_inc(0.5 * nu, 0.5, nu / (nu + t * t))
}

/// Holm's step-down adjusted p-values (same order as the input).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adj = vec![1.0; m];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        let v = ((m - rank) as f64 * p[i]).min(1.0);
        running = running.max(v);
        adj[i] = running;
    }
    adj
}

/// Median of a slice (NaN for an empty one).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Median absolute deviation scaled to the normal sd (×1.4826).
pub fn mad_sd(v: &[f64]) -> f64 {
    let m = median(v);
    let dev: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
    1.4826 * median(&dev)
}

/// Mean and variance of the number of runs of a sequence with n₊ and n₋ signs
/// (Wald–Wolfowitz): E = 1 + 2n₊n₋/n, Var = 2n₊n₋(2n₊n₋ − n)/(n²(n − 1)).
pub fn runs_moments(n_plus: usize, n_minus: usize) -> (f64, f64) {
    let (a, b) = (n_plus as f64, n_minus as f64);
    let n = a + b;
    if n < 2.0 || a == 0.0 || b == 0.0 {
        return (1.0, 0.0);
    }
    let e = 1.0 + 2.0 * a * b / n;
    let v = 2.0 * a * b * (2.0 * a * b - n) / (n * n * (n - 1.0));
    (e, v)
}

/// χ²₁ 95 % quantile.
pub const CHI2_95_1: f64 = 3.841_458_820_694_124;

/// Profile-likelihood limit of a one-parameter 95 % interval for a least-squares fit of `n`
/// points with minimum sum of squares `sse_min`: SSE ≤ SSE_min·(1 + χ²₁,₉₅/(n − 2)).
pub fn profile_limit(sse_min: f64, n: usize) -> f64 {
    sse_min * (1.0 + CHI2_95_1 / (n as f64 - 2.0).max(1.0))
}

/// One end of a profile-likelihood interval: from the estimate `best` toward the bound
/// `toward`, the last value whose sum of squares `sse(value)` stays within `limit`
/// (`toward` itself if it does; else `steps` bisections).
pub fn profile_bound<E>(
    best: f64,
    toward: f64,
    limit: f64,
    steps: usize,
    mut sse: impl FnMut(f64) -> Result<f64, E>,
) -> Result<f64, E> {
    if sse(toward)? <= limit {
        return Ok(toward);
    }
    let (mut inside, mut outside) = (best, toward);
    for _ in 0..steps {
        let mid = 0.5 * (inside + outside);
        if sse(mid)? <= limit {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    Ok(inside)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values (Abramowitz & Stegun / standard tables) to 1e-9 or better.
    #[test]
    fn distribution_values() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        // χ²: P(χ²_1 ≥ 3.841459) = 0.05; P(χ²_10 ≥ 18.307038) = 0.05.
        assert!((chi2_sf(3.841_458_820_694_124, 1.0) - 0.05).abs() < 1e-9);
        assert!((chi2_sf(18.307_038_053_275_146, 10.0) - 0.05).abs() < 1e-9);
        // χ²_2 is exponential: P = e^(−x/2).
        assert!((chi2_sf(7.0, 2.0) - (-3.5f64).exp()).abs() < 1e-12);
        // Normal: P(Z ≥ 1.959964) = 0.025, P(Z ≥ −1) = 0.841344746.
        assert!((normal_sf(1.959_963_984_540_054) - 0.025).abs() < 1e-10);
        assert!((normal_sf(-1.0) - 0.841_344_746_068_542_9).abs() < 1e-10);
        // t: two-sided 5 % point of t_10 is 2.228139.
        assert!((t_two_sided(2.228_138_851_986_274, 10.0) - 0.05).abs() < 1e-9);
        // t_1 is Cauchy: P(|T| ≥ 1) = 0.5.
        assert!((t_two_sided(1.0, 1.0) - 0.5).abs() < 1e-12);
        let adj = holm(&[0.01, 0.04, 0.03]);
        assert!((adj[0] - 0.03).abs() < 1e-15 && (adj[2] - 0.06).abs() < 1e-15);
        assert!((adj[1] - 0.06).abs() < 1e-15);
        let (e, v) = runs_moments(5, 5);
        assert!((e - 6.0).abs() < 1e-12 && (v - 2.0 * 25.0 * 40.0 / (100.0 * 9.0)).abs() < 1e-12);
    }
}
