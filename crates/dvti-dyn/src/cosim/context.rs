//! The fixed context of one co-simulation run: the vehicle's system matrices, the wheels solved
//! for, which rail each runs on, and where each wheel is and what irregularity it meets at a
//! given position of the vehicle reference. Built once, after every input has been checked.

use super::excitation::{add_excitation, excitations_by_active};
use super::statics::build_actives;
use super::{body_point_row, Active, CosimParams, RailInput};
use crate::error::{param, DynError, DynResult};
use crate::vehicle::{Vehicle, VehicleSystem};

/// Everything a run reads that does not change during it.
pub(crate) struct RunContext<'a> {
    pub(crate) vehicle: &'a Vehicle,
    pub(crate) sys: VehicleSystem,
    pub(crate) actives: Vec<Active>,
    /// The active wheels on each rail, in active order.
    pub(crate) by_rail: Vec<Vec<usize>>,
    /// The rails with at least one active wheel, sorted.
    pub(crate) rails_used: Vec<usize>,
    pub(crate) rails: &'a [RailInput],
    pub(crate) params: &'a CosimParams,
    /// Rows of the body points whose accelerations are recorded.
    pub(crate) body_rows: Vec<Vec<f64>>,
    /// Indices of the wheel excitations that roll with each active wheel.
    wheel_exc: Vec<Vec<usize>>,
}

impl<'a> RunContext<'a> {
    /// Builds the context and checks that every wheel stays on its track model and its
    /// irregularity for the whole run.
    pub(crate) fn new(
        vehicle: &'a Vehicle,
        rails: &'a [RailInput],
        params: &'a CosimParams,
    ) -> DynResult<RunContext<'a>> {
        params.validate()?;
        let sys = VehicleSystem::new(vehicle)?;
        let actives = build_actives(vehicle, &sys, params)?;
        let wheel_exc = excitations_by_active(vehicle, &actives, params)?;
        let mut rails_used: Vec<usize> = actives.iter().map(|a| a.rail).collect();
        rails_used.sort_unstable();
        rails_used.dedup();
        let na = actives.len();
        let by_rail = (0..rails.len())
            .map(|r| (0..na).filter(|&c| actives[c].rail == r).collect())
            .collect();
        let body_rows = params
            .body_acceleration_at
            .iter()
            .map(|bp| body_point_row(&sys, bp))
            .collect();
        let ctx = RunContext {
            vehicle,
            sys,
            actives,
            by_rail,
            rails_used,
            rails,
            params,
            body_rows,
            wheel_exc,
        };
        ctx.check_rails()?;
        ctx.check_coverage()?;
        ctx.check_requests()?;
        Ok(ctx)
    }

    /// Every rail a wheel runs on is given, with a finite offset and a valid profile.
    fn check_rails(&self) -> DynResult<()> {
        for &r in &self.rails_used {
            if r >= self.rails.len() {
                return Err(DynError::Input {
                    input: format!("rail {r}"),
                    what: format!(
                        "a wheel runs on rail {r} but only {} rails are given",
                        self.rails.len()
                    ),
                });
            }
        }
        for (ri, r) in self.rails.iter().enumerate() {
            if !r.offset.is_finite() {
                return Err(DynError::Input {
                    input: format!("rail {ri}"),
                    what: "offset is not finite".into(),
                });
            }
            if let Some(p) = &r.irregularity {
                p.validate(&format!("irregularity of rail {ri}"))?;
            }
        }
        Ok(())
    }

    /// Every wheel stays on its track model and its irregularity for the whole run.
    fn check_coverage(&self) -> DynResult<()> {
        let params = self.params;
        let x_end = params.start + params.distance;
        for a in &self.actives {
            let rail = &self.rails[a.rail];
            let (w0, w1) = (params.start + a.x_offset, x_end + a.x_offset);
            if let Some((t0, t1)) = rail.track.rail_range() {
                let (t0, t1) = (t0 + rail.offset, t1 + rail.offset);
                if w0 < t0 || w1 > t1 {
                    return Err(DynError::Input {
                        input: format!("track of rail {}", a.rail),
                        what: format!(
                            "wheel '{}' runs from x = {w0:.3} to {w1:.3} m but the {} track covers [{t0:.3}, {t1:.3}] m",
                            a.name,
                            rail.track.kind()
                        ),
                    });
                }
            }
            if let Some(p) = &rail.irregularity {
                let (p0, p1) = p.range();
                if w0 < p0 - 1e-9 || w1 > p1 + 1e-9 {
                    return Err(DynError::Input {
                        input: format!("irregularity of rail {}", a.rail),
                        what: format!(
                            "wheel '{}' runs from x = {w0:.3} to {w1:.3} m but the profile covers [{p0:.3}, {p1:.3}] m",
                            a.name
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The requested rail deflections and body accelerations exist.
    fn check_requests(&self) -> DynResult<()> {
        let params = self.params;
        for req in &params.rail_deflection_at {
            if req.rail >= self.rails.len() || (params.mirror_rails && req.rail != 0) {
                return Err(param(
                    "rail_deflection_at",
                    format!("rail {} is not simulated", req.rail),
                ));
            }
        }
        for bp in &params.body_acceleration_at {
            if bp.body >= self.vehicle.bodies.len() || !bp.dx.is_finite() {
                return Err(param(
                    "body_acceleration_at",
                    format!("body index {} invalid", bp.body),
                ));
            }
        }
        Ok(())
    }

    /// Number of active wheels.
    pub(crate) fn na(&self) -> usize {
        self.actives.len()
    }

    /// Rail irregularity under wheel `c` with the vehicle reference at run coordinate `s`,
    /// plus the wheel's own excitation after `travelled` m.
    pub(crate) fn irregularity(&self, c: usize, s: f64, travelled: f64) -> f64 {
        let a = &self.actives[c];
        let rail = self.rails[a.rail]
            .irregularity
            .as_ref()
            .and_then(|p| p.at(s + a.x_offset))
            .unwrap_or(0.0);
        add_excitation(
            rail,
            &self.wheel_exc[c],
            &self.params.wheel_excitation,
            travelled,
        )
    }

    /// Position of wheel `c` in its track's coordinates.
    pub(crate) fn track_x(&self, c: usize, s: f64) -> f64 {
        let a = &self.actives[c];
        s + a.x_offset - self.rails[a.rail].offset
    }

    /// Every active wheel's track position with the reference at `s`.
    pub(crate) fn positions(&self, s: f64) -> Vec<f64> {
        (0..self.na()).map(|c| self.track_x(c, s)).collect()
    }

    /// Every active wheel's irregularity with the reference at `s` after `travelled` m.
    pub(crate) fn irregularities(&self, s: f64, travelled: f64) -> Vec<f64> {
        (0..self.na())
            .map(|c| self.irregularity(c, s, travelled))
            .collect()
    }
}
