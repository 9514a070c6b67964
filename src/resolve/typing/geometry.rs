//! Geometry sources (`psd`, `wagon`, `excitation`, `scale_sd`, `sum`, `cut`, `ramp`) and
//! `spectrum` blocks.

use super::{data_file, decl_span, list, record, seed, string, Cx, Fields, Limit};
use crate::diag::Diagnostic;
use crate::ir::{Band, Chord, FieldSpans, Geometry, GeometryKind, Spectrum};
use crate::resolve::value::{Call, Record, VKind, Value};
use crate::units::Dim;

/// A `spectrum` block (ORE B176 / ERRI form).
pub(crate) fn spectrum(cx: &mut Cx<'_>, rec: &Record) -> Option<Spectrum> {
    let mut f = Fields::new(rec);
    let a = f.req_num(
        cx,
        "a",
        Dim::SPECTRUM_CONSTANT,
        Limit::Positive,
        "4.032e-7 m*rad",
    );
    let wc = f.req_num(
        cx,
        "omega_c",
        Dim::WAVENUMBER,
        Limit::Positive,
        "0.8246 rad/m",
    );
    let wr = f.req_num(
        cx,
        "omega_r",
        Dim::WAVENUMBER,
        Limit::Positive,
        "0.0206 rad/m",
    );
    let sd = f.opt_num(cx, "sd", Dim::LENGTH, Limit::Positive, "0.91 mm");
    let field_spans = f.finish(cx);
    Some(Spectrum {
        name: rec.name.clone().unwrap_or_default(),
        a: a?,
        omega_c: wc?,
        omega_r: wr?,
        target_sd: sd?,
        span: decl_span(rec),
        field_spans,
    })
}

/// A wavelength band written as a range of lengths, `0.5 m .. 50 m`.
fn band(cx: &mut Cx<'_>, v: &Value) -> Option<Band> {
    match &v.kind {
        VKind::Range { start, end, step } => {
            if let Some(st) = step {
                cx.err(
                    Diagnostic::error("wrong_type", "a wavelength band has no `step`")
                        .with_label(st.span, "remove this")
                        .with_help("write `band = 0.5 m .. 50 m`"),
                );
                return None;
            }
            let lo = super::num(
                cx,
                start,
                Dim::LENGTH,
                Limit::Positive,
                "band",
                "0.5 m .. 50 m",
            );
            let hi = super::num(
                cx,
                end,
                Dim::LENGTH,
                Limit::Positive,
                "band",
                "0.5 m .. 50 m",
            );
            let (lo, hi) = (lo?, hi?);
            if lo >= hi {
                cx.err(
                    Diagnostic::error(
                        "out_of_range",
                        "the band's shortest wavelength must come first",
                    )
                    .with_label(v.span, "the lower end is not below the upper end")
                    .with_help("write `band = 0.5 m .. 50 m`"),
                );
                return None;
            }
            Some(Band {
                min_wavelength: lo,
                max_wavelength: hi,
            })
        }
        VKind::Error => None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!(
                        "`band` must be a range of wavelengths, found {}",
                        v.describe()
                    ),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help("write `band = 0.5 m .. 50 m`"),
            );
            None
        }
    }
}

fn chord(cx: &mut Cx<'_>, v: &Value) -> Option<(Chord, FieldSpans)> {
    let c = match &v.kind {
        VKind::Call(c) if c.func == "chord" => c,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`chord` must be `chord(…)`, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help("write `chord = chord(behind = 2 m, ahead = 4 m)`"),
            );
            return None;
        }
    };
    let rec = c.as_record();
    let mut f = Fields::new(&rec);
    let b = f.req_num(cx, "behind", Dim::LENGTH, Limit::Positive, "2 m");
    let a = f.req_num(cx, "ahead", Dim::LENGTH, Limit::Positive, "4 m");
    let ch = Chord {
        behind: b?,
        ahead: a?,
    };
    Some((ch, f.spans()))
}

const GEOMETRY_FUNCS: &[&str] = &[
    "psd",
    "wagon",
    "excitation",
    "scale_sd",
    "sum",
    "cut",
    "ramp",
];

/// A geometry source.
pub(crate) fn geometry(cx: &mut Cx<'_>, v: &Value, what: &str) -> Option<Geometry> {
    let call = match &v.kind {
        VKind::Call(c) if GEOMETRY_FUNCS.contains(&c.func) => c,
        VKind::Error => return None,
        _ => {
            let help = if matches!(&v.kind, VKind::Record(r) if r.kind == "spectrum") {
                "a spectrum is not a track: make one from it with `psd(spectrum, length = 500 m, seed = 1)`"
            } else {
                "write `psd(erri_low_vertical, length = 500 m, seed = 1)`, `wagon(\"file.csv\", chord = chord(behind = 2 m, ahead = 4 m))` or a name bound to one"
            };
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`{what}` must be a geometry source, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(help),
            );
            return None;
        }
    };
    let (kind, field_spans) = geometry_kind(cx, call)?;
    Some(Geometry {
        kind,
        span: call.span,
        field_spans,
    })
}

/// The kind of a geometry call and where its arguments are written (a nested source's under
/// `source.`, a spectrum's under `spectrum.`).
fn geometry_kind(cx: &mut Cx<'_>, c: &Call) -> Option<(GeometryKind, FieldSpans)> {
    let rec = c.as_record();
    let mut f = Fields::new(&rec);
    let sub = |cx: &mut Cx<'_>, f: &mut Fields<'_>| {
        let g = f
            .req(cx, "source", "g2012")
            .and_then(|v| geometry(cx, v, "source"))?;
        f.nest("source", &g.field_spans);
        Some(Box::new(g))
    };
    let kind = match c.func {
        "psd" => {
            let sp = f
                .req(cx, "spectrum", "erri_low_vertical")
                .and_then(|v| record(cx, v, "spectrum", "spectrum"))
                .and_then(|r| spectrum(cx, r));
            if let Some(sp) = &sp {
                f.nest("spectrum", &sp.field_spans);
            }
            let length = f.req_num(cx, "length", Dim::LENGTH, Limit::Positive, "500 m");
            let b = match f.opt("band") {
                None => Some(Band::default()),
                Some(v) => band(cx, v),
            };
            let step = f.num_or(cx, "step", Dim::LENGTH, Limit::Positive, "0.01 m", 0.01);
            let s = f.req(cx, "seed", "2012").and_then(|v| seed(cx, v));
            let (length, b, step) = (length?, b?, step?);
            if 2.0 * step > b.min_wavelength {
                cx.err(
                    Diagnostic::error(
                        "out_of_range",
                        format!(
                            "a step of {} m cannot represent wavelengths down to {} m",
                            crate::units::format_number(step),
                            crate::units::format_number(b.min_wavelength)
                        ),
                    )
                    .with_label(c.span, "step too coarse for the band")
                    .with_help(format!(
                        "the shortest wavelength needs at least two samples: use `step = {} m` or less",
                        crate::units::format_number(b.min_wavelength / 2.0)
                    )),
                );
                return None;
            }
            if length < b.max_wavelength {
                cx.err(
                    Diagnostic::error(
                        "out_of_range",
                        format!(
                            "a {} m realisation cannot hold wavelengths up to {} m",
                            crate::units::format_number(length),
                            crate::units::format_number(b.max_wavelength)
                        ),
                    )
                    .with_label(c.span, "length shorter than the longest wavelength")
                    .with_help("make `length` longer or the band's upper end shorter"),
                );
                return None;
            }
            GeometryKind::Psd {
                spectrum: sp?,
                length,
                band: b,
                step,
                seed: s?,
            }
        }
        "wagon" => {
            let file = f
                .req(cx, "file", "\"wagon.csv\"")
                .and_then(|v| data_file(cx, v, c.dir.as_deref(), "file"));
            let channel = match f.opt("channel") {
                None => Some("A1".to_string()),
                Some(v) => string(cx, v, "channel", "\"A1\"").and_then(|s| {
                    if ["A1", "A2", "Pfeilhöhe"].contains(&s) {
                        Some(s.to_string())
                    } else {
                        cx.err(
                            Diagnostic::error("out_of_range", format!("unknown wagon channel `{s}`"))
                                .with_label(v.span, "not a chord channel")
                                .with_help("the chord channels are \"A1\", \"A2\" (vertical) and \"Pfeilhöhe\" (lateral)"),
                        );
                        None
                    }
                }),
            };
            let ch = f
                .req(cx, "chord", "chord(behind = 2 m, ahead = 4 m)")
                .and_then(|v| chord(cx, v))
                .map(|(ch, spans)| {
                    f.nest("chord", &spans);
                    ch
                });
            let b = match f.opt("band") {
                None => Some(Band::default()),
                Some(v) => band(cx, v),
            };
            GeometryKind::Wagon {
                file: file?,
                channel: channel?,
                chord: ch?,
                band: b?,
            }
        }
        "excitation" => {
            let file = f
                .req(cx, "file", "\"excitation.txt\"")
                .and_then(|v| data_file(cx, v, c.dir.as_deref(), "file"));
            GeometryKind::Excitation { file: file? }
        }
        "scale_sd" => {
            let s = sub(cx, &mut f);
            let sd = f.req_num(cx, "sd", Dim::LENGTH, Limit::Positive, "0.74 mm");
            GeometryKind::ScaleSd {
                source: s?,
                sd: sd?,
            }
        }
        "sum" => {
            let items = f
                .req(cx, "sources", "a, b")
                .and_then(|v| list(cx, v, "sources"))?;
            let mut parts = Vec::new();
            let mut ok = true;
            for (k, i) in items.iter().enumerate() {
                match geometry(cx, i, "sources") {
                    Some(g) => {
                        f.nest(&format!("sources.{k}"), &g.field_spans);
                        parts.push(g);
                    }
                    None => ok = false,
                }
            }
            if !ok {
                return None;
            }
            GeometryKind::Sum(parts)
        }
        "cut" => {
            let s = sub(cx, &mut f);
            let from = f.req_num(cx, "from", Dim::LENGTH, Limit::NonNegative, "100 m");
            let to = f.req_num(cx, "to", Dim::LENGTH, Limit::Positive, "600 m");
            let (from, to) = (from?, to?);
            if to <= from {
                cx.err(
                    Diagnostic::error("out_of_range", "`cut` needs `to` beyond `from`")
                        .with_label(c.span, "empty section"),
                );
                return None;
            }
            GeometryKind::Cut {
                source: s?,
                from,
                to,
            }
        }
        _ => {
            let s = sub(cx, &mut f);
            let l = f.req_num(cx, "length", Dim::LENGTH, Limit::Positive, "20 m");
            GeometryKind::Ramp {
                source: s?,
                length: l?,
            }
        }
    };
    Some((kind, f.spans()))
}
