//! How dvti's stage results are written to a stage store ([`crate::plan::Store`]): records
//! and outputs as JSON, which gives every `f64` back bit for bit (serde_json's
//! `float_roundtrip`; a non-finite value cannot be written and makes the entry unreadable, so
//! the stage is recomputed, never misread).

use super::dynamics::SimulationResult;
use super::stiffness::stand_in::StandIn;
use super::stiffness::{TrackOutput, TrackSource};
use super::StageCtx;
use crate::diag::{Diagnostic, Severity};
use crate::syntax::{FileId, Span};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `v` as stored bytes (`None` when it cannot be serialised).
pub fn to_bytes<T: Serialize + ?Sized>(v: &T) -> Option<Vec<u8>> {
    serde_json::to_vec(v).ok()
}

/// A value read back from [`to_bytes`]' bytes.
pub fn from_bytes<T: DeserializeOwned>(bytes: &[u8]) -> Option<T> {
    serde_json::from_slice(bytes).ok()
}

/// A warning as stored: every part of the [`Diagnostic`] a stage builds.
#[derive(Serialize, Deserialize)]
struct StoredWarning {
    code: String,
    message: String,
    help: Option<String>,
    /// (file, start, end, message) of each label.
    labels: Vec<(u32, usize, usize, String)>,
}

/// A [`StageCtx`] as stored (its progress handle is not part of it).
#[derive(Serialize, Deserialize)]
struct StoredCtx {
    inputs: Vec<(String, PathBuf)>,
    seeds: Vec<(String, u64)>,
    settings: Vec<(String, serde_json::Value)>,
    warnings: Vec<StoredWarning>,
}

/// A stage's record as stored bytes (`None` if a warning is not a stage warning dvti makes).
pub fn encode_ctx(c: &StageCtx) -> Option<Vec<u8>> {
    let mut warnings = Vec::new();
    for w in &c.warnings {
        if w.severity != Severity::Warning || !w.code.starts_with("dvti::") {
            return None;
        }
        warnings.push(StoredWarning {
            code: w.code.clone(),
            message: w.message.clone(),
            help: w.help.clone(),
            labels: w
                .labels
                .iter()
                .map(|l| (l.span.file.0, l.span.start, l.span.end, l.message.clone()))
                .collect(),
        });
    }
    to_bytes(&StoredCtx {
        inputs: c.inputs.clone(),
        seeds: c.seeds.clone(),
        settings: c.settings.clone(),
        warnings,
    })
}

/// A stage's record read back from [`encode_ctx`]' bytes.
pub fn decode_ctx(bytes: &[u8]) -> Option<StageCtx> {
    let s: StoredCtx = from_bytes(bytes)?;
    let mut c = StageCtx {
        inputs: s.inputs,
        seeds: s.seeds,
        settings: s.settings,
        ..StageCtx::default()
    };
    for w in s.warnings {
        let code = w.code.strip_prefix("dvti::")?;
        let mut d = Diagnostic::warning(code, w.message).with_help_opt(w.help);
        for (file, start, end, m) in w.labels {
            d = d.with_label(Span::new(FileId(file), start, end), m);
        }
        c.warnings.push(d);
    }
    Some(c)
}

/// A simulation result with the signals its report serialisation leaves out.
type StoredSim = (
    SimulationResult,
    Vec<f64>,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
);

/// A simulation's result as stored bytes, signals included.
pub fn encode_simulation(r: &SimulationResult) -> Option<Vec<u8>> {
    to_bytes(&(r, &r.position, &r.force, &r.raw_force, &r.deflection_series))
}

/// A simulation's result read back from [`encode_simulation`]' bytes.
pub fn decode_simulation(bytes: &[u8]) -> Option<SimulationResult> {
    let (mut r, position, force, raw_force, deflection_series): StoredSim = from_bytes(bytes)?;
    r.position = position;
    r.force = force;
    r.raw_force = raw_force;
    r.deflection_series = deflection_series;
    Some(r)
}

/// A FEM track as stored: a uniform or stand-in track (a calibrated one holds the
/// calibration's report lines, which are not stored: that stage runs again).
#[derive(Serialize, Deserialize)]
struct StoredTrack {
    track: dvti_fem::Track,
    mesh: dvti_fem::Mesh,
    stand_in: Option<StandIn>,
}

/// A FEM track's output as stored bytes (`None` for a calibrated track).
pub fn encode_track(t: &TrackOutput) -> Option<Vec<u8>> {
    let stand_in = match &t.source {
        TrackSource::Uniform => None,
        TrackSource::StandIn(s) => Some(s.clone()),
        TrackSource::Calibrated(_) => return None,
    };
    to_bytes(&StoredTrack {
        track: t.track.clone(),
        mesh: t.mesh,
        stand_in,
    })
}

/// A FEM track's output read back from [`encode_track`]'s bytes.
pub fn decode_track(bytes: &[u8]) -> Option<TrackOutput> {
    let s: StoredTrack = from_bytes(bytes)?;
    Some(TrackOutput {
        track: s.track,
        mesh: s.mesh,
        source: s
            .stand_in
            .map_or(TrackSource::Uniform, TrackSource::StandIn),
    })
}
