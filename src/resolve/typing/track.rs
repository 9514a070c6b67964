//! `rail`, layer, `sleeper`, `ballast` and `track` blocks; stiffness sources; calibration.

use super::{data_file, decl_span, record, spec_num, spec_num_list, Cx, Fields};
use crate::diag::{did_you_mean, Diagnostic};
use crate::ir::printed::{self, CaseReference, Printed, PrintedReference, StudyReference};
use crate::ir::printed_schema as pr;
use crate::ir::{
    ballast_schema as bs, benkelman_schema as bk, dissertation_schema as ds, layer_schema as ls,
    least_squares_schema as lq, mesh_schema as ms, rail_schema as rs, sleeper_schema as ss,
    stand_in_schema as si, track_schema as ts,
};
use crate::ir::{
    Ballast, Calibration, FieldSpans, Mesh, Rail, Sleeper, Spacing, SpringLayer, StiffnessKind,
    StiffnessSource, Track,
};
use crate::resolve::value::{Record, VKind, Value};
use crate::syntax::Span;

/// A `rail` block.
pub(crate) fn rail(cx: &mut Cx<'_>, rec: &Record) -> Option<Rail> {
    let mut f = Fields::of(rec, &rs::BLOCK);
    let e = f.quantity(cx, &rs::YOUNGS_MODULUS);
    let i = f.quantity(cx, &rs::SECOND_MOMENT);
    let m = f.quantity(cx, &rs::MASS_PER_LENGTH);
    let a = f.quantity(cx, &rs::AREA);
    let g = f.quantity(cx, &rs::SHEAR_MODULUS);
    let k = f.quantity(cx, &rs::SHEAR_COEFFICIENT);
    let field_spans = f.finish(cx);
    Some(Rail {
        name: rec.name.clone().unwrap_or_else(|| "rail".into()),
        youngs_modulus: e?,
        second_moment: i?,
        mass_per_length: m?,
        area: a?,
        shear_modulus: g?,
        shear_coefficient: k?,
        span: decl_span(rec),
        field_spans,
    })
}

/// A spring layer (`pad`, `under_sleeper_pad`, `sub_ballast_mat`, `subgrade`).
pub(crate) fn layer(cx: &mut Cx<'_>, rec: &Record) -> Option<SpringLayer> {
    let mut f = Fields::of(rec, &ls::BLOCK);
    let k = f.quantity(cx, &ls::STIFFNESS);
    let c = f.quantity(cx, &ls::DAMPING);
    let field_spans = f.finish(cx);
    Some(SpringLayer {
        name: if rec.top_level {
            rec.name.clone()
        } else {
            None
        },
        stiffness: k?,
        damping: c?,
        span: decl_span(rec),
        field_spans,
    })
}

/// A `sleeper` block (values per rail seat).
pub(crate) fn sleeper(cx: &mut Cx<'_>, rec: &Record) -> Option<Sleeper> {
    let mut f = Fields::of(rec, &ss::BLOCK);
    let m = f.quantity(cx, &ss::MASS);
    let a = f.quantity_opt(cx, &ss::AREA);
    let field_spans = f.finish(cx);
    Some(Sleeper {
        name: if rec.top_level {
            rec.name.clone()
        } else {
            None
        },
        mass: m?,
        area: a?,
        span: decl_span(rec),
        field_spans,
    })
}

/// A `ballast` block: a spring given directly, or from modulus, thickness and area.
fn ballast(cx: &mut Cx<'_>, rec: &Record) -> Option<Ballast> {
    let mut f = Fields::of(rec, &bs::BLOCK);
    let k = f.quantity_opt(cx, &bs::STIFFNESS);
    let e = f.quantity_opt(cx, &bs::MODULUS);
    let h = f.quantity_opt(cx, &bs::THICKNESS);
    let a = f.quantity_opt(cx, &bs::AREA);
    let c = f.quantity(cx, &bs::DAMPING);
    let m = f.quantity(cx, &bs::MASS);
    let field_spans = f.finish(cx);
    let (k, e, h, a) = (k?, e?, h?, a?);
    let stiffness = match (k, e) {
        (Some(_), Some(_)) => {
            let span = rec.field("modulus").map_or(rec.span, |x| x.key_span);
            cx.err(
                Diagnostic::error(
                    "conflicting_fields",
                    "the ballast has both `stiffness` and `modulus`",
                )
                .with_label(span, "give one or the other")
                .with_help(
                    "either `stiffness = 150 kN/mm`, or `modulus`, `thickness` and `area` (k = E·A/h)",
                ),
            );
            return None;
        }
        (Some(k), None) => k,
        (None, Some(e)) => {
            let mut missing = Vec::new();
            if h.is_none() {
                missing.push("thickness = 300 mm");
            }
            if a.is_none() {
                missing.push("area = 273000 mm^2");
            }
            if !missing.is_empty() {
                cx.err(
                    Diagnostic::error(
                        "missing_field",
                        "a ballast given by its `modulus` also needs `thickness` and `area`",
                    )
                    .with_label(rec.span, "k = E·A/h needs all three")
                    .with_help(format!("add `{}`", missing.join("` and `"))),
                );
                return None;
            }
            e * a.unwrap_or(0.0) / h.unwrap_or(1.0)
        }
        (None, None) => {
            cx.err(
                Diagnostic::error("missing_field", format!("{} has no spring", rec.describe()))
                    .with_label(rec.span, "needs `stiffness`, or `modulus`, `thickness` and `area`")
                    .with_help("add `stiffness = 150 kN/mm`, or `modulus = 14 N/mm^2`, `thickness = 300 mm` and `area = 273000 mm^2`"),
            );
            return None;
        }
    };
    Some(Ballast {
        stiffness,
        damping: c?,
        mass: m?,
        modulus: e,
        thickness: h,
        area: a,
        span: decl_span(rec),
        field_spans,
    })
}

/// A layer field: a nested block named like the field, or a reference to a `pad` block.
fn layer_field(cx: &mut Cx<'_>, v: &Value, key: &'static str) -> Option<SpringLayer> {
    let kind = match &v.kind {
        VKind::Record(r) if r.kind == "pad" => "pad",
        _ => key,
    };
    let r = record(cx, v, kind, key)?;
    layer(cx, r)
}

/// A `stiffness = …` value: `benkelman(…)` or `stand_in(…)`.
pub(crate) fn stiffness_source(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<StiffnessSource> {
    let call = match &v.kind {
        VKind::Call(c) if c.func == "benkelman" || c.func == "stand_in" => c,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}` must be a stiffness source, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(
                    "write `benkelman(\"data.csv\", wheel_load = 85 kN)` for measured data, or \
                     `stand_in(sd = 0.20 mm, mean = 1.0 mm, seats = 75, seed = 3)` for a declared stand-in",
                ),
            );
            return None;
        }
    };
    let rec = call.as_record();
    let mut f = Fields::new(&rec);
    let mut reference = Some(None);
    let kind = if call.func == "benkelman" {
        let file = f
            .value(cx, &bk::FILE)
            .and_then(|fv| data_file(cx, fv, call.dir.as_deref(), "file"));
        let w = f.quantity_opt(cx, &bk::WHEEL_LOAD);
        reference = match f.value(cx, &bk::REFERENCE) {
            None => Some(None),
            Some(v) => printed(cx, v, bk::REFERENCE.name).map(Some),
        };
        StiffnessKind::Benkelman {
            file: file?,
            wheel_load: w?,
        }
    } else {
        let sd = f.quantity(cx, &si::SD);
        let mean = f.quantity(cx, &si::MEAN);
        let seats = f.whole(cx, &si::SEATS);
        let s = f.whole(cx, &si::SEED);
        let w = f.quantity_opt(cx, &si::WHEEL_LOAD);
        StiffnessKind::StandIn {
            sd: sd?,
            mean: mean?,
            seats: usize::try_from(seats?).ok()?,
            seed: s?,
            wheel_load: w?,
        }
    };
    Some(StiffnessSource {
        kind,
        reference: reference?,
        span: call.span,
        field_spans: f.spans(),
    })
}

/// A `printed("…")` value of any kind, and where it is written.
pub(crate) fn printed_any(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<(Printed, Span)> {
    let call = match &v.kind {
        VKind::Call(c) if c.func == "printed" => c,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}` must be printed values, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(
                    "name printed values of stdlib/thesis.dvti: `use stdlib.thesis`, then \
                     `reference = thesis.section4_inside`",
                ),
            );
            return None;
        }
    };
    let rec = call.as_record();
    let mut f = Fields::new(&rec);
    let name_v = f.value(cx, &pr::SET)?;
    let name = super::string(cx, name_v, pr::SET.name, pr::SET.example)?;
    match printed::lookup(name) {
        Some(p) => Some((p, v.span)),
        None => {
            let help = match did_you_mean(name, printed::names()) {
                Some(h) => format!("did you mean `{h}`?"),
                None => format!(
                    "the printed values are {}",
                    printed::names().collect::<Vec<_>>().join(", ")
                ),
            };
            cx.err(
                Diagnostic::error(
                    "unknown_name",
                    format!("the dissertation prints no values called `{name}`"),
                )
                .with_label(name_v.span, "not printed values dvti knows")
                .with_help(help),
            );
            None
        }
    }
}

/// Reports printed values of the wrong kind for `what` (e.g. a Table 35 case named by a
/// measurement).
fn wrong_printed(cx: &mut Cx<'_>, span: Span, what: &str, found: Printed, wanted: &str) {
    cx.err(
        Diagnostic::error(
            "wrong_type",
            format!("`{what}` must be {wanted}, found {}", found.describe()),
        )
        .with_label(span, "printed values of another kind")
        .with_help(format!(
            "the kinds of printed values are listed in stdlib/thesis.dvti; `{what}` here takes {wanted}"
        )),
    );
}

/// A `printed("…")` value: the dissertation's printed values of one measured data set.
pub(crate) fn printed(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<PrintedReference> {
    match printed_any(cx, v, what)? {
        (Printed::Set(set), span) => Some(PrintedReference { set, span }),
        (other, span) => {
            wrong_printed(
                cx,
                span,
                what,
                other,
                "a measured data set's printed values",
            );
            None
        }
    }
}

/// A scenario's `reference`: one printed simulation case (Table 35).
pub(crate) fn printed_case(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<CaseReference> {
    match printed_any(cx, v, what)? {
        (Printed::Case(case), span) => Some(CaseReference { case, span }),
        (other, span) => {
            wrong_printed(cx, span, what, other, "a printed simulation case");
            None
        }
    }
}

/// A study's `reference`: a printed study table (Table 40).
pub(crate) fn printed_study(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<StudyReference> {
    match printed_any(cx, v, what)? {
        (Printed::Study(study), span) => Some(StudyReference { study, span }),
        (other, span) => {
            wrong_printed(cx, span, what, other, "a printed study table");
            None
        }
    }
}

/// A `calibration = …` value.
pub(crate) fn calibration(cx: &mut Cx<'_>, v: &Value) -> Option<Calibration> {
    calibration_spanned(cx, v).map(|(c, _)| c)
}

/// A `calibration = …` value and where its arguments are written.
fn calibration_spanned(cx: &mut Cx<'_>, v: &Value) -> Option<(Calibration, FieldSpans)> {
    let call = match &v.kind {
        VKind::Call(c) if c.func == "dissertation" || c.func == "least_squares" => c,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!(
                        "`calibration` must be a calibration method, found {}",
                        v.describe()
                    ),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(
                    "write `dissertation` (§5.2.3) or `least_squares(regularisation = 0.1)`",
                ),
            );
            return None;
        }
    };
    let rec = call.as_record();
    let mut f = Fields::new(&rec);
    let c = if call.func == "dissertation" {
        let tol = f.quantity(cx, &ds::TOLERANCE);
        let it = f.whole(cx, &ds::MAX_ITERATIONS);
        Calibration::Dissertation {
            tolerance: tol?,
            max_iterations: usize::try_from(it?).ok()?,
        }
    } else {
        let r = f.quantity(cx, &lq::REGULARISATION);
        let it = f.whole(cx, &lq::MAX_ITERATIONS);
        let p = f.choice(cx, &lq::PARAMETER);
        Calibration::LeastSquares {
            regularisation: r?,
            max_iterations: usize::try_from(it?).ok()?,
            parameter: p?,
        }
    };
    Some((c, f.spans()))
}

fn mesh(cx: &mut Cx<'_>, rec: &Record) -> Option<(Mesh, FieldSpans)> {
    let mut f = Fields::of(rec, &ms::BLOCK);
    let n = f.whole(cx, &ms::ELEMENTS_PER_BAY);
    let t = f.choice(cx, &ms::THEORY);
    let spans = f.finish(cx);
    let m = Mesh {
        elements_per_bay: usize::try_from(n?).ok()?,
        theory: t?,
    };
    Some((m, spans))
}

/// A `track` block.
pub(crate) fn track(cx: &mut Cx<'_>, rec: &Record) -> Option<Track> {
    let mut f = Fields::of(rec, &ts::BLOCK);
    let rail_v = f
        .value(cx, &ts::RAIL)
        .and_then(|v| record(cx, v, "rail", "rail"))
        .and_then(|r| rail(cx, r));
    let spacing = f.value(cx, &ts::SPACING).and_then(|v| match &v.kind {
        VKind::List(_) => spec_num_list(cx, v, &ts::SPACING).map(Spacing::Bays),
        _ => spec_num(cx, v, &ts::SPACING).map(Spacing::Uniform),
    });
    let seats = f
        .whole_opt(cx, &ts::SEATS)
        .map(|n| n.and_then(|n| usize::try_from(n).ok()));
    let boundary = f.whole(cx, &ts::BOUNDARY_SEATS);
    let pad = f
        .value(cx, &ts::PAD)
        .and_then(|v| layer_field(cx, v, "pad"));
    let sl = f
        .value(cx, &ts::SLEEPER)
        .and_then(|v| record(cx, v, "sleeper", "sleeper"))
        .and_then(|r| sleeper(cx, r));
    let ballast_v = f
        .value(cx, &ts::BALLAST)
        .and_then(|v| record(cx, v, "ballast", "ballast"))
        .and_then(|r| ballast(cx, r));
    let opt_layer = |f: &mut Fields<'_>, cx: &mut Cx<'_>, key: &'static str| match f.opt(key) {
        None => Some(None),
        Some(v) => layer_field(cx, v, key).map(Some),
    };
    let usp = opt_layer(&mut f, cx, ts::UNDER_SLEEPER_PAD.name);
    let mat = opt_layer(&mut f, cx, ts::SUB_BALLAST_MAT.name);
    let subgrade = opt_layer(&mut f, cx, ts::SUBGRADE.name);
    let stiffness = match f.value(cx, &ts::STIFFNESS) {
        None => Some(None),
        Some(v) => stiffness_source(cx, v, "stiffness").map(Some),
    };
    let calib_v = f.value(cx, &ts::CALIBRATION);
    let calib = match calib_v {
        None => Some(None),
        Some(v) => calibration_spanned(cx, v).map(|(c, spans)| {
            f.nest("calibration", &spans);
            Some(c)
        }),
    };
    let mesh_v = match f.value(cx, &ts::MESH) {
        None => Some(Mesh::default()),
        Some(v) => record(cx, v, "mesh", "mesh")
            .and_then(|r| mesh(cx, r))
            .map(|(m, spans)| {
                f.nest("mesh", &spans);
                m
            }),
    };
    let overhang = f.quantity_opt(cx, &ts::OVERHANG);
    let mut field_spans = f.finish(cx);

    let (spacing, seats, stiffness, calib) = (spacing?, seats?, stiffness?, calib?);
    consistent(
        cx,
        rec,
        &spacing,
        seats,
        calib.is_some(),
        stiffness.as_ref(),
        calib_v,
    )?;
    let boundary = usize::try_from(boundary?).ok()?;
    let (rail_v, pad, sl, ballast_v) = (rail_v?, pad?, sl?, ballast_v?);
    let (usp, mat, subgrade) = (usp?, mat?, subgrade?);
    nest_parts(
        &mut field_spans,
        &[
            ("rail", Some(&rail_v.field_spans)),
            ("pad", Some(&pad.field_spans)),
            ("sleeper", Some(&sl.field_spans)),
            ("ballast", Some(&ballast_v.field_spans)),
            ("under_sleeper_pad", usp.as_ref().map(|l| &l.field_spans)),
            ("sub_ballast_mat", mat.as_ref().map(|l| &l.field_spans)),
            ("subgrade", subgrade.as_ref().map(|l| &l.field_spans)),
            ("stiffness", stiffness.as_ref().map(|s| &s.field_spans)),
        ],
    );
    Some(Track {
        name: rec.name.clone().unwrap_or_else(|| "track".into()),
        rail: rail_v,
        spacing,
        seats,
        boundary_seats: boundary,
        pad,
        sleeper: sl,
        under_sleeper_pad: usp,
        ballast: ballast_v,
        sub_ballast_mat: mat,
        subgrade,
        stiffness,
        calibration: calib,
        mesh: mesh_v?,
        overhang: overhang?,
        span: decl_span(rec),
        field_spans,
    })
}

/// A track's fields agree with each other: as many bay lengths as seats − 1, and a
/// calibration only with measured data. `None` when they do not (reported).
fn consistent(
    cx: &mut Cx<'_>,
    rec: &Record,
    spacing: &Spacing,
    seats: Option<usize>,
    calibrated: bool,
    stiffness: Option<&StiffnessSource>,
    calib_v: Option<&Value>,
) -> Option<()> {
    if let (Spacing::Bays(b), Some(n)) = (spacing, seats) {
        if b.len() + 1 != n {
            cx.err(
                Diagnostic::error(
                    "inconsistent",
                    format!(
                        "{} lists {} bay lengths but has {n} seats (expected {})",
                        rec.describe(),
                        b.len(),
                        n.saturating_sub(1)
                    ),
                )
                .with_label(
                    rec.field("spacing").map_or(rec.span, |x| x.value.span),
                    "bay lengths",
                )
                .with_help(
                    "a list `spacing` gives the distance between each pair of neighbouring seats",
                ),
            );
            return None;
        }
    }
    if let (true, Some(src)) = (calibrated, stiffness) {
        if !matches!(src.kind, StiffnessKind::Benkelman { .. }) {
            let span = calib_v.map_or(rec.span, |v| v.span);
            cx.err(
                Diagnostic::error(
                    "inconsistent",
                    "a calibration needs measured Benkelman data to calibrate against",
                )
                .with_label(span, "nothing to calibrate")
                .with_help("use `stiffness = benkelman(\"file.csv\", wheel_load = 85 kN)`, or remove `calibration`"),
            );
            return None;
        }
    }
    Some(())
}

/// Adds the field spans of a track's parts under their field names.
fn nest_parts(spans: &mut FieldSpans, parts: &[(&str, Option<&FieldSpans>)]) {
    for (key, inner) in parts {
        if let Some(inner) = inner {
            spans.nest(key, inner);
        }
    }
}
