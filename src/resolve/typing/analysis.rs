//! Closed-form analysis blocks inside a scenario.

use super::{choice, decl_span, record, spec_num, string, Cx, Fields};
use crate::diag::Diagnostic;
use crate::ir::schema::FieldSpec;
use crate::ir::{
    db1993_case_schema as dc, db1993_schema as db, limit_curve_schema as lcs,
    min_length_schema as ml, wavelength_schema as wl, zimmermann_case_schema as zc,
    zimmermann_schema as zs, DB1993_QUALITY_N,
};
use crate::ir::{
    Analysis, AnalysisKind, Db1993, Db1993Case, FieldSpans, LimitCurve, MinLength, TrackQuality,
    Wavelength, Zimmermann, ZimmermannCase,
};
use crate::resolve::value::{Record, VKind};

/// Kinds of analysis block.
pub(crate) const ANALYSES: &[&str] = &[
    "zimmermann",
    "db1993",
    "limit_curve",
    "min_length",
    "wavelength",
];

/// The `case` blocks of an analysis, in order.
fn cases(rec: &Record) -> Vec<&Record> {
    rec.fields
        .iter()
        .filter_map(|f| match &f.value.kind {
            VKind::Record(r) if r.kind == "case" => Some(&**r),
            _ => None,
        })
        .collect()
}

fn label(cx: &mut Cx<'_>, f: &mut Fields<'_>, rec: &Record, spec: &FieldSpec) -> Option<String> {
    match f.value(cx, spec) {
        None => Some(rec.name.clone().unwrap_or_else(|| rec.kind.clone())),
        Some(v) => string(cx, v, spec.name, spec.example).map(str::to_string),
    }
}

/// Reports fields of `rec` that are neither read nor `case` blocks.
fn finish_with_cases(cx: &mut Cx<'_>, f: Fields<'_>) -> FieldSpans {
    // `case` blocks are read separately.
    let rec = f.rec;
    let mut f = f;
    for c in &rec.fields {
        if matches!(&c.value.kind, VKind::Record(r) if r.kind == "case") {
            f.mark(&c.key);
        }
    }
    f.finish(cx)
}

fn zimmermann(cx: &mut Cx<'_>, rec: &Record) -> Option<(Zimmermann, FieldSpans)> {
    let mut f = Fields::of(rec, &zs::BLOCK);
    let rail = f
        .value(cx, &zs::RAIL)
        .and_then(|v| record(cx, v, "rail", "rail"))
        .and_then(|r| super::rail(cx, r));
    let a = f.quantity(cx, &zs::SPACING);
    let q = f.quantity(cx, &zs::WHEEL_LOAD);
    let area = f.quantity_opt(cx, &zs::SLEEPER_AREA);
    let pad0 = f.quantity_opt(cx, &zs::PAD_STIFFNESS);
    let bal0 = f.quantity_opt(cx, &zs::BALLAST_STIFFNESS);
    let (pad0, bal0) = (pad0?, bal0?);
    let mut out = Vec::new();
    let mut ok = true;
    let list = cases(rec);
    let case_recs: Vec<&Record> = if list.is_empty() { vec![rec] } else { list };
    for c in case_recs {
        let own = !std::ptr::eq(c, rec);
        let mut cf = Fields::of(c, &zc::BLOCK);
        let lbl = if own {
            label(cx, &mut cf, c, &zc::LABEL)
        } else {
            Some(rec.name.clone().unwrap_or_else(|| "zimmermann".into()))
        };
        let pad = if own {
            cf.quantity_opt(cx, &zc::PAD_STIFFNESS)
        } else {
            Some(None)
        };
        let bal = if own {
            cf.quantity_opt(cx, &zc::BALLAST_STIFFNESS)
        } else {
            Some(None)
        };
        let case_spans = if own {
            cf.finish(cx)
        } else {
            FieldSpans::new()
        };
        let (Some(lbl), Some(pad), Some(bal)) = (lbl, pad, bal) else {
            ok = false;
            continue;
        };
        let (Some(pad), Some(bal)) = (pad.or(pad0), bal.or(bal0)) else {
            let missing = if pad.or(pad0).is_none() {
                "pad_stiffness = 40 kN/mm"
            } else {
                "ballast_stiffness = 125 kN/mm"
            };
            cx.err(
                Diagnostic::error(
                    "missing_field",
                    format!(
                        "{} has no {}",
                        c.describe(),
                        missing.split(' ').next().unwrap_or("")
                    ),
                )
                .with_label(c.span, "set it here or in the enclosing `zimmermann` block")
                .with_help(format!("add `{missing}`")),
            );
            ok = false;
            continue;
        };
        out.push(ZimmermannCase {
            label: lbl,
            pad_stiffness: pad,
            ballast_stiffness: bal,
            span: decl_span(c),
            field_spans: case_spans,
        });
    }
    let mut spans = finish_with_cases(cx, f);
    if !ok {
        return None;
    }
    let rail = rail?;
    spans.nest("rail", &rail.field_spans);
    let z = Zimmermann {
        rail,
        spacing: a?,
        wheel_load: q?,
        sleeper_area: area?,
        cases: out,
    };
    Some((z, spans))
}

fn db1993(cx: &mut Cx<'_>, rec: &Record) -> Option<(Db1993, FieldSpans)> {
    let mut f = Fields::of(rec, &db::BLOCK);
    let t = f.quantity(cx, &db::T);
    let train = f.choice(cx, &db::TRAIN);
    let q = f.quantity_opt(cx, &db::WHEEL_LOAD);
    let mut out = Vec::new();
    let mut ok = true;
    for c in cases(rec) {
        let mut cf = Fields::of(c, &dc::BLOCK);
        let lbl = label(cx, &mut cf, c, &dc::LABEL);
        let v = cf.quantity(cx, &dc::SPEED);
        let quality = cf.value(cx, &dc::QUALITY).and_then(|qv| match &qv.kind {
            VKind::Num(_) => spec_num(cx, qv, &DB1993_QUALITY_N).map(|n| (n, None)),
            _ => choice::<TrackQuality>(cx, qv, dc::QUALITY.name).map(|tq| (tq.n(), Some(tq))),
        });
        let field_spans = cf.finish(cx);
        match (lbl, v, quality) {
            (Some(label), Some(speed), Some((n, quality))) => out.push(Db1993Case {
                label,
                speed,
                n,
                quality,
                span: decl_span(c),
                field_spans,
            }),
            _ => ok = false,
        }
    }
    if out.is_empty() && ok {
        cx.err(
            Diagnostic::error(
                "missing_field",
                format!("{} has no `case` blocks", rec.describe()),
            )
            .with_label(rec.span, "nothing to compute")
            .with_help("add `case c160 { speed = 160 km/h  quality = very_good }`"),
        );
        ok = false;
    }
    let spans = finish_with_cases(cx, f);
    if !ok {
        return None;
    }
    let d = Db1993 {
        t: t?,
        train: train?,
        wheel_load: q?,
        cases: out,
    };
    Some((d, spans))
}

/// One analysis block (`kind` is one of [`ANALYSES`]).
pub(crate) fn analysis(cx: &mut Cx<'_>, rec: &Record) -> Option<Analysis> {
    let (kind, field_spans) = match rec.kind.as_str() {
        "zimmermann" => {
            let (z, spans) = zimmermann(cx, rec)?;
            (AnalysisKind::Zimmermann(z), spans)
        }
        "db1993" => {
            let (d, spans) = db1993(cx, rec)?;
            (AnalysisKind::Db1993(d), spans)
        }
        "limit_curve" => {
            let mut f = Fields::of(rec, &lcs::BLOCK);
            let q = f.quantity_opt(cx, &lcs::WHEEL_LOAD);
            let v = f.quantities(cx, &lcs::SPEEDS);
            let spans = f.finish(cx);
            let v = v?;
            // §6.4: the curve is stated for straight track, 60 ≤ V ≤ 300 km/h.
            if let Some(bad) = v
                .iter()
                .find(|s| **s * 3.6 < 60.0 - 1e-9 || **s * 3.6 > 300.0 + 1e-9)
            {
                let span = rec.field("speeds").map_or(rec.span, |x| x.value.span);
                cx.err(
                    Diagnostic::error(
                        "out_of_range",
                        format!(
                            "the §6.4 limit curve holds from 60 to 300 km/h; {} km/h is outside",
                            crate::units::format_number(bad * 3.6)
                        ),
                    )
                    .with_label(span, "speed out of range")
                    .with_help("keep the speeds between 60 km/h and 300 km/h"),
                );
                return None;
            }
            let l = LimitCurve {
                wheel_load: q?,
                speeds: v,
            };
            (AnalysisKind::LimitCurve(l), spans)
        }
        "min_length" => {
            let mut f = Fields::of(rec, &ml::BLOCK);
            let fr = f.quantity(cx, &ml::CAR_BODY_FREQUENCY);
            let n = f.whole(cx, &ml::REPEATS);
            let r = f.quantity(cx, &ml::ROUND_DOWN_TO);
            let v = f.quantities(cx, &ml::SPEEDS);
            let spans = f.finish(cx);
            let m = MinLength {
                car_body_frequency: fr?,
                repeats: u32::try_from(n?).ok()?,
                round_down_to: r?,
                speeds: v?,
            };
            (AnalysisKind::MinLength(m), spans)
        }
        _ => {
            let mut f = Fields::of(rec, &wl::BLOCK);
            let fr = f.quantities(cx, &wl::FREQUENCIES);
            let v = f.quantities(cx, &wl::SPEEDS);
            let spans = f.finish(cx);
            let w = Wavelength {
                frequencies: fr?,
                speeds: v?,
            };
            (AnalysisKind::Wavelength(w), spans)
        }
    };
    Some(Analysis {
        name: rec.name.clone().unwrap_or_else(|| rec.kind.clone()),
        kind,
        span: decl_span(rec),
        field_spans,
    })
}
