//! What a stage will cost, known before it runs: peak memory and floating-point work, from
//! the sizes in its IR (seats, FEM dofs, condensed masters, time steps, samples).
//!
//! The models follow the stages' own algorithms (the dominant allocations and the dominant
//! loops), with constants measured on this code (peak RSS of `dvti run` on growing inputs;
//! `tests/reliability/budget.rs` keeps each within a factor of the measurement). They are
//! deliberately on the high side: a refusal that was not needed costs a `--max-memory`, an
//! abort at 20 GB costs an afternoon.
//!
//! Each estimate names its *driver*: the declared field that makes it large, with its span, so
//! a refusal points at the line to change.

use super::dynamics::frame::{SKIP_END_S, SKIP_START_S, TRACK_MARGIN};
use super::dynamics::simulate::DEFAULT_DT;
use crate::ir;
use crate::syntax::Span;

/// Bytes per seat of a FEM track with its per-seat support data, before anything is solved
/// (measured: 127 B at 1e6 and 4e6 seats; the mesh is built only by the solves, so the figure
/// does not grow with the elements per bay).
const TRACK_BYTES_PER_SEAT: f64 = 160.0;
/// Bytes per seat of the track's per-seat report tables while the bundle is written: the
/// workbook writer (`tables.xlsx`) holds every cell until it saves (measured: +4 MiB at 1e5
/// seats, about 42 B per seat; 100 B keeps a margin).
const REPORT_BYTES_PER_SEAT: f64 = 100.0;
/// Right-hand sides solved at once by the calibration's influence probe (its stride, about
/// the decay length of a seat load in seats plus the half-width; 64 is above every track in
/// the stdlib and scenarios).
const CALIBRATION_STRIDE: f64 = 64.0;
/// Dense n×n matrices alive at once while the modal track is condensed and reduced (K_c, M_c,
/// their Cholesky factor, the reduced A, its eigenvectors, work space): measured 356 MB at
/// 2 073 masters, 131 MB at 1 073.
const MODAL_DENSE_MATRICES: f64 = 12.0;
/// Recorded doubles per output sample and wheel (force, filtered force, their copies in the
/// statistics, ESD and histogram, vector growth), and per sample for time, position and each
/// body: measured 355 B per step for the Bo'Bo' locomotive on rigid track.
const DOUBLES_PER_WHEEL_SAMPLE: f64 = 6.0;
const DOUBLES_PER_BODY_SAMPLE: f64 = 2.0;
/// Doubles per geometry sample (profile, band-limited copy, report spectra).
const DOUBLES_PER_GEOMETRY_SAMPLE: f64 = 8.0;
/// Report memory per measured Benkelman reading: the deflection lines, residual map and
/// per-point data in the sections, their JSON and the rendered HTML and markdown (measured:
/// 3.5 kB per reading between 9 000 and 90 000 readings).
const REPORT_BYTES_PER_READING: f64 = 4000.0;
/// The prediction cache of a dynamic loop is bounded at 128 MB (`dvti-loop`).
const DYNAMIC_LOOP_CACHE_BYTES: f64 = 128e6;
/// Fixed cost of a process: binary, stdlib, rayon threads, report rendering.
pub const BASE_BYTES: f64 = 40e6;

/// A count with thin groups of three digits (`100 000 050`), rounded to a whole number.
pub fn grouped(x: f64) -> String {
    if !x.is_finite() || x >= 1e15 {
        return format!("{x:.2e}");
    }
    let digits = format!("{:.0}", x.max(0.0));
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// A byte count in binary units (`1.5 GiB`).
pub fn bytes(x: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = x.max(0.0);
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 || v >= 100.0 {
        format!("{v:.0} {}", UNITS[u])
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// The declared field an estimate grows with.
#[derive(Debug, Clone, PartialEq)]
pub struct Driver {
    /// What grows, in words (`"100 000 050 seats of track \`t\`"`).
    pub what: String,
    /// The field to change (its span), or the declaration.
    pub span: Span,
    /// How to make it smaller.
    pub advice: String,
}

/// The cost of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The stage's label (`dvti explain`).
    pub stage: String,
    /// Memory the stage's result keeps while later stages run, bytes.
    pub retained_bytes: f64,
    /// Memory in use while the stage runs, on top of what earlier stages keep, bytes.
    pub peak_bytes: f64,
    /// Floating-point operations.
    pub flops: f64,
    /// What makes it large.
    pub driver: Driver,
    /// Whether it runs in parallel with the plan's other simulations.
    pub parallel: bool,
}

fn seats_of(t: &ir::Track, measured: Option<Measured>) -> f64 {
    let core = match (&t.stiffness, t.seats) {
        (Some(ir::StiffnessSource { kind, .. }), _) => match kind {
            ir::StiffnessKind::StandIn { seats, .. } => *seats as f64,
            // The seat numbers the file names (a quick scan, see `budget::benkelman_seats`).
            ir::StiffnessKind::Benkelman { .. } => measured.map_or(1, |m| m.seats) as f64,
        },
        (None, Some(n)) => n as f64,
        (None, None) => 1.0,
    };
    core + 2.0 * t.boundary_seats as f64
}

fn spacing(t: &ir::Track) -> f64 {
    match &t.spacing {
        ir::Spacing::Uniform(a) => *a,
        ir::Spacing::Bays(b) if !b.is_empty() => b.iter().sum::<f64>() / b.len() as f64,
        ir::Spacing::Bays(_) => 0.6,
    }
}

/// FEM dofs of `seats` seats: deflection and rotation per rail node, the sleeper, and the
/// ballast mass where there is one.
fn fem_dofs(t: &ir::Track, seats: f64) -> f64 {
    let nodes = seats * t.mesh.elements_per_bay as f64 + 1.0;
    let per_seat = 1.0 + f64::from(u8::from(t.ballast.mass > 0.0));
    2.0 * nodes + per_seat * seats
}

fn track_driver(t: &ir::Track, seats: f64) -> Driver {
    // The finer of the two factors is the one to point at: an unusual mesh, else the seats.
    let span = if t.mesh.elements_per_bay > 8 {
        t.span_of("mesh.elements_per_bay")
    } else {
        match (&t.stiffness, t.seats) {
            (Some(s), _) => s.span_of("seats"),
            (None, Some(_)) => t.span_of("seats"),
            (None, None) => t.span,
        }
    };
    Driver {
        what: format!(
            "{} seats × {} elements per bay of track `{}`",
            grouped(seats),
            t.mesh.elements_per_bay,
            t.name
        ),
        span,
        advice: "declare fewer `seats` (or a shorter stiffness source), or fewer \
                 `elements_per_bay`"
            .into(),
    }
}

/// The FEM track of a section and its calibration.
pub fn track(t: &ir::Track, measured: Option<Measured>) -> Estimate {
    let seats = seats_of(t, measured);
    let dofs = fem_dofs(t, seats);
    let readings = measured.map_or(0.0, |m| m.points as f64);
    let retained = (TRACK_BYTES_PER_SEAT + REPORT_BYTES_PER_SEAT) * seats
        + REPORT_BYTES_PER_READING * readings;
    let (calib_bytes, iterations) = match &t.calibration {
        Some(ir::Calibration::LeastSquares { max_iterations, .. })
        | Some(ir::Calibration::Dissertation { max_iterations, .. })
            if matches!(
                t.stiffness.as_ref().map(|s| &s.kind),
                Some(ir::StiffnessKind::Benkelman { .. })
            ) =>
        {
            (
                8.0 * dofs * (CALIBRATION_STRIDE + 30.0),
                *max_iterations as f64,
            )
        }
        _ => (0.0, 0.0),
    };
    // A banded factorisation (band ≈ 8 dofs) per solve, stride solves per iteration.
    let flops = dofs * 200.0 * (1.0 + iterations * CALIBRATION_STRIDE);
    Estimate {
        stage: format!("track {}", t.name),
        retained_bytes: retained,
        peak_bytes: retained + calib_bytes,
        flops,
        driver: track_driver(t, seats),
        parallel: false,
    }
}

/// Running distance of a scenario, m: `run_length`, else the geometry's length, else the
/// track region with the transients skipped before and after.
fn distance(sc: &ir::Scenario, geometry_len: Option<f64>, region: f64) -> (f64, Span, String) {
    let speed = sc.speed.unwrap_or(1.0);
    match (sc.run_length, geometry_len) {
        (Some(d), _) => (d, sc.span_of("run_length"), "a shorter `run_length`".into()),
        (None, Some(g)) => (
            g,
            sc.span_of("geometry"),
            "a shorter geometry or a `run_length`".into(),
        ),
        (None, None) => (
            region + (SKIP_START_S + SKIP_END_S) * speed + 50.0,
            sc.span_of("track"),
            "a shorter track".into(),
        ),
    }
}

/// Length of a geometry source's profile, m, when the IR says it (files: unknown here).
pub fn geometry_length(g: &ir::Geometry) -> Option<f64> {
    match &g.kind {
        ir::GeometryKind::Psd { length, .. } => Some(*length),
        ir::GeometryKind::ScaleSd { source, .. } | ir::GeometryKind::Ramp { source, .. } => {
            geometry_length(source)
        }
        ir::GeometryKind::Cut { source, .. } => geometry_length(source),
        ir::GeometryKind::Sum(parts) => parts.iter().filter_map(geometry_length).reduce(f64::max),
        ir::GeometryKind::Wagon { .. } | ir::GeometryKind::Excitation { .. } => None,
    }
}

fn geometry_samples(g: &ir::Geometry) -> f64 {
    match &g.kind {
        ir::GeometryKind::Psd { length, step, .. } => length / step.max(1e-6),
        ir::GeometryKind::ScaleSd { source, .. }
        | ir::GeometryKind::Ramp { source, .. }
        | ir::GeometryKind::Cut { source, .. } => geometry_samples(source),
        ir::GeometryKind::Sum(parts) => parts.iter().map(geometry_samples).sum(),
        // Files are bounded by the data-file size limit; a sample is at least ~10 bytes.
        ir::GeometryKind::Wagon { .. } | ir::GeometryKind::Excitation { .. } => 1e6,
    }
}

/// A geometry source evaluated into a profile.
pub fn geometry(label: &str, g: &ir::Geometry) -> Estimate {
    let n = geometry_samples(g);
    let bytes = 8.0 * DOUBLES_PER_GEOMETRY_SAMPLE * n;
    Estimate {
        stage: label.to_string(),
        retained_bytes: 8.0 * n,
        peak_bytes: bytes,
        // FFT-based synthesis and spectra.
        flops: n * (50.0 + 10.0 * n.max(2.0).log2()),
        driver: Driver {
            what: format!("{} geometry samples", grouped(n)),
            span: g.span_of("length"),
            advice: "a shorter `length` or a coarser `step` of the geometry".into(),
        },
        parallel: false,
    }
}

/// Seats of the long track a scenario's modal track covers, and the field that sets them.
fn long_track_seats(sc: &ir::Scenario, t: &ir::Track, rows: Option<Measured>) -> (f64, Span) {
    let a = spacing(t).max(0.05);
    let region_seats = seats_of(t, rows);
    let vehicle_len = sc.vehicle.as_ref().map_or(20.0, |v| {
        let xs = v.wheelsets.iter().map(|w| w.x);
        let (lo, hi) = xs.fold((0.0f64, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
        hi - lo
    });
    let (d, span, _) = distance(
        sc,
        sc.geometry.as_ref().and_then(geometry_length),
        region_seats * a,
    );
    let covered = (d + vehicle_len + 2.0 * TRACK_MARGIN) / a;
    if covered >= region_seats {
        (covered + 1.0, span)
    } else {
        (region_seats + 1.0, track_driver(t, region_seats).span)
    }
}

/// The dynamic track: the modal track's condensation to its masters and dense eigenproblem,
/// or the direct FEM track's sparse matrices.
pub fn track_modes(
    label: &str,
    sc: &ir::Scenario,
    t: &ir::Track,
    rows: Option<Measured>,
) -> Estimate {
    let (seats, span) = long_track_seats(sc, t, rows);
    let nodes = seats * t.mesh.elements_per_bay as f64 + 1.0;
    let dofs = fem_dofs(t, seats);
    let settings = crate::exec::dynamics::TrackSettings::of(sc);
    let n = match (settings.solver, settings.condensation) {
        (ir::TrackSolver::Direct, _) => 0.0,
        (_, ir::TrackCondensation::Seats) => seats,
        (_, ir::TrackCondensation::SeatsAndSleepers) => dofs - 2.0 * nodes + seats,
        (_, ir::TrackCondensation::None) => dofs,
    };
    let modes = settings.modes.map_or(n, |m| (m as f64).min(n));
    let dense = 8.0 * MODAL_DENSE_MATRICES * n * n;
    let shapes = 8.0 * 2.0 * nodes * modes;
    let sparse = 8.0 * dofs * 60.0;
    let what = if n == seats {
        format!(
            "a modal track of {} condensed seats (dense {n0} × {n0} matrices)",
            grouped(n),
            n0 = grouped(n)
        )
    } else if n > 0.0 {
        format!(
            "a modal track of {} masters over {} seats (dense {n0} × {n0} matrices)",
            grouped(n),
            grouped(seats),
            n0 = grouped(n)
        )
    } else {
        format!("a direct FEM track of {} dofs", grouped(dofs))
    };
    Estimate {
        stage: label.to_string(),
        retained_bytes: shapes + sparse / 4.0,
        peak_bytes: dense + shapes + sparse,
        // Cholesky, two triangular solves and a symmetric eigendecomposition with vectors.
        flops: 12.0 * n * n * n + 100.0 * fem_dofs(t, n),
        driver: Driver {
            what,
            span,
            advice: "a shorter `run_length` (the modal track covers the run), a shorter \
                     geometry, or fewer `seats`"
                .into(),
        },
        parallel: false,
    }
}

/// A time simulation and its post-processing.
pub fn simulate(label: &str, sc: &ir::Scenario, track_rows: Option<Measured>) -> Estimate {
    let speed = sc.speed.unwrap_or(1.0).max(1e-3);
    let region = sc
        .track
        .as_ref()
        .map_or(0.0, |t| seats_of(t, track_rows) * spacing(t));
    let (d, mut span, shorter) =
        distance(sc, sc.geometry.as_ref().and_then(geometry_length), region);
    let quasi = sc.model == ir::Model::QuasiStatic;
    let dt = if quasi {
        0.1 / speed
    } else {
        sc.time_step.unwrap_or(DEFAULT_DT)
    };
    let duration = d / speed;
    let steps = duration / dt;
    let samples = match sc.simulation_frequency {
        Some(f) if !quasi => (duration * f).min(steps),
        _ => steps,
    };
    let (wheels, bodies, vdofs) = sc.vehicle.as_ref().map_or((1.0, 1.0, 2.0), |v| {
        let w: f64 = v.wheelsets.iter().map(|w| f64::from(w.wheels.max(1))).sum();
        let b = (v.bodies.len() + v.wheelsets.len()) as f64;
        (w, b, 2.0 * b)
    });
    let modes = match (&sc.track, sc.model) {
        (Some(_), ir::Model::Flexible | ir::Model::QuasiStatic) => sc.track_modes as f64,
        _ => 0.0,
    };
    let per_sample =
        8.0 * (2.0 + DOUBLES_PER_WHEEL_SAMPLE * wheels + DOUBLES_PER_BODY_SAMPLE * bodies);
    let bytes = per_sample * samples * 1.5;
    let per_step = 4.0 * vdofs * vdofs + 30.0 * modes * wheels + 200.0 * wheels;
    let what = format!(
        "{} time steps ({:.1} m at {:.1} km/h, step {} ms) recording {} samples",
        grouped(steps),
        d,
        speed * 3.6,
        crate::format::trimmed(dt * 1e3, 4),
        grouped(samples)
    );
    if sc.time_step.is_some_and(|t| t < DEFAULT_DT / 4.0) {
        span = sc.span_of("time_step");
    }
    let time_step_hint = if sc.time_step.is_some() {
        ", a larger `time_step`"
    } else {
        ""
    };
    Estimate {
        stage: label.to_string(),
        retained_bytes: bytes / 1.5,
        peak_bytes: bytes,
        flops: steps * per_step,
        driver: Driver {
            what,
            span,
            advice: format!(
                "{shorter}{time_step_hint} or a lower `simulation_frequency` (fewer recorded \
                 samples)"
            ),
        },
        parallel: true,
    }
}

/// What a Benkelman file holds, from a quick scan (see `budget::benkelman_size`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Measured {
    /// Distinct seat numbers (loaded and measured).
    pub seats: usize,
    /// Readings (data rows).
    pub points: usize,
}

/// What estimates read besides the stages: the size of a Benkelman file.
pub type Env = dyn Fn(&ir::DataFile) -> Option<Measured> + Sync;

/// The size of the Benkelman file a track reads, if it has one.
pub fn benkelman_rows(t: &ir::Track, env: &Env) -> Option<Measured> {
    match t.stiffness.as_ref().map(|s| &s.kind) {
        Some(ir::StiffnessKind::Benkelman { file, .. }) => env(file),
        _ => None,
    }
}

/// A stage whose cost does not grow with any declared size.
pub fn small(label: &str, span: Span) -> Estimate {
    Estimate {
        stage: label.to_string(),
        retained_bytes: 1e5,
        peak_bytes: 1e6,
        flops: 1e6,
        driver: Driver {
            what: "a fixed-size computation".into(),
            span,
            advice: String::new(),
        },
        parallel: false,
    }
}

/// A stage counted with the stages that read it (a measurement's data are sized with its
/// track and loop) or too small to count (a run's frame).
pub fn nothing(label: &str, span: Span) -> Estimate {
    Estimate {
        stage: label.to_string(),
        retained_bytes: 0.0,
        peak_bytes: 0.0,
        flops: 0.0,
        driver: Driver {
            what: "counted with the stages that read it".into(),
            span,
            advice: String::new(),
        },
        parallel: false,
    }
}

/// A loop: its base model's refits (deflection lines), or its co-simulations and the dynamic
/// loop's bounded prediction cache (wheel-load series).
pub fn closed_loop(l: &ir::ClosedLoop, env: &Env) -> Estimate {
    match &l.subject {
        ir::LoopSubject::Deflection { track: t } => {
            let mut e = track(t, benkelman_rows(t, env));
            e.stage = format!("loop {}", l.name);
            // Every candidate refits the model; the fits run one after another.
            e.flops *= (l.candidates.len() as f64 + 1.0) * (l.folds as f64 + 1.0);
            e
        }
        ir::LoopSubject::WheelLoad { scenario, .. } => {
            let rows = scenario.track.as_ref().and_then(|t| benkelman_rows(t, env));
            let mut e = simulate(&format!("loop {}", l.name), scenario, rows);
            e.peak_bytes += DYNAMIC_LOOP_CACHE_BYTES;
            // About a thousand co-simulations for a flat and a dip (session benchmarks).
            e.flops *= 1000.0;
            e.parallel = false;
            e
        }
    }
}

/// Peak memory of a list of estimates run as the runner does: every stage's retained result
/// stays until the end; the simulations run `threads` at a time.
pub fn peak_bytes(estimates: &[Estimate], threads: usize) -> f64 {
    let retained: f64 = estimates.iter().map(|e| e.retained_bytes).sum();
    let serial = estimates
        .iter()
        .filter(|e| !e.parallel)
        .map(|e| e.peak_bytes - e.retained_bytes)
        .fold(0.0, f64::max);
    let mut par: Vec<f64> = estimates
        .iter()
        .filter(|e| e.parallel)
        .map(|e| e.peak_bytes - e.retained_bytes)
        .collect();
    par.sort_by(|a, b| b.total_cmp(a));
    let parallel: f64 = par.iter().take(threads.max(1)).sum();
    BASE_BYTES + retained + serial.max(parallel)
}
