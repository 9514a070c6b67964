//! Deterministic number formatting for reports and exported tables.
//!
//! Rust's float formatting is already deterministic (shortest round-trip, correctly rounded
//! fixed decimals); these helpers add what reports need on top: no `-0.00`, explicit text for
//! non-finite values, and trimmed trailing zeros for machine-readable exports.

/// Text written for a NaN (reports show it rather than hide it).
pub const NAN_TEXT: &str = "NaN";

fn non_finite(x: f64) -> Option<&'static str> {
    if x.is_nan() {
        Some(NAN_TEXT)
    } else if x == f64::INFINITY {
        Some("inf")
    } else if x == f64::NEG_INFINITY {
        Some("-inf")
    } else {
        None
    }
}

/// Magnitude from which [`fixed`] writes `e` notation: an f64 holds 15–17 significant
/// digits, so the integer digits of larger values are noise (and 1e300 would be a 301-digit
/// cell).
pub const FIXED_LIMIT: f64 = 1e15;

/// `x` with exactly `decimals` decimals, correctly rounded from its exact binary value (exact
/// ties go to even: `0.125` → `0.12`); a value that rounds to zero is written without a sign
/// (`-0.004` with 2 decimals → `0.00`). A magnitude of [`FIXED_LIMIT`] or more is written in
/// `e` notation with 6 significant digits (`1.23457e20`).
pub fn fixed(x: f64, decimals: usize) -> String {
    if let Some(s) = non_finite(x) {
        return s.to_owned();
    }
    if x.abs() >= FIXED_LIMIT {
        return significant(x, 6);
    }
    let s = format!("{x:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|c| c == b'0' || c == b'.') => rest.to_owned(),
        _ => s,
    }
}

/// `x` rounded to at most `max_decimals` decimals with trailing zeros (and a bare point)
/// removed: `0.01000000` → `0.01`, `2.0` → `2`, `-0.0000001` → `0`.
pub fn trimmed(x: f64, max_decimals: usize) -> String {
    let s = fixed(x, max_decimals);
    if !s.contains('.') {
        return s;
    }
    let t = s.trim_end_matches('0').trim_end_matches('.');
    match t {
        "" | "-" | "-0" => "0".to_owned(),
        _ => t.to_owned(),
    }
}

/// `x` rounded to `significant` significant digits, written in plain decimal notation when
/// that stays short and in `e` notation otherwise (`1.08e-6`). For captions and axis notes.
pub fn significant(x: f64, significant: usize) -> String {
    if let Some(s) = non_finite(x) {
        return s.to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let significant = significant.max(1);
    let exponent = x.abs().log10().floor() as i32;
    if (-4..6).contains(&exponent) {
        let decimals = (significant as i32 - 1 - exponent).max(0) as usize;
        trimmed(x, decimals)
    } else {
        let s = format!("{:.*e}", significant - 1, x);
        // `1.080e-6` → `1.08e-6`
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            _ => s,
        }
    }
}

/// A percentage of a fraction with fixed decimals: `percent(0.5684, 1)` → `56.8`.
pub fn percent(fraction: f64, decimals: usize) -> String {
    fixed(fraction * 100.0, decimals)
}
