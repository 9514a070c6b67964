//! `report.html`: one self-contained page that reads on a laptop screen and in print.
//!
//! A collapsed table of contents heads the page (every section, table and figure, each with
//! its own anchor: `s-<n>-<slug>`, `table-<id>`, `figure-<id>`); a long table shows its excerpt
//! and keeps the full table in a `<details>` below it; provenance paragraphs are collapsed;
//! wide tables scroll inside their box rather than widening the page; the print stylesheet
//! drops the navigation and prints every collapsed part open.

use super::escape::html_text as esc;
use super::model::{Bundle, Figure, Section, Table};
use super::render::{excerpt_note, shown_rows};
use super::ReportError;

const STYLE: &str =
    "body{font-family:sans-serif;max-width:64rem;margin:1.5rem auto;padding:0 1rem;\
color:#222;line-height:1.4}h1{font-size:1.5rem;margin:.5rem 0}h2{font-size:1.2rem;\
margin:1.6rem 0 .5rem;border-bottom:1px solid #ccc}\
nav.toc{font-size:.9rem;margin:.3rem 0 .8rem}nav.toc ol{margin:.2rem 0;padding-left:1.4rem}\
nav.toc ol ol{font-size:.85rem;color:#444}\
.tw{max-width:100%;overflow-x:auto}\
table{border-collapse:collapse;margin:.6rem 0;font-size:.85rem}\
caption{caption-side:top;text-align:left;font-weight:bold;padding-bottom:.3rem}\
th,td{border:1px solid #bbb;padding:.15rem .4rem}th{background:#eee;font-weight:600}\
td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\
tr.gap td{text-align:center;color:#777}p.note{font-size:.85rem;color:#444}\
.figs{display:flex;flex-wrap:wrap;gap:1rem;align-items:flex-start}\
figure{margin:.8rem 0;flex:1 1 26rem;min-width:0}figure svg{max-width:100%;height:auto}\
figcaption{font-style:italic;font-size:.9rem}details{margin:.4rem 0}\
summary{cursor:pointer;color:#235}footer{margin-top:2rem;font-size:.85rem;color:#555}\
code{font-size:.9em}section.summary{background:#f6f8fa;padding:.2rem .8rem;border-radius:4px}\
@media print{body{max-width:none;margin:0;font-size:10pt}nav.toc{display:none}\
table.excerpt,p.note,details>summary{display:none}\
details::details-content{content-visibility:visible;display:contents}\
.tw{overflow:visible}table{font-size:8pt}tr,figure{break-inside:avoid}\
h2{break-after:avoid}section.summary{background:none}}";

/// A section's anchor: `s-<n>-<slug of the title>` (the number keeps equal titles apart).
pub fn section_anchor(n: usize, title: &str) -> String {
    let mut slug = String::new();
    for c in title.chars() {
        if c.is_ascii_alphanumeric() {
            slug.push(c.to_ascii_lowercase());
        } else if !slug.ends_with('-') && !slug.is_empty() {
            slug.push('-');
        }
        if slug.len() >= 48 {
            break;
        }
    }
    format!("s-{}-{}", n + 1, slug.trim_end_matches('-'))
}

fn toc(bundle: &Bundle) -> String {
    let tables: usize = bundle.sections.iter().map(|s| s.tables.len()).sum();
    let mut out = format!(
        "<nav class=\"toc\" id=\"contents\">\n<details>\n<summary>Contents: {} sections, {} \
         tables</summary>\n<ol>\n",
        bundle.sections.len(),
        tables
    );
    for (n, s) in bundle.sections.iter().enumerate() {
        out.push_str(&format!(
            "<li><a href=\"#{}\">{}</a>",
            section_anchor(n, &s.title),
            esc(s.title.trim())
        ));
        if !s.tables.is_empty() || !s.figures.is_empty() {
            out.push_str("<ol>");
            for t in &s.tables {
                out.push_str(&format!(
                    "<li><a href=\"#table-{}\">Table {}</a></li>",
                    esc(&t.id),
                    esc(&t.id)
                ));
            }
            for f in &s.figures {
                out.push_str(&format!(
                    "<li><a href=\"#figure-{}\">Figure {}</a></li>",
                    esc(&f.id),
                    esc(&f.id)
                ));
            }
            out.push_str("</ol>");
        }
        out.push_str("</li>\n");
    }
    out.push_str("</ol>\n</details>\n</nav>\n");
    out
}

fn rows_html(t: &Table, rows: &[Option<&[super::Cell]>]) -> String {
    let mut out = String::from("<thead><tr>");
    for c in &t.columns {
        out.push_str(&format!("<th>{}</th>", esc(&c.heading())));
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for row in rows {
        match row {
            Some(row) => {
                out.push_str("<tr>");
                for c in *row {
                    let class = if c.is_number() { " class=\"n\"" } else { "" };
                    out.push_str(&format!("<td{class}>{}</td>", esc(&c.render())));
                }
                out.push_str("</tr>\n");
            }
            None => out.push_str(&format!(
                "<tr class=\"gap\"><td colspan=\"{}\">…</td></tr>\n",
                t.columns.len()
            )),
        }
    }
    out.push_str("</tbody>\n");
    out
}

fn table_html(t: &Table) -> String {
    let caption = format!(
        "<caption>Table {}. {}</caption>\n",
        esc(&t.id),
        esc(t.caption.trim())
    );
    let all: Vec<Option<&[super::Cell]>> = t.rows.iter().map(|r| Some(r.as_slice())).collect();
    match excerpt_note(t) {
        None => format!(
            "<div class=\"tw\"><table id=\"table-{}\">\n{caption}{}</table></div>\n",
            esc(&t.id),
            rows_html(t, &all)
        ),
        Some(note) => format!(
            "<div class=\"tw\"><table class=\"excerpt\" id=\"table-{id}\">\n{caption}{}</table></div>\n\
             <p class=\"note\">{}</p>\n<details>\n<summary>All {} rows of table {id}</summary>\n\
             <div class=\"tw\"><table id=\"table-{id}-all\">\n{caption}{}</table></div>\n</details>\n",
            rows_html(t, &shown_rows(t)),
            esc(&note),
            t.rows.len(),
            rows_html(t, &all),
            id = esc(&t.id),
        ),
    }
}

fn figure_html(f: &Figure) -> Result<String, ReportError> {
    f.validate_svg()?;
    Ok(format!(
        "<figure id=\"figure-{}\">\n{}\n<figcaption>Figure {}. {}</figcaption>\n</figure>\n",
        esc(&f.id),
        f.svg_element().trim_end(),
        esc(&f.id),
        esc(f.caption.trim())
    ))
}

fn section_html(n: usize, s: &Section) -> Result<String, ReportError> {
    let class = if n == 0 && s.title == "Summary" {
        " class=\"summary\""
    } else {
        ""
    };
    let mut out = format!(
        "<section id=\"{}\"{class}>\n<h2>{}</h2>\n",
        section_anchor(n, &s.title),
        esc(s.title.trim())
    );
    for p in &s.paragraphs {
        out.push_str(&format!("<p>{}</p>\n", esc(p.trim())));
    }
    for t in &s.tables {
        out.push_str(&table_html(t));
    }
    if !s.figures.is_empty() {
        // Beside each other under the numbers they illustrate, as wide as the page allows.
        out.push_str("<div class=\"figs\">\n");
        for f in &s.figures {
            out.push_str(&figure_html(f)?);
        }
        out.push_str("</div>\n");
    }
    if !s.details.is_empty() {
        out.push_str("<details class=\"prov\">\n<summary>Provenance</summary>\n");
        for p in &s.details {
            out.push_str(&format!("<p>{}</p>\n", esc(p.trim())));
        }
        out.push_str("</details>\n");
    }
    out.push_str("</section>\n");
    Ok(out)
}

/// The page (see the module documentation).
pub fn page(bundle: &Bundle) -> Result<String, ReportError> {
    let title = esc(bundle.title.trim());
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    );
    out.push_str(&toc(bundle));
    for (n, s) in bundle.sections.iter().enumerate() {
        out.push_str(&section_html(n, s)?);
    }
    let m = &bundle.manifest;
    out.push_str(&format!(
        "<footer>Scenario <code>{}</code> (sha256 <code>{}</code>), dvti {} (commit \
         <code>{}</code>). Inputs and settings: <code>manifest.json</code>; every table also \
         in <code>tables/</code> and <code>tables.xlsx</code>.</footer>\n</body>\n</html>\n",
        esc(&m.scenario.name),
        esc(&m.scenario.sha256),
        esc(&m.dvti_version),
        esc(&m.git_commit)
    ));
    Ok(out)
}
