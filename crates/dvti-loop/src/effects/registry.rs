//! Every effect, once: its physics name (what an `effect` block's `physics` names), the
//! name of its stdlib block, its settings table and how it is built. The language types an
//! `effect` block from the entry its physics names; the evidence tables name a candidate
//! by its declared block name. Adding an effect: one module, one line here, one stdlib block.

use super::dynamic::{detected, dipped_joint, wheel_flat};
use super::settings::{SettingSpec, SettingValue, Settings};
use super::{bending, instrument, load_position, progressive, shear, station_offset, void};
use super::{Candidate, Effect};
use crate::error::{param, LoopResult};
use std::sync::Arc;

/// What an effect is fitted on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Benkelman deflection lines.
    Static,
    /// A wheel-load time series.
    Dynamic,
}

/// One registry entry.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Physics name (`physics = …` in an `effect` block).
    pub physics: &'static str,
    /// Name of the effect's block in `stdlib/effects.dvti`.
    pub library: &'static str,
    /// What it is fitted on.
    pub kind: Kind,
    /// Settings table.
    pub settings: &'static [SettingSpec],
    /// Builds the effect from its settings.
    pub build: fn(&Settings) -> LoopResult<Effect>,
}

fn fixed<T: super::StaticEffect + 'static>(e: LoopResult<T>) -> LoopResult<Effect> {
    Ok(Effect::Static(Arc::new(e?)))
}

fn dynamic<T: super::dynamic::DynamicEffect + 'static>(e: LoopResult<T>) -> LoopResult<Effect> {
    Ok(Effect::Dynamic(Arc::new(e?)))
}

const fn entry(
    physics: &'static str,
    library: &'static str,
    kind: Kind,
    settings: &'static [SettingSpec],
    build: fn(&Settings) -> LoopResult<Effect>,
) -> Entry {
    Entry {
        physics,
        library,
        kind,
        settings,
        build,
    }
}

/// The registry, in the order of `stdlib/effects.dvti` (static parameters are laid out in
/// this order).
pub const REGISTRY: &[Entry] = &[
    entry(
        void::PHYSICS,
        "voided_sleeper",
        Kind::Static,
        void::SETTINGS,
        |s| fixed(void::VoidSettings::from_settings(s)),
    ),
    entry(
        progressive::PHYSICS,
        "progressive_stiffness",
        Kind::Static,
        progressive::SETTINGS,
        |s| fixed(progressive::ProgressiveSettings::from_settings(s)),
    ),
    entry(
        shear::PHYSICS,
        "sleeper_shear_coupling",
        Kind::Static,
        shear::SETTINGS,
        |s| fixed(shear::ShearSettings::from_settings(s)),
    ),
    entry(
        bending::PHYSICS,
        "rail_bending_factor",
        Kind::Static,
        bending::SETTINGS,
        |s| fixed(bending::BendingSettings::from_settings(s)),
    ),
    entry(
        instrument::PHYSICS,
        "instrument_reference",
        Kind::Static,
        instrument::SETTINGS,
        |s| fixed(instrument::InstrumentSettings::from_settings(s)),
    ),
    entry(
        station_offset::PHYSICS,
        "measurement_offset",
        Kind::Static,
        station_offset::SETTINGS,
        |s| fixed(station_offset::StationOffsetSettings::from_settings(s)),
    ),
    entry(
        load_position::PHYSICS,
        "load_position",
        Kind::Static,
        load_position::SETTINGS,
        |s| fixed(load_position::LoadPositionSettings::from_settings(s)),
    ),
    entry(
        detected::DISCRETE_SUPPORT,
        "discrete_support",
        Kind::Dynamic,
        detected::SETTINGS,
        |_| {
            dynamic(Ok(detected::Detected {
                test: "sleeper_passing",
            }))
        },
    ),
    entry(
        wheel_flat::PHYSICS,
        "wheel_flat",
        Kind::Dynamic,
        wheel_flat::SETTINGS,
        |s| dynamic(wheel_flat::WheelFlatSettings::from_settings(s)),
    ),
    entry(
        dipped_joint::PHYSICS,
        "dipped_joint",
        Kind::Dynamic,
        dipped_joint::SETTINGS,
        |s| dynamic(dipped_joint::DippedJointSettings::from_settings(s)),
    ),
    entry(
        detected::STIFFNESS_STEP,
        "stiffness_transition",
        Kind::Dynamic,
        detected::SETTINGS,
        |_| {
            dynamic(Ok(detected::Detected {
                test: "level_change",
            }))
        },
    ),
];

/// The entry of `physics`.
pub fn entry_of(physics: &str) -> Option<(usize, &'static Entry)> {
    REGISTRY
        .iter()
        .enumerate()
        .find(|(_, e)| e.physics == physics)
}

/// Every physics name, in registry order.
pub fn physics_names() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.physics).collect()
}

/// The candidate `name` of `physics` with `settings` (validated).
pub fn build(name: &str, physics: &str, settings: Settings) -> LoopResult<Candidate> {
    let c = build_unchecked(name, physics, settings)?;
    c.validate()?;
    Ok(c)
}

/// The candidate `name` of `physics` with `settings`, not yet validated (the language
/// builds it while typing; the loop validates every candidate before it runs).
pub fn build_unchecked(name: &str, physics: &str, settings: Settings) -> LoopResult<Candidate> {
    let (slot, e) = entry_of(physics)
        .ok_or_else(|| param("physics", format!("no effect has the physics `{physics}`")))?;
    let effect = (e.build)(&settings)?;
    Ok(Candidate {
        name: name.to_string(),
        physics: e.physics,
        settings,
        effect,
        slot,
    })
}

/// The library block `library` with the defaults of its table and `overrides`.
pub fn candidate(library: &str, overrides: &[(&str, SettingValue)]) -> LoopResult<Candidate> {
    let e = REGISTRY
        .iter()
        .find(|e| e.library == library)
        .ok_or_else(|| param("library", format!("no library effect `{library}`")))?;
    let mut s = Settings::defaults(e.settings);
    for (k, v) in overrides {
        s.set(k, v.clone());
    }
    build(e.library, e.physics, s)
}

/// Every library effect of `kind` with default settings, in registry order.
pub fn library(kind: Kind) -> Vec<Candidate> {
    REGISTRY
        .iter()
        .filter(|e| e.kind == kind)
        .filter_map(|e| candidate(e.library, &[]).ok())
        .collect()
}

/// The table of every effect for the language reference (docs/LANGUAGE.md; a test keeps
/// the document equal to it): physics, stdlib block, settings with their dimension.
pub fn markdown_table() -> String {
    use super::settings::{Dimension, SettingKind};
    let dim = |d: Dimension| match d {
        Dimension::None => "",
        Dimension::Length => "length",
        Dimension::Stiffness => "N/m",
        Dimension::Time => "time",
    };
    let mut out =
        String::from("| physics | stdlib block | fitted on | settings |\n|---|---|---|---|\n");
    for e in REGISTRY {
        let settings: Vec<String> = e
            .settings
            .iter()
            .map(|s| {
                let what = match s.kind {
                    SettingKind::Number(d, _) => dim(d).to_string(),
                    SettingKind::Count { min } => format!("count ≥ {min}"),
                    SettingKind::Bounds(d) => format!("{} range", dim(d)).trim().to_string(),
                    SettingKind::List(d, _) => format!("{} list", dim(d)).trim().to_string(),
                    SettingKind::Flag => "true/false".into(),
                };
                if what.is_empty() {
                    format!("`{}`", s.name)
                } else {
                    format!("`{}` ({what})", s.name)
                }
            })
            .collect();
        let kind = match e.kind {
            Kind::Static => "deflection lines",
            Kind::Dynamic => "wheel load",
        };
        let settings = if settings.is_empty() {
            "(detected, not fitted)".to_string()
        } else {
            settings.join(", ")
        };
        out.push_str(&format!(
            "| `{}` | `{}` | {kind} | {settings} |\n",
            e.physics, e.library
        ));
    }
    out
}
