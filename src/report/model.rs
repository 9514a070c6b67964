//! The bundle model: what a run reports, independent of how it is rendered.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::manifest::Manifest;
use super::ReportError;

/// Everything one run writes: rendered into `report.md`, `report.html`, `tables/*.csv`,
/// `figures/*.svg`, `data/*.json`, `manifest.json` and `timing.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bundle {
    /// Report title (the scenario's name, usually).
    pub title: String,
    /// Sections in reading order.
    pub sections: Vec<Section>,
    /// Machine-readable results, each written to `data/<name>.json` with sorted keys.
    pub data: Vec<(String, serde_json::Value)>,
    /// Text files in field formats, written to `exports/<name>` (e.g. an MBS excitation
    /// table), in order.
    #[serde(default)]
    pub exports: Vec<(String, String)>,
    /// Provenance: scenario text and hash, input hashes, version, seeds, settings.
    pub manifest: Manifest,
    /// Wall times, kept out of everything else so the rest stays byte-identical across runs.
    pub timing: Timing,
}

/// One section: paragraphs, then tables, then figures.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Section heading.
    pub title: String,
    /// Plain-text paragraphs.
    pub paragraphs: Vec<String>,
    /// Tables, each also written as `tables/<id>.csv`.
    pub tables: Vec<Table>,
    /// Figures, each also written as `figures/<id>.svg` and inlined in the HTML.
    pub figures: Vec<Figure>,
    /// Paragraphs of provenance (stage hashes, …), after everything else and collapsed in the
    /// HTML.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub details: Vec<String>,
}

impl Section {
    /// An empty section with a heading.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            ..Self::default()
        }
    }

    /// Adds a paragraph.
    pub fn paragraph(mut self, text: impl Into<String>) -> Self {
        self.paragraphs.push(text.into());
        self
    }

    /// Adds a paragraph of provenance ([`Section::details`]).
    pub fn detail(mut self, text: impl Into<String>) -> Self {
        self.details.push(text.into());
        self
    }

    /// Adds a table.
    pub fn table(mut self, table: Table) -> Self {
        self.tables.push(table);
        self
    }

    /// Adds a figure.
    pub fn figure(mut self, figure: Figure) -> Self {
        self.figures.push(figure);
        self
    }
}

/// A table column: a name and the unit of its values (`None` for text or pure numbers).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Column {
    /// Column heading.
    pub name: String,
    /// Unit of the values, e.g. `km/h`, `kN`, `%`.
    pub unit: Option<String>,
}

impl Column {
    /// The heading with its unit: `V [km/h]`, or just the name.
    pub fn heading(&self) -> String {
        match &self.unit {
            Some(u) if !u.is_empty() => format!("{} [{u}]", self.name),
            _ => self.name.clone(),
        }
    }
}

/// One table cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Cell {
    /// Text, written as is.
    Text(String),
    /// A number written with a fixed count of decimals (the table's declared rounding).
    Number {
        /// The value, in the column's unit.
        value: f64,
        /// Decimals written.
        decimals: u8,
    },
    /// An empty cell (no value for this row).
    Empty,
}

impl Cell {
    /// A number cell.
    pub fn num(value: f64, decimals: u8) -> Self {
        Self::Number { value, decimals }
    }

    /// A text cell.
    pub fn text(s: impl Into<String>) -> Self {
        Self::Text(s.into())
    }

    /// The cell as written in every output (CSV, markdown, HTML).
    pub fn render(&self) -> String {
        match self {
            Self::Text(s) => s.clone(),
            Self::Number { value, decimals } => {
                super::format::fixed(*value, usize::from(*decimals))
            }
            Self::Empty => String::new(),
        }
    }

    /// True for number cells (right-aligned in the rendered tables).
    pub fn is_number(&self) -> bool {
        matches!(self, Self::Number { .. })
    }

    /// The non-finite value this cell holds, as written (`NaN`, `inf`, `-inf`): a number
    /// cell that is not finite, or a text cell with such a word (a number formatted into a
    /// text, e.g. `0.5 … NaN mm`).
    pub fn non_finite(&self) -> Option<String> {
        match self {
            Self::Number { value, .. } if !value.is_finite() => {
                Some(super::format::fixed(*value, 0))
            }
            Self::Text(s) => s
                .split(|c: char| c.is_whitespace() || matches!(c, ',' | ';' | '(' | ')' | '/'))
                .find(|w| matches!(*w, "NaN" | "inf" | "-inf" | "+inf"))
                .map(str::to_owned),
            _ => None,
        }
    }
}

/// A table: an id (its CSV file name), a caption, columns with units, and rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// File-name-safe id, unique in the bundle: `[A-Za-z0-9][A-Za-z0-9_.-]*`.
    pub id: String,
    /// Caption shown above the table.
    pub caption: String,
    /// Columns.
    pub columns: Vec<Column>,
    /// Rows, one cell per column.
    pub rows: Vec<Vec<Cell>>,
    /// A headline result (e.g. a comparison with the dissertation's printed values): the
    /// bundle shows it in its summary, at the top.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub headline: bool,
}

impl Table {
    /// An empty table.
    pub fn new(id: impl Into<String>, caption: impl Into<String>) -> Self {
        Self {
            id: id.into(),
            caption: caption.into(),
            columns: Vec::new(),
            rows: Vec::new(),
            headline: false,
        }
    }

    /// Marks the table as a headline result ([`Table::headline`]).
    pub fn headline(mut self) -> Self {
        self.headline = true;
        self
    }

    /// Adds a column with an optional unit.
    pub fn column(mut self, name: impl Into<String>, unit: Option<&str>) -> Self {
        self.columns.push(Column {
            name: name.into(),
            unit: unit.map(str::to_owned),
        });
        self
    }

    /// Adds a row.
    pub fn row(mut self, cells: Vec<Cell>) -> Self {
        self.rows.push(cells);
        self
    }

    /// The first cell that holds a non-finite value: a result table must never show NaN
    /// or infinity as if it were a result.
    pub fn check_finite(&self) -> Result<(), ReportError> {
        for (i, row) in self.rows.iter().enumerate() {
            for (cell, col) in row.iter().zip(&self.columns) {
                if let Some(value) = cell.non_finite() {
                    return Err(ReportError::NonFinite {
                        id: self.id.clone(),
                        row: i + 1,
                        column: col.heading(),
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// Checks the id, that every row has one cell per column, and that no cell is
    /// non-finite ([`Table::check_finite`]).
    pub fn validate(&self) -> Result<(), ReportError> {
        check_id("table", &self.id)?;
        if self.columns.is_empty() {
            return Err(ReportError::TableShape {
                id: self.id.clone(),
                reason: "it has no columns".into(),
            });
        }
        for (i, row) in self.rows.iter().enumerate() {
            if row.len() != self.columns.len() {
                return Err(ReportError::TableShape {
                    id: self.id.clone(),
                    reason: format!(
                        "row {} has {} cells for {} columns",
                        i + 1,
                        row.len(),
                        self.columns.len()
                    ),
                });
            }
        }
        self.check_finite()
    }
}

/// A figure: an id (its SVG file name), a caption and a complete SVG document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// File-name-safe id, unique in the bundle.
    pub id: String,
    /// Caption shown below the figure.
    pub caption: String,
    /// The SVG text (from the [`super::plot`] helpers, or any self-contained SVG).
    pub svg: String,
}

impl Figure {
    /// A figure from an SVG string. Control characters (a label from the scenario or a data
    /// file may hold one) are made visible: XML forbids most of them, and a browser would
    /// refuse the whole figure.
    pub fn new(id: impl Into<String>, caption: impl Into<String>, svg: String) -> Self {
        Self {
            id: id.into(),
            caption: caption.into(),
            svg: crate::diag::text::escape_text(&svg).into_owned(),
        }
    }

    /// Checks that the SVG is one self-contained `<svg>` element: no scripts, no external
    /// references (the HTML report must open offline and unchanged forever).
    pub fn validate_svg(&self) -> Result<(), ReportError> {
        let bad = |reason: &str| ReportError::BadFigure {
            id: self.id.clone(),
            reason: reason.to_owned(),
        };
        let body = self.svg_element();
        if !body.starts_with("<svg") {
            return Err(bad("it does not start with an <svg> element"));
        }
        if !body.trim_end().ends_with("</svg>") {
            return Err(bad("it does not end with </svg>"));
        }
        let lower = body.to_ascii_lowercase();
        if lower.contains("<script") || lower.contains("javascript:") {
            return Err(bad("it contains a script"));
        }
        for pattern in ["href=\"http", "href='http", "url(http", "<image", "@import"] {
            if lower.contains(pattern) {
                return Err(bad("it refers to an external resource"));
            }
        }
        Ok(())
    }

    /// The `<svg …>…</svg>` element without an XML prolog or doctype (for inlining).
    pub fn svg_element(&self) -> &str {
        let s = self.svg.trim_start();
        match s.find("<svg") {
            // Only a prolog (`<?xml …?>`), a doctype or comments (`<!…>`) may come first.
            Some(i) if s[..i].is_empty() || s.starts_with("<?") || s.starts_with("<!") => &s[i..],
            _ => s,
        }
    }
}

/// Wall time of one executed stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTiming {
    /// Stage name as in `dvti explain`.
    pub stage: String,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Per-stage wall times (written to `timing.json` only).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Stages in execution order.
    pub stages: Vec<StageTiming>,
    /// Whole run, s.
    pub total_s: f64,
    /// The run's estimated peak memory, bytes (what the budget was checked against).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimated_peak_bytes: Option<u64>,
    /// The process's measured peak resident memory when the bundle was assembled, bytes
    /// (Linux `VmHWM`), to compare with the estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_peak_bytes: Option<u64>,
}

impl Timing {
    /// Records a stage's wall time.
    pub fn push(&mut self, stage: impl Into<String>, wall: std::time::Duration) {
        self.stages.push(StageTiming {
            stage: stage.into(),
            wall_s: wall.as_secs_f64(),
        });
    }
}

/// Checks a file-name-safe id: `[A-Za-z0-9][A-Za-z0-9_.-]*`, at most 100 characters, no `..`.
pub fn check_id(what: &'static str, id: &str) -> Result<(), ReportError> {
    let ok = !id.is_empty()
        && id.len() <= 100
        && id.as_bytes()[0].is_ascii_alphanumeric()
        && id
            .bytes()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.'))
        && !id.contains("..");
    if ok {
        Ok(())
    } else {
        Err(ReportError::InvalidId {
            what,
            id: id.to_owned(),
        })
    }
}

impl Bundle {
    /// An empty bundle for a manifest.
    pub fn new(title: impl Into<String>, manifest: Manifest) -> Self {
        Self {
            title: title.into(),
            sections: Vec::new(),
            data: Vec::new(),
            exports: Vec::new(),
            manifest,
            timing: Timing::default(),
        }
    }

    /// Adds a text file in a field format (e.g. an MBS excitation table), written to
    /// `exports/<name>`; `name` must be a valid id (letters, digits, `_`, `-`, `.`).
    pub fn add_export(&mut self, name: impl Into<String>, text: impl Into<String>) {
        self.exports.push((name.into(), text.into()));
    }

    /// Adds machine-readable data, written to `data/<name>.json`.
    pub fn add_data<T: Serialize>(
        &mut self,
        name: impl Into<String>,
        value: &T,
    ) -> Result<(), ReportError> {
        let name = name.into();
        let v = serde_json::to_value(value).map_err(|e| ReportError::Render {
            what: format!("data {name}"),
            reason: e.to_string(),
        })?;
        self.data.push((name, v));
        Ok(())
    }

    /// Checks ids (valid, unique per kind) and table shapes. Figures' SVG is checked as each
    /// is written.
    pub fn validate(&self) -> Result<(), ReportError> {
        let mut tables = BTreeMap::new();
        let mut figures = BTreeMap::new();
        for s in &self.sections {
            for t in &s.tables {
                t.validate()?;
                if tables.insert(t.id.as_str(), ()).is_some() {
                    return Err(ReportError::DuplicateId {
                        what: "table",
                        id: t.id.clone(),
                    });
                }
            }
            for f in &s.figures {
                check_id("figure", &f.id)?;
                if figures.insert(f.id.as_str(), ()).is_some() {
                    return Err(ReportError::DuplicateId {
                        what: "figure",
                        id: f.id.clone(),
                    });
                }
            }
        }
        let mut data = BTreeMap::new();
        for (name, _) in &self.data {
            check_id("data", name)?;
            if data.insert(name.as_str(), ()).is_some() {
                return Err(ReportError::DuplicateId {
                    what: "data",
                    id: name.clone(),
                });
            }
        }
        Ok(())
    }
}
