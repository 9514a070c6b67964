//! `study` blocks: speed (X), geometry (Y) and stiffness (Z) levels and the runs over them.

use super::scenario::reports;
use super::{count, decl_span, geometry, list, record, scenario, stiffness_source, Cx, Fields};
use crate::diag::Diagnostic;
use crate::ir::schema::FieldSpec;
use crate::ir::{
    study_schema as st, study_x_schema as sx, study_y_schema as sy, study_z_schema as sz,
};
use crate::ir::{GeometryLevel, Scenario, SpeedLevel, StiffnessLevel, Study, StudyRun};
use crate::resolve::value::{Record, VKind, Value};
use crate::syntax::Span;

/// The largest index a level may have (one digit of the `DVTI_XYZ` code).
const MAX_LEVELS: usize = 9;

/// A level block (`x { … }`): `Some(None)` when an optional one is absent.
fn level_block<'r>(
    cx: &mut Cx<'_>,
    f: &mut Fields<'r>,
    spec: &FieldSpec,
) -> Option<Option<&'r Record>> {
    match f.value(cx, spec) {
        None if spec.required() => None,
        None => Some(None),
        Some(v) => record(cx, v, spec.name, spec.name).map(Some),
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

/// The speed levels of the `x` block (`None` when invalid).
fn speed_levels(cx: &mut Cx<'_>, f: &mut Fields<'_>) -> Option<Vec<SpeedLevel>> {
    let x = level_block(cx, f, &st::X)??;
    let mut xf = Fields::of(x, &sx::BLOCK);
    let v = xf.quantities(cx, &sx::SPEED);
    let fs = match xf.value(cx, &sx::SIMULATION_FREQUENCY) {
        None => Some(None),
        Some(v) => super::spec_num_list(cx, v, &sx::SIMULATION_FREQUENCY).map(Some),
    };
    let spans = xf.finish(cx);
    f.nest("x", &spans);
    let (v, fs) = (v?, fs?);
    let matched = fs.as_ref().is_none_or(|fs| fs.len() == v.len());
    if let (false, Some(fs)) = (matched, &fs) {
        cx.err(
            Diagnostic::error(
                "inconsistent",
                format!("{} speeds but {} simulation frequencies", v.len(), fs.len()),
            )
            .with_label(x.span, "the lists must be as long as each other")
            .with_help("give one simulation frequency per speed (Table 37)"),
        );
    }
    if v.len() > MAX_LEVELS {
        too_many(cx, x.span, "speed", v.len());
        return None;
    }
    if !matched {
        return None;
    }
    Some(
        v.iter()
            .enumerate()
            .map(|(k, s)| SpeedLevel {
                index: (k + 1) as u8,
                speed: *s,
                simulation_frequency: fs.as_ref().and_then(|fs| fs.get(k).copied()),
            })
            .collect(),
    )
}

/// The items of an optional level block's list field (`y { geometry = […] }`), with the span
/// of the block; `Some(None)` when the block is absent.
fn level_items(
    cx: &mut Cx<'_>,
    f: &mut Fields<'_>,
    block: &FieldSpec,
    field: &FieldSpec,
    schema: &'static crate::ir::schema::BlockSpec,
) -> Option<Option<(Vec<Value>, Span)>> {
    let Some(b) = level_block(cx, f, block)? else {
        return Some(None);
    };
    let mut bf = Fields::of(b, schema);
    let items = bf.value(cx, field).and_then(|v| list(cx, v, field.name));
    let spans = bf.finish(cx);
    f.nest(block.name, &spans);
    Some(Some((items?, b.span)))
}

/// The geometry levels of the `y` block (empty when there is none).
fn geometry_levels(cx: &mut Cx<'_>, f: &mut Fields<'_>) -> Option<Vec<GeometryLevel>> {
    let Some((items, span)) = level_items(cx, f, &st::Y, &sy::GEOMETRY, &sy::BLOCK)? else {
        return Some(Vec::new());
    };
    if items.len() > MAX_LEVELS {
        too_many(cx, span, "geometry", items.len());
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
}

/// The stiffness levels of the `z` block (empty when there is none).
fn stiffness_levels(cx: &mut Cx<'_>, f: &mut Fields<'_>) -> Option<Vec<StiffnessLevel>> {
    let Some((items, span)) = level_items(cx, f, &st::Z, &sz::STIFFNESS, &sz::BLOCK)? else {
        return Some(Vec::new());
    };
    if items.len() > MAX_LEVELS {
        too_many(cx, span, "stiffness", items.len());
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
}

/// A `study` block.
pub(crate) fn study(cx: &mut Cx<'_>, rec: &Record) -> Option<Study> {
    let mut f = Fields::of(rec, &st::BLOCK);
    let base = f
        .value(cx, &st::BASE)
        .and_then(|v| record(cx, v, "scenario", "base"))
        .and_then(|r| scenario(cx, r));
    let speeds = speed_levels(cx, &mut f);
    let geometries = geometry_levels(cx, &mut f);
    let stiffnesses = stiffness_levels(cx, &mut f);
    let runs_v = f.value(cx, &st::RUNS);
    let reps = reports(cx, &mut f);
    let reference = match f.value(cx, &st::REFERENCE) {
        None => Some(None),
        Some(v) => super::printed_study(cx, v, st::REFERENCE.name).map(Some),
    };
    let field_spans = f.finish(cx);
    let (base, speeds, geometries, stiffnesses, runs_v) =
        (base?, speeds?, geometries?, stiffnesses?, runs_v?);
    let levels = Levels {
        speeds: &speeds,
        geometries: &geometries,
        stiffnesses: &stiffnesses,
    };
    let (codes, codes_ok) = run_codes(cx, runs_v)?;
    let runs = materialise(cx, &base, &levels, codes);
    if !codes_ok {
        return None;
    }
    let runs = runs?;
    Some(Study {
        name: rec.name.clone().unwrap_or_default(),
        base,
        speeds,
        geometries,
        stiffnesses,
        runs,
        reports: reps?,
        reference: reference?,
        span: decl_span(rec),
        field_spans,
    })
}

/// The levels of a study.
struct Levels<'a> {
    speeds: &'a [SpeedLevel],
    geometries: &'a [GeometryLevel],
    stiffnesses: &'a [StiffnessLevel],
}

/// One run as written: X, Y, Z and where.
type Code = (u8, u8, u8, Span);

/// The XYZ codes of `runs`, and whether all were valid (`None`: not a list at all).
fn run_codes(cx: &mut Cx<'_>, runs_v: &Value) -> Option<(Vec<Code>, bool)> {
    let items = list(cx, runs_v, st::RUNS.name)?;
    let mut codes: Vec<Code> = Vec::new();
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
    Some((codes, ok))
}

/// The runs of `codes`, each a copy of `base` with its levels; `None` when a code names a
/// level the study does not have (every such code is reported).
fn materialise(
    cx: &mut Cx<'_>,
    base: &Scenario,
    levels: &Levels<'_>,
    codes: Vec<Code>,
) -> Option<Vec<StudyRun>> {
    let Levels {
        speeds,
        geometries,
        stiffnesses,
    } = *levels;
    let mut ok = true;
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
    ok.then_some(runs)
}
