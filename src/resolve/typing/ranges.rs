//! Plausibility ranges of the settings of `effect` and `loop` blocks, which
//! `closed_loop.rs` reads by name (every other field's range is in its
//! [`FieldSpec`](crate::ir::schema::FieldSpec)). They move to the effects' own setting tables.
//!
//! A value is looked up by the kind of its block and its field name, then by the field name in
//! any block (`"*"`), then by its dimension alone ([`by_dim`]).

use crate::ir::schema::ranges::{r, DEFLECTION, MM, NONE, WHEEL_DEFECT_DEPTH};
use crate::ir::schema::{by_dim, Range};
use crate::units::Dim;

/// Ranges of quantities by (block kind, field); kind `"*"` matches any block.
const QUANTITIES: &[(&str, &str, Range)] = &[
    // Effects and loops.
    ("*", "max_gap", DEFLECTION),
    ("*", "initial_gap", DEFLECTION),
    ("*", "delta_ref", DEFLECTION),
    ("*", "max_depth", WHEEL_DEFECT_DEPTH),
    (
        "effect",
        "max_distance",
        r(
            NONE,
            100.0,
            "m",
            1.0,
            "a Benkelman beam's reference feet stand a few metres away",
        ),
    ),
    (
        "effect",
        "distance_step",
        r(NONE, 10.0, "m", 1.0, "half the sleeper spacing is 0.3 m"),
    ),
    (
        "*",
        "lengths",
        r(
            NONE,
            100.0,
            "m",
            1.0,
            "dipped joints and local irregularities are 0.3–2 m long",
        ),
    ),
    (
        "effect",
        "cv_block",
        r(
            NONE,
            10.0,
            "s",
            1.0,
            "cross-validation blocks are some ms of a wheel-load series",
        ),
    ),
    (
        "loop",
        "resolution",
        r(
            NONE,
            10.0 * MM,
            "mm",
            MM,
            "Benkelman readings are rounded to 0.01 mm",
        ),
    ),
    (
        "loop",
        "extra_noise",
        r(
            NONE,
            10.0 * MM,
            "mm",
            MM,
            "Benkelman readings are rounded to 0.01 mm",
        ),
    ),
];

/// Ranges of whole numbers by (kind, field).
const COUNTS: &[(&str, &str, (u64, u64), &str)] = &[
    (
        "loop",
        "folds",
        (2, 1000),
        "cross-validation uses 5–10 folds",
    ),
    (
        "loop",
        "max_rounds",
        (1, 1000),
        "the greedy selection stops after a few rounds",
    ),
    (
        "effect",
        "screen_seats",
        (1, 100_000),
        "a section has some tens of seats",
    ),
    (
        "effect",
        "needs_load_levels",
        (1, 100),
        "Benkelman files hold one to a few load levels",
    ),
    (
        "effect",
        "starts",
        (1, 10_000),
        "a few starting points refine the profile minima",
    ),
    (
        "effect",
        "harmonics",
        (1, 10_000),
        "the wheel-flat test uses some tens of harmonics",
    ),
    (
        "effect",
        "depth_steps",
        (1, 10_000),
        "golden-section searches take some tens of steps",
    ),
    (
        "effect",
        "position_grid",
        (1, 1_000_000),
        "the position screens try some hundred positions",
    ),
];

/// The plausible range of quantity `field` of a `kind` block with dimension `dim`.
pub(crate) fn quantity(kind: &str, field: &str, dim: Dim) -> Range {
    let find = |k: &str| {
        QUANTITIES
            .iter()
            .find(|(rk, rf, _)| *rk == k && *rf == field)
            .map(|(_, _, r)| *r)
    };
    find(kind)
        .or_else(|| find("*"))
        .unwrap_or_else(|| by_dim(dim))
}

/// The plausible range of whole number `field` of a `kind` block, if it has one, with its
/// reason.
pub(crate) fn count(kind: &str, field: &str) -> Option<((u64, u64), &'static str)> {
    let find = |k: &str| {
        COUNTS
            .iter()
            .find(|(rk, rf, _, _)| *rk == k && *rf == field)
            .map(|(_, _, r, why)| (*r, *why))
    };
    find(kind).or_else(|| find("*"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_fall_back_to_any_block_then_to_the_dimension() {
        let gap = quantity("effect", "max_gap", Dim::LENGTH);
        assert!(gap.contains(3e-3) && !gap.contains(0.1));
        let other = quantity("whatever", "length", Dim::LENGTH);
        assert!(other.contains(-10.0) && !other.contains(1e7));
        assert_eq!(count("loop", "folds").map(|c| c.0), Some((2, 1000)));
    }
}
