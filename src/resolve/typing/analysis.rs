//! Closed-form analysis blocks inside a scenario.

use super::{count, decl_span, num, num_list, record, string, symbol, Cx, Fields, Limit};
use crate::diag::Diagnostic;
use crate::ir::{
    Analysis, AnalysisKind, Db1993, Db1993Case, FieldSpans, LimitCurve, MinLength, TrackQuality,
    TrainKind, Wavelength, Zimmermann, ZimmermannCase,
};
use crate::resolve::builtins::{QUALITIES, TRAINS};
use crate::resolve::value::{Record, VKind};
use crate::units::Dim;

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

fn label(cx: &mut Cx<'_>, f: &mut Fields<'_>, rec: &Record) -> Option<String> {
    match f.opt("label") {
        None => Some(rec.name.clone().unwrap_or_else(|| rec.kind.clone())),
        Some(v) => string(cx, v, "label", "\"soft pad\"").map(str::to_string),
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
    let mut f = Fields::new(rec);
    let rail = f
        .req(cx, "rail", "r60e2")
        .and_then(|v| record(cx, v, "rail", "rail"))
        .and_then(|r| super::rail(cx, r));
    let a = f.req_num(cx, "spacing", Dim::LENGTH, Limit::Positive, "600 mm");
    let q = f.req_num(cx, "wheel_load", Dim::FORCE, Limit::Positive, "100 kN");
    let area = f.opt_num(
        cx,
        "sleeper_area",
        Dim::AREA,
        Limit::Positive,
        "546000 mm^2",
    );
    let pad0 = f.opt_num(
        cx,
        "pad_stiffness",
        Dim::STIFFNESS,
        Limit::Positive,
        "40 kN/mm",
    );
    let bal0 = f.opt_num(
        cx,
        "ballast_stiffness",
        Dim::STIFFNESS,
        Limit::Positive,
        "125 kN/mm",
    );
    let (pad0, bal0) = (pad0?, bal0?);
    let mut out = Vec::new();
    let mut ok = true;
    let list = cases(rec);
    let case_recs: Vec<&Record> = if list.is_empty() { vec![rec] } else { list };
    for c in case_recs {
        let own = !std::ptr::eq(c, rec);
        let mut cf = Fields::new(c);
        let lbl = if own {
            label(cx, &mut cf, c)
        } else {
            Some(rec.name.clone().unwrap_or_else(|| "zimmermann".into()))
        };
        let pad = if own {
            cf.opt_num(
                cx,
                "pad_stiffness",
                Dim::STIFFNESS,
                Limit::Positive,
                "40 kN/mm",
            )
        } else {
            Some(None)
        };
        let bal = if own {
            cf.opt_num(
                cx,
                "ballast_stiffness",
                Dim::STIFFNESS,
                Limit::Positive,
                "125 kN/mm",
            )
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
    let mut f = Fields::new(rec);
    let t = f.num_or(cx, "t", Dim::NONE, Limit::Positive, "3", 3.0);
    let train = f.symbol_or(cx, "train", TRAINS, "passenger");
    let q = f.opt_num(cx, "wheel_load", Dim::FORCE, Limit::Positive, "105 kN");
    let mut out = Vec::new();
    let mut ok = true;
    for c in cases(rec) {
        let mut cf = Fields::new(c);
        let lbl = label(cx, &mut cf, c);
        let v = cf.req_num(cx, "speed", Dim::SPEED, Limit::Positive, "160 km/h");
        let quality =
            cf.req(cx, "quality", "very_good")
                .and_then(|qv| match &qv.kind {
                    VKind::Num(_) => num(cx, qv, Dim::NONE, Limit::Positive, "quality", "0.10")
                        .map(|n| (n, None)),
                    _ => symbol(cx, qv, "quality", QUALITIES).map(|s| {
                        let tq = match s {
                            "very_good" => TrackQuality::VeryGood,
                            "good" => TrackQuality::Good,
                            "bad" => TrackQuality::Bad,
                            _ => TrackQuality::VeryBad,
                        };
                        (tq.n(), Some(tq))
                    }),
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
        train: if train? == "freight" {
            TrainKind::Freight
        } else {
            TrainKind::Passenger
        },
        wheel_load: q?,
        cases: out,
    };
    Some((d, spans))
}

fn speeds(cx: &mut Cx<'_>, f: &mut Fields<'_>) -> Option<Vec<f64>> {
    f.req(cx, "speeds", "[160 km/h, 250 km/h, 300 km/h]")
        .and_then(|v| num_list(cx, v, Dim::SPEED, Limit::Positive, "speeds", "160 km/h"))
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
            let mut f = Fields::new(rec);
            let q = f.opt_num(cx, "wheel_load", Dim::FORCE, Limit::Positive, "105 kN");
            let v = speeds(cx, &mut f);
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
            let mut f = Fields::new(rec);
            let fr = f.req_num(
                cx,
                "car_body_frequency",
                Dim::FREQUENCY,
                Limit::Positive,
                "1 Hz",
            );
            let n = f
                .req(cx, "repeats", "8")
                .and_then(|v| count(cx, v, 1, "repeats"));
            let r = f.req_num(cx, "round_down_to", Dim::LENGTH, Limit::Positive, "50 m");
            let v = speeds(cx, &mut f);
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
            let mut f = Fields::new(rec);
            let fr = f.req(cx, "frequencies", "[4.5 Hz, 20 Hz]").and_then(|v| {
                num_list(
                    cx,
                    v,
                    Dim::FREQUENCY,
                    Limit::Positive,
                    "frequencies",
                    "4.5 Hz",
                )
            });
            let v = speeds(cx, &mut f);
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
