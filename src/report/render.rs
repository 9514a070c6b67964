//! Renderers: bundle → file contents. Pure functions (no I/O), deterministic.

use serde_json::Value;

use crate::diag::text::escape_text;

use super::escape::{html_text, md_text, MdContext};
use super::model::{Bundle, Cell, Table};
use super::ReportError;

/// Tables longer than this are summarised in the reports (an excerpt, the columns' ranges);
/// the full table is in `tables/<id>.csv` and `tables.xlsx` (and collapsed in the HTML).
pub const LONG_TABLE: usize = 20;
/// Rows of a long table's excerpt: the first ones, then the last ones.
const EXCERPT_HEAD: usize = 5;
const EXCERPT_TAIL: usize = 2;

/// The rows a report shows of `t`: all of a short table; the first and last rows of a long
/// one, with `None` standing for the rows left out.
pub fn shown_rows(t: &Table) -> Vec<Option<&[Cell]>> {
    let n = t.rows.len();
    if n <= LONG_TABLE {
        return t.rows.iter().map(|r| Some(r.as_slice())).collect();
    }
    let mut out: Vec<Option<&[Cell]>> = t.rows[..EXCERPT_HEAD]
        .iter()
        .map(|r| Some(r.as_slice()))
        .collect();
    out.push(None);
    out.extend(
        t.rows[n - EXCERPT_TAIL..]
            .iter()
            .map(|r| Some(r.as_slice())),
    );
    out
}

/// What a long table's excerpt leaves out, in words: the row count, each number column's
/// range (at the table's rounding), and where the full table is. `None` for a short table.
pub fn excerpt_note(t: &Table) -> Option<String> {
    let n = t.rows.len();
    if n <= LONG_TABLE {
        return None;
    }
    let mut ranges = Vec::new();
    for (j, c) in t.columns.iter().enumerate() {
        let mut lo: Option<&Cell> = None;
        let mut hi: Option<&Cell> = None;
        let value = |c: &Cell| match c {
            Cell::Number { value, .. } => Some(*value),
            _ => None,
        };
        for cell in t.rows.iter().filter_map(|r| r.get(j)) {
            let Some(v) = value(cell) else { continue };
            if lo.and_then(value).is_none_or(|l| v < l) {
                lo = Some(cell);
            }
            if hi.and_then(value).is_none_or(|h| v > h) {
                hi = Some(cell);
            }
        }
        if let (Some(lo), Some(hi)) = (lo, hi) {
            ranges.push(format!("{} {} … {}", c.heading(), lo.render(), hi.render()));
        }
    }
    let ranges = if ranges.is_empty() {
        String::new()
    } else {
        format!(" Ranges: {}.", ranges.join("; "))
    };
    Some(format!(
        "{n} rows; shown: the first {EXCERPT_HEAD} and the last {EXCERPT_TAIL}.{ranges} The \
         full table: `tables/{}.csv`, sheet `{}` of `tables.xlsx`.",
        t.id,
        super::xlsx::sheet_name(&t.id)
    ))
}

fn markdown_table(out: &mut String, t: &Table) {
    let line = |s: &str| md_text(s.trim(), MdContext::Line);
    let cell = |s: &str| md_text(s, MdContext::Cell);
    out.push_str(&format!(
        "\n**Table {}.** {}\n\n",
        line(&t.id),
        line(&t.caption)
    ));
    let headings: Vec<String> = t.columns.iter().map(|c| cell(&c.heading())).collect();
    out.push_str(&format!("| {} |\n", headings.join(" | ")));
    let aligns: Vec<&str> = (0..t.columns.len())
        .map(|j| {
            if t.rows.iter().any(|r| r.get(j).is_some_and(Cell::is_number)) {
                "---:"
            } else {
                "---"
            }
        })
        .collect();
    out.push_str(&format!("|{}|\n", aligns.join("|")));
    for row in shown_rows(t) {
        let cells: Vec<String> = match row {
            Some(row) => row.iter().map(|c| cell(&c.render())).collect(),
            None => vec!["…".to_owned(); t.columns.len()],
        };
        out.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    match excerpt_note(t) {
        Some(note) => out.push_str(&format!("\n{}\n", md_text(&note, MdContext::Block))),
        None => out.push_str(&format!("\nCSV: `tables/{}.csv`\n", t.id)),
    }
}

/// `report.md`: headings, paragraphs, pipe tables (numbers right-aligned; a long table as an
/// excerpt with its ranges, see [`LONG_TABLE`]) and image links to `figures/<id>.svg`, then a
/// provenance footer. Every text is escaped ([`md_text`]).
pub fn markdown(bundle: &Bundle) -> String {
    let line = |s: &str| md_text(s.trim(), MdContext::Line);
    let mut out = format!("# {}\n", line(&bundle.title));
    for section in &bundle.sections {
        out.push_str(&format!("\n## {}\n", line(&section.title)));
        for p in &section.paragraphs {
            out.push_str(&format!("\n{}\n", md_text(p.trim(), MdContext::Block)));
        }
        for t in &section.tables {
            markdown_table(&mut out, t);
        }
        for f in &section.figures {
            out.push_str(&format!(
                "\n![{}](figures/{}.svg)\n\n*Figure {}.* {}\n",
                md_text(f.caption.trim(), MdContext::LinkText),
                f.id,
                line(&f.id),
                line(&f.caption)
            ));
        }
        for p in &section.details {
            out.push_str(&format!("\n{}\n", md_text(p.trim(), MdContext::Block)));
        }
    }
    let m = &bundle.manifest;
    out.push_str(&format!(
        "\n---\n\n{}\n",
        md_text(
            &format!(
                "Scenario `{}` (sha256 `{}`), dvti {} (commit `{}`). Inputs and settings: \
                 `manifest.json`.",
                m.scenario.name, m.scenario.sha256, m.dvti_version, m.git_commit
            ),
            MdContext::Block
        )
    ));
    out
}

/// Escapes text for HTML content and attribute values (control characters made visible).
pub fn html_escape(s: &str) -> String {
    html_text(s)
}

/// `report.html`: one self-contained page (inline style, inline SVG, no external resource)
/// with a table of contents, an anchor per section, table and figure, long tables collapsed
/// behind their excerpt, and a print stylesheet (see [`super::html`]).
pub fn html(bundle: &Bundle) -> Result<String, ReportError> {
    super::html::page(bundle)
}

/// `tables/<id>.csv`: a header row of `name [unit]`, then the rows as rendered, `\n` line ends.
pub fn table_csv(t: &Table) -> Result<String, ReportError> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let csv_err = |e: csv::Error| ReportError::Render {
        what: format!("table {}", t.id),
        reason: e.to_string(),
    };
    // Text cells are data, kept as written, but no control character reaches the file.
    let text = |s: String| escape_text(&s).into_owned();
    w.write_record(t.columns.iter().map(|c| text(c.heading())))
        .map_err(csv_err)?;
    for row in &t.rows {
        w.write_record(row.iter().map(|c| text(c.render())))
            .map_err(csv_err)?;
    }
    let bytes = w.into_inner().map_err(|e| ReportError::Render {
        what: format!("table {}", t.id),
        reason: e.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|e| ReportError::Render {
        what: format!("table {}", t.id),
        reason: e.to_string(),
    })
}

/// `value` with every object's keys sorted, whatever serde_json's map order is.
pub fn canonical_json(value: &Value) -> Value {
    match value {
        Value::Object(map) => {
            let mut entries: Vec<(&String, &Value)> = map.iter().collect();
            entries.sort_by(|a, b| a.0.cmp(b.0));
            Value::Object(
                entries
                    .into_iter()
                    .map(|(k, v)| (k.clone(), canonical_json(v)))
                    .collect(),
            )
        }
        Value::Array(items) => Value::Array(items.iter().map(canonical_json).collect()),
        other => other.clone(),
    }
}

/// Pretty JSON with sorted keys and a final newline.
pub fn pretty_json<T: serde::Serialize>(what: &str, value: &T) -> Result<String, ReportError> {
    let v = serde_json::to_value(value).map_err(|e| ReportError::Render {
        what: what.to_owned(),
        reason: e.to_string(),
    })?;
    let mut s =
        serde_json::to_string_pretty(&canonical_json(&v)).map_err(|e| ReportError::Render {
            what: what.to_owned(),
            reason: e.to_string(),
        })?;
    s.push('\n');
    Ok(s)
}
