//! Report bundles: the only code in dvti that writes files.
//!
//! [`sections`] lays out the stages' typed outputs as report sections (pure functions, per
//! declared report); [`bundle`] runs a file's stage graph and assembles the bundle from its
//! outputs.
//!
//! A run builds a [`Bundle`] (sections of paragraphs, tables and figures, plus JSON data, a
//! [`Manifest`] and [`Timing`]) and hands it to [`write_bundle`], which writes
//!
//! ```text
//! <out>/report.md        the summary first, then headings, paragraphs, pipe tables (long
//!                        ones as excerpts), links to figures/
//! <out>/report.html      the same, self-contained: inline style and inline SVG, contents,
//!                        anchors, collapsed details, a print stylesheet
//! <out>/tables/<id>.csv  every table, header `name [unit]`
//! <out>/tables.xlsx      every table again, a sheet each, numbers as numbers
//! <out>/figures/<id>.svg every figure
//! <out>/data/<name>.json machine-readable results, sorted keys
//! <out>/manifest.json    scenario text + sha256, input sha256s, version, commit, seeds, settings
//! <out>/timing.json      per-stage wall times (the only file that differs between runs)
//! ```
//!
//! into a temporary sibling folder and renames it into place when complete.
//!
//! - [`escape`]: what the engineer and the data files wrote is escaped in markdown and HTML.
//! - [`format`]: deterministic number formatting (fixed decimals, no `-0.00`).
//! - [`plot`]: SVG plots (line, log–log with marker lines, bars/histogram, heat map).

pub mod bundle;
pub mod escape;
mod html;
/// Deterministic number formatting, shared with the data readers and exec's messages.
pub use crate::format;
pub mod manifest;
pub mod model;
pub mod out_dir;
pub mod plot;
pub mod render;
pub mod sections;
mod swap;
pub mod write;
pub mod xlsx;

use std::path::PathBuf;

pub use manifest::{sha256_hex, InputFile, Manifest, OutputFile, ScenarioRecord};
pub use model::{Bundle, Cell, Column, Figure, Section, StageTiming, Table, Timing};
pub use write::{check_output, write_bundle, write_bundle_with, WriteOptions, Written};

/// Why a bundle could not be written. Nothing is left behind in any of these cases.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file-system operation failed.
    #[error("cannot {what} `{}`: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// An id cannot be a file name.
    #[error("{what} id `{id}` is not a valid file name: use letters, digits, `_`, `-`, `.`")]
    InvalidId {
        /// Table, figure or data.
        what: &'static str,
        /// The id.
        id: String,
    },
    /// Two tables, figures or data entries share an id.
    #[error("two {what}s have the id `{id}`")]
    DuplicateId {
        /// Table, figure or data.
        what: &'static str,
        /// The id.
        id: String,
    },
    /// A table holds a NaN or an infinity (a result that is not a number must never be
    /// written as one).
    #[error(
        "table `{id}`, row {row}, column `{column}`: the value is {value}, not a finite number"
    )]
    NonFinite {
        /// The table id.
        id: String,
        /// 1-based row.
        row: usize,
        /// Column heading.
        column: String,
        /// `NaN`, `inf` or `-inf`.
        value: String,
    },
    /// A table's rows do not fit its columns.
    #[error("table `{id}`: {reason}")]
    TableShape {
        /// The table id.
        id: String,
        /// What is wrong.
        reason: String,
    },
    /// A figure's SVG is not a self-contained SVG document.
    #[error("figure `{id}`: {reason}")]
    BadFigure {
        /// The figure id.
        id: String,
        /// What is wrong.
        reason: String,
    },
    /// Rendering a file failed.
    #[error("cannot render {what}: {reason}")]
    Render {
        /// What was rendered.
        what: String,
        /// Why it failed.
        reason: String,
    },
    /// The output path cannot hold a bundle.
    #[error("output `{}`: {reason}", path.display())]
    BadOutput {
        /// The path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Something is at the output path that dvti cannot prove it wrote (see `out_dir`).
    #[error("output `{}` exists and is not a bundle dvti may replace:{}", path.display(), found.iter().map(|f| format!("\n  - {f}")).collect::<String>())]
    NotABundle {
        /// The path.
        path: PathBuf,
        /// What was found there.
        found: Vec<String>,
    },
    /// A stop was requested (SIGINT, SIGTERM, SIGHUP) before the bundle was in place.
    #[error("interrupted before the new bundle was complete; the temporary folder was removed")]
    Interrupted,
}

impl ReportError {
    /// How to proceed, for the errors where the user has a choice.
    pub fn help(&self) -> Option<String> {
        match self {
            ReportError::NotABundle { .. } => Some(
                "dvti replaces only a folder it wrote itself, holding exactly the files its \
                 manifest lists, unchanged. Choose another `--out` (e.g. `--out out/run2`), or \
                 move or delete the folder yourself if you are sure it is not needed."
                    .into(),
            ),
            ReportError::BadOutput { .. } => {
                Some("give `--out` a folder of its own, e.g. `--out out/run1`".into())
            }
            ReportError::Interrupted => {
                Some("the previous bundle, if there was one, is unchanged".into())
            }
            _ => None,
        }
    }
}
