//! The field tables of docs/LANGUAGE.md, generated from the schema.
//!
//! Each table stands between `<!-- fields: KIND -->` and `<!-- /fields -->` (KIND is the
//! schema's [`BlockSpec::id`]: the block kind or call, `zimmermann_case` for a nested kind); [`splice`] rewrites every such region from the schema, so a test can
//! compare the committed docs with it.

use super::{all, BlockSpec, FieldSpec, Kind, Limit, Need};
use crate::units::format_number;

/// The marker that closes a generated region.
pub const END: &str = "<!-- /fields -->";

/// The marker that opens the generated region of `kind`.
pub fn begin(kind: &str) -> String {
    format!("<!-- fields: {kind} -->")
}

fn value_of(f: &FieldSpec) -> String {
    let one = match f.kind {
        Kind::Quantity { dim, limit } => {
            // "stiffness (N/m)", "plain number".
            let what = dim.describe();
            match limit {
                Limit::Any => what,
                Limit::Positive => format!("{what}, > 0"),
                Limit::NonNegative => format!("{what}, ≥ 0"),
                Limit::Fraction => format!("{what}, 0 to < 100 %"),
            }
        }
        Kind::Count { min } => format!("whole number ≥ {min}"),
        Kind::Symbol(choices) => choices
            .iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(" \\| "),
        Kind::Text => "string".to_string(),
        Kind::Block(k) => {
            let article = if k.starts_with(['a', 'e', 'i', 'o', 'u']) {
                "an"
            } else {
                "a"
            };
            format!("{article} `{k}` block or reference")
        }
        Kind::Other(what) => what.to_string(),
    };
    if f.list {
        format!("{one}; or a list")
    } else {
        one
    }
}

fn need_of(f: &FieldSpec) -> String {
    match f.need {
        Need::Required => "required".to_string(),
        Need::Optional { absent } => format!("[{absent}]"),
        Need::Default { shown, .. } => format!("[{shown}]"),
    }
}

fn meaning_of(f: &FieldSpec) -> String {
    let mut m = f.doc.to_string();
    if let Some(r) = f.range {
        let hi = r.show(r.hi);
        let range = if r.lo == f64::NEG_INFINITY {
            format!("≤ {hi}")
        } else {
            format!("{} – {hi}", r.show(r.lo))
        };
        m.push_str(&format!(" (plausible: {range})"));
    }
    if let Some(c) = f.counts {
        m.push_str(&format!(
            " (plausible: {}–{})",
            format_number(c.lo as f64),
            format_number(c.hi as f64)
        ));
    }
    m.replace('|', "\\|")
}

/// The markdown table of one block kind or call.
pub fn table(b: &BlockSpec) -> String {
    let mut out = format!(
        "{}\n\n| field | value | default | meaning |\n|---|---|---|---|\n",
        b.doc
    );
    for f in b.fields {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            f.name,
            value_of(f),
            need_of(f),
            meaning_of(f)
        ));
    }
    out
}

/// `doc` with every generated region rewritten from the schema; `Err` names a region whose
/// kind has no schema or that is not closed.
pub fn splice(doc: &str) -> Result<String, String> {
    let mut out = String::with_capacity(doc.len());
    let mut rest = doc;
    while let Some(at) = rest.find("<!-- fields: ") {
        let (before, from) = rest.split_at(at);
        out.push_str(before);
        let head_end = from
            .find(" -->")
            .ok_or_else(|| "an unclosed `<!-- fields:` marker".to_string())?;
        let kind = &from["<!-- fields: ".len()..head_end];
        let block = all()
            .into_iter()
            .find(|b| b.id() == kind)
            .ok_or_else(|| format!("no schema for `{kind}`"))?;
        let close = from
            .find(END)
            .ok_or_else(|| format!("the region of `{kind}` has no `{END}`"))?;
        out.push_str(&begin(kind));
        out.push('\n');
        out.push_str(&table(block));
        out.push_str(END);
        rest = &from[close + END.len()..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/LANGUAGE.md holds the tables the schema generates; `DVTI_WRITE_DOCS=1` rewrites them.
    #[test]
    fn the_language_docs_show_the_schema() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/LANGUAGE.md");
        let doc = std::fs::read_to_string(&path).expect("docs/LANGUAGE.md");
        let fresh = splice(&doc).expect("every region names a schema");
        if std::env::var_os("DVTI_WRITE_DOCS").is_some() {
            std::fs::write(&path, &fresh).expect("docs/LANGUAGE.md is writable");
            return;
        }
        assert!(
            doc == fresh,
            "docs/LANGUAGE.md differs from the schema: run \
             `DVTI_WRITE_DOCS=1 cargo test --lib schema::docs` and commit the result"
        );
        for b in all() {
            assert!(doc.contains(&begin(b.id())), "no table of `{}`", b.id());
        }
    }

    #[test]
    fn a_table_lists_every_field_with_its_default_and_range() {
        let t = table(&crate::ir::layer_schema::BLOCK);
        assert!(
            t.contains("| `stiffness` | stiffness (N/m), > 0 | required |"),
            "{t}"
        );
        assert!(t.contains("| `damping` |") && t.contains("| [0] |"), "{t}");
        assert!(t.contains("plausible: 0.1 kN/mm – 10000 kN/mm"), "{t}");
        assert_eq!(
            splice("a\n<!-- fields: nothing -->\n<!-- /fields -->"),
            Err("no schema for `nothing`".into())
        );
    }
}
