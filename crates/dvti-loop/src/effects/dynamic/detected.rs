//! Signatures the dynamic loop detects but cannot fit with a wheel-load model that lacks the
//! feature: discrete rather than continuous support (sleeper passing at V/a) and a stiffness
//! transition (a step in the mean wheel load along the run).

use super::DynamicEffect;
use crate::effects::settings::SettingSpec;
use crate::error::LoopResult;
use serde::Serialize;

/// Registry name of discrete support.
pub const DISCRETE_SUPPORT: &str = "sleeper_passing";
/// Registry name of a stiffness transition.
pub const STIFFNESS_STEP: &str = "stiffness_step";

/// Neither has settings.
pub const SETTINGS: &[SettingSpec] = &[];

/// A detected-only signature: the name of its structure test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Detected {
    /// The structure test that points at it.
    pub test: &'static str,
}

impl DynamicEffect for Detected {
    fn validate(&self) -> LoopResult<()> {
        Ok(())
    }

    fn signature_test(&self) -> &'static str {
        self.test
    }

    fn pass(&self) -> Option<usize> {
        None
    }
}
