//! `rail`, layer, `sleeper`, `ballast` and `track` blocks; stiffness sources; calibration.

use super::{count, data_file, decl_span, num_list, record, seed, Cx, Fields, Limit};
use crate::diag::Diagnostic;
use crate::ir::{
    Ballast, BeamTheory, CalibratedParameter, Calibration, FieldSpans, Mesh, Rail, Sleeper,
    Spacing, SpringLayer, StiffnessKind, StiffnessSource, Track,
};
use crate::resolve::builtins::{PARAMETERS, THEORIES};
use crate::resolve::value::{Record, VKind, Value};
use crate::units::Dim;

/// A `rail` block.
pub(crate) fn rail(cx: &mut Cx<'_>, rec: &Record) -> Option<Rail> {
    let mut f = Fields::new(rec);
    let e = f.req_num(
        cx,
        "youngs_modulus",
        Dim::PRESSURE,
        Limit::Positive,
        "210000 N/mm^2",
    );
    let i = f.req_num(
        cx,
        "second_moment",
        Dim::SECOND_MOMENT,
        Limit::Positive,
        "3038 cm^4",
    );
    let m = f.req_num(
        cx,
        "mass_per_length",
        Dim::MASS_PER_LENGTH,
        Limit::Positive,
        "60.21 kg/m",
    );
    let a = f.req_num(cx, "area", Dim::AREA, Limit::Positive, "76.70 cm^2");
    let g = f.req_num(
        cx,
        "shear_modulus",
        Dim::PRESSURE,
        Limit::Positive,
        "80770 N/mm^2",
    );
    let k = f.req_num(cx, "shear_coefficient", Dim::NONE, Limit::Positive, "0.4");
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
    let mut f = Fields::new(rec);
    let k = f.req_num(
        cx,
        "stiffness",
        Dim::STIFFNESS,
        Limit::Positive,
        "300 kN/mm",
    );
    let c = f.num_or(
        cx,
        "damping",
        Dim::DAMPING,
        Limit::NonNegative,
        "50 kN*s/m",
        0.0,
    );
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
    let mut f = Fields::new(rec);
    let m = f.req_num(cx, "mass", Dim::MASS, Limit::Positive, "150 kg");
    let a = f.opt_num(cx, "area", Dim::AREA, Limit::Positive, "273000 mm^2");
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
    let mut f = Fields::new(rec);
    let k = f.opt_num(
        cx,
        "stiffness",
        Dim::STIFFNESS,
        Limit::Positive,
        "150 kN/mm",
    );
    let e = f.opt_num(cx, "modulus", Dim::PRESSURE, Limit::Positive, "14 N/mm^2");
    let h = f.opt_num(cx, "thickness", Dim::LENGTH, Limit::Positive, "300 mm");
    let a = f.opt_num(cx, "area", Dim::AREA, Limit::Positive, "273000 mm^2");
    let c = f.num_or(
        cx,
        "damping",
        Dim::DAMPING,
        Limit::NonNegative,
        "58.8 kN*s/m",
        0.0,
    );
    let m = f.num_or(cx, "mass", Dim::MASS, Limit::NonNegative, "400 kg", 0.0);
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
    let kind = if call.func == "benkelman" {
        let file = f
            .req(cx, "file", "\"data.csv\"")
            .and_then(|fv| data_file(cx, fv, call.dir.as_deref(), "file"));
        let w = f.opt_num(cx, "wheel_load", Dim::FORCE, Limit::Positive, "85 kN");
        StiffnessKind::Benkelman {
            file: file?,
            wheel_load: w?,
        }
    } else {
        let sd = f.req_num(cx, "sd", Dim::LENGTH, Limit::Positive, "0.20 mm");
        let mean = f.req_num(cx, "mean", Dim::LENGTH, Limit::Positive, "1.0 mm");
        let seats = f
            .req(cx, "seats", "75")
            .and_then(|x| count(cx, x, 1, "seats"));
        let s = f.req(cx, "seed", "3").and_then(|x| seed(cx, x));
        let w = f.opt_num(cx, "wheel_load", Dim::FORCE, Limit::Positive, "105 kN");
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
        span: call.span,
        field_spans: f.spans(),
    })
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
    if call.func == "dissertation" {
        let tol = f.num_or(
            cx,
            "tolerance",
            Dim::LENGTH,
            Limit::Positive,
            "0.01 mm",
            1e-5,
        );
        let it = f.count_or(cx, "max_iterations", 1, 30);
        let c = Calibration::Dissertation {
            tolerance: tol?,
            max_iterations: usize::try_from(it?).ok()?,
        };
        Some((c, f.spans()))
    } else {
        // The weight multiplies (ln k_{j+1} − ln k_j)² against squared deflection residuals,
        // so it is an area; the default is the FEM crate's 1e-3 mm².
        let r = f.num_or(
            cx,
            "regularisation",
            Dim::AREA,
            Limit::NonNegative,
            "0.001 mm^2",
            1e-9,
        );
        let it = f.count_or(cx, "max_iterations", 1, 100);
        let p = f.symbol_or(cx, "parameter", PARAMETERS, "ballast");
        let c = Calibration::LeastSquares {
            regularisation: r?,
            max_iterations: usize::try_from(it?).ok()?,
            parameter: match p? {
                "support" => CalibratedParameter::Support,
                _ => CalibratedParameter::Ballast,
            },
        };
        Some((c, f.spans()))
    }
}

fn mesh(cx: &mut Cx<'_>, rec: &Record) -> Option<(Mesh, FieldSpans)> {
    let mut f = Fields::new(rec);
    let n = f.count_or(cx, "elements_per_bay", 1, 4);
    let t = f.symbol_or(cx, "theory", THEORIES, "euler_bernoulli");
    let spans = f.finish(cx);
    let m = Mesh {
        elements_per_bay: usize::try_from(n?).ok()?,
        theory: match t? {
            "timoshenko" => BeamTheory::Timoshenko,
            _ => BeamTheory::EulerBernoulli,
        },
    };
    Some((m, spans))
}

/// A `track` block.
pub(crate) fn track(cx: &mut Cx<'_>, rec: &Record) -> Option<Track> {
    let mut f = Fields::new(rec);
    let rail_v = f
        .req(cx, "rail", "r60e2")
        .and_then(|v| record(cx, v, "rail", "rail"))
        .and_then(|r| rail(cx, r));
    let spacing = f.req(cx, "spacing", "600 mm").and_then(|v| match &v.kind {
        VKind::List(_) => {
            num_list(cx, v, Dim::LENGTH, Limit::Positive, "spacing", "600 mm").map(Spacing::Bays)
        }
        _ => super::num(cx, v, Dim::LENGTH, Limit::Positive, "spacing", "600 mm")
            .map(Spacing::Uniform),
    });
    let seats = match f.opt("seats") {
        None => Some(None),
        Some(v) => count(cx, v, 2, "seats").map(|n| usize::try_from(n).ok()),
    };
    let boundary = f.count_or(cx, "boundary_seats", 0, 0);
    let pad = f
        .req(cx, "pad", "{ stiffness = 300 kN/mm }")
        .and_then(|v| layer_field(cx, v, "pad"));
    let sl = f
        .req(cx, "sleeper", "{ mass = 150 kg }")
        .and_then(|v| record(cx, v, "sleeper", "sleeper"))
        .and_then(|r| sleeper(cx, r));
    let ballast_v = f
        .req(cx, "ballast", "{ stiffness = 150 kN/mm }")
        .and_then(|v| record(cx, v, "ballast", "ballast"))
        .and_then(|r| ballast(cx, r));
    let opt_layer = |f: &mut Fields<'_>, cx: &mut Cx<'_>, key: &'static str| match f.opt(key) {
        None => Some(None),
        Some(v) => layer_field(cx, v, key).map(Some),
    };
    let usp = opt_layer(&mut f, cx, "under_sleeper_pad");
    let mat = opt_layer(&mut f, cx, "sub_ballast_mat");
    let subgrade = opt_layer(&mut f, cx, "subgrade");
    let stiffness = match f.opt("stiffness") {
        None => Some(None),
        Some(v) => stiffness_source(cx, v, "stiffness").map(Some),
    };
    let calib_v = f.opt("calibration");
    let calib = match calib_v {
        None => Some(None),
        Some(v) => calibration_spanned(cx, v).map(|(c, spans)| {
            f.nest("calibration", &spans);
            Some(c)
        }),
    };
    let mesh_v = match f.opt("mesh") {
        None => Some(Mesh::default()),
        Some(v) => record(cx, v, "mesh", "mesh")
            .and_then(|r| mesh(cx, r))
            .map(|(m, spans)| {
                f.nest("mesh", &spans);
                m
            }),
    };
    let overhang = f.opt_num(cx, "overhang", Dim::LENGTH, Limit::NonNegative, "1.2 m");
    let mut field_spans = f.finish(cx);

    let (spacing, seats, stiffness, calib) = (spacing?, seats?, stiffness?, calib?);
    if let (Spacing::Bays(b), Some(n)) = (&spacing, seats) {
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
    if let (Some(_), Some(src)) = (&calib, &stiffness) {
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

/// Adds the field spans of a track's parts under their field names.
fn nest_parts(spans: &mut FieldSpans, parts: &[(&str, Option<&FieldSpans>)]) {
    for (key, inner) in parts {
        if let Some(inner) = inner {
            spans.nest(key, inner);
        }
    }
}
