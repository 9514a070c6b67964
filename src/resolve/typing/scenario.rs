//! `scenario` blocks and their wheel defects.

use super::analysis::{analysis, ANALYSES};
use super::{choice, decl_span, geometry, list, record, track, vehicle, Cx, Fields};
use crate::diag::Diagnostic;
use crate::ir::{flat_schema as fl, scenario_schema as sc};
use crate::ir::{
    Analysis, DlfDefinition, Model, Report, Scenario, TrackCondensation, TrackDamping, TrackSolver,
    WheelFlat,
};
use crate::resolve::value::{Record, VKind, Value};

/// The `reports` list, without duplicates.
pub(super) fn reports(cx: &mut Cx<'_>, f: &mut Fields<'_>) -> Option<Vec<Report>> {
    let Some(v) = f.value(cx, &sc::REPORTS) else {
        return Some(Vec::new());
    };
    let items = list(cx, v, sc::REPORTS.name)?;
    let mut out = Vec::new();
    let mut ok = true;
    for i in &items {
        match choice::<Report>(cx, i, sc::REPORTS.name) {
            Some(r) if !out.contains(&r) => out.push(r),
            Some(_) => {}
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// The analysis blocks nested in a scenario, marked as read; `None` when one is invalid.
fn analyses(cx: &mut Cx<'_>, f: &mut Fields<'_>, rec: &Record) -> (Option<Vec<Analysis>>, usize) {
    let mut out = Vec::new();
    let mut blocks = 0usize;
    let mut ok = true;
    for field in &rec.fields {
        if let VKind::Record(r) = &field.value.kind {
            if ANALYSES.contains(&r.kind.as_str()) {
                blocks += 1;
                f.mark(&field.key);
                match analysis(cx, r) {
                    Some(a) => out.push(a),
                    None => ok = false,
                }
            }
        }
    }
    f.suggest_also(ANALYSES);
    (ok.then_some(out), blocks)
}

/// The model a scenario runs when `model` is not written.
fn implied_model(has_vehicle: bool, has_track: bool) -> Model {
    if has_vehicle {
        Model::Flexible
    } else if has_track {
        Model::Static
    } else {
        Model::ClosedForm
    }
}

/// A `scenario` block.
pub(crate) fn scenario(cx: &mut Cx<'_>, rec: &Record) -> Option<Scenario> {
    let mut f = Fields::of(rec, &sc::BLOCK);
    let veh = match f.value(cx, &sc::VEHICLE) {
        None => Some(None),
        Some(v) => record(cx, v, "vehicle", "vehicle")
            .and_then(|r| vehicle(cx, r))
            .map(Some),
    };
    let trk = match f.value(cx, &sc::TRACK) {
        None => Some(None),
        Some(v) => record(cx, v, "track", "track")
            .and_then(|r| track(cx, r))
            .map(Some),
    };
    let geo = match f.value(cx, &sc::GEOMETRY) {
        None => Some(None),
        Some(v) => geometry(cx, v, "geometry").map(Some),
    };
    let speed = f.quantity_opt(cx, &sc::SPEED);
    let wheel_load = f.quantity_opt(cx, &sc::WHEEL_LOAD);
    let model = f.choice_opt::<Model>(cx, &sc::MODEL);
    let modes = f.whole(cx, &sc::TRACK_MODES);
    let zeta = f.quantity(cx, &sc::MODAL_DAMPING);
    let solver = f.choice_opt::<TrackSolver>(cx, &sc::TRACK_SOLVER);
    let up_to = f.quantity_opt(cx, &sc::TRACK_MODES_UP_TO);
    let condensation = f.choice_opt::<TrackCondensation>(cx, &sc::TRACK_CONDENSATION);
    let damping = f.choice_opt::<TrackDamping>(cx, &sc::TRACK_DAMPING);
    let dt = f.quantity_opt(cx, &sc::TIME_STEP);
    let fs = f.quantity_opt(cx, &sc::SIMULATION_FREQUENCY);
    let fc = f.quantity(cx, &sc::FILTER_CUTOFF);
    let order = f.whole(cx, &sc::FILTER_ORDER);
    let dlf = f.choice::<DlfDefinition>(cx, &sc::DLF);
    let pos = f.quantity(cx, &sc::TRACK_POSITION);
    let run = f.quantity_opt(cx, &sc::RUN_LENGTH);
    let reps = reports(cx, &mut f);
    let defects = match f.value(cx, &sc::WHEEL_DEFECTS) {
        None => Some(Vec::new()),
        Some(v) => wheel_defects(cx, v),
    };
    let reference = match f.value(cx, &sc::REFERENCE) {
        None => Some(None),
        Some(v) => super::printed_case(cx, v, sc::REFERENCE.name).map(Some),
    };
    let (analyses, analysis_blocks) = analyses(cx, &mut f, rec);
    let field_spans = f.finish(cx);
    let (veh, trk, geo, speed, model) = (veh?, trk?, geo?, speed?, model?);
    let model = model.unwrap_or_else(|| implied_model(veh.is_some(), trk.is_some()));
    let parts = Parts {
        has_vehicle: veh.is_some(),
        has_track: trk.is_some(),
        has_speed: speed.is_some(),
        analyses: analysis_blocks,
    };
    let complete = complete(cx, rec, model, &parts);
    let analyses = analyses?;
    if !complete {
        return None;
    }
    // Model 3 runs at crawling speed: 1 m/s unless stated (§5.4).
    let speed = match (model, speed) {
        (Model::QuasiStatic, None) => Some(1.0),
        (_, s) => s,
    };
    let scenario = Scenario {
        name: rec.name.clone().unwrap_or_default(),
        model,
        vehicle: veh,
        track: trk,
        geometry: geo,
        speed,
        wheel_load: wheel_load?,
        track_modes: usize::try_from(modes?).ok()?,
        modal_damping: zeta?,
        track_solver: solver?.unwrap_or(TrackSolver::Modal),
        track_modes_up_to: up_to?,
        track_condensation: condensation?.unwrap_or(TrackCondensation::Seats),
        track_damping: damping?,
        time_step: dt?,
        simulation_frequency: fs?,
        filter_cutoff: fc?,
        filter_order: usize::try_from(order?).ok()?,
        dlf: dlf?,
        track_position: pos?,
        run_length: run?,
        reports: reps?,
        analyses,
        wheel_defects: defects?,
        reference: reference?,
        span: decl_span(rec),
        field_spans,
    };
    super::track_dynamics::check(cx, &scenario).then_some(scenario)
}

/// What a scenario declares, for the checks of what its model needs.
struct Parts {
    has_vehicle: bool,
    has_track: bool,
    has_speed: bool,
    analyses: usize,
}

/// Whether the scenario has what `model` needs; reports each missing part.
fn complete(cx: &mut Cx<'_>, rec: &Record, model: Model, parts: &Parts) -> bool {
    use crate::ir::schema::Symbolic;
    let model_name = model.symbol();
    let need = |cx: &mut Cx<'_>, key: &str, example: &str| {
        cx.err(
            Diagnostic::error(
                "missing_field",
                format!("{} has no `{key}`", rec.describe()),
            )
            .with_label(
                rec.span,
                format!("`{key}` is required for model = {model_name}"),
            )
            .with_help(format!("add `{key} = {example}`")),
        );
    };
    let mut ok = true;
    let needs_vehicle = matches!(model, Model::Rigid | Model::QuasiStatic | Model::Flexible);
    let needs_track = matches!(model, Model::Static | Model::QuasiStatic | Model::Flexible);
    if needs_vehicle && !parts.has_vehicle {
        need(cx, sc::VEHICLE.name, sc::VEHICLE.example);
        ok = false;
    }
    if needs_track && !parts.has_track {
        need(cx, sc::TRACK.name, sc::TRACK.example);
        ok = false;
    }
    if matches!(model, Model::Rigid | Model::Flexible) && !parts.has_speed {
        need(cx, sc::SPEED.name, sc::SPEED.example);
        ok = false;
    }
    if model == Model::ClosedForm && parts.analyses == 0 {
        cx.err(
            Diagnostic::error(
                "missing_field",
                format!("{} has nothing to compute", rec.describe()),
            )
            .with_label(rec.span, "no vehicle, no track, no analysis")
            .with_help("add `vehicle` and `track` for a simulation, or an analysis block such as `zimmermann { … }`"),
        );
        ok = false;
    }
    ok
}

/// `wheel_defects = [flat(wheel = "ws1.right", depth = 0.6 mm, start = 0.4 m), …]`.
fn wheel_defects(cx: &mut Cx<'_>, v: &Value) -> Option<Vec<WheelFlat>> {
    let items = list(cx, v, "wheel_defects")?;
    let mut out = Vec::with_capacity(items.len());
    let mut ok = true;
    for i in &items {
        let call = match &i.kind {
            VKind::Call(c) if c.func == "flat" => c,
            VKind::Error => {
                ok = false;
                continue;
            }
            _ => {
                cx.err(
                    Diagnostic::error(
                        "wrong_type",
                        format!("a wheel defect must be a `flat(…)`, found {}", i.describe()),
                    )
                    .with_label(i.span, format!("this is {}", i.describe()))
                    .with_help(
                        "write `wheel_defects = [flat(wheel = \"ws1.right\", depth = 0.6 mm)]`",
                    ),
                );
                ok = false;
                continue;
            }
        };
        let rec = call.as_record();
        let mut f = Fields::of(&rec, &fl::BLOCK);
        let wheel = f.text(cx, &fl::WHEEL);
        let depth = f.quantity(cx, &fl::DEPTH);
        let start = f.quantity(cx, &fl::START);
        let field_spans = f.finish(cx);
        match (wheel, depth, start) {
            (Some(wheel), Some(depth), Some(start)) => out.push(WheelFlat {
                wheel,
                depth,
                start,
                span: call.span,
                field_spans,
            }),
            _ => ok = false,
        }
    }
    ok.then_some(out)
}
