//! IR → stage graph: every scenario, study and loop of a file in one [`Graph`], so identical
//! stages are run once across all of them (one calibration per track, one condensation per
//! modal track and frame), and the [`Unit`]s that say which stages each declaration uses (its
//! report, its share of the manifest and its memory estimate are made from them).
//!
//! A run (a scenario, or one run of a study) is, in this order: its closed-form analyses, the
//! measurement and FEM track of its track, its geometry, its vehicle's modes, its frame, the
//! modal track and the simulation. A study's runs on one track with the same modal settings
//! share one modal track covering all their frames.

use super::closed_form::{ClosedFormOutput, ClosedFormStage};
use super::closed_loop::{LoopInputs, LoopOutput, LoopStage};
use super::dynamics::frame::{FrameSpec, PlannedGeometry};
use super::dynamics::{
    FrameOutput, FrameStage, ImpactConvergence, ImpactConvergenceStage, ModalTracks, SimulateStage,
    SimulationResult, TrackModesStage, TrackSettings, VehicleModesResult, VehicleModesStage,
};
use super::geometry::{extent, GeometryOutput, GeometryStage};
use super::stiffness::{Measurement, MeasurementStage, TrackOutput, TrackStage};
use super::trackside::{TracksideOutput, TracksideStage};
use super::Graph;
use crate::ir;
use crate::plan::{Handle, StageId};
use std::collections::HashMap;
use std::sync::Arc;

/// The stages of one run (a scenario, or one run of a study).
#[derive(Debug, Clone, Default)]
pub struct RunStages {
    /// Its closed-form analyses, in declaration order.
    pub closed_forms: Vec<Handle<ClosedFormOutput>>,
    /// The Benkelman data of its track.
    pub measurement: Option<Handle<Measurement>>,
    /// Its FEM track.
    pub track: Option<Handle<TrackOutput>>,
    /// Its geometry.
    pub geometry: Option<Handle<GeometryOutput>>,
    /// Its vehicle's modes.
    pub vehicle: Option<Handle<VehicleModesResult>>,
    /// Its frame.
    pub frame: Option<Handle<FrameOutput>>,
    /// Its modal track.
    pub track_modes: Option<Handle<ModalTracks>>,
    /// Its simulation.
    pub simulate: Option<Handle<SimulationResult>>,
    /// Its raw-impact convergence ladder (`impact_convergence`).
    pub impact: Option<Handle<ImpactConvergence>>,
}

impl RunStages {
    /// The stages in run order.
    pub fn ids(&self) -> Vec<StageId> {
        let mut v: Vec<StageId> = self.closed_forms.iter().map(|h| h.id()).collect();
        v.extend(self.measurement.map(Handle::id));
        v.extend(self.track.map(Handle::id));
        v.extend(self.geometry.map(Handle::id));
        v.extend(self.vehicle.map(Handle::id));
        v.extend(self.frame.map(Handle::id));
        v.extend(self.track_modes.map(Handle::id));
        v.extend(self.simulate.map(Handle::id));
        v.extend(self.impact.map(Handle::id));
        v
    }
}

/// One declaration of a file that the bundle reports on, with the stages it uses.
#[derive(Debug)]
pub enum Unit<'m> {
    /// A scenario.
    Scenario {
        /// The scenario.
        scenario: &'m ir::Scenario,
        /// Its stages.
        stages: RunStages,
    },
    /// A study.
    Study {
        /// The study.
        study: &'m ir::Study,
        /// Its runs in declaration order: (run, its stages).
        runs: Vec<(&'m ir::StudyRun, RunStages)>,
    },
    /// A loop.
    Loop {
        /// The loop.
        l: &'m ir::ClosedLoop,
        /// Its stage.
        stage: Handle<LoopOutput>,
    },
    /// A trackside strain-gauge array.
    Trackside {
        /// The block.
        t: &'m ir::Trackside,
        /// Its stage.
        stage: Handle<TracksideOutput>,
    },
}

impl Unit<'_> {
    /// The declaration's name.
    pub fn name(&self) -> &str {
        match self {
            Unit::Scenario { scenario, .. } => &scenario.name,
            Unit::Study { study, .. } => &study.name,
            Unit::Loop { l, .. } => &l.name,
            Unit::Trackside { t, .. } => &t.name,
        }
    }
}

/// The graph of a file and its units (scenarios first, then studies, loops and trackside
/// arrays, each in declaration order).
pub struct FileGraph<'m> {
    /// The file's name (its stem).
    pub name: String,
    /// Every stage.
    pub graph: Graph,
    /// The declarations reported on.
    pub units: Vec<Unit<'m>>,
}

impl FileGraph<'_> {
    /// The stages unit `u` uses, each once, in the order it uses them (a run's stages in
    /// run order; a loop's stage after everything it reads).
    pub fn ids(&self, u: &Unit<'_>) -> Vec<StageId> {
        let raw: Vec<StageId> = match u {
            Unit::Scenario { stages, .. } => stages.ids(),
            Unit::Study { runs, .. } => runs.iter().flat_map(|(_, s)| s.ids()).collect(),
            Unit::Loop { stage, .. } => self.graph.closure(&[stage.id()]),
            Unit::Trackside { stage, .. } => vec![stage.id()],
        };
        let mut seen = std::collections::BTreeSet::new();
        raw.into_iter().filter(|i| seen.insert(*i)).collect()
    }
}

/// Builds the graph; remembers the planned extent of every geometry it has seen (a study
/// reads the same files in many runs).
#[derive(Default)]
struct Builder {
    graph: Graph,
    extents: HashMap<String, PlannedGeometry>,
}

impl Builder {
    fn planned(&mut self, g: Option<&ir::Geometry>) -> PlannedGeometry {
        let Some(g) = g else {
            return PlannedGeometry::None;
        };
        let key = serde_json::to_string(g).unwrap_or_default();
        *self
            .extents
            .entry(key)
            .or_insert_with(|| extent(g).map_or(PlannedGeometry::Unknown, PlannedGeometry::Known))
    }

    /// A run's stages up to its frame.
    fn base(&mut self, sc: &ir::Scenario, with_closed_forms: bool) -> RunStages {
        let mut r = RunStages::default();
        if with_closed_forms {
            for a in &sc.analyses {
                r.closed_forms.push(self.graph.add(ClosedFormStage {
                    analysis: a.clone(),
                    scenario: sc.name.clone(),
                }));
            }
        }
        let dynamic = matches!(
            sc.model,
            ir::Model::Rigid | ir::Model::QuasiStatic | ir::Model::Flexible
        );
        if let Some(t) = &sc.track {
            r.measurement = MeasurementStage::of(t).map(|m| self.graph.add(m));
            r.track = Some(
                self.graph
                    .add(TrackStage::new(t, sc.wheel_load, r.measurement)),
            );
        }
        if let Some(g) = &sc.geometry {
            r.geometry = Some(self.graph.add(GeometryStage::new(g, &sc.name)));
        }
        if !dynamic {
            return r;
        }
        if with_closed_forms {
            if let Some(v) = &sc.vehicle {
                r.vehicle = Some(self.graph.add(VehicleModesStage { vehicle: v.clone() }));
            }
        }
        let flexible = sc.model != ir::Model::Rigid;
        let geometry = self.planned(sc.geometry.as_ref());
        let track = match (&sc.track, r.track) {
            (Some(t), Some(h)) if flexible => Some((h, t.name.clone(), t.span)),
            _ => None,
        };
        r.frame = Some(self.graph.add(FrameStage {
            spec: FrameSpec::of(sc),
            vehicle: sc.vehicle.clone(),
            geometry,
            track_position: sc.track_position,
            track,
            flexible,
        }));
        r
    }

    /// The modal track of the runs `group` (all on one track with the same modal settings).
    fn track_modes(
        &mut self,
        group: &[(&ir::Scenario, &RunStages)],
    ) -> Option<Handle<ModalTracks>> {
        let (first, stages) = group.first()?;
        let t = first.track.as_ref()?;
        let frames = group
            .iter()
            .filter_map(|(sc, r)| r.frame.map(|f| (sc.track_position, f)))
            .collect();
        Some(self.graph.add(TrackModesStage {
            track_ir: t.clone(),
            track: stages.track?,
            frames,
            settings: TrackSettings::of(first),
            first: Arc::new((*first).clone()),
        }))
    }

    /// The simulation of a run.
    fn simulate(&mut self, sc: &ir::Scenario, r: &mut RunStages, keep_signals: bool) {
        if let Some(frame) = r.frame {
            r.simulate = Some(self.graph.add(SimulateStage {
                scenario: Arc::new(sc.clone()),
                keep_signals,
                geometry: r.geometry,
                frame,
                track_modes: r.track_modes,
            }));
        }
    }

    fn needs_modes(sc: &ir::Scenario, r: &RunStages) -> bool {
        r.frame.is_some() && r.track.is_some() && sc.model != ir::Model::Rigid
    }

    /// Every stage of a scenario.
    fn scenario(&mut self, sc: &ir::Scenario) -> RunStages {
        let mut r = self.base(sc, true);
        if Self::needs_modes(sc, &r) {
            r.track_modes = self.track_modes(&[(sc, &r)]);
        }
        self.simulate(sc, &mut r, true);
        if let (true, Some(track), Some(frame)) = (
            sc.reports.contains(&ir::Report::ImpactConvergence),
            r.track,
            r.frame,
        ) {
            r.impact = Some(self.graph.add(ImpactConvergenceStage {
                scenario: Arc::new(sc.clone()),
                track,
                frame,
                geometry: r.geometry,
            }));
        }
        r
    }

    /// Every stage of a study: its runs' stages up to their frames, one modal track per
    /// track and modal settings, then the simulations (which keep no signals).
    fn study(&mut self, st: &ir::Study) -> Vec<RunStages> {
        let mut runs: Vec<RunStages> = st
            .runs
            .iter()
            .map(|run| self.base(&run.scenario, true))
            .collect();
        let mut groups: Vec<((StageId, TrackSettings), Vec<usize>)> = Vec::new();
        for (i, (run, r)) in st.runs.iter().zip(&runs).enumerate() {
            let sc = &run.scenario;
            let (Some(t), true) = (r.track, Self::needs_modes(sc, r)) else {
                continue;
            };
            let key = (t.id(), TrackSettings::of(sc));
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1.push(i),
                None => groups.push((key, vec![i])),
            }
        }
        for (_, members) in &groups {
            let group: Vec<(&ir::Scenario, &RunStages)> = members
                .iter()
                .map(|&i| (&st.runs[i].scenario, &runs[i]))
                .collect();
            let tm = self.track_modes(&group);
            for &i in members {
                runs[i].track_modes = tm;
            }
        }
        for (run, r) in st.runs.iter().zip(runs.iter_mut()) {
            self.simulate(&run.scenario, r, false);
        }
        runs
    }

    /// The stage of a loop and the stages it reads.
    fn closed_loop(&mut self, l: &ir::ClosedLoop) -> Option<Handle<LoopOutput>> {
        let inputs = match &l.subject {
            ir::LoopSubject::Deflection { track } => LoopInputs::Deflection {
                measurement: MeasurementStage::of(track).map(|m| self.graph.add(m)),
            },
            ir::LoopSubject::WheelLoad { scenario, .. } => {
                let mut r = self.base(scenario, false);
                if Self::needs_modes(scenario, &r) {
                    r.track_modes = self.track_modes(&[(scenario, &r)]);
                }
                LoopInputs::WheelLoad {
                    geometry: r.geometry,
                    frame: r.frame?,
                    track_modes: r.track_modes,
                }
            }
        };
        Some(self.graph.add(LoopStage {
            l: l.clone(),
            inputs,
        }))
    }
}

/// The graph of every scenario, study and loop of `module`.
pub fn build_graph(module: &ir::Module) -> FileGraph<'_> {
    let name = std::path::Path::new(&module.file)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scenario")
        .to_string();
    let mut b = Builder::default();
    let mut units = Vec::new();
    for sc in &module.scenarios {
        let stages = b.scenario(sc);
        units.push(Unit::Scenario {
            scenario: sc,
            stages,
        });
    }
    for st in &module.studies {
        let runs = b.study(st);
        units.push(Unit::Study {
            study: st,
            runs: st.runs.iter().zip(runs).collect(),
        });
    }
    for l in &module.loops {
        if let Some(stage) = b.closed_loop(l) {
            units.push(Unit::Loop { l, stage });
        }
    }
    for t in &module.tracksides {
        let stage = b.graph.add(TracksideStage { t: t.clone() });
        units.push(Unit::Trackside { t, stage });
    }
    FileGraph {
        name,
        graph: b.graph,
        units,
    }
}

/// The graph of one scenario alone.
pub fn plan_scenario(sc: &ir::Scenario) -> FileGraph<'_> {
    let mut b = Builder::default();
    let stages = b.scenario(sc);
    FileGraph {
        name: sc.name.clone(),
        graph: b.graph,
        units: vec![Unit::Scenario {
            scenario: sc,
            stages,
        }],
    }
}

/// The graph of one study alone.
pub fn plan_study(st: &ir::Study) -> FileGraph<'_> {
    let mut b = Builder::default();
    let runs = b.study(st);
    FileGraph {
        name: st.name.clone(),
        graph: b.graph,
        units: vec![Unit::Study {
            study: st,
            runs: st.runs.iter().zip(runs).collect(),
        }],
    }
}
