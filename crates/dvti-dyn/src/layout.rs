//! A track stiffness region (a calibrated section with per-seat supports, in its own
//! coordinates) embedded in a longer uniform track, so that a long geometry run uses the
//! calibrated seats exactly where they were measured.

use crate::error::{param, positive, DynError, DynResult};
use dvti_fem::{Rail, SeatSupport, Track};
use serde::Serialize;

/// Description of a long track built around an optional region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackLayout {
    /// The calibrated (or otherwise special) region, seat positions in its own coordinates.
    pub region: Option<Track>,
    /// Run coordinate of the region's x = 0 (m).
    pub region_offset: f64,
    /// Rail of the whole track (must equal the region's rail).
    pub rail: Rail,
    /// Support of every seat outside the region.
    pub uniform_support: SeatSupport,
    /// Seat spacing outside the region (m).
    pub spacing: f64,
    /// Free rail beyond the end seats (m).
    pub overhang: f64,
}

/// Builds the fem [`Track`] covering at least [from, to] (run coordinates): uniform seats at
/// `spacing`, continued from the region's first and last seat so the spacing runs on without
/// a jump. The returned track's seat positions are run coordinates (use offset 0).
pub fn embed_region(layout: &TrackLayout, from: f64, to: f64) -> DynResult<Track> {
    if !(from.is_finite() && to.is_finite() && to > from) {
        return Err(param(
            "track range",
            format!("[{from}, {to}] m is empty or not finite"),
        ));
    }
    if !positive(layout.spacing) {
        return Err(param(
            "spacing",
            format!("{} m must be > 0", layout.spacing),
        ));
    }
    if !layout.region_offset.is_finite() {
        return Err(param("region_offset", "must be finite"));
    }
    let n_max = ((to - from) / layout.spacing).ceil() as usize + 2;
    if n_max > 2_000_000 {
        return Err(param("spacing", format!("{n_max} seats requested")));
    }
    let mut seat_x = Vec::new();
    let mut supports = Vec::new();
    match &layout.region {
        None => {
            let n = ((to - from) / layout.spacing).ceil() as usize + 1;
            for i in 0..n {
                seat_x.push(from + i as f64 * layout.spacing);
                supports.push(layout.uniform_support);
            }
        }
        Some(region) => {
            region.validate()?;
            if region.rail != layout.rail {
                return Err(DynError::Track(
                    "the region's rail differs from the layout's rail".into(),
                ));
            }
            let first = layout.region_offset + region.seat_x[0];
            let last = layout.region_offset + region.seat_x[region.seat_x.len() - 1];
            let mut before = Vec::new();
            let mut x = first - layout.spacing;
            while x >= from - layout.spacing + 1e-9 {
                before.push(x);
                x -= layout.spacing;
            }
            before.reverse();
            for x in before {
                seat_x.push(x);
                supports.push(layout.uniform_support);
            }
            for (x, s) in region.seat_x.iter().zip(&region.supports) {
                seat_x.push(layout.region_offset + x);
                supports.push(*s);
            }
            let mut x = last + layout.spacing;
            while x <= to + layout.spacing - 1e-9 {
                seat_x.push(x);
                supports.push(layout.uniform_support);
                x += layout.spacing;
            }
        }
    }
    let track = Track {
        rail: layout.rail,
        seat_x,
        supports,
        overhang: layout.overhang,
    };
    track.validate()?;
    Ok(track)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 5-seat region at offset 100 m inside [0, 200] m: the region's seats keep their
    /// supports and positions, the spacing continues across both joins, and the track covers
    /// the range.
    #[test]
    fn region_is_embedded_in_place() {
        let soft = SeatSupport::two_springs(100e6, 50e6);
        let stiff = SeatSupport::two_springs(500e6, 125e6);
        let region = Track::uniform(Rail::r60e2(), soft, 0.6, 5, 0.0).unwrap();
        let layout = TrackLayout {
            region: Some(region),
            region_offset: 100.0,
            rail: Rail::r60e2(),
            uniform_support: stiff,
            spacing: 0.6,
            overhang: 0.0,
        };
        let t = embed_region(&layout, 0.0, 200.0).unwrap();
        assert!(t.seat_x[0] <= 0.0 && *t.seat_x.last().unwrap() >= 200.0);
        let i = t
            .seat_x
            .iter()
            .position(|&x| (x - 100.0).abs() < 1e-9)
            .unwrap();
        for k in 0..5 {
            assert_eq!(t.supports[i + k], soft);
            assert!((t.seat_x[i + k] - (100.0 + 0.6 * k as f64)).abs() < 1e-9);
        }
        assert_eq!(t.supports[i - 1], stiff);
        assert_eq!(t.supports[i + 5], stiff);
        for w in t.seat_x.windows(2) {
            assert!((w[1] - w[0] - 0.6).abs() < 1e-9);
        }
        assert!(embed_region(&layout, 10.0, 5.0).is_err());
    }
}
