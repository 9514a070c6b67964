//! Building plans from checked scenarios and studies.

use super::hash::StageHasher;
use super::{Plan, Stage, StageId, StageKind};
use crate::input::InputKind;
use crate::ir;

/// Hash of a data file's bytes, streamed under the rules every input file is read by, or of
/// the reason it cannot be read (so a bad file still plans; the stage that reads it reports
/// the error with its span).
fn file_hash(f: &ir::DataFile) -> (String, String) {
    let kind = InputKind::data("a data file");
    let sha = match crate::input::sha256(&f.path, kind) {
        Ok((hex, _)) => hex,
        Err(e) => format!("unreadable:{}", e.predicate(kind)),
    };
    (f.written.clone(), sha)
}

/// Every data file a geometry tree reads, in tree order.
fn geometry_files(g: &ir::Geometry, out: &mut Vec<(String, String)>) {
    match &g.kind {
        ir::GeometryKind::Wagon { file, .. } | ir::GeometryKind::Excitation { file } => {
            out.push(file_hash(file))
        }
        ir::GeometryKind::Psd { .. } => {}
        ir::GeometryKind::ScaleSd { source, .. }
        | ir::GeometryKind::Cut { source, .. }
        | ir::GeometryKind::Ramp { source, .. } => geometry_files(source, out),
        ir::GeometryKind::Sum(parts) => parts.iter().for_each(|p| geometry_files(p, out)),
    }
}

/// Assembles a stage: hashes kind tag, payload, files and input hashes.
fn stage<T: serde::Serialize>(
    plan: &Plan,
    label: String,
    kind: StageKind,
    payload: &T,
    inputs: Vec<StageId>,
    files: Vec<(String, String)>,
    span: crate::syntax::Span,
) -> Stage {
    let mut h = StageHasher::new(kind.tag());
    h.value(payload);
    for (path, sha) in &files {
        h.text(path);
        h.text(sha);
    }
    for &i in &inputs {
        h.text(&plan.stages[i].hash);
    }
    Stage {
        label,
        kind,
        inputs,
        files,
        hash: h.finish(),
        span,
    }
}

fn push_track(plan: &mut Plan, track: &ir::Track) -> StageId {
    let mut files = Vec::new();
    if let Some(ir::StiffnessSource {
        kind: ir::StiffnessKind::Benkelman { file, .. },
        ..
    }) = &track.stiffness
    {
        files.push(file_hash(file));
    }
    let s = stage(
        plan,
        format!("track {}", track.name),
        StageKind::Track(track.clone()),
        track,
        vec![],
        files,
        track.span,
    );
    plan.push(s)
}

fn push_geometry(plan: &mut Plan, name: &str, g: &ir::Geometry) -> StageId {
    let mut files = Vec::new();
    geometry_files(g, &mut files);
    let s = stage(
        plan,
        format!("geometry {name}"),
        StageKind::Geometry(g.clone()),
        g,
        vec![],
        files,
        g.span,
    );
    plan.push(s)
}

/// Adds a scenario's stages to `plan`; returns the id of its simulation stage, if any.
fn add_scenario(plan: &mut Plan, sc: &ir::Scenario) -> Option<StageId> {
    for a in &sc.analyses {
        let s = stage(
            plan,
            format!("{} {}", sc.name, a.name),
            StageKind::ClosedForm(a.clone()),
            a,
            vec![],
            vec![],
            a.span,
        );
        plan.push(s);
    }
    let dynamic = matches!(
        sc.model,
        ir::Model::Rigid | ir::Model::QuasiStatic | ir::Model::Flexible
    );
    let track = sc.track.as_ref().map(|t| push_track(plan, t));
    let geometry = sc
        .geometry
        .as_ref()
        .map(|g| push_geometry(plan, &sc.name, g));
    if let Some(v) = sc.vehicle.as_ref().filter(|_| dynamic) {
        let s = stage(
            plan,
            format!("vehicle {}", v.name),
            StageKind::VehicleModes(v.clone()),
            v,
            vec![],
            vec![],
            v.span,
        );
        plan.push(s);
    }
    if !dynamic {
        return None;
    }
    let mut inputs = Vec::new();
    if let (Some(t), true) = (track, sc.model != ir::Model::Rigid) {
        let payload = (sc.track_modes, sc.modal_damping);
        let s = stage(
            plan,
            format!("modes {} ({} modes)", sc.name, sc.track_modes),
            StageKind::TrackModes {
                modes: sc.track_modes,
                damping: sc.modal_damping,
            },
            &payload,
            vec![t],
            vec![],
            sc.span,
        );
        inputs.push(plan.push(s));
    }
    if let Some(g) = geometry {
        inputs.push(g);
    }
    let s = stage(
        plan,
        format!("simulate {}", sc.name),
        StageKind::Simulate(Box::new(sc.clone())),
        sc,
        inputs,
        vec![],
        sc.span,
    );
    Some(plan.push(s))
}

/// The plan of one scenario.
pub fn plan_scenario(sc: &ir::Scenario) -> Plan {
    let mut plan = Plan {
        name: sc.name.clone(),
        ..Plan::default()
    };
    add_scenario(&mut plan, sc);
    plan
}

/// The plan of a study: every run's stages, shared where their hashes agree.
pub fn plan_study(st: &ir::Study) -> Plan {
    let mut plan = Plan {
        name: st.name.clone(),
        ..Plan::default()
    };
    for run in &st.runs {
        if let Some(id) = add_scenario(&mut plan, &run.scenario) {
            plan.runs.push((run.code.clone(), id));
        }
    }
    plan
}
