//! Deterministic number formatting: fixed decimals, no `-0.00`, explicit non-finite text.

use dvti::report::format::{fixed, percent, significant, trimmed};

#[test]
fn fixed_decimals_without_negative_zero() {
    assert_eq!(fixed(1.2345, 2), "1.23");
    assert_eq!(fixed(-1.2355, 3), "-1.236"); // -1.2355 is stored as -1.23550000000000004
    assert_eq!(fixed(-0.004, 2), "0.00");
    assert_eq!(fixed(-0.0, 1), "0.0");
    assert_eq!(fixed(-0.0, 0), "0");
    // Exact ties round half to even (−0.5 → −0, written 0; 2.5 → 2), like Rust's `{:.0}`.
    assert_eq!(fixed(-0.5, 0), "0");
    assert_eq!(fixed(2.5, 0), "2");
    assert_eq!(fixed(0.125, 2), "0.12");
    assert_eq!(fixed(144.7947, 1), "144.8");
    assert_eq!(fixed(f64::NAN, 2), "NaN");
    assert_eq!(fixed(f64::NEG_INFINITY, 2), "-inf");
}

#[test]
fn trimmed_and_significant() {
    assert_eq!(trimmed(0.01, 8), "0.01");
    assert_eq!(trimmed(0.1 + 0.2, 9), "0.3");
    assert_eq!(trimmed(2.0, 4), "2");
    assert_eq!(trimmed(-0.000_000_1, 4), "0");
    assert_eq!(trimmed(-0.000_258_89, 8), "-0.00025889");
    assert_eq!(significant(4.032e-7, 4), "4.032e-7");
    assert_eq!(significant(1.080e-6, 4), "1.08e-6");
    assert_eq!(significant(1298.0, 3), "1298");
    assert_eq!(significant(0.8246, 3), "0.825");
    assert_eq!(significant(0.0, 3), "0");
    assert_eq!(significant(123_456_789.0, 3), "1.23e8");
    assert_eq!(percent(0.5684, 1), "56.8");
}
