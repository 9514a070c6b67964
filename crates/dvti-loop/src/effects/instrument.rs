//! The Benkelman instrument's reference foot inside the bowl: reading = w(x) − c·w(x + d)
//! (d signed along the line direction; dvti-fem's reading operator). d is searched on a
//! grid (the profile over d is multimodal), then refined with c jointly with the stiffness.

use super::settings::{DefaultValue as D, Dimension, Range, SettingKind as K, SettingSpec};
use super::{check_bounds, needs_offsets, EffectStart, ProposeCx, Settings, StaticEffect};
use crate::error::{check_positive, param, LoopResult};
use crate::measured::Prepared;
use crate::params::{FemParam, ParamSpec};
use dvti_fem::seat_fem::Instrument;
use serde::{Deserialize, Serialize};

/// Registry name of the physics.
pub const PHYSICS: &str = "reference_foot";

/// Settings table.
pub const SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        name: "weight_bounds",
        kind: K::Bounds(Dimension::None),
        default: D::Bounds(0.0, 1.0),
        example: "0 .. 1",
        doc: "bounds of the weight c",
    },
    SettingSpec {
        name: "max_distance",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(6.0),
        example: "6 m",
        doc: "largest |d|",
    },
    SettingSpec {
        name: "distance_step",
        kind: K::Number(Dimension::Length, Range::Positive),
        default: D::Number(0.3),
        example: "0.3 m",
        doc: "grid step of the search over d",
    },
    SettingSpec {
        name: "starts",
        kind: K::Count { min: 1 },
        default: D::Count(2),
        example: "2",
        doc: "grid minima refined by the full fit",
    },
];

/// Settings of the instrument-reference effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstrumentSettings {
    /// Bounds of the weight c.
    pub weight_bounds: (f64, f64),
    /// Largest |d| (m).
    pub max_distance: f64,
    /// Grid step of the search over d (m).
    pub distance_step: f64,
    /// Grid minima refined by the full fit.
    pub starts: usize,
}

impl InstrumentSettings {
    /// From the settings table's values.
    pub fn from_settings(s: &Settings) -> LoopResult<InstrumentSettings> {
        Ok(InstrumentSettings {
            weight_bounds: s.bounds("weight_bounds")?,
            max_distance: s.number("max_distance")?,
            distance_step: s.number("distance_step")?,
            starts: s.count("starts")?,
        })
    }
}

impl StaticEffect for InstrumentSettings {
    fn validate(&self) -> LoopResult<()> {
        check_bounds(
            "instrument.weight_bounds",
            self.weight_bounds,
            self.weight_bounds.0,
        )?;
        check_positive("instrument.max_distance", self.max_distance)?;
        check_positive("instrument.distance_step", self.distance_step)?;
        if self.max_distance / self.distance_step > 10_000.0 || self.starts == 0 {
            return Err(param("instrument", "grid too fine or no starts"));
        }
        Ok(())
    }

    fn not_identifiable(&self, prep: &Prepared) -> Option<String> {
        needs_offsets(prep)
    }

    fn propose(&self, cx: &mut ProposeCx<'_, '_>) -> LoopResult<Result<Vec<EffectStart>, String>> {
        instrument_starts(self, cx).map(Ok)
    }
}

/// Profile of the cost over the foot distance d with the current stiffness held and the
/// weight solved in closed form; its `starts` lowest local minima become starts.
fn instrument_starts(
    s: &InstrumentSettings,
    cx: &mut ProposeCx<'_, '_>,
) -> LoopResult<Vec<EffectStart>> {
    let prep = cx.evaluator.prepared();
    let fit = cx.fit;
    let measured = prep.measured();
    let p0 = &fit.predicted;
    let steps = (s.max_distance / s.distance_step).floor() as i64;
    let mut profile: Vec<(f64, f64, f64)> = Vec::new(); // (d, weight, ss)
    for k in -steps..=steps {
        let d = k as f64 * s.distance_step;
        let mut m = fit.model.clone();
        m.instrument = Some(Instrument {
            weight: 1.0,
            distance: d,
            direction: prep.direction,
        });
        let pred = cx.evaluator.evaluate(&m, &[], false)?.predicted;
        let (mut sfr, mut sff) = (0.0, 0.0);
        for ((a, b), y) in p0.iter().zip(&pred).zip(&measured) {
            let foot = a - b;
            sfr += foot * (a - y);
            sff += foot * foot;
        }
        let c = if sff > 0.0 { sfr / sff } else { 0.0 };
        let c = c.clamp(s.weight_bounds.0, s.weight_bounds.1);
        let ss: f64 = p0
            .iter()
            .zip(&pred)
            .zip(&measured)
            .map(|((a, b), y)| {
                let r = a - c * (a - b) - y;
                r * r
            })
            .sum();
        profile.push((d, c, ss));
    }
    let mut minima: Vec<(f64, f64, f64)> = (0..profile.len())
        .filter(|&i| {
            let ss = profile[i].2;
            (i == 0 || profile[i - 1].2 > ss) && (i + 1 == profile.len() || profile[i + 1].2 >= ss)
        })
        .map(|i| profile[i])
        .collect();
    minima.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.total_cmp(&b.0)));
    let params = vec![
        ParamSpec::effect(
            cx.name,
            FemParam::InstrumentWeight,
            s.weight_bounds,
            ("weight", "1"),
        ),
        ParamSpec::effect(
            cx.name,
            FemParam::InstrumentDistance,
            (-s.max_distance, s.max_distance),
            ("distance", "m"),
        ),
    ];
    Ok(minima
        .iter()
        .take(s.starts)
        .map(|&(d, c, _)| {
            let mut model = fit.model.clone();
            // A zero weight leaves d without gradient: start slightly inside.
            let span = s.weight_bounds.1 - s.weight_bounds.0;
            let w = c.clamp(s.weight_bounds.0 + 0.05 * span, s.weight_bounds.1);
            model.instrument = Some(Instrument {
                weight: w,
                distance: d,
                direction: prep.direction,
            });
            EffectStart {
                model,
                located: Vec::new(),
                params: params.clone(),
                note: format!("profile minimum d = {d:+.2} m, weight {c:.2}"),
            }
        })
        .collect())
}
