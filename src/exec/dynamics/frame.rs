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

use super::vehicle::convert;
use crate::exec::estimate::{self, Env, Estimate};
use crate::exec::geometry::Grid;
use crate::exec::stiffness::TrackOutput;
use crate::exec::{need, Exec, ExecError, StageCtx};
use crate::ir;
use crate::plan::{Handle, Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use serde::{Deserialize, Serialize};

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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// What a run's frame is computed from, of its scenario: the values, and the name and spans
/// its messages are labelled with.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSpec {
    /// Scenario name (messages only).
    pub name: String,
    /// The scenario's span (messages only).
    pub span: Span,
    /// The span of its `run_length` (messages only).
    pub run_length_span: Span,
    /// Running speed, m/s.
    pub speed: Option<f64>,
    /// Model 3 (no transient to skip).
    pub quasi_static: bool,
    /// Declared run length, m.
    pub run_length: Option<f64>,
}

impl FrameSpec {
    /// The spec of a scenario.
    pub fn of(sc: &ir::Scenario) -> Self {
        FrameSpec {
            name: sc.name.clone(),
            span: sc.span,
            run_length_span: sc.span_of("run_length"),
            speed: sc.speed,
            quasi_static: sc.model == ir::Model::QuasiStatic,
            run_length: sc.run_length,
        }
    }

    /// The values the frame depends on (the stage key).
    fn key(&self, h: &mut StageHasher) {
        h.value(&(self.speed, self.quasi_static, self.run_length));
    }
}

/// The running speed of a scenario, m/s (Model 3 defaults to 1 m/s in the resolver).
pub fn speed_of(sc: &ir::Scenario) -> Result<f64, ExecError> {
    speed_of_spec(&FrameSpec::of(sc))
}

fn speed_of_spec(sc: &FrameSpec) -> Result<f64, ExecError> {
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
    frame_of_spec(&FrameSpec::of(sc), wheels, profile, region)
}

/// [`run_frame`] of a [`FrameSpec`].
pub fn frame_of_spec(
    sc: &FrameSpec,
    wheels: (f64, f64),
    profile: Option<(f64, f64)>,
    region: Option<(f64, f64)>,
) -> Result<RunFrame, ExecError> {
    let speed = speed_of_spec(sc)?;
    let (rear, front) = wheels;
    if !(rear.is_finite() && front.is_finite()) {
        return Err(ExecError::at(
            sc.span,
            "vehicle",
            format!("scenario `{}`: the vehicle has no wheels", sc.name),
            "declare at least one `wheelset`",
        ));
    }
    let (skip_start, skip_end) = if sc.quasi_static {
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
                    sc.run_length_span,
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
            sc.run_length_span,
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

/// Where a run's geometry lies, as planned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PlannedGeometry {
    /// The run has no geometry.
    None,
    /// The profile's grid.
    Known(Grid),
    /// The grid could not be known before the geometry is evaluated (its stage fails first).
    Unknown,
}

/// The frame stage's output: the run's frame and what it was computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOutput {
    /// The frame.
    pub frame: RunFrame,
    /// The geometry extent it assumed (the simulation checks the profile against it).
    pub geometry: Option<(f64, f64)>,
    /// The track region's first and last seat in run coordinates, on flexible track.
    pub region: Option<(f64, f64)>,
}

/// The frame of one run: its speed, run length, the vehicle's wheel extent, the geometry's
/// extent (planned, not evaluated) and the track region, before the stages that need them.
pub struct FrameStage {
    /// The scenario's values.
    pub spec: FrameSpec,
    /// The vehicle (its wheel extent).
    pub vehicle: Option<ir::Vehicle>,
    /// The geometry's planned extent.
    pub geometry: PlannedGeometry,
    /// Run coordinate of the track region's x = 0, m (flexible track).
    pub track_position: f64,
    /// The track, on flexible track (its seats give the region), with its name and span
    /// for messages.
    pub track: Option<(Handle<TrackOutput>, String, Span)>,
    /// The run is on flexible track (Models 3 and 4), which needs a track.
    pub flexible: bool,
}

impl Stage<Exec> for FrameStage {
    type Output = FrameOutput;

    fn tag(&self) -> &'static str {
        "frame"
    }

    fn label(&self) -> String {
        format!("frame {}", self.spec.name)
    }

    fn span(&self) -> Span {
        self.spec.span
    }

    fn inputs(&self) -> Vec<StageId> {
        self.track.iter().map(|(h, _, _)| h.id()).collect()
    }

    fn key(&self, h: &mut StageHasher) {
        self.spec.key(h);
        h.value(&self.vehicle);
        h.value(&self.geometry);
        h.value(&(
            self.flexible,
            self.track.as_ref().map(|_| self.track_position),
        ));
    }

    fn run(&self, inputs: &Outputs<'_>, _: &mut StageCtx) -> Result<FrameOutput, ExecError> {
        let v = self
            .vehicle
            .as_ref()
            .ok_or_else(|| missing_vehicle(&self.spec))?;
        let c = convert(v)?;
        if self.flexible && self.track.is_none() {
            return Err(missing_track(&self.spec));
        }
        let region = match &self.track {
            Some((h, name, span)) => {
                let t = need(inputs, *h, self.spec.span)?;
                Some(region_of(t, self.track_position, name, *span)?)
            }
            None => None,
        };
        let geometry = match self.geometry {
            PlannedGeometry::None => None,
            PlannedGeometry::Known(g) => Some(g.range()),
            PlannedGeometry::Unknown => {
                return Err(ExecError::at(
                    self.spec.span,
                    "geometry",
                    format!(
                        "scenario `{}`: the extent of the geometry could not be read before the \
                         run",
                        self.spec.name
                    ),
                    "check the geometry's data files",
                ))
            }
        };
        let frame = frame_of_spec(&self.spec, c.wheel_extent(), geometry, region)?;
        Ok(FrameOutput {
            frame,
            geometry,
            region,
        })
    }

    fn estimate(&self, _: &Env) -> Estimate {
        estimate::nothing(&self.label(), self.spec.span)
    }
}

/// The error of a simulation on flexible track without a track.
pub fn missing_track(sc: &FrameSpec) -> ExecError {
    ExecError::at(
        sc.span,
        "missing_track",
        format!(
            "scenario `{}` runs on flexible track but has no modal track",
            sc.name
        ),
        "declare `track = …` (model = flexible and quasi_static need one)",
    )
}

/// The error of a simulation without a vehicle.
pub fn missing_vehicle(sc: &FrameSpec) -> ExecError {
    ExecError::at(
        sc.span,
        "missing_vehicle",
        format!("scenario `{}` simulates without a vehicle", sc.name),
        "declare `vehicle = locomotive_bobo`",
    )
}

/// The track region's first and last seat in run coordinates, the region placed at `tp`
/// (`name` and `span`: the track's, for the message).
pub fn region_of(
    t: &TrackOutput,
    tp: f64,
    name: &str,
    span: Span,
) -> Result<(f64, f64), ExecError> {
    match (t.track.seat_x.first(), t.track.seat_x.last()) {
        (Some(f), Some(l)) => Ok((tp + f, tp + l)),
        _ => Err(ExecError::at(
            span,
            "empty_track",
            format!("track `{name}` has no seats"),
            "declare `seats` or a stiffness source",
        )),
    }
}
