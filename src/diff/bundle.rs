//! `dvti diff BUNDLE_A BUNDLE_B`: which inputs and stages changed, and which table cells moved.
//!
//! Both bundles are read through their `manifest.json` (input hashes, the scenario's
//! canonical text hash, seeds, each stage's solver settings, every output's hash) and their
//! `tables/*.csv`. Cells are matched by table, row (its first cell, repeated labels numbered)
//! and column (header `name [unit]`); a numeric cell moved when its change exceeds both the
//! absolute tolerance of its column or unit and the relative tolerance. Moved cells are listed
//! worst first (largest relative change).

use crate::input::InputKind;
use crate::report::manifest::Manifest;
use crate::units::format_number;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// How far a cell may move before it counts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tolerance {
    /// Absolute tolerance for every cell without a more specific one.
    pub abs: f64,
    /// Relative tolerance (a fraction of the larger magnitude).
    pub rel: f64,
    /// Absolute tolerances by column name or unit (`DLF` → 0.5, `kN` → 0.1): the column name
    /// wins over the unit.
    pub by_key: BTreeMap<String, f64>,
    /// Only these columns are compared (empty: every column).
    pub only: Vec<String>,
}

impl Tolerance {
    /// The absolute tolerance of a cell of this column and unit.
    pub fn abs_for(&self, column: &str, unit: &str) -> f64 {
        self.by_key
            .get(column)
            .or_else(|| self.by_key.get(unit))
            .copied()
            .unwrap_or(self.abs)
    }
}

/// One numeric cell that moved beyond the tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct MovedCell {
    /// `tables/x.csv`.
    pub table: String,
    /// The row's label.
    pub row: String,
    /// The column's name (without unit).
    pub column: String,
    /// The unit (the header's `[unit]`, else the row's `unit` cell), maybe empty.
    pub unit: String,
    /// The values as written in the two tables.
    pub before: String,
    /// The value after.
    pub after: String,
    /// after − before.
    pub delta: f64,
    /// |delta| / max(|before|, |after|).
    pub relative: f64,
}

/// What differs between two bundles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BundleDiff {
    /// Whether the scenario's canonical text differs.
    pub scenario_changed: bool,
    /// Input files: (path, before sha256, after sha256), `None` when absent on one side.
    pub inputs: Vec<(String, Option<String>, Option<String>)>,
    /// Seeds that differ: (name, before, after).
    pub seeds: Vec<(String, Option<u64>, Option<u64>)>,
    /// Stages whose recorded solver settings differ.
    pub stages: Vec<String>,
    /// Output files whose hash differs (or exist on one side only).
    pub outputs: Vec<String>,
    /// Cells that moved, worst first.
    pub moved: Vec<MovedCell>,
    /// Cells compared.
    pub compared: usize,
    /// Non-numeric cells that differ, and rows or columns on one side only.
    pub other: Vec<String>,
    /// Figures present in both bundles (paths inside them), for the side-by-side report.
    pub figures: Vec<String>,
}

impl BundleDiff {
    /// True when nothing differs: no moved cell, no changed input, seed or stage.
    pub fn is_empty(&self) -> bool {
        !self.scenario_changed
            && self.inputs.is_empty()
            && self.seeds.is_empty()
            && self.stages.is_empty()
            && self.results_within_tolerance()
    }

    /// True when the results agree: no table cell moved beyond the tolerance, no row, column
    /// or text cell differs (what `--exit-code` gates on; a changed input is reported but is
    /// what a branch changes on purpose).
    pub fn results_within_tolerance(&self) -> bool {
        self.moved.is_empty() && self.other.is_empty()
    }
}

/// True when `p` is a directory holding a `manifest.json`.
pub fn is_bundle(p: &Path) -> bool {
    p.is_dir() && p.join("manifest.json").is_file()
}

fn read_text(p: &Path, what: &'static str) -> Result<String, String> {
    let bytes = crate::input::read(p, InputKind::data(what))
        .map_err(|e| format!("{}: {}", p.display(), e.predicate(InputKind::data(what))))?;
    String::from_utf8(bytes).map_err(|_| format!("{}: not valid UTF-8", p.display()))
}

fn manifest(dir: &Path) -> Result<Manifest, String> {
    let text = read_text(&dir.join("manifest.json"), "a bundle manifest")?;
    serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}: not a dvti manifest: {e}",
            dir.join("manifest.json").display()
        )
    })
}

/// Compares two bundles.
pub fn diff_bundles(a: &Path, b: &Path, tol: &Tolerance) -> Result<BundleDiff, String> {
    let ma = manifest(a)?;
    let mb = manifest(b)?;
    let mut d = BundleDiff {
        scenario_changed: ma.scenario.sha256 != mb.scenario.sha256,
        ..BundleDiff::default()
    };
    let ia: BTreeMap<_, _> = ma.inputs.iter().map(|i| (&i.path, &i.sha256)).collect();
    let ib: BTreeMap<_, _> = mb.inputs.iter().map(|i| (&i.path, &i.sha256)).collect();
    for p in ia.keys().chain(ib.keys()) {
        let (x, y) = (ia.get(p), ib.get(p));
        if x != y && !d.inputs.iter().any(|(q, ..)| q == *p) {
            d.inputs.push((
                p.to_string(),
                x.map(|s| s.to_string()),
                y.map(|s| s.to_string()),
            ));
        }
    }
    for k in ma.seeds.keys().chain(mb.seeds.keys()) {
        let (x, y) = (ma.seeds.get(k).copied(), mb.seeds.get(k).copied());
        if x != y && !d.seeds.iter().any(|(q, ..)| q == k) {
            d.seeds.push((k.clone(), x, y));
        }
    }
    for k in ma.solver_settings.keys().chain(mb.solver_settings.keys()) {
        if ma.solver_settings.get(k) != mb.solver_settings.get(k) && !d.stages.contains(k) {
            d.stages.push(k.clone());
        }
    }
    let oa: BTreeMap<_, _> = ma.outputs.iter().map(|o| (&o.path, &o.sha256)).collect();
    let ob: BTreeMap<_, _> = mb.outputs.iter().map(|o| (&o.path, &o.sha256)).collect();
    let paths: BTreeSet<&String> = oa.keys().chain(ob.keys()).copied().collect();
    for p in paths {
        let (x, y) = (oa.get(p), ob.get(p));
        if x != y {
            d.outputs.push(p.to_string());
        }
        if p.starts_with("figures/") && x.is_some() && y.is_some() {
            d.figures.push(p.to_string());
        }
        if !(p.starts_with("tables/") && p.ends_with(".csv")) {
            continue;
        }
        match (x, y) {
            (Some(x), Some(y)) if x != y => {
                compare_tables(&mut d, p, &a.join(p.as_str()), &b.join(p.as_str()), tol)?
            }
            (Some(_), None) => d.other.push(format!("{p}: only in the first bundle")),
            (None, Some(_)) => d.other.push(format!("{p}: only in the second bundle")),
            _ => {}
        }
    }
    d.moved.sort_by(|x, y| {
        y.relative
            .total_cmp(&x.relative)
            .then_with(|| x.table.cmp(&y.table))
    });
    Ok(d)
}

/// A table read as rows of cells keyed by row label and column header.
struct Table {
    header: Vec<String>,
    rows: Vec<(String, Vec<String>)>,
}

fn read_table(p: &Path) -> Result<Table, String> {
    let text = read_text(p, "a bundle table")?;
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header: Vec<String> = r
        .headers()
        .map_err(|e| format!("{}: {e}", p.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows: Vec<(String, Vec<String>)> = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", p.display()))?;
        let cells: Vec<String> = rec.iter().map(str::to_string).collect();
        let label = cells.first().cloned().unwrap_or_default();
        let n = rows
            .iter()
            .filter(|(l, _)| l.split(" #").next() == Some(&label))
            .count();
        let key = if n == 0 {
            label
        } else {
            format!("{label} #{}", n + 1)
        };
        rows.push((key, cells));
    }
    Ok(Table { header, rows })
}

/// `DLF [%]` → (`DLF`, `%`).
fn split_header(h: &str) -> (String, String) {
    match h.rsplit_once(" [") {
        Some((name, unit)) if unit.ends_with(']') => {
            (name.to_string(), unit.trim_end_matches(']').to_string())
        }
        _ => (h.to_string(), String::new()),
    }
}

fn compare_tables(
    d: &mut BundleDiff,
    name: &str,
    a: &Path,
    b: &Path,
    tol: &Tolerance,
) -> Result<(), String> {
    let ta = read_table(a)?;
    let tb = read_table(b)?;
    let unit_col = |t: &Table| t.header.iter().position(|h| h == "unit");
    // Non-numeric differences, counted per column with the first example.
    let mut text_cells: BTreeMap<String, (usize, String)> = BTreeMap::new();
    for (key, rb) in &tb.rows {
        let Some((_, ra)) = ta.rows.iter().find(|(k, _)| k == key) else {
            d.other
                .push(format!("{name}: row `{key}` only in the second bundle"));
            continue;
        };
        for (j, h) in tb.header.iter().enumerate().skip(1) {
            let Some(i) = ta.header.iter().position(|x| x == h) else {
                continue;
            };
            let (x, y) = (
                ra.get(i).map_or("", String::as_str),
                rb.get(j).map_or("", String::as_str),
            );
            let (column, mut unit) = split_header(h);
            if !tol.only.is_empty() && !tol.only.contains(&column) {
                continue;
            }
            if unit.is_empty() {
                if let Some(u) = unit_col(&tb).and_then(|u| rb.get(u)) {
                    unit = u.clone();
                }
            }
            match (x.trim().parse::<f64>(), y.trim().parse::<f64>()) {
                (Ok(p), Ok(q)) if p.is_finite() && q.is_finite() => {
                    d.compared += 1;
                    let delta = q - p;
                    let scale = p.abs().max(q.abs());
                    let relative = if scale > 0.0 {
                        delta.abs() / scale
                    } else {
                        0.0
                    };
                    let beyond =
                        delta.abs() > tol.abs_for(&column, &unit) && delta.abs() > tol.rel * scale;
                    if beyond {
                        d.moved.push(MovedCell {
                            table: name.to_string(),
                            row: key.clone(),
                            column,
                            unit,
                            before: x.to_string(),
                            after: y.to_string(),
                            delta,
                            relative,
                        });
                    }
                }
                _ if x != y => {
                    let e = text_cells.entry(h.clone()).or_insert((0, String::new()));
                    e.0 += 1;
                    if e.1.is_empty() {
                        e.1 = format!("row `{key}`: `{x}` → `{y}`");
                    }
                }
                _ => {}
            }
        }
    }
    for (h, (n, first)) in text_cells {
        let more = if n > 1 {
            format!(" and {} more", n - 1)
        } else {
            String::new()
        };
        d.other.push(format!("{name}: column `{h}`: {first}{more}"));
    }
    for (key, _) in &ta.rows {
        if !tb.rows.iter().any(|(k, _)| k == key) {
            d.other
                .push(format!("{name}: row `{key}` only in the first bundle"));
        }
    }
    for h in &ta.header {
        if !tb.header.contains(h) {
            d.other
                .push(format!("{name}: column `{h}` only in the first bundle"));
        }
    }
    for h in &tb.header {
        if !ta.header.contains(h) {
            d.other
                .push(format!("{name}: column `{h}` only in the second bundle"));
        }
    }
    Ok(())
}

/// The bundle diff as text (or markdown: the same lines, the moved cells as a table).
pub fn render(d: &BundleDiff, a: &str, b: &str, markdown: bool) -> String {
    use crate::diag::text::escape_line as e;
    let mut s = String::new();
    let mut line = |t: String| {
        s.push_str(&t);
        s.push('\n');
    };
    if markdown {
        line(format!("### dvti diff `{}` → `{}`\n", e(a), e(b)));
    } else {
        line(format!("dvti diff {} → {}", e(a), e(b)));
    }
    if d.is_empty() && d.outputs.iter().all(|o| o == "timing.json") {
        line("no change: same inputs, same stages, every table cell within tolerance".into());
    }
    line(format!(
        "scenario text: {}",
        if d.scenario_changed {
            "changed"
        } else {
            "same"
        }
    ));
    let short = |h: &Option<String>| {
        h.as_deref()
            .map_or("absent".into(), |h| h[..12.min(h.len())].to_string())
    };
    for (p, x, y) in &d.inputs {
        line(format!("input {}: {} → {}", e(p), short(x), short(y)));
    }
    for (k, x, y) in &d.seeds {
        let f = |v: &Option<u64>| v.map_or("absent".into(), |v| v.to_string());
        line(format!("seed {}: {} → {}", e(k), f(x), f(y)));
    }
    if d.stages.is_empty() {
        line("stages: same settings".into());
    } else {
        let names: Vec<_> = d.stages.iter().map(|s| e(s).into_owned()).collect();
        line(format!(
            "stages with changed settings: {}",
            names.join(", ")
        ));
    }
    let changed: Vec<_> = d.outputs.iter().map(|s| e(s).into_owned()).collect();
    if !changed.is_empty() {
        line(format!("output files that differ: {}", changed.join(", ")));
    }
    line(format!(
        "table cells: {} compared, {} moved beyond the tolerance",
        d.compared,
        d.moved.len()
    ));
    if markdown && !d.moved.is_empty() {
        line("\n| table | row | column | before | after | change | relative |".into());
        line("|---|---|---|---|---|---|---|".into());
    }
    for c in &d.moved {
        let unit = if c.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", c.unit)
        };
        let rel = format!("{:.2} %", 100.0 * c.relative);
        if markdown {
            use crate::report::escape::{md_text, MdContext::Cell};
            line(format!(
                "| {} | {} | {} | {} | {} | {:+}{} | {} |",
                md_text(&c.table, Cell),
                md_text(&c.row, Cell),
                md_text(&c.column, Cell),
                md_text(&c.before, Cell),
                md_text(&c.after, Cell),
                format_number(c.delta),
                md_text(&unit, Cell),
                rel
            ));
        } else {
            line(format!(
                "  {} · {} · {}: {} → {}{unit} ({}{}{unit}, {rel})",
                e(&c.table),
                e(&c.row),
                e(&c.column),
                e(&c.before),
                e(&c.after),
                if c.delta >= 0.0 { "+" } else { "" },
                format_number(c.delta),
            ));
        }
    }
    for o in &d.other {
        line(format!("  {}", e(o)));
    }
    s
}

/// An HTML page with the moved cells and each figure of both bundles side by side. The SVGs
/// are embedded as `<img>` data URLs, so nothing in them runs.
pub fn html(d: &BundleDiff, a: &Path, b: &Path) -> Result<String, String> {
    use crate::report::escape::html_text as h;
    let mut s = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>dvti diff</title>\
         <style>body{font-family:sans-serif}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}\
         .pair{display:flex;gap:1em}.pair img{width:48%}</style></head><body>\n",
    );
    let text = render(d, &a.to_string_lossy(), &b.to_string_lossy(), false);
    s.push_str(&format!("<pre>{}</pre>\n", h(&text)));
    for f in &d.figures {
        let img = |dir: &Path| -> Result<String, String> {
            let svg = read_text(&dir.join(f), "a bundle figure")?;
            Ok(format!(
                "<img alt=\"{}\" src=\"data:image/svg+xml,{}\">",
                h(&dir.join(f).to_string_lossy()),
                percent(&svg)
            ))
        };
        s.push_str(&format!(
            "<h2>{}</h2>\n<div class=\"pair\">{}{}</div>\n",
            h(f),
            img(a)?,
            img(b)?
        ));
    }
    s.push_str("</body></html>\n");
    Ok(s)
}

/// Percent-encodes everything but unreserved characters (a data URL's payload).
fn percent(s: &str) -> String {
    let mut out = String::with_capacity(s.len() * 2);
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~ ".contains(&b) {
            out.push(if b == b' ' { ' ' } else { b as char });
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out.replace(' ', "%20")
}
