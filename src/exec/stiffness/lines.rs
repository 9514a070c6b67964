//! Measured against simulated deflection lines of selected seats (style of Figures 30/31):
//! the worst-fitting and a typical seat, plus seats 10 and 12 (the dissertation's) when
//! present. The simulated line is the calibrated FEM track's static solution with the wheel
//! over the seat, sampled between the measured offsets; for the dissertation's procedure the
//! initial condition's values (measured − Table 27-style error) are kept too.

use dvti_fem::calibrate::PointResult;
use dvti_fem::{Calibration, CalibrationSetup, PointLoad, StaticSolver};
use std::collections::BTreeMap;

/// Samples of the simulated line per seat spacing.
const SAMPLES_PER_BAY: usize = 8;

/// The curves of one drawn seat: (offset m, deflection mm), offsets ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct LineCurves {
    /// Measured readings.
    pub measured: Vec<(f64, f64)>,
    /// The calibrated track's static line.
    pub simulated: Vec<(f64, f64)>,
    /// The dissertation procedure's initial condition (measured − its error table).
    pub initial: Option<Vec<(f64, f64)>>,
}

/// One seat the report draws.
#[derive(Debug, Clone, PartialEq)]
pub struct DeflectionLine {
    /// The loaded seat.
    pub seat: i64,
    /// Why it is drawn (worst fit, typical fit, the dissertation's figures).
    pub why: Vec<&'static str>,
    /// Readings of the seat.
    pub readings: usize,
    /// RMS residual, m.
    pub rms: f64,
    /// Largest |residual|, m.
    pub max: f64,
    /// The curves (`None` when the calibration has no such seat).
    pub curves: Option<LineCurves>,
}

/// Per loaded seat: its points, RMS and max |residual|.
type PerSeat<'a> = BTreeMap<i64, (Vec<&'a PointResult>, f64, f64)>;

fn per_seat(points: &[PointResult]) -> PerSeat<'_> {
    let mut m: BTreeMap<i64, Vec<&PointResult>> = BTreeMap::new();
    for p in points {
        m.entry(p.loaded_seat).or_default().push(p);
    }
    m.into_iter()
        .map(|(s, v)| {
            let n = v.len().max(1) as f64;
            let rms = (v.iter().map(|p| p.residual * p.residual).sum::<f64>() / n).sqrt();
            let max = v.iter().map(|p| p.residual.abs()).fold(0.0, f64::max);
            (s, (v, rms, max))
        })
        .collect()
}

/// The seats to draw, with why: worst, typical (median RMS), 10 and 12.
fn selection(seats: &PerSeat<'_>) -> Vec<(i64, Vec<&'static str>)> {
    let mut chosen: BTreeMap<i64, Vec<&'static str>> = BTreeMap::new();
    let worst = seats
        .iter()
        .max_by(|a, b| a.1 .2.total_cmp(&b.1 .2).then(b.0.cmp(a.0)))
        .map(|(s, _)| *s);
    let mut by_rms: Vec<(i64, f64)> = seats
        .iter()
        .filter(|(_, v)| v.0.len() > 1)
        .map(|(s, v)| (*s, v.1))
        .collect();
    by_rms.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let typical = by_rms.get(by_rms.len() / 2).map(|(s, _)| *s);
    if let Some(s) = worst {
        chosen.entry(s).or_default().push("worst fit");
    }
    if let Some(s) = typical {
        chosen
            .entry(s)
            .or_default()
            .push("typical fit (median RMS)");
    }
    for s in [10, 12] {
        if seats.contains_key(&s) {
            chosen.entry(s).or_default().push("Figures 30/31");
        }
    }
    chosen.into_iter().collect()
}

/// The drawn seats of a calibration with their curves, or the solver's reason why the
/// calibrated track cannot be solved.
pub fn simulated(c: &Calibration, setup: &CalibrationSetup) -> Result<Vec<DeflectionLine>, String> {
    let seats = per_seat(&c.points);
    let chosen = selection(&seats);
    let track = c.track(setup, 0.0).map_err(|e| e.to_string())?;
    let mut solver = StaticSolver::new(&track, &setup.mesh).map_err(|e| e.to_string())?;
    let initial = c.dissertation.as_ref().map(|d| &d.initial_errors);
    let mut out = Vec::new();
    for (seat, why) in chosen {
        let Some((points, rms, max)) = seats.get(&seat) else {
            continue;
        };
        let curves = match c.seats.iter().find(|q| q.seat == seat) {
            None => None,
            Some(cal) => {
                let direction = points
                    .iter()
                    .find(|p| p.measured_seat != p.loaded_seat)
                    .map_or(1.0, |p| {
                        if p.measured_seat > p.loaded_seat {
                            1.0
                        } else {
                            -1.0
                        }
                    });
                let force = points.first().map_or(f64::NAN, |p| p.wheel_load);
                let reach = points.iter().map(|p| p.offset).fold(c.spacing, f64::max);
                let sol = solver
                    .solve(&[PointLoad { x: cal.x, force }])
                    .map_err(|e| e.to_string())?;
                let steps = (reach / c.spacing * SAMPLES_PER_BAY as f64).round() as usize;
                let simulated: Vec<(f64, f64)> = (0..=steps)
                    .filter_map(|i| {
                        let off = i as f64 * c.spacing / SAMPLES_PER_BAY as f64;
                        solver
                            .deflection_at(&sol.u, cal.x + direction * off)
                            .map(|w| (off, w * 1e3))
                    })
                    .collect();
                let mut measured: Vec<(f64, f64)> = points
                    .iter()
                    .map(|p| (p.offset, p.measured * 1e3))
                    .collect();
                measured.sort_by(|a, b| a.0.total_cmp(&b.0));
                let initial = initial
                    .and_then(|t| t.rows.iter().find(|(s, _)| *s == seat))
                    .map(|row| {
                        let mut first: Vec<(f64, f64)> = points
                            .iter()
                            .filter_map(|p| {
                                let i = (p.offset / c.spacing).round() as usize;
                                let e = row.1.get(i).copied().flatten()?;
                                Some((p.offset, (p.measured - e) * 1e3))
                            })
                            .collect();
                        first.sort_by(|a, b| a.0.total_cmp(&b.0));
                        first
                    });
                Some(LineCurves {
                    measured,
                    simulated,
                    initial,
                })
            }
        };
        out.push(DeflectionLine {
            seat,
            why,
            readings: points.len(),
            rms: *rms,
            max: *max,
            curves,
        });
    }
    Ok(out)
}
