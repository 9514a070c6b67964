//! Renderers: bundle → file contents. Pure functions (no I/O), deterministic.

use serde_json::Value;

use crate::diag::text::escape_text;

use super::escape::{html_text, md_text, MdContext};
use super::model::{Bundle, Cell, Figure, Table};
use super::ReportError;

/// `report.md`: headings, paragraphs, pipe tables (numbers right-aligned) and image links to
/// `figures/<id>.svg`, then a provenance footer. Every text is escaped ([`md_text`]).
pub fn markdown(bundle: &Bundle) -> String {
    let line = |s: &str| md_text(s.trim(), MdContext::Line);
    let cell = |s: &str| md_text(s, MdContext::Cell);
    let mut out = format!("# {}\n", line(&bundle.title));
    for section in &bundle.sections {
        out.push_str(&format!("\n## {}\n", line(&section.title)));
        for p in &section.paragraphs {
            out.push_str(&format!("\n{}\n", md_text(p.trim(), MdContext::Block)));
        }
        for t in &section.tables {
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
            for row in &t.rows {
                let cells: Vec<String> = row.iter().map(|c| cell(&c.render())).collect();
                out.push_str(&format!("| {} |\n", cells.join(" | ")));
            }
            out.push_str(&format!("\nCSV: `tables/{}.csv`\n", t.id));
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

const STYLE: &str = "body{font-family:sans-serif;max-width:60rem;margin:2rem auto;padding:0 1rem;\
color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:1rem 0}\
caption{caption-side:top;text-align:left;font-weight:bold;padding-bottom:.3rem}\
th,td{border:1px solid #bbb;padding:.2rem .5rem}th{background:#eee}\
td.n{text-align:right;font-variant-numeric:tabular-nums}\
figure{margin:1.5rem 0}figure svg{max-width:100%;height:auto}\
figcaption{font-style:italic}footer{margin-top:2rem;font-size:.85rem;color:#555}\
code{font-size:.9em}";

fn html_table(t: &Table) -> String {
    let mut out = format!(
        "<table id=\"table-{}\">\n<caption>Table {}. {}</caption>\n<thead><tr>",
        html_escape(&t.id),
        html_escape(&t.id),
        html_escape(t.caption.trim())
    );
    for c in &t.columns {
        out.push_str(&format!("<th>{}</th>", html_escape(&c.heading())));
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for row in &t.rows {
        out.push_str("<tr>");
        for c in row {
            let class = if c.is_number() { " class=\"n\"" } else { "" };
            out.push_str(&format!("<td{class}>{}</td>", html_escape(&c.render())));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n");
    out
}

fn html_figure(f: &Figure) -> Result<String, ReportError> {
    f.validate_svg()?;
    Ok(format!(
        "<figure id=\"figure-{}\">\n{}\n<figcaption>Figure {}. {}</figcaption>\n</figure>\n",
        html_escape(&f.id),
        f.svg_element().trim_end(),
        html_escape(&f.id),
        html_escape(f.caption.trim())
    ))
}

/// `report.html`: one self-contained page (inline style, inline SVG, no external resource).
pub fn html(bundle: &Bundle) -> Result<String, ReportError> {
    let title = html_escape(bundle.title.trim());
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    );
    for s in &bundle.sections {
        out.push_str(&format!(
            "<section>\n<h2>{}</h2>\n",
            html_escape(s.title.trim())
        ));
        for p in &s.paragraphs {
            out.push_str(&format!("<p>{}</p>\n", html_escape(p.trim())));
        }
        for t in &s.tables {
            out.push_str(&html_table(t));
        }
        for f in &s.figures {
            out.push_str(&html_figure(f)?);
        }
        out.push_str("</section>\n");
    }
    let m = &bundle.manifest;
    out.push_str(&format!(
        "<footer>Scenario <code>{}</code> (sha256 <code>{}</code>), dvti {} (commit \
         <code>{}</code>). Inputs and settings: <code>manifest.json</code>.</footer>\n\
         </body>\n</html>\n",
        html_escape(&m.scenario.name),
        html_escape(&m.scenario.sha256),
        html_escape(&m.dvti_version),
        html_escape(&m.git_commit)
    ));
    Ok(out)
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
