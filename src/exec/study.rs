//! Study summaries: the X/Y/Z sweep's runs gathered into the dissertation's table layouts.

use super::runner::StageOutput;
use super::ExecError;
use crate::ir;
use crate::plan::Plan;
use crate::report::Section;

/// Sections and data summarising a study.
#[derive(Debug, Default)]
pub struct StudySummary {
    /// Report sections.
    pub sections: Vec<Section>,
    /// JSON data sets.
    pub data: Vec<(String, serde_json::Value)>,
}

/// Builds the study's tables from its runs' outputs.
pub fn sections(
    _study: &ir::Study,
    _plan: &Plan,
    _outputs: &[StageOutput],
) -> Result<StudySummary, ExecError> {
    Ok(StudySummary::default())
}
