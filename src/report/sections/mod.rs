//! Report sections as pure functions of the stages' typed outputs.
//!
//! A scenario's report is the list [`SCENARIO_REPORTS`]: each entry reads the outputs of one
//! kind of stage of the scenario and writes its part (sections, data sets, exports). An entry
//! runs when the scenario asks for one of the [`ir::Report`]s that select it (an empty
//! `reports` list asks for everything); entries selected by no report are always on and pick
//! their parts from `reports` themselves (the simulation's statistics, ESD, distribution…).
//! Studies ([`study`]), loops ([`closed_loop`]) and trackside arrays ([`trackside`]) have one
//! report each.
//!
//! Nothing here runs a solver: the stages computed every number; these functions lay them out.

pub mod closed_form;
pub mod closed_loop;
pub mod geometry;
pub mod impact;
pub mod simulation;
pub mod stiffness;
pub mod study;
pub mod summary;
pub mod track_modes;
pub mod trackside;
pub mod vehicle_modes;
pub mod wheel_load_export;

use crate::exec::{Done, ExecError, RunStages};
use crate::ir::{self, Report};
use crate::plan::{Handle, StageId};
use crate::report::Section;
use serde::Serialize;

/// What a report writes: sections, JSON data sets (`data/<name>.json`) and text exports.
#[derive(Debug, Default)]
pub struct Part {
    /// Report sections in order.
    pub sections: Vec<Section>,
    /// Named JSON data sets.
    pub data: Vec<(String, serde_json::Value)>,
    /// Text exports in the field's formats: (file name, text).
    pub exports: Vec<(String, String)>,
}

/// What a scenario's reports read: the scenario, its stages and the graph's outputs.
pub struct ScenarioView<'a> {
    /// The scenario.
    pub sc: &'a ir::Scenario,
    /// Its stages.
    pub stages: &'a RunStages,
    /// The graph's outputs.
    pub done: &'a Done,
}

impl ScenarioView<'_> {
    /// The output behind `h`, or an internal error (every stage of a finished graph ran).
    pub fn get<T: Send + Sync + 'static>(&self, h: Handle<T>) -> Result<&T, ExecError> {
        self.done.get(h).ok_or_else(|| {
            ExecError::at(
                self.sc.span,
                "internal",
                format!(
                    "scenario `{}`: stage {} has no output",
                    self.sc.name,
                    h.id()
                ),
                "this is a bug in dvti's report assembly",
            )
        })
    }
}

/// What a report entry writes from a scenario's view: each part with the stage it reports
/// on.
pub type Write = fn(&ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError>;

/// One report of a scenario: the reports that select it (empty: always on) and the function
/// that writes it, part by part with the stage each part reports on.
pub struct Entry {
    /// What it shows, in words.
    pub what: &'static str,
    /// The declared reports that select it.
    pub asked_by: &'static [Report],
    /// Writes it: (stage reported on, part).
    pub write: Write,
}

/// A scenario's reports, in the order they appear in the bundle.
pub const SCENARIO_REPORTS: &[Entry] = &[
    Entry {
        what: "closed-form tables",
        asked_by: &[],
        write: closed_forms,
    },
    Entry {
        what: "the track: seats, stand-in, or Benkelman statistics, calibration and \
               deflection lines as `reports` selects them",
        asked_by: &[],
        write: track,
    },
    Entry {
        what: "the geometry's data and export, and its PSD section when `geometry_psd` is asked",
        asked_by: &[],
        write: geometry_part,
    },
    Entry {
        what: "the vehicle's modes (Table 33)",
        asked_by: &[Report::VehicleModes],
        write: vehicle_modes_part,
    },
    Entry {
        what: "the modal track (appendix 30)",
        asked_by: &[Report::TrackModes],
        write: track_modes_part,
    },
    Entry {
        what: "a wheel flat's raw impact on the ladder of track models",
        asked_by: &[Report::ImpactConvergence],
        write: impact_part,
    },
    Entry {
        what: "the simulation: statistics, ESD, distribution, wheel load, deflections and the \
               wheel-load export as `reports` selects them",
        asked_by: &[],
        write: simulation_part,
    },
];

/// Every part of a scenario's report, each with the stage it reports on.
pub fn scenario(view: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let reports = &view.sc.reports;
    let mut out = Vec::new();
    for e in SCENARIO_REPORTS {
        let asked = e.asked_by.is_empty() || e.asked_by.iter().any(|r| wants(reports, *r));
        if asked {
            out.extend((e.write)(view)?);
        }
    }
    Ok(out)
}

fn closed_forms(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let mut out = Vec::new();
    for (a, h) in v.sc.analyses.iter().zip(&v.stages.closed_forms) {
        let part = Part {
            sections: closed_form::sections(a, v.get(*h)?)?,
            ..Part::default()
        };
        out.push((h.id(), part));
    }
    Ok(out)
}

fn track(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let (Some(t), Some(h)) = (&v.sc.track, v.stages.track) else {
        return Ok(Vec::new());
    };
    let m = match v.stages.measurement {
        Some(m) => Some(v.get(m)?),
        None => None,
    };
    let part = stiffness::part(t, m, v.get(h)?, &v.sc.reports)?;
    Ok(vec![(h.id(), part)])
}

fn geometry_part(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let (Some(g), Some(h)) = (&v.sc.geometry, v.stages.geometry) else {
        return Ok(Vec::new());
    };
    let part = geometry::part(v.sc, g, v.get(h)?);
    Ok(vec![(h.id(), part)])
}

fn vehicle_modes_part(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let (Some(veh), Some(h)) = (&v.sc.vehicle, v.stages.vehicle) else {
        return Ok(Vec::new());
    };
    let r = v.get(h)?;
    let part = Part {
        sections: vec![vehicle_modes::section(veh, r)],
        data: vec![(
            format!("{}_vehicle_modes", file_id(&veh.name, 'd')),
            to_json(r),
        )],
        ..Part::default()
    };
    Ok(vec![(h.id(), part)])
}

fn track_modes_part(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let (Some(t), Some(h)) = (&v.sc.track, v.stages.track_modes) else {
        return Ok(Vec::new());
    };
    let mut part = Part::default();
    for (k, b) in v.get(h)?.tracks.iter().enumerate() {
        let id = if k == 0 {
            file_id(&t.name, 'd')
        } else {
            format!("{}_{k}", file_id(&t.name, 'd'))
        };
        part.sections.push(track_modes::section(&id, b, &[v.sc])?);
        let mut data = to_json(b.as_ref());
        if let serde_json::Value::Object(m) = &mut data {
            m.insert("users".into(), to_json(&[&v.sc.name]));
        }
        part.data.push((format!("{id}_track_modes"), data));
    }
    Ok(vec![(h.id(), part)])
}

fn impact_part(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let Some(h) = v.stages.impact else {
        return Ok(Vec::new());
    };
    let c = v.get(h)?;
    let id = file_id(&v.sc.name, 's');
    let part = Part {
        sections: vec![impact::section(&id, &v.sc.name, c)],
        data: vec![(format!("{id}_impact_convergence"), to_json(c))],
        exports: Vec::new(),
    };
    Ok(vec![(h.id(), part)])
}

fn simulation_part(v: &ScenarioView<'_>) -> Result<Vec<(StageId, Part)>, ExecError> {
    let Some(h) = v.stages.simulate else {
        return Ok(Vec::new());
    };
    let r = v.get(h)?;
    let markers = match v.stages.vehicle {
        Some(m) => v.get(m)?.markers(),
        None => Vec::new(),
    };
    // A scenario's run is the only one on its modal track (a study's runs share theirs).
    let shared_by = 1;
    let mut data = to_json(r);
    if let Some(serde_json::Value::Object(t)) = data.get_mut("track") {
        t.insert("shared_by".into(), to_json(&shared_by));
    }
    let mut part = Part {
        sections: simulation::sections(v.sc, r, &markers, shared_by)?,
        data: vec![(format!("{}_simulation", file_id(&v.sc.name, 'd')), data)],
        ..Part::default()
    };
    if v.sc.reports.contains(&Report::WheelLoadExport) && !r.position.is_empty() {
        part.exports
            .push(wheel_load_export::wheel_load_csv(&v.sc.name, r));
    }
    Ok(vec![(h.id(), part)])
}

/// True when `reports` asks for `r` (an empty list asks for everything).
pub fn wants(reports: &[Report], r: Report) -> bool {
    reports.is_empty() || reports.contains(&r)
}

/// A value as JSON (`null` if it cannot be written, which the serialisable outputs never
/// are).
pub fn to_json<T: Serialize + ?Sized>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

/// A name made file-name safe for table and figure ids; a name that does not start with a
/// letter or digit gets `prefix` in front.
pub fn file_id(name: &str, prefix: char) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    match s.chars().next() {
        Some(c) if c.is_ascii_alphanumeric() => s,
        _ => format!("{prefix}{s}"),
    }
}
