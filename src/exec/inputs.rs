//! The data files of checked modules, read as the stages read them, so `dvti check` reports
//! every problem `dvti run` would find in them, with the same diagnostics.
//!
//! Each file is read with the reading half of the stage that uses it (nothing is solved):
//! Benkelman deflection lines through [`stiffness::benkelman::read`] (the reader, the load
//! level, the degenerate-data checks, the FEM crate's point validation and the fit to the
//! declared section), wagon exports and excitation tables through the geometry stage's
//! readers, wheel-load series through [`read_wheel_load`]. Files reached only through a study
//! level or a `loop` block are read as well, and so are the strain records and allocations of
//! `trackside` blocks. A file used twice in the same way (every run of a
//! study on one track) is read once.
//!
//! Values the stages would adjust and that are known once the data are read are warnings here
//! too: a loop with more folds than its section has seats, and (with a declared `run_length`)
//! more track modes than the modal track can have.

use super::dynamics::frame::run_frame;
use super::dynamics::track::spacing_of;
use super::dynamics::vehicle::convert;
use super::geometry::files::{read_excitation_file, read_wagon_file};
use super::stiffness;
use super::{ExecError, StageCtx};
use crate::data::read_wheel_load;
use crate::diag::Diagnostic;
use crate::ir::{self, DataFile, Geometry, GeometryKind, LoopSubject, StiffnessKind};
use std::collections::BTreeMap;

/// What reading the data files found.
#[derive(Debug, Default)]
pub struct InputCheck {
    /// Problems `dvti run` would stop at, in declaration order.
    pub errors: Vec<ExecError>,
    /// Values `dvti run` would adjust once the data are known (a loop with more folds than
    /// its section has seats), labelled at the field.
    pub warnings: Vec<Diagnostic>,
}

/// Reads every data file `modules` name.
pub fn check_inputs(modules: &[ir::Module]) -> InputCheck {
    let mut c = Inputs::default();
    for m in modules {
        c.module(m);
    }
    InputCheck {
        errors: c.errors,
        warnings: c.warnings,
    }
}

/// The files read so far (one key per file and use, with the section's seat count of a
/// Benkelman file that read cleanly) and what was found.
#[derive(Default)]
struct Inputs {
    seen: BTreeMap<String, Option<usize>>,
    errors: Vec<ExecError>,
    warnings: Vec<Diagnostic>,
}

impl Inputs {
    fn module(&mut self, m: &ir::Module) {
        for t in &m.tracks {
            self.track(t);
        }
        for g in &m.geometries {
            self.geometry(&g.geometry);
        }
        for sc in &m.scenarios {
            self.scenario(sc);
        }
        for st in &m.studies {
            self.study(st);
        }
        for l in &m.loops {
            match &l.subject {
                LoopSubject::Deflection { track } => {
                    if let Some(seats) = self.track(track) {
                        let w = super::closed_loop::run::folds_warning(l, seats);
                        self.warnings.extend(w);
                    }
                }
                LoopSubject::WheelLoad {
                    scenario,
                    file,
                    wheel,
                    filtered,
                    ..
                } => {
                    self.scenario(scenario);
                    self.wheel_load(file, wheel, *filtered);
                }
            }
        }
        for t in &m.tracksides {
            for r in &t.records {
                let key = format!("strain:{}:{}", r.file.from_root, r.allocation.from_root);
                if self.seen.insert(key, None).is_none() {
                    if let Err(e) = super::trackside::read(r) {
                        self.errors.push(e);
                    }
                }
            }
            for v in &t.vibration {
                let key = format!("vibration:{}:{:?}", v.file.from_root, v.hammer);
                if self.seen.insert(key, None).is_none() {
                    let read = crate::data::vibration::read_vibration_record(
                        &v.file.path,
                        v.hammer.as_deref(),
                    );
                    if let Err(e) = read {
                        self.errors.push(e.into());
                    }
                }
            }
        }
    }

    fn scenario(&mut self, sc: &ir::Scenario) {
        self.scenario_with(sc, true);
    }

    fn study(&mut self, st: &ir::Study) {
        self.scenario(&st.base);
        for level in &st.geometries {
            self.geometry(&level.geometry);
        }
        // A stiffness level calibrates on the base track, as its runs do.
        if let Some(base) = &st.base.track {
            for level in &st.stiffnesses {
                let mut t = base.clone();
                t.stiffness = Some(level.stiffness.clone());
                self.track(&t);
            }
        }
        for run in &st.runs {
            self.scenario_with(&run.scenario, false);
        }
    }

    /// Reads a scenario's files; `modes`: also warn when its `track_modes` cannot be
    /// honoured (for declared scenarios and study bases, not for every run of a study).
    fn scenario_with(&mut self, sc: &ir::Scenario, modes: bool) {
        let mut region_seats = None;
        if let Some(t) = &sc.track {
            let from_file = self.track(t);
            let section = t.seats.or(from_file).or(match &t.spacing {
                ir::Spacing::Bays(b) => Some(b.len() + 1),
                ir::Spacing::Uniform(_) => None,
            });
            region_seats = section.map(|n| n + 2 * t.boundary_seats);
        }
        if let Some(g) = &sc.geometry {
            self.geometry(g);
        }
        let warning = region_seats
            .filter(|_| modes)
            .and_then(|n| too_many_modes(sc, n));
        if let Some(w) = warning {
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
        }
    }

    /// Records a problem once (two uses of a bad file fail the same way).
    fn error(&mut self, e: ExecError) {
        let text = e.to_string();
        if !self.errors.iter().any(|x| x.to_string() == text) {
            self.errors.push(e);
        }
    }

    /// `true` the first time `key` is seen.
    fn first(&mut self, key: String) -> bool {
        self.seen.insert(key, None).is_none()
    }

    /// Reads the track's Benkelman file (once for each file, load level and section); the
    /// number of section seats the file spans when it reads cleanly.
    fn track(&mut self, t: &ir::Track) -> Option<usize> {
        let Some(StiffnessKind::Benkelman { file, wheel_load }) =
            t.stiffness.as_ref().map(|s| &s.kind)
        else {
            return None;
        };
        // What the reading depends on: the file, the load level and the declared section.
        let key = format!(
            "benkelman {} {wheel_load:?} {:?} {:?}",
            file.path.display(),
            t.seats,
            t.spacing
        );
        if let Some(seats) = self.seen.get(&key) {
            return *seats;
        }
        let seats = match stiffness::benkelman::read(file, *wheel_load, t, &mut StageCtx::default())
        {
            Ok(m) => Some(m.data.n_rail_seats()),
            Err(e) => {
                self.error(e);
                None
            }
        };
        self.seen.insert(key, seats);
        seats
    }

    fn geometry(&mut self, g: &Geometry) {
        match &g.kind {
            GeometryKind::Psd { .. } => {}
            GeometryKind::Wagon { file, .. } => {
                if self.first(format!("wagon {}", file.path.display())) {
                    if let Err(e) = read_wagon_file(file) {
                        self.error(e);
                    }
                }
            }
            GeometryKind::Excitation { file } => {
                if self.first(format!("excitation {}", file.path.display())) {
                    if let Err(e) = read_excitation_file(file) {
                        self.error(e);
                    }
                }
            }
            GeometryKind::ScaleSd { source, .. }
            | GeometryKind::Cut { source, .. }
            | GeometryKind::Ramp { source, .. } => self.geometry(source),
            GeometryKind::Sum(parts) => {
                for p in parts {
                    self.geometry(p);
                }
            }
        }
    }

    fn wheel_load(&mut self, file: &DataFile, wheel: &str, filtered: bool) {
        let key = format!("wheel load {} {wheel} {filtered}", file.path.display());
        if self.first(key) {
            if let Err(e) = read_wheel_load(&file.path, wheel, filtered) {
                self.error(e.into());
            }
        }
    }
}

/// The check-time form of the modal stage's "fewer track modes" warning: with a declared
/// `run_length`, the run frame (the stage's own [`run_frame`]) fixes the rail the modal track
/// covers, so its seat count, and with it the number of modes (one per seat), has an upper
/// bound: the uniform seats over that rail plus the region's `region_seats`. A `track_modes`
/// above it is certain to be cut down when the scenario runs.
fn too_many_modes(sc: &ir::Scenario, region_seats: usize) -> Option<Diagnostic> {
    if !matches!(sc.model, ir::Model::Flexible | ir::Model::QuasiStatic) {
        return None;
    }
    sc.run_length?;
    let (v, t) = (sc.vehicle.as_ref()?, sc.track.as_ref()?);
    let wheels = convert(v).ok()?.wheel_extent();
    let frame = run_frame(sc, wheels, None, None).ok()?;
    let spacing = spacing_of(t);
    let rail = frame.track_range.1 - frame.track_range.0;
    let bound = (rail / spacing).ceil() as usize + 3 + region_seats;
    (sc.track_modes > bound).then(|| {
        Diagnostic::warning(
            "clamped",
            format!(
                "scenario `{}` asks for {} track modes, but its modal track has at most {bound} \
                 seats ({:.1} m of rail at {} m spacing around the run, plus the track's \
                 {region_seats} seats), one mode per seat; `dvti run` will use fewer",
                sc.name,
                sc.track_modes,
                rail,
                crate::format::significant(spacing, 4)
            ),
        )
        .with_label(sc.span_of("track_modes"), format!("more than {bound}"))
        .with_help(format!(
            "write `track_modes = {bound}` or fewer (the run reports the exact count)"
        ))
    })
}
