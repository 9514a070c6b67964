//! `trackside` blocks and their `strain_record(…)` and `vibration_record(…)` calls.

use super::{data_file, decl_span, list, record, vehicle, Cx, Fields};
use crate::diag::Diagnostic;
use crate::ir::{
    strain_record_schema as sr, trackside_schema as ts, vibration_record_schema as vr,
};
use crate::ir::{StrainRecordSource, Trackside, VibrationRecordSource};
use crate::resolve::value::{Record, VKind, Value};

/// How to write a record, for help lines.
const RECORD_EXAMPLE: &str = "strain_record(\"passage_1.csv\", allocation = \"allocation.csv\")";
/// How to write a vibration record, for help lines.
const VIBRATION_EXAMPLE: &str = "vibration_record(\"hammer_a.csv\", hammer = \"force_n\")";

/// A `trackside` block.
pub(crate) fn trackside(cx: &mut Cx<'_>, rec: &Record) -> Option<Trackside> {
    let mut f = Fields::of(rec, &ts::BLOCK);
    let records = match f.value(cx, &ts::RECORDS) {
        None => Some(Vec::new()),
        Some(v) => calls(cx, v, "records", RECORD_EXAMPLE, strain_record),
    };
    let vibration = match f.value(cx, &ts::VIBRATION) {
        None => Some(Vec::new()),
        Some(v) => calls(cx, v, "vibration", VIBRATION_EXAMPLE, vibration_record),
    };
    if matches!((&records, &vibration), (Some(r), Some(v)) if r.is_empty() && v.is_empty()) {
        cx.err(
            Diagnostic::error("missing_field", format!("{} has no record", f.what()))
                .with_label(rec.span, "`records` or `vibration` is required here")
                .with_help(format!("add `records = [{RECORD_EXAMPLE}]`")),
        );
        return None;
    }
    let veh = match f.value(cx, &ts::VEHICLE) {
        None => Some(None),
        Some(v) => record(cx, v, "vehicle", "vehicle")
            .and_then(|r| vehicle(cx, r))
            .map(Some),
    };
    let axles = f.whole_opt(cx, &ts::AXLES);
    let threshold = f.quantity(cx, &ts::THRESHOLD);
    let interval = f.quantity(cx, &ts::MIN_AXLE_INTERVAL);
    let e = f.quantity(cx, &ts::YOUNGS_MODULUS);
    let field_spans = f.finish(cx);
    Some(Trackside {
        name: rec.name.clone().unwrap_or_else(|| "trackside".into()),
        records: records?,
        vibration: vibration?,
        vehicle: veh?,
        axles: axles?.and_then(|a| usize::try_from(a).ok()),
        threshold: threshold?,
        min_axle_interval: interval?,
        youngs_modulus: e?,
        span: decl_span(rec),
        field_spans,
    })
}

/// `records` or `vibration`: one call or a non-empty list of calls, each typed by `one`.
fn calls<T>(
    cx: &mut Cx<'_>,
    v: &Value,
    what: &str,
    example: &str,
    one: fn(&mut Cx<'_>, &Value) -> Option<T>,
) -> Option<Vec<T>> {
    let items = list(cx, v, what)?;
    if items.is_empty() {
        cx.err(
            Diagnostic::error("empty_list", format!("`{what}` lists no record"))
                .with_label(v.span, "no record here")
                .with_help(format!("write `{what} = [{example}]`")),
        );
        return None;
    }
    let typed: Vec<Option<T>> = items.iter().map(|i| one(cx, i)).collect();
    typed.into_iter().collect()
}

/// A value that must be a call of `func`; reported otherwise.
fn call_of<'v>(
    cx: &mut Cx<'_>,
    v: &'v Value,
    func: &str,
    example: &str,
) -> Option<&'v crate::resolve::value::Call> {
    match &v.kind {
        VKind::Call(c) if c.func == func => Some(c),
        VKind::Error => None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("expected a `{func}(…)`, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(format!("write `{example}`")),
            );
            None
        }
    }
}

/// One `strain_record(file, allocation = file)`.
fn strain_record(cx: &mut Cx<'_>, v: &Value) -> Option<StrainRecordSource> {
    let call = call_of(cx, v, "strain_record", RECORD_EXAMPLE)?;
    let rec = call.as_record();
    let mut f = Fields::of(&rec, &sr::BLOCK);
    let file = f
        .value(cx, &sr::FILE)
        .and_then(|fv| data_file(cx, fv, call.dir.as_deref(), "file"));
    let allocation = f
        .value(cx, &sr::ALLOCATION)
        .and_then(|fv| data_file(cx, fv, call.dir.as_deref(), "allocation"));
    f.finish(cx);
    Some(StrainRecordSource {
        file: file?,
        allocation: allocation?,
        span: v.span,
    })
}

/// One `vibration_record(file, hammer = column, resolution = 1.25 Hz)`.
fn vibration_record(cx: &mut Cx<'_>, v: &Value) -> Option<VibrationRecordSource> {
    let call = call_of(cx, v, "vibration_record", VIBRATION_EXAMPLE)?;
    let rec = call.as_record();
    let mut f = Fields::of(&rec, &vr::BLOCK);
    let file = f
        .value(cx, &vr::FILE)
        .and_then(|fv| data_file(cx, fv, call.dir.as_deref(), "file"));
    let hammer = match f.opt(vr::HAMMER.name) {
        None => Some(None),
        Some(h) => super::string(cx, h, "hammer", vr::HAMMER.example).map(|s| Some(s.to_string())),
    };
    let resolution = f.quantity(cx, &vr::RESOLUTION);
    f.finish(cx);
    Some(VibrationRecordSource {
        file: file?,
        hammer: hammer?,
        resolution: resolution?,
        span: v.span,
    })
}
