//! `scenario` and `study` blocks.

use super::analysis::{analysis, ANALYSES};
use super::{count, decl_span, geometry, list, num_list, record, stiffness_source, symbol};
use super::{track, vehicle, Cx, Fields, Limit};
use crate::diag::Diagnostic;
use crate::ir::{
    GeometryLevel, Model, Report, Scenario, SpeedLevel, StiffnessLevel, Study, StudyRun, WheelFlat,
};
use crate::resolve::builtins::MODELS;
use crate::resolve::value::{Record, VKind, Value};
use crate::syntax::Span;
use crate::units::Dim;

fn reports(cx: &mut Cx<'_>, v: &Value) -> Option<Vec<Report>> {
    let names: Vec<&'static str> = Report::ALL.iter().map(|(n, _)| *n).collect();
    let items = list(cx, v, "reports")?;
    let mut out = Vec::new();
    let mut ok = true;
    for i in &items {
        match symbol(cx, i, "reports", &names) {
            Some(n) => {
                let r = Report::ALL.iter().find(|(k, _)| *k == n).map(|(_, r)| *r);
                if let Some(r) = r {
                    if !out.contains(&r) {
                        out.push(r);
                    }
                }
            }
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// A `scenario` block.
pub(crate) fn scenario(cx: &mut Cx<'_>, rec: &Record) -> Option<Scenario> {
    let mut f = Fields::new(rec);
    let veh = match f.opt("vehicle") {
        None => Some(None),
        Some(v) => record(cx, v, "vehicle", "vehicle")
            .and_then(|r| vehicle(cx, r))
            .map(Some),
    };
    let trk = match f.opt("track") {
        None => Some(None),
        Some(v) => record(cx, v, "track", "track")
            .and_then(|r| track(cx, r))
            .map(Some),
    };
    let geo = match f.opt("geometry") {
        None => Some(None),
        Some(v) => geometry(cx, v, "geometry").map(Some),
    };
    let speed = f.opt_num(cx, "speed", Dim::SPEED, Limit::Positive, "160 km/h");
    let wheel_load = f.opt_num(cx, "wheel_load", Dim::FORCE, Limit::Positive, "105 kN");
    let model_v = f.opt("model");
    let model = match model_v {
        None => Some(None),
        Some(v) => symbol(cx, v, "model", MODELS).map(Some),
    };
    let modes = f.count_or(cx, "track_modes", 1, 150);
    let zeta = f.num_or(cx, "modal_damping", Dim::NONE, Limit::Fraction, "5 %", 0.05);
    let dt = f.opt_num(cx, "time_step", Dim::TIME, Limit::Positive, "0.05 ms");
    let fs = f.opt_num(
        cx,
        "simulation_frequency",
        Dim::FREQUENCY,
        Limit::Positive,
        "500 Hz",
    );
    let fc = f.num_or(
        cx,
        "filter_cutoff",
        Dim::FREQUENCY,
        Limit::Positive,
        "20 Hz",
        20.0,
    );
    let order = f.count_or(cx, "filter_order", 1, 4);
    let pos = f.num_or(
        cx,
        "track_position",
        Dim::LENGTH,
        Limit::NonNegative,
        "100 m",
        0.0,
    );
    let run = f.opt_num(cx, "run_length", Dim::LENGTH, Limit::Positive, "500 m");
    let reps = match f.opt("reports") {
        None => Some(Vec::new()),
        Some(v) => reports(cx, v),
    };
    let defects = match f.opt("wheel_defects") {
        None => Some(Vec::new()),
        Some(v) => wheel_defects(cx, v),
    };
    let mut analyses = Vec::new();
    let mut analysis_blocks = 0usize;
    let mut ok = true;
    for field in &rec.fields {
        if let VKind::Record(r) = &field.value.kind {
            if ANALYSES.contains(&r.kind.as_str()) {
                analysis_blocks += 1;
                f.mark(&field.key);
                match analysis(cx, r) {
                    Some(a) => analyses.push(a),
                    None => ok = false,
                }
            }
        }
    }
    f.suggest_also(ANALYSES);
    let field_spans = f.finish(cx);
    let (veh, trk, geo, speed, model) = (veh?, trk?, geo?, speed?, model?);
    let model = match model {
        Some("static") => Model::Static,
        Some("rigid") => Model::Rigid,
        Some("quasi_static") => Model::QuasiStatic,
        Some("flexible") => Model::Flexible,
        Some(_) => Model::ClosedForm,
        None if veh.is_some() => Model::Flexible,
        None if trk.is_some() => Model::Static,
        None => Model::ClosedForm,
    };
    let model_name = match model {
        Model::Static => "static",
        Model::Rigid => "rigid",
        Model::QuasiStatic => "quasi_static",
        Model::Flexible => "flexible",
        Model::ClosedForm => "closed_form",
    };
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
    let needs_vehicle = matches!(model, Model::Rigid | Model::QuasiStatic | Model::Flexible);
    let needs_track = matches!(model, Model::Static | Model::QuasiStatic | Model::Flexible);
    if needs_vehicle && veh.is_none() {
        need(cx, "vehicle", "locomotive_bobo");
        ok = false;
    }
    if needs_track && trk.is_none() {
        need(cx, "track", "section4_inside");
        ok = false;
    }
    if matches!(model, Model::Rigid | Model::Flexible) && speed.is_none() {
        need(cx, "speed", "160 km/h");
        ok = false;
    }
    if model == Model::ClosedForm && analysis_blocks == 0 {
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
    if !ok {
        return None;
    }
    // Model 3 runs at crawling speed: 1 m/s unless stated (§5.4).
    let speed = match (model, speed) {
        (Model::QuasiStatic, None) => Some(1.0),
        (_, s) => s,
    };
    Some(Scenario {
        name: rec.name.clone().unwrap_or_default(),
        model,
        vehicle: veh,
        track: trk,
        geometry: geo,
        speed,
        wheel_load: wheel_load?,
        track_modes: usize::try_from(modes?).ok()?,
        modal_damping: zeta?,
        time_step: dt?,
        simulation_frequency: fs?,
        filter_cutoff: fc?,
        filter_order: usize::try_from(order?).ok()?,
        track_position: pos?,
        run_length: run?,
        reports: reps?,
        analyses,
        wheel_defects: defects?,
        span: decl_span(rec),
        field_spans,
    })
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
        let mut f = Fields::new(&rec);
        let wheel = f
            .req(cx, "wheel", "\"ws1.right\"")
            .and_then(|w| super::string(cx, w, "wheel", "\"ws1.right\""))
            .map(str::to_string);
        let depth = f.req_num(cx, "depth", Dim::LENGTH, Limit::Positive, "0.6 mm");
        let start = f.num_or(cx, "start", Dim::LENGTH, Limit::NonNegative, "0.4 m", 0.0);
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

/// The largest index a level may have (one digit of the `DVTI_XYZ` code).
const MAX_LEVELS: usize = 9;

fn level_block<'r>(
    cx: &mut Cx<'_>,
    f: &mut Fields<'r>,
    key: &'static str,
    required: bool,
) -> Option<Option<&'r Record>> {
    let v = if required {
        f.req(cx, key, "{ … }")
    } else {
        f.opt(key)
    };
    match v {
        None if required => None,
        None => Some(None),
        Some(v) => record(cx, v, key, key).map(Some),
    }
}

fn too_many(cx: &mut Cx<'_>, span: Span, what: &str, n: usize) {
    cx.err(
        Diagnostic::error(
            "out_of_range",
            format!("a study has at most {MAX_LEVELS} {what} levels (one digit of DVTI_XYZ); this one has {n}"),
        )
        .with_label(span, "too many levels"),
    );
}

/// Indices from a `grid(…)` argument: a whole number, a list or a range of them.
fn indices(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<Vec<u8>> {
    let items = list(cx, v, what)?;
    let mut out = Vec::new();
    for i in &items {
        let n = count(cx, i, 0, what)?;
        match u8::try_from(n) {
            Ok(n) if usize::from(n) <= MAX_LEVELS => out.push(n),
            _ => {
                cx.err(
                    Diagnostic::error(
                        "out_of_range",
                        format!("`{what}` = {n}: a study has at most {MAX_LEVELS} levels"),
                    )
                    .with_label(i.span, "not a level index")
                    .with_help("a level index is one digit of DVTI_XYZ: 0 (none) to 9"),
                );
                return None;
            }
        }
    }
    Some(out)
}

/// A `study` block.
pub(crate) fn study(cx: &mut Cx<'_>, rec: &Record) -> Option<Study> {
    let mut f = Fields::new(rec);
    let base = f
        .req(cx, "base", "model4_2012")
        .and_then(|v| record(cx, v, "scenario", "base"))
        .and_then(|r| scenario(cx, r));
    let mut speeds = None;
    if let Some(Some(x)) = level_block(cx, &mut f, "x", true) {
        let mut xf = Fields::new(x);
        let v = xf
            .req(cx, "speed", "[80 km/h, 120 km/h, 160 km/h]")
            .and_then(|v| num_list(cx, v, Dim::SPEED, Limit::Positive, "speed", "160 km/h"));
        let fs = match xf.opt("simulation_frequency") {
            None => Some(None),
            Some(v) => num_list(
                cx,
                v,
                Dim::FREQUENCY,
                Limit::Positive,
                "simulation_frequency",
                "500 Hz",
            )
            .map(Some),
        };
        let spans = xf.finish(cx);
        f.nest("x", &spans);
        if let (Some(v), Some(fs)) = (v, fs) {
            if let Some(fs) = &fs {
                if fs.len() != v.len() {
                    cx.err(
                        Diagnostic::error(
                            "inconsistent",
                            format!("{} speeds but {} simulation frequencies", v.len(), fs.len()),
                        )
                        .with_label(x.span, "the lists must be as long as each other")
                        .with_help("give one simulation frequency per speed (Table 37)"),
                    );
                }
            }
            if v.len() > MAX_LEVELS {
                too_many(cx, x.span, "speed", v.len());
            } else if fs.as_ref().is_none_or(|fs| fs.len() == v.len()) {
                speeds = Some(
                    v.iter()
                        .enumerate()
                        .map(|(k, s)| SpeedLevel {
                            index: (k + 1) as u8,
                            speed: *s,
                            simulation_frequency: fs.as_ref().and_then(|fs| fs.get(k).copied()),
                        })
                        .collect::<Vec<_>>(),
                );
            }
        }
    }
    let geometries = match level_block(cx, &mut f, "y", false) {
        None => None,
        Some(None) => Some(Vec::new()),
        Some(Some(y)) => {
            let mut yf = Fields::new(y);
            let items = yf
                .req(cx, "geometry", "[g1, g2]")
                .and_then(|v| list(cx, v, "geometry"));
            let spans = yf.finish(cx);
            f.nest("y", &spans);
            items.and_then(|items| {
                if items.len() > MAX_LEVELS {
                    too_many(cx, y.span, "geometry", items.len());
                    return None;
                }
                let mut out = Vec::new();
                let mut ok = true;
                for (k, i) in items.iter().enumerate() {
                    match geometry(cx, i, "geometry") {
                        Some(g) => out.push(GeometryLevel {
                            index: (k + 1) as u8,
                            label: i.ident.clone(),
                            geometry: g,
                        }),
                        None => ok = false,
                    }
                }
                ok.then_some(out)
            })
        }
    };
    let stiffnesses = match level_block(cx, &mut f, "z", false) {
        None => None,
        Some(None) => Some(Vec::new()),
        Some(Some(z)) => {
            let mut zf = Fields::new(z);
            let items = zf
                .req(cx, "stiffness", "[me1, me3]")
                .and_then(|v| list(cx, v, "stiffness"));
            let spans = zf.finish(cx);
            f.nest("z", &spans);
            items.and_then(|items| {
                if items.len() > MAX_LEVELS {
                    too_many(cx, z.span, "stiffness", items.len());
                    return None;
                }
                let mut out = Vec::new();
                let mut ok = true;
                for (k, i) in items.iter().enumerate() {
                    match stiffness_source(cx, i, "stiffness") {
                        Some(s) => out.push(StiffnessLevel {
                            index: (k + 1) as u8,
                            label: i.ident.clone(),
                            stiffness: s,
                        }),
                        None => ok = false,
                    }
                }
                ok.then_some(out)
            })
        }
    };
    let runs_v = f.req(cx, "runs", "[\"611\", \"522\"]");
    let reps = match f.opt("reports") {
        None => Some(Vec::new()),
        Some(v) => reports(cx, v),
    };
    let field_spans = f.finish(cx);
    let (base, speeds, geometries, stiffnesses, runs_v) =
        (base?, speeds?, geometries?, stiffnesses?, runs_v?);
    let items = list(cx, runs_v, "runs")?;
    let mut codes: Vec<(u8, u8, u8, Span)> = Vec::new();
    let mut ok = true;
    for i in &items {
        match &i.kind {
            VKind::Str(s) => {
                let digits: Vec<u8> = s
                    .chars()
                    .filter_map(|c| c.to_digit(10).map(|d| d as u8))
                    .collect();
                if digits.len() != 3 || s.chars().count() != 3 {
                    cx.err(
                        Diagnostic::error("wrong_type", format!("run `{s}` is not a three-digit XYZ code"))
                            .with_label(i.span, "expected three digits, e.g. \"611\"")
                            .with_help("X = speed level, Y = geometry level, Z = stiffness level (0 = none), as in Table 37"),
                    );
                    ok = false;
                    continue;
                }
                codes.push((digits[0], digits[1], digits[2], i.span));
            }
            VKind::Call(c) if c.func == "grid" => {
                let xs = c.arg("x").and_then(|v| indices(cx, v, "x"));
                let ys = c.arg("y").and_then(|v| indices(cx, v, "y"));
                let zs = c.arg("z").and_then(|v| indices(cx, v, "z"));
                let (Some(xs), Some(ys), Some(zs)) = (xs, ys, zs) else {
                    ok = false;
                    continue;
                };
                for x in &xs {
                    for y in &ys {
                        for z in &zs {
                            codes.push((*x, *y, *z, c.span));
                        }
                    }
                }
            }
            VKind::Error => ok = false,
            _ => {
                cx.err(
                    Diagnostic::error(
                        "wrong_type",
                        format!(
                            "a run must be an XYZ code or `grid(…)`, found {}",
                            i.describe()
                        ),
                    )
                    .with_label(i.span, format!("this is {}", i.describe()))
                    .with_help(
                        "write `runs = [\"611\", \"522\", grid(x = 1 .. 7, y = 1 .. 5, z = 0)]`",
                    ),
                );
                ok = false;
            }
        }
    }
    let mut runs: Vec<StudyRun> = Vec::new();
    for (x, y, z, span) in codes {
        let code = format!("{x}{y}{z}");
        let mut bad = |what: &str, idx: u8, n: usize, lowest: u8| {
            let have = if n == 0 {
                format!("the study has no {what} levels")
            } else {
                format!("the study has {what} levels {lowest} to {n}")
            };
            cx.err(
                Diagnostic::error(
                    "out_of_range",
                    format!("run `{code}`: there is no {what} level {idx}"),
                )
                .with_label(span, have)
                .with_help("the levels are numbered from 1 in the order of the `x`, `y` and `z` lists; 0 means no excitation"),
            );
        };
        if x == 0 || usize::from(x) > speeds.len() {
            bad("speed (X)", x, speeds.len(), 1);
            ok = false;
            continue;
        }
        if usize::from(y) > geometries.len() {
            bad("geometry (Y)", y, geometries.len(), 0);
            ok = false;
            continue;
        }
        if usize::from(z) > stiffnesses.len() {
            bad("stiffness (Z)", z, stiffnesses.len(), 0);
            ok = false;
            continue;
        }
        if runs.iter().any(|r| r.code == code) {
            continue;
        }
        let mut s = base.clone();
        s.name = format!("DVTI_{code}");
        let lvl = &speeds[usize::from(x) - 1];
        s.speed = Some(lvl.speed);
        if lvl.simulation_frequency.is_some() {
            s.simulation_frequency = lvl.simulation_frequency;
        }
        s.geometry = (y > 0).then(|| geometries[usize::from(y) - 1].geometry.clone());
        match s.track.as_mut() {
            Some(t) => {
                // Z = 0: uniform track. A measured level keeps the base track's calibration
                // method; a stand-in needs none.
                t.stiffness = (z > 0).then(|| stiffnesses[usize::from(z) - 1].stiffness.clone());
                let measured = matches!(
                    t.stiffness.as_ref().map(|s| &s.kind),
                    Some(crate::ir::StiffnessKind::Benkelman { .. })
                );
                if !measured {
                    t.calibration = None;
                }
            }
            None if z > 0 => {
                cx.err(
                    Diagnostic::error(
                        "inconsistent",
                        format!(
                            "run `{code}` varies the stiffness, but the base scenario has no track"
                        ),
                    )
                    .with_label(span, "Z > 0 needs a track"),
                );
                ok = false;
                continue;
            }
            None => {}
        }
        runs.push(StudyRun {
            code,
            x,
            y,
            z,
            scenario: s,
        });
    }
    if !ok {
        return None;
    }
    Some(Study {
        name: rec.name.clone().unwrap_or_default(),
        base,
        speeds,
        geometries,
        stiffnesses,
        runs,
        reports: reps?,
        span: decl_span(rec),
        field_spans,
    })
}
