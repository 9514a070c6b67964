//! Dipped joint or local rail irregularity: a cosine dip of the rail, depth d and length L,
//! starting at track position x0; every wheel on that rail passes it. Fitted after the
//! pass-0 effects, on top of the model chosen so far ([`crate::dynamic_dip`]), when the
//! wheel-load model can take a rail irregularity.

use super::{DynamicCx, DynamicEffect, DynamicState};
use crate::dynamic_dip::{fit_dip, DipFitter, DipStop};
use crate::effects::settings::{
    DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec,
};
use crate::effects::Settings;
use crate::error::{check_positive, param, LoopResult};
use crate::report::{EvidenceRow, RowStatus};
use crate::spectral::spectral_structure;
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "local_transient";

/// The default length grid: 0.3 m to 2.4 m in steps of 2^(1/12) ≈ 6 % (the load responds at
/// the dip's entry and exit, so a coarser length grid misplaces the exit transient).
fn default_lengths() -> Vec<f64> {
    (0..=36).map(|k| 0.3 * 2f64.powf(k as f64 / 12.0)).collect()
}

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "max_depth",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(2e-3),
        example: "2 mm",
        doc: "largest depth searched",
    },
    SettingSpec {
        name: "lengths",
        kind: K::List(Dimension::Length, Range::Positive),
        default: D::Computed(default_lengths),
        example: "[0.3 m, 0.6 m, 1.2 m]",
        doc: "dip lengths of the grid search",
    },
    SettingSpec {
        name: "position_grid",
        kind: K::Count { min: 2 },
        default: D::Count(401),
        example: "401",
        doc: "start positions screened per length",
    },
    SettingSpec {
        name: "depth_steps",
        kind: K::Count { min: 1 },
        default: D::Count(16),
        example: "16",
        doc: "golden-section steps of the depth search",
    },
    SettingSpec {
        name: "cv_block",
        kind: K::Number(Dimension::Time, Range::Positive),
        default: D::Number(0.01),
        example: "10 ms",
        doc: "held-out time blocks dealt to the folds in turn",
    },
    SettingSpec {
        name: "min_dominance",
        kind: K::Number(Dimension::None, Range::Positive),
        default: D::Number(4.0),
        example: "4",
        doc: "the dip's burst must exceed every other burst by this factor (mean square)",
    },
];

/// Settings of the dipped-joint candidate (a [`RailDip`] fitted by position, length and
/// depth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DippedJointSettings {
    /// Largest depth searched (m).
    pub max_depth: f64,
    /// Dip lengths of the grid search (m), each > 0; the best is refined between its
    /// neighbours.
    pub lengths: Vec<f64>,
    /// Start positions per length screened around the position of the largest residual
    /// (all from one run per length: its response shifted in time).
    pub position_grid: usize,
    /// Golden-section steps of the depth search.
    pub depth_steps: usize,
    /// Duration of the contiguous time blocks of the held-out error (s): blocks are dealt to
    /// the folds in turn. A single local event lies inside one of a few long blocks, whose
    /// held-out prediction would then come from data without it; blocks shorter than the
    /// event (but longer than the noise correlation) let every held-out block be predicted
    /// from its neighbours.
    pub cv_block: f64,
    /// A dip is one local event: the largest windowed mean square of the residual must
    /// exceed every window farther than two longest dip lengths of travel from it by this
    /// factor. Periodic bursts (a flat's impacts, left-over model error at each of them) are
    /// then not taken for a dip.
    pub min_dominance: f64,
}

impl Default for DippedJointSettings {
    fn default() -> Self {
        DippedJointSettings {
            max_depth: 2e-3,
            // 0.3 m to 2.4 m in steps of 2^(1/12) ≈ 6 %: the load responds at the dip's
            // entry and exit, so a coarser length grid misplaces the exit transient.
            lengths: (0..=36).map(|k| 0.3 * 2f64.powf(k as f64 / 12.0)).collect(),
            position_grid: 401,
            depth_steps: 16,
            cv_block: 0.01,
            min_dominance: 4.0,
        }
    }
}

impl DippedJointSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<DippedJointSettings> {
        Ok(DippedJointSettings {
            max_depth: s.number("max_depth")?,
            lengths: s.list("lengths")?,
            position_grid: s.count("position_grid")?,
            depth_steps: s.count("depth_steps")?,
            cv_block: s.number("cv_block")?,
            min_dominance: s.number("min_dominance")?,
        })
    }
}

impl DippedJointSettings {
    /// Checks the settings.
    fn check(&self) -> LoopResult<()> {
        check_positive("dipped_joint.max_depth", self.max_depth)?;
        check_positive("dipped_joint.cv_block", self.cv_block)?;
        check_positive("dipped_joint.min_dominance", self.min_dominance)?;
        if self.lengths.is_empty() {
            return Err(param("dipped_joint.lengths", "needs >= 1 length"));
        }
        for &l in &self.lengths {
            check_positive("dipped_joint.lengths", l)?;
        }
        if self.position_grid < 2 || self.depth_steps < 5 {
            return Err(param(
                "dipped_joint",
                "needs >= 2 positions and >= 5 depth steps",
            ));
        }
        Ok(())
    }
}

impl DynamicEffect for DippedJointSettings {
    fn validate(&self) -> LoopResult<()> {
        self.check()
    }

    fn signature_test(&self) -> &'static str {
        "local_transient"
    }

    fn pass(&self) -> Option<usize> {
        Some(1)
    }

    fn fit(
        &self,
        cx: &mut DynamicCx<'_>,
        state: &mut DynamicState,
        row: &mut EvidenceRow,
    ) -> LoopResult<()> {
        if state.dip.is_some() {
            row.status = RowStatus::AlreadyInModel;
            row.verdict = "a rail dip is already in the model (one per run)".into();
            return Ok(());
        }
        let (fs, n) = (cx.measured.sample_rate, cx.measured.values.len());
        let excitation = match &state.flat {
            Some(f) => f.flat.excitation(cx.setup.speed, fs, n),
            None => vec![0.0; n],
        };
        let current_flagged = if state.flat.is_some() {
            let r: Vec<f64> = state
                .prediction
                .iter()
                .zip(&cx.measured.values)
                .map(|(a, b)| a - b)
                .collect();
            spectral_structure(&r, fs, cx.setup, cx.harmonics, &cx.params.structure)?
                .tests
                .iter()
                .any(|t| t.name == "local_transient" && t.structured)
        } else {
            cx.flagged("local_transient")
        };
        let mut df = DipFitter::new(
            cx.model,
            &cx.measured.values,
            fs,
            &excitation,
            &state.prediction,
            self,
        );
        let mut trial = row.clone();
        let out = fit_dip(
            &mut df,
            cx.params,
            cx.setup.speed / fs,
            current_flagged,
            &mut trial,
        );
        cx.runs += df.runs;
        cx.reused += df.reused;
        match out {
            Ok(o) => {
                if state.flat.is_some() {
                    trial.verdict = format!("{} (on top of the wheel flat)", trial.verdict);
                }
                *row = trial;
                if let Some((e, y)) = o.estimate {
                    state.prediction = y;
                    state.dip = Some(e);
                }
                Ok(())
            }
            // The model cannot take a rail dip: the row stays as the loop wrote it.
            Err(DipStop::Unsupported) => Ok(()),
            Err(DipStop::Failed(e)) => Err(e),
        }
    }
}
