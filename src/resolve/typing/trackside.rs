//! `trackside` blocks and `strain_record(…)` calls.

use super::{data_file, decl_span, list, record, vehicle, Cx, Fields};
use crate::diag::Diagnostic;
use crate::ir::{strain_record_schema as sr, trackside_schema as ts};
use crate::ir::{StrainRecordSource, Trackside};
use crate::resolve::value::{Record, VKind, Value};

/// How to write a record, for help lines.
const RECORD_EXAMPLE: &str = "strain_record(\"passage_1.csv\", allocation = \"allocation.csv\")";

/// A `trackside` block.
pub(crate) fn trackside(cx: &mut Cx<'_>, rec: &Record) -> Option<Trackside> {
    let mut f = Fields::of(rec, &ts::BLOCK);
    let records = match f.value(cx, &ts::RECORDS) {
        None => None,
        Some(v) => records(cx, v),
    };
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
        vehicle: veh?,
        axles: axles?.and_then(|a| usize::try_from(a).ok()),
        threshold: threshold?,
        min_axle_interval: interval?,
        youngs_modulus: e?,
        span: decl_span(rec),
        field_spans,
    })
}

/// `records`: one `strain_record(…)` or a non-empty list of them.
fn records(cx: &mut Cx<'_>, v: &Value) -> Option<Vec<StrainRecordSource>> {
    let items = list(cx, v, "records")?;
    if items.is_empty() {
        cx.err(
            Diagnostic::error("empty_list", "`records` lists no record")
                .with_label(v.span, "no train here")
                .with_help(format!("write `records = [{RECORD_EXAMPLE}]`")),
        );
        return None;
    }
    let typed: Vec<Option<StrainRecordSource>> =
        items.iter().map(|i| strain_record(cx, i)).collect();
    typed.into_iter().collect()
}

/// One `strain_record(file, allocation = file)`.
fn strain_record(cx: &mut Cx<'_>, v: &Value) -> Option<StrainRecordSource> {
    let call = match &v.kind {
        VKind::Call(c) if c.func == "strain_record" => c,
        VKind::Error => return None,
        _ => {
            cx.err(
                Diagnostic::error(
                    "wrong_type",
                    format!("`records` holds strain records, found {}", v.describe()),
                )
                .with_label(v.span, format!("this is {}", v.describe()))
                .with_help(format!("write `{RECORD_EXAMPLE}`")),
            );
            return None;
        }
    };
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
