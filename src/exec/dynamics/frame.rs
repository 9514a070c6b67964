//! Where a run lies in run coordinates (the geometry's coordinates; without geometry the rear
//! wheel starts at x = 0): the vehicle reference's start and distance, the evaluation window
//! of the statistics, and the rail a track must cover.
//!
//! - With a geometry profile the run starts with the rear wheel [`LEAD`] inside the profile;
//!   `run_length` (default: as far as the profile reaches) must keep the front wheel
//!   [`LEAD`] inside its end.
//! - Without geometry: `run_length` from the rear wheel at x = 0, or, with no `run_length`,
//!   the vehicle crosses the whole track region with the skipped stretches before and after.
//! - Statistics skip the start transient (the run starts from static equilibrium at rest,
//!   on an irregular rail) and the filter's edge: the first max([`SKIP_START_M`],
//!   [`SKIP_START_S`]·V) and the last max([`SKIP_END_M`], [`SKIP_END_S`]·V) of the reference's
//!   path. Quasi-static runs have no transient and skip nothing.
//! - The track covers every wheel plus [`TRACK_MARGIN`] at both ends (free rail ends stay
//!   away from the wheels).

use crate::exec::ExecError;
use crate::ir;
use serde::Serialize;

/// Distance the end wheels keep from the ends of the geometry profile, m.
pub const LEAD: f64 = 1.0;
/// Track beyond the outermost wheels at both ends of the run, m.
pub const TRACK_MARGIN: f64 = 15.0;
/// Minimum start skip, m.
pub const SKIP_START_M: f64 = 20.0;
/// Start skip in time (the car body's transient), s.
pub const SKIP_START_S: f64 = 0.5;
/// Minimum end skip, m.
pub const SKIP_END_M: f64 = 5.0;
/// End skip in time (zero-phase filter edge), s.
pub const SKIP_END_S: f64 = 0.2;

/// The frame of one run (m, run coordinates of the vehicle reference unless stated).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunFrame {
    /// Speed, m/s.
    pub speed: f64,
    /// Reference position at t = 0.
    pub start: f64,
    /// Distance run.
    pub distance: f64,
    /// Statistics use reference positions in [from, to].
    pub window: (f64, f64),
    /// Skipped at the start.
    pub skip_start: f64,
    /// Skipped at the end.
    pub skip_end: f64,
    /// Rail the track must cover (wheels ± margin), run coordinates.
    pub track_range: (f64, f64),
}

/// The running speed of a scenario, m/s (Model 3 defaults to 1 m/s in the resolver).
pub fn speed_of(sc: &ir::Scenario) -> Result<f64, ExecError> {
    match sc.speed {
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(ExecError::at(
            sc.span,
            "speed",
            format!("scenario `{}` has no positive running speed", sc.name),
            "declare `speed = 160 km/h`",
        )),
    }
}

/// The frame of a run. `wheels` = (rearmost, foremost) wheel x in the vehicle frame;
/// `profile` = geometry extent (first, last sample); `region` = the track region's first and
/// last seat in run coordinates.
pub fn run_frame(
    sc: &ir::Scenario,
    wheels: (f64, f64),
    profile: Option<(f64, f64)>,
    region: Option<(f64, f64)>,
) -> Result<RunFrame, ExecError> {
    let speed = speed_of(sc)?;
    let (rear, front) = wheels;
    if !(rear.is_finite() && front.is_finite()) {
        return Err(ExecError::at(
            sc.span,
            "vehicle",
            format!("scenario `{}`: the vehicle has no wheels", sc.name),
            "declare at least one `wheelset`",
        ));
    }
    let (skip_start, skip_end) = if sc.model == ir::Model::QuasiStatic {
        (0.0, 0.0)
    } else {
        (
            SKIP_START_M.max(SKIP_START_S * speed),
            SKIP_END_M.max(SKIP_END_S * speed),
        )
    };
    let (start, distance) = match (profile, sc.run_length, region) {
        (Some((p0, p1)), run, _) => {
            let start = p0 + LEAD - rear;
            let available = p1 - LEAD - front - start;
            let distance = run.unwrap_or(available);
            if distance > available + 1e-9 {
                return Err(ExecError::field(
                    sc.span_of("run_length"),
                    "run_too_long",
                    format!(
                        "scenario `{}`: a {distance:.1} m run of a vehicle {:.2} m long needs \
                         geometry over {:.1} … {:.1} m, but the geometry covers {p0:.1} … \
                         {p1:.1} m",
                        sc.name,
                        front - rear,
                        start + rear - LEAD,
                        start + distance + front + LEAD
                    ),
                    format!("shorten `run_length` to at most {available:.1} m, or lengthen the geometry"),
                ));
            }
            (start, distance)
        }
        (None, Some(run), _) => (-rear, run),
        (None, None, Some((r0, r1))) => (
            r0 - front - skip_start,
            (r1 - r0) + (front - rear) + skip_start + skip_end,
        ),
        (None, None, None) => {
            return Err(ExecError::at(
                sc.span,
                "run_length",
                format!(
                    "scenario `{}` has neither geometry nor a track region to set the length \
                     of the run",
                    sc.name
                ),
                "declare `run_length = 500 m`",
            ))
        }
    };
    if distance <= skip_start + skip_end {
        return Err(ExecError::field(
            sc.span_of("run_length"),
            "run_too_short",
            format!(
                "scenario `{}`: the {distance:.1} m run leaves nothing after skipping the first \
                 {skip_start:.1} m (start transient) and the last {skip_end:.1} m (filter edge)",
                sc.name
            ),
            format!("declare `run_length` above {:.1} m", skip_start + skip_end),
        ));
    }
    Ok(RunFrame {
        speed,
        start,
        distance,
        window: (start + skip_start, start + distance - skip_end),
        skip_start,
        skip_end,
        track_range: (
            start + rear - TRACK_MARGIN,
            start + distance + front + TRACK_MARGIN,
        ),
    })
}
