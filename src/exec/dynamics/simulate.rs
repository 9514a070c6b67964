//! `Simulate` stage: the vehicle over rigid track (Model 2), quasi-static over the modal track
//! (Model 3) or at speed over the modal track (Model 4), with the geometry profile under
//! every wheel, then the post-processing of [`super::post`].
//!
//! - Time step: the scenario's `time_step`, else [`DEFAULT_DT`]; with a declared
//!   `simulation_frequency` (Table 37) the step is shortened so that the output sampling is an
//!   integer decimation of it. An undeclared step the contact cannot take is replaced once by
//!   90 % of the solver's largest admissible step; a declared one is a diagnostic naming the
//!   contact frequency and that step.
//! - Model 3 is a sequence of static equilibria every [`QUASI_STATIC_STEP`] (or
//!   speed/simulation_frequency) along the track, the limit of the dissertation's 1 m/s run; no
//!   filter (the 20 Hz corner is meaningless at crawling speed).
//! - A symmetric vehicle (two wheels per wheelset) on identical rails simulates rail 0 and
//!   mirrors rail 1 (`mirror_rails`).
//! - The DLF is the scenario's `dlf`: max/mean − 1 (the default, the dissertation's
//!   arithmetic), or max/static − 1 with the scenario's `wheel_load`, else each wheel's own
//!   static load. The result also carries the vehicle's mass and wheel count, so the report
//!   states the static wheel load the masses give beside the declared one.

use super::frame::{FrameOutput, RunFrame};
use super::post::{self, Spectrum, PERCENTILE};
pub use super::result::{AccelerationSummary, DeflectionPoint, SimulationResult, TrackInfo};
use super::setup::{cosim_setup, CosimSetup};
use super::track::{fewer_modes, spacing_of, ModalTracks};
use super::vehicle::vehicle_error;
use crate::diag::Diagnostic;
use crate::exec::estimate::{self, Env, Estimate};
use crate::exec::geometry::GeometryOutput;
use crate::exec::{check_finite, need, Exec, ExecError, StageCtx};
use crate::format::significant;
use crate::ir;
use crate::plan::{Handle, Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_dyn::{
    simulate, CosimStats, DlfDefinition, DynError, PostParams, WheelHistory, WheelStatistics,
};
use std::sync::Arc;

/// Time step when the scenario declares none, s (the modal track's contact admits about
/// 1.7e-4 s for the locomotive).
pub const DEFAULT_DT: f64 = 1e-4;
/// Distance between the quasi-static equilibria of Model 3, m (a sixth of a 0.6 m bay).
pub const QUASI_STATIC_STEP: f64 = 0.1;
/// Highest frequency of the unfiltered spectrum in the report, Hz (or 2.5·V/a if higher).
const RAW_SPECTRUM_MAX_HZ: f64 = 100.0;

/// Step and decimation for a largest step `dt_max` and an output rate.
pub(super) fn step_grid(dt_max: f64, rate: Option<f64>, declared: bool) -> (f64, usize) {
    match rate {
        Some(f) if f > 0.0 && f.is_finite() => {
            let ratio = 1.0 / (f * dt_max);
            if declared {
                (dt_max, ratio.round().max(1.0) as usize)
            } else {
                let n = (ratio - 1e-9).ceil().max(1.0) as usize;
                (1.0 / (f * n as f64), n)
            }
        }
        _ => (dt_max, 1),
    }
}

/// The warning for a declared output rate that is not a whole fraction of the declared
/// integration rate: the outputs are decimated to the nearest rate that is.
fn output_rate_warning(sc: &ir::Scenario, asked: f64, realised: f64, dt: f64) -> Diagnostic {
    Diagnostic::warning(
        "clamped",
        format!(
            "scenario `{}`: `simulation_frequency` = {} Hz is not a whole fraction of the \
             integration rate {} Hz (time_step = {} ms); the outputs are sampled at {} Hz",
            sc.name,
            significant(asked, 6),
            significant(1.0 / dt, 6),
            significant(dt * 1e3, 6),
            significant(realised, 6)
        ),
    )
    .with_label(
        sc.span_of("simulation_frequency"),
        format!("{} Hz is used", significant(realised, 6)),
    )
    .with_help(format!(
        "write `simulation_frequency = {} Hz`, or leave out `time_step` so the step fits the rate",
        significant(realised, 6)
    ))
}

/// A dynamics error of the run as a diagnostic at the scenario.
pub(super) fn sim_error(sc: &ir::Scenario, v: &ir::Vehicle, e: DynError) -> ExecError {
    let stage = format!("simulate {}", sc.name);
    match e {
        DynError::StepTooCoarse { max_step, .. } => ExecError::field(
            sc.span_of("time_step"),
            "step_too_coarse",
            format!("stage `{stage}`: {e}"),
            format!(
                "declare `time_step = {:.4} ms` or less (or leave it out: the stage then \
                 chooses an admissible step)",
                (max_step * 1e7).floor() / 1e4
            ),
        ),
        DynError::NonFinite { .. } => ExecError::at(
            sc.span,
            "non_finite",
            format!("stage `{stage}`: {e}"),
            "the integration diverged; reduce `time_step` or check the vehicle's and track's values",
        ),
        DynError::Body { .. } | DynError::Element { .. } | DynError::Vehicle(_) => {
            vehicle_error(v, e)
        }
        other => ExecError::solver(sc.span, &stage, other),
    }
}

/// The `Simulate` stage of one run.
pub struct SimulateStage {
    /// The run's scenario.
    pub scenario: Arc<ir::Scenario>,
    /// Keep the signals (position, forces, deflections) in the output: a study's runs keep
    /// statistics and spectra only, as the signals would hold memory for every run.
    pub keep_signals: bool,
    /// The geometry stage.
    pub geometry: Option<Handle<GeometryOutput>>,
    /// The run's frame.
    pub frame: Handle<FrameOutput>,
    /// The modal tracks (flexible and quasi-static runs).
    pub track_modes: Option<Handle<ModalTracks>>,
}

impl Stage<Exec> for SimulateStage {
    type Output = SimulationResult;

    fn tag(&self) -> &'static str {
        "simulate"
    }

    fn label(&self) -> String {
        format!("simulate {}", self.scenario.name)
    }

    fn span(&self) -> Span {
        self.scenario.span
    }

    fn inputs(&self) -> Vec<StageId> {
        let mut v: Vec<StageId> = self.geometry.iter().map(|h| h.id()).collect();
        v.push(self.frame.id());
        v.extend(self.track_modes.iter().map(|h| h.id()));
        v
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(self.scenario.as_ref());
        h.value(&self.keep_signals);
    }

    fn run(&self, inputs: &Outputs<'_>, ctx: &mut StageCtx) -> Result<SimulationResult, ExecError> {
        let sc = self.scenario.as_ref();
        let f = need(inputs, self.frame, sc.span)?;
        let profile = match self.geometry {
            Some(h) => Some(need(inputs, h, sc.span)?.profile.as_ref()),
            None => None,
        };
        check_extent(sc, f, profile)?;
        let built = match self.track_modes {
            Some(h) => need(inputs, h, sc.span)?.at(sc.track_position),
            None => None,
        };
        if let Some(d) = built.and_then(|b| fewer_modes(sc, b)) {
            ctx.warn(d);
        }
        let setup = cosim_setup(sc, profile, built, f.frame)?;
        run(sc, &setup, self.keep_signals, ctx)
    }

    fn encode(&self, out: &SimulationResult) -> Option<Vec<u8>> {
        crate::exec::stored::encode_simulation(out)
    }

    fn decode(&self, bytes: &[u8]) -> Option<SimulationResult> {
        crate::exec::stored::decode_simulation(bytes)
    }

    fn estimate(&self, env: &Env) -> Estimate {
        let sc = self.scenario.as_ref();
        estimate::simulate(
            &self.label(),
            sc,
            sc.track
                .as_ref()
                .and_then(|t| estimate::benkelman_rows(t, env)),
        )
    }
}

/// The frame was planned from the geometry's extent before the geometry was evaluated: the
/// profile must lie exactly there.
pub(crate) fn check_extent(
    sc: &ir::Scenario,
    f: &FrameOutput,
    profile: Option<&dvti_signal::Profile>,
) -> Result<(), ExecError> {
    let actual = profile.map(|p| (p.start_m, p.end_m()));
    let same = match (f.geometry, actual) {
        (None, None) => true,
        (Some(a), Some(b)) => a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits(),
        _ => false,
    };
    if same {
        return Ok(());
    }
    Err(ExecError::at(
        sc.span,
        "internal",
        format!(
            "scenario `{}`: the geometry covers {actual:?} m, not the {:?} m its run was \
             planned for",
            sc.name, f.geometry
        ),
        "this is a bug in dvti's planning of the geometry's extent; please report it",
    ))
}

/// An integrated run before post-processing.
struct Integrated {
    out: dvti_dyn::CosimOutput,
    stats: CosimStats,
    dt: f64,
    decimation: usize,
    replaced: Option<f64>,
}

/// Integrates the run, replacing an undeclared step the contact cannot take once by 90 % of
/// the largest admissible one.
fn integrate(
    sc: &ir::Scenario,
    setup: &CosimSetup<'_>,
    ctx: &mut StageCtx,
) -> Result<Integrated, ExecError> {
    let (v, c, quasi) = (setup.ir_vehicle, &setup.converted, setup.quasi);
    let (mut dt, mut n_dec, declared) = (setup.dt, setup.decimation, setup.declared_dt);
    if let (Some(f), Some(_), false) = (sc.simulation_frequency, declared, quasi) {
        let realised = 1.0 / (dt * n_dec as f64);
        if (realised - f).abs() > 1e-9 * f {
            ctx.warn(output_rate_warning(sc, f, realised, dt));
        }
    }
    let mut replaced = None;
    let mut params = setup.params(dt);
    let first = simulate(&c.vehicle, &setup.rails, &params);
    let (out, stats) = match first {
        Err(DynError::StepTooCoarse { max_step, .. }) if declared.is_none() && !quasi => {
            replaced = Some(dt);
            (dt, n_dec) = step_grid(0.9 * max_step, sc.simulation_frequency, false);
            params = setup.params(dt);
            simulate(&c.vehicle, &setup.rails, &params).map_err(|e| sim_error(sc, v, e))?
        }
        other => other.map_err(|e| sim_error(sc, v, e))?,
    };
    ctx.settings(format!("simulate.{}", sc.name), &params);
    if out.wheels.is_empty() {
        return Err(ExecError::at(
            v.span,
            "vehicle",
            format!("vehicle `{}` has no wheel on the rail", v.name),
            "declare at least one `wheelset`",
        ));
    }
    Ok(Integrated {
        out,
        stats,
        dt,
        decimation: n_dec,
        replaced,
    })
}

/// Every wheel's force low-pass filtered at the integration rate (quasi-static: raw), checked
/// finite. Mirrored wheels carry their twin's force exactly, so each distinct history is
/// filtered once: returns the distinct filtered histories and each wheel's index into them.
fn filtered(
    sc: &ir::Scenario,
    run: &Integrated,
    filter: Option<(f64, usize)>,
) -> Result<(Vec<Vec<f64>>, Vec<usize>), ExecError> {
    let rate = run.out.sample_rate_hz;
    let raw: Vec<&[f64]> = run.out.wheels.iter().map(|w| w.force.as_slice()).collect();
    let mut index = vec![0usize; raw.len()];
    let mut distinct: Vec<&[f64]> = Vec::new();
    for i in 0..raw.len() {
        index[i] = match (0..i).find(|&j| raw[j] == raw[i]) {
            Some(j) => index[j],
            None => {
                distinct.push(raw[i]);
                distinct.len() - 1
            }
        };
    }
    let filtered_distinct = match filter {
        Some((fc, order)) => post::low_pass(&distinct, rate, fc, order).map_err(|e| {
            ExecError::field(
                sc.span_of("filter_cutoff"),
                "filter",
                format!(
                    "scenario `{}`: the {fc} Hz wheel-force filter at {rate:.1} Hz sampling: {e}",
                    sc.name
                ),
                "the cut-off must lie below half the integration rate",
            )
        })?,
        None => distinct.iter().map(|d| d.to_vec()).collect(),
    };
    for (w, &k) in run.out.wheels.iter().zip(&index) {
        check_finite(
            &filtered_distinct[k],
            &format!("simulate {}", sc.name),
            &format!("the force of wheel `{}`", w.name),
            sc.span,
        )?;
    }
    Ok((filtered_distinct, index))
}

/// Runs the simulation set up by `setup` and post-processes it.
pub fn run(
    sc: &ir::Scenario,
    setup: &CosimSetup<'_>,
    keep_signals: bool,
    ctx: &mut StageCtx,
) -> Result<SimulationResult, ExecError> {
    let v = setup.ir_vehicle;
    let frame = setup.frame;
    let quasi = setup.quasi;
    let run = integrate(sc, setup, ctx)?;
    let n_dec = run.decimation;
    let filter = (!quasi).then_some((sc.filter_cutoff, sc.filter_order));
    let (filtered_distinct, index) = filtered(sc, &run, filter)?;
    let out = &run.out;
    let position = post::decimate(&out.position, n_dec);
    // Point samples of the contact force at the output rate (what a measuring wheelset
    // sampling at that rate records; no anti-alias filter).
    let raw_force: Vec<Vec<f64>> = if sc.reports.contains(&ir::Report::WheelLoadExport) {
        out.wheels
            .iter()
            .map(|w| post::decimate(&w.force, n_dec))
            .collect()
    } else {
        Vec::new()
    };
    let force: Vec<Vec<f64>> = index
        .iter()
        .map(|&k| post::decimate(&filtered_distinct[k], n_dec))
        .collect();
    drop(filtered_distinct);
    let rate = out.sample_rate_hz;
    let output_rate = rate / n_dec as f64;
    let post_params = PostParams {
        from_position: frame.window.0,
        to_position: frame.window.1,
        use_filtered: true,
        percentile: Some(PERCENTILE),
        dlf: dlf_definition(sc.dlf),
        static_load: sc.wheel_load,
    };
    ctx.settings(format!("post.{}", sc.name), &post_params);
    let mut wheels = Vec::with_capacity(out.wheels.len());
    for (w, f) in out.wheels.iter().zip(&force) {
        let h = WheelHistory {
            name: w.name.clone(),
            rail: w.rail,
            x_offset: w.x_offset,
            static_load: w.static_load,
            force: post::decimate(&w.force, n_dec),
            filtered: Some(f.clone()),
        };
        wheels.push(
            dvti_dyn::wheel_statistics_of(&h, &position, &post_params)
                .map_err(|e| sim_error(sc, v, e))?,
        );
    }
    let signals = Signals {
        position,
        force,
        raw_force,
        output_rate,
    };
    let mut result = assemble(sc, setup, &run, wheels, signals, filter)?;
    if !keep_signals {
        result.position = Vec::new();
        result.force = Vec::new();
        result.deflection_series = Vec::new();
    }
    Ok(result)
}

/// The solver's DLF definition for the scenario's.
pub fn dlf_definition(d: ir::DlfDefinition) -> DlfDefinition {
    match d {
        ir::DlfDefinition::MaxOverMean => DlfDefinition::MaxOverMean,
        ir::DlfDefinition::MaxOverStatic => DlfDefinition::MaxOverStatic,
    }
}

/// The decimated signals of a run.
struct Signals {
    position: Vec<f64>,
    force: Vec<Vec<f64>>,
    raw_force: Vec<Vec<f64>>,
    output_rate: f64,
}

/// The post-processed run: spectra and distribution of the reference wheel, rail deflections
/// and body accelerations over the evaluation window, and the run's facts.
fn assemble(
    sc: &ir::Scenario,
    setup: &CosimSetup<'_>,
    run: &Integrated,
    wheels: Vec<WheelStatistics>,
    signals: Signals,
    filter: Option<(f64, usize)>,
) -> Result<SimulationResult, ExecError> {
    let (out, frame, n_dec) = (&run.out, setup.frame, run.decimation);
    let (position, force) = (&signals.position, &signals.force);
    let wheel_x: Vec<f64> = out.wheels.iter().map(|w| w.x_offset).collect();
    let reference_wheel =
        wheel_x
            .iter()
            .enumerate()
            .fold(0, |best, (i, x)| if *x > wheel_x[best] { i } else { best });
    let spacing = sc
        .track
        .as_ref()
        .map(spacing_of)
        .filter(|a| a.is_finite() && *a > 0.0);
    let passing = spacing.map(|a| frame.speed / a);
    let (esd, esd_unfiltered) = if setup.quasi {
        (Spectrum::default(), Spectrum::default())
    } else {
        let reference = Reference {
            filtered: &force[reference_wheel],
            position,
            rate: signals.output_rate,
            raw: &out.wheels[reference_wheel].force,
            raw_position: &out.position,
            raw_rate: out.sample_rate_hz,
        };
        spectra(&reference, &frame, passing)
            .map_err(|e| ExecError::solver(sc.span, "wheel-force spectrum", e))?
    };
    let ref_window = post::window(
        &force[reference_wheel],
        position,
        frame.window.0,
        frame.window.1,
    );
    let distribution = post::distribution(&ref_window)
        .map_err(|e| ExecError::solver(sc.span, "wheel-force distribution", e))?;
    let deflection_series: Vec<Vec<f64>> = out
        .rail_deflection
        .iter()
        .map(|d| post::decimate(&d.deflection, n_dec))
        .collect();
    let critical = out
        .critical_speed
        .iter()
        .flatten()
        .copied()
        .reduce(f64::min);
    Ok(SimulationResult {
        scenario: sc.name.clone(),
        model: sc.model,
        vehicle: setup.ir_vehicle.name.clone(),
        frame,
        dt_s: run.dt,
        output_rate_hz: signals.output_rate,
        decimation: n_dec,
        replaced_step_s: run.replaced,
        track_kind: setup.rails[0].track.kind().to_string(),
        track: setup.built.map(|b| TrackInfo {
            name: b.track.clone(),
            modes: b.stats.n_modes,
            seats: b.seats,
            region: b.region,
        }),
        sleeper_spacing_m: spacing,
        sleeper_passing_hz: passing,
        filter,
        declared_static_load_n: sc.wheel_load,
        dlf: dlf_definition(sc.dlf),
        vehicle_mass_kg: setup.converted.vehicle.total_mass(),
        wheel_count: setup.converted.vehicle.contacts().len(),
        percentile: PERCENTILE,
        wheels,
        wheel_x,
        reference_wheel,
        esd,
        esd_unfiltered,
        distribution,
        contact_losses: out.contact_losses.clone(),
        critical_speed_m_s: critical,
        above_critical_speed: !out.warnings.is_empty(),
        contact_frequency_hz: out.contact_frequency_hz,
        max_step_s: out.max_step,
        stats: run.stats,
        deflections: deflections(out, &frame),
        accelerations: accelerations(out, &frame),
        position: signals.position,
        force: signals.force,
        raw_force: signals.raw_force,
        deflection_series,
    })
}

/// Largest rail deflection at each interview point over the evaluation window.
fn deflections(out: &dvti_dyn::CosimOutput, frame: &RunFrame) -> Vec<DeflectionPoint> {
    out.rail_deflection
        .iter()
        .map(|d| DeflectionPoint {
            x: d.x,
            max: post::window(&d.deflection, &out.position, frame.window.0, frame.window.1)
                .into_iter()
                .fold(f64::NEG_INFINITY, f64::max),
        })
        .collect()
}

/// RMS and largest body-centre accelerations over the evaluation window.
fn accelerations(out: &dvti_dyn::CosimOutput, frame: &RunFrame) -> Vec<AccelerationSummary> {
    out.body_acceleration
        .iter()
        .map(|a| {
            let w = post::window(
                &a.acceleration,
                &out.position,
                frame.window.0,
                frame.window.1,
            );
            let n = w.len().max(1) as f64;
            AccelerationSummary {
                body: a.body.clone(),
                rms: (w.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
                max_abs: w.iter().fold(0.0f64, |m, x| m.max(x.abs())),
            }
        })
        .collect()
}

/// The reference wheel's force: filtered at the output rate, raw at the integration rate.
struct Reference<'a> {
    filtered: &'a [f64],
    position: &'a [f64],
    rate: f64,
    raw: &'a [f64],
    raw_position: &'a [f64],
    raw_rate: f64,
}

/// Banded spectra of the reference wheel: filtered force at the output rate and unfiltered
/// force at the integration rate, both over the evaluation window.
fn spectra(
    w: &Reference<'_>,
    frame: &RunFrame,
    passing: Option<f64>,
) -> Result<(Spectrum, Spectrum), String> {
    let (a, b) = frame.window;
    let (rate, raw_rate) = (w.rate, w.raw_rate);
    let f = post::esd(&post::window(w.filtered, w.position, a, b), rate)?;
    let r = post::esd(&post::window(w.raw, w.raw_position, a, b), raw_rate)?;
    let top = passing.map_or(RAW_SPECTRUM_MAX_HZ, |p| (2.5 * p).max(RAW_SPECTRUM_MAX_HZ));
    Ok((
        post::banded(&f, 2.0 * f.resolution, rate / 2.0),
        post::banded(&r, 2.0 * r.resolution, top.min(raw_rate / 2.0)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 500 Hz output from a 1e-4 s largest step: 20 steps per sample exactly; a declared step
    /// keeps its value.
    #[test]
    fn step_grid_decimates_exactly() {
        let (dt, n) = step_grid(1e-4, Some(500.0), false);
        assert_eq!(n, 20);
        assert!((dt - 1e-4).abs() < 1e-15);
        let (dt, n) = step_grid(1.5e-4, Some(250.0), false);
        assert_eq!(n, 27);
        assert!(dt <= 1.5e-4 && (1.0 / (dt * n as f64) - 250.0).abs() < 1e-9);
        let (dt, n) = step_grid(5e-5, Some(1000.0), true);
        assert_eq!((dt, n), (5e-5, 20));
        assert_eq!(step_grid(1e-4, None, false), (1e-4, 1));
    }
}
