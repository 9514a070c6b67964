//! Report sections of the static closed loop on Benkelman deflection lines
//! ([`dvti_loop::LoopReport`]): summary and stated margin, every round's structure tests and
//! evidence table (every candidate, whatever its status), the chosen effects with their 95 %
//! intervals and locations, errors before/after per seat, residual maps before/after, the
//! worst seats' deflection lines before/after, per-seat stiffness before/after and the final
//! structure tests.
//!
//! Units in the tables: mm, kN, kN/mm, MN/m; residuals are model − measured. Table and figure
//! ids start with a file-safe form of `id` followed by `_loop_`.

use super::tables::*;
use crate::exec::ExecError;
use crate::format::{fixed, trimmed};
use crate::report::plot::{heat_map, line_plot, Axis, HeatMap, LinePlot, Series, SeriesStyle};
use crate::report::sections::file_id;
use crate::report::{Cell, Figure, Section, Table};
use crate::syntax::Span;
use dvti_loop::report::{ChosenEffect, ParamEstimate, WorstSeat};
use dvti_loop::residual::ResidualMap;
use dvti_loop::LoopReport;

/// The sections of a static loop report, in reading order.
pub fn static_loop_sections(
    id: &str,
    report: &LoopReport,
    span: Span,
) -> Result<Vec<Section>, ExecError> {
    let name = id;
    let id = format!("{}_loop", file_id(id, 't'));
    let mut out = vec![summary_section(&id, report)];
    for round in &report.rounds {
        let r = round.round;
        let mut s = Section::new(format!("Closed loop: round {r}")).paragraph(format!(
            "Current model RMS {} mm{}. Decision: {}.",
            fixed(mm(round.model_rms), 4),
            round.model_cv_rms.map_or(String::new(), |cv| format!(
                ", held-out RMS {} mm",
                fixed(mm(cv), 4)
            )),
            round.decision
        ));
        s = s.table(structure_table(
            format!("{id}_r{r}_structure"),
            &format!("Round {r}: structure tests on the current model's residual"),
            &round.structure,
            static_location_unit,
        ));
        if round.rows.is_empty() {
            s = s.paragraph("No candidate was fitted in this round (see the decision).");
        } else {
            s = s.table(evidence_table(
                format!("{id}_r{r}_evidence"),
                format!(
                    "Round {r}: evidence for every candidate on top of the current model \
                     ({} candidates; CV reduction = relative reduction of the held-out mean \
                     square; ΔBIC, ΔAIC against the current model)",
                    round.rows.len()
                ),
                &round.rows,
                1e3,
                "mm",
                "locations (seats)",
            ));
        }
        out.push(s);
    }
    out.push(chosen_section(&id, report));
    out.push(seat_errors_section(&id, report, span)?);
    out.push(maps_section(&id, report, span)?);
    out.push(worst_seats_section(&id, report, span)?);
    out.push(stiffness_section(&id, report, span)?);
    out.push(
        Section::new("Closed loop: final structure tests")
            .paragraph(if report.final_structure.any_structured {
                "The final model's residual is still structured by at least one test: an \
                 effect outside the candidate library, or one the margin did not justify, may \
                 remain."
            } else {
                "No structure test flags the final model's residual: it is consistent with \
                 the measurement noise."
            })
            .table(structure_table(
                format!("{id}_final_structure"),
                "Structure tests on the final model's residual",
                &report.final_structure,
                static_location_unit,
            )),
    );
    Ok(named(out, name))
}

/// Section titles name the loop (several loops may share one bundle).
pub(crate) fn named(mut sections: Vec<Section>, name: &str) -> Vec<Section> {
    for s in &mut sections {
        if let Some(rest) = s.title.strip_prefix("Closed loop") {
            s.title = format!("Closed loop `{name}`{rest}");
        }
    }
    sections
}

fn summary_section(id: &str, r: &LoopReport) -> Section {
    let loads: Vec<String> = r.load_levels.iter().map(|q| trimmed(q / 1e3, 2)).collect();
    let chosen: Vec<&str> = r.chosen.iter().map(|c| c.candidate.as_str()).collect();
    let chosen_text = if chosen.is_empty() {
        "none".to_string()
    } else {
        chosen.join(", ")
    };
    let text = |q: &str, v: String| vec![Cell::text(q), Cell::text(v), Cell::Empty];
    let num =
        |q: &str, v: f64, d: u8, unit: &str| vec![Cell::text(q), Cell::num(v, d), Cell::text(unit)];
    let summary = Table::new(format!("{id}_summary"), "Closed loop: summary")
        .headline()
        .column("quantity", None)
        .column("value", None)
        .column("unit", None)
        .row(num("measured points", r.n_points as f64, 0, ""))
        .row(num("measured-section seats", r.n_seats as f64, 0, ""))
        .row(text("load levels [kN]", loads.join(", ")))
        .row(num("noise sd", mm(r.noise_sd), 4, "mm"))
        .row(num(
            "dvti-fem least-squares RMS",
            mm(r.base.fem_rms),
            4,
            "mm",
        ))
        .row(text(
            "dvti-fem calibration",
            format!(
                "{}: {}",
                if r.base.fem_converged {
                    "converged"
                } else {
                    "NOT CONVERGED"
                },
                r.base.fem_reason
            ),
        ))
        .row(num(
            "base model effective params",
            r.base.effective_params,
            1,
            "",
        ))
        .row(num("base RMS", mm(r.before.rms), 4, "mm"))
        .row(num("base max |residual|", mm(r.before.max_abs), 3, "mm"))
        .row(num("final RMS", mm(r.after.rms), 4, "mm"))
        .row(num("final max |residual|", mm(r.after.max_abs), 3, "mm"))
        .row(num("RMS reduction factor", r.reduction_factor, 2, ""))
        .row(num("final RMS / noise sd", r.after.rms / r.noise_sd, 2, ""))
        .row(text("effects chosen", chosen_text.clone()))
        .row(num("rounds", r.rounds.len() as f64, 0, ""))
        .row(text("stopped", r.stopped.clone()));
    let m = &r.margin;
    let correction = r
        .rounds
        .first()
        .map_or_else(String::new, |x| x.structure.correction.clone());
    let margin = Table::new(
        format!("{id}_margin"),
        "Closed loop: the margin a candidate must beat to be added",
    )
    .column("rule", None)
    .column("value", None)
    .row(vec![
        Cell::text("held-out mean square reduction at least [%]"),
        Cell::num(100.0 * m.min_cv_reduction, 1),
    ])
    .row(vec![
        Cell::text("ΔBIC at most"),
        Cell::num(m.max_delta_bic, 1),
    ])
    .row(vec![
        Cell::text("cross-validation folds"),
        Cell::num(m.folds as f64, 0),
    ])
    .row(vec![
        Cell::text("cross-validation scheme"),
        Cell::text(m.cv_scheme.clone()),
    ])
    .row(vec![
        Cell::text("parameter count"),
        Cell::text(m.parameter_count.clone()),
    ])
    .row(vec![
        Cell::text("structure tests: family-wise significance"),
        Cell::num(m.significance, 3),
    ])
    .row(vec![
        Cell::text("structure tests: correction"),
        Cell::text(correction),
    ]);
    Section::new("Closed loop: measured deflection lines against the model")
        .paragraph(format!(
            "{} readings at {} seats ({} load level(s): {} kN), measurement noise sd {} mm. \
             The base model (per-seat stiffness, least squares) leaves RMS {} mm, max {} mm \
             (model − measured). Effects chosen by evidence: {}. Final RMS {} mm, max {} mm: \
             the RMS falls by a factor {}. Why the loop stopped: {}.",
            r.n_points,
            r.n_seats,
            r.load_levels.len(),
            loads.join(", "),
            fixed(mm(r.noise_sd), 4),
            fixed(mm(r.before.rms), 4),
            fixed(mm(r.before.max_abs), 3),
            chosen_text,
            fixed(mm(r.after.rms), 4),
            fixed(mm(r.after.max_abs), 3),
            fixed(r.reduction_factor, 2),
            r.stopped
        ))
        .paragraph(format!(
            "A candidate is added only if the structure tests flag the residual, it lowers \
             the held-out mean square by at least {} % and its ΔBIC is at most {}; the best \
             such candidate (lowest held-out error) is added and the loop repeats.",
            fixed(100.0 * m.min_cv_reduction, 1),
            fixed(m.max_delta_bic, 1)
        ))
        .table(summary)
        .table(margin)
}

fn chosen_section(id: &str, r: &LoopReport) -> Section {
    let mut s = Section::new("Closed loop: chosen effects");
    if r.chosen.is_empty() {
        return s.paragraph(
            "No effect was justified by the evidence: the base model stays. This is a valid \
             answer when the residual is noise or no candidate beats the margin.",
        );
    }
    let mut t = Table::new(
        format!("{id}_chosen"),
        "Effects added by the loop, parameters at the final model with 95 % intervals",
    )
    .column("candidate", None)
    .column("round", None)
    .column("parameters (95 % interval)", None)
    .column("locations (seats)", None)
    .column("CV reduction", Some("%"))
    .column("ΔBIC", None)
    .column("RMS at locations before", Some("mm"))
    .column("RMS at locations after", Some("mm"))
    .column("factor at locations", None);
    for c in &r.chosen {
        t = t.row(chosen_row(c));
    }
    s = s.table(t);
    let gaps: Vec<&ParamEstimate> = r
        .chosen
        .iter()
        .flat_map(|c| c.parameters.iter())
        .filter(|p| p.name == "gap")
        .collect();
    if !gaps.is_empty() {
        let mut g = Table::new(
            format!("{id}_gaps"),
            "Seats with a gap under the sleeper (voided or hanging sleeper)",
        )
        .column("seat", None)
        .column("gap", Some("mm"))
        .column("95 % lower", Some("mm"))
        .column("95 % upper", Some("mm"))
        .column("at bound", None);
        for p in gaps {
            let d = interval_decimals(p.lower, p.upper, 3);
            g = g.row(vec![
                p.seat.map_or(Cell::Empty, |x| Cell::num(x as f64, 0)),
                Cell::num(p.value, d),
                Cell::num(p.lower, d),
                Cell::num(p.upper, d),
                Cell::text(if p.at_bound { "yes" } else { "no" }),
            ]);
        }
        s = s.table(g);
    }
    s
}

fn chosen_row(c: &ChosenEffect) -> Vec<Cell> {
    let factor = match (c.rms_before_at_locations, c.rms_after_at_locations) {
        (Some(b), Some(a)) if a > 0.0 => Cell::num(b / a, 2),
        _ => Cell::Empty,
    };
    vec![
        Cell::text(c.candidate.clone()),
        Cell::num(c.round as f64, 0),
        Cell::text(params_text(&c.parameters)),
        Cell::text(seats_text(&c.locations)),
        Cell::num(100.0 * c.cv_reduction, 1),
        Cell::num(c.delta_bic, 1),
        opt(c.rms_before_at_locations, 1e3, 4),
        opt(c.rms_after_at_locations, 1e3, 4),
        factor,
    ]
}

fn plot_err(span: Span) -> impl Fn(crate::report::plot::PlotError) -> ExecError {
    move |e| ExecError::solver(span, "closed-loop report figure", e)
}

fn seat_errors_section(id: &str, r: &LoopReport, span: Span) -> Result<Section, ExecError> {
    let mut t = Table::new(
        format!("{id}_seat_errors"),
        "Error per loaded seat (all load levels), base model against final model",
    )
    .column("seat", None)
    .column("points", None)
    .column("RMS before", Some("mm"))
    .column("RMS after", Some("mm"))
    .column("max before", Some("mm"))
    .column("max after", Some("mm"))
    .column("factor", None);
    let mut before_pts = Vec::new();
    let mut after_pts = Vec::new();
    for b in &r.before.per_seat {
        let a = r.after.per_seat.iter().find(|a| a.seat == b.seat);
        let factor = a
            .filter(|a| a.rms > 0.0)
            .map_or(Cell::Empty, |a| Cell::num(b.rms / a.rms, 2));
        t = t.row(vec![
            Cell::num(b.seat as f64, 0),
            Cell::num(b.n as f64, 0),
            Cell::num(mm(b.rms), 4),
            a.map_or(Cell::Empty, |a| Cell::num(mm(a.rms), 4)),
            Cell::num(mm(b.max_abs), 3),
            a.map_or(Cell::Empty, |a| Cell::num(mm(a.max_abs), 3)),
            factor,
        ]);
        before_pts.push((b.seat as f64, mm(b.rms)));
        if let Some(a) = a {
            after_pts.push((a.seat as f64, mm(a.rms)));
        }
    }
    let mut s = Section::new("Closed loop: error per seat before and after").table(t);
    if !before_pts.is_empty() {
        let (lo, hi) = before_pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.0), h.max(p.0))
            });
        let p = LinePlot::new(
            "RMS error per loaded seat",
            Axis::plain("loaded seat"),
            Axis::new("RMS of model − measured", "mm"),
        )
        .with(Series {
            style: SeriesStyle::LineAndMarkers,
            ..Series::line("base model", before_pts)
        })
        .with(Series {
            style: SeriesStyle::LineAndMarkers,
            ..Series::line("final model", after_pts)
        })
        .with(Series::line(
            "noise sd",
            vec![(lo, mm(r.noise_sd)), (hi, mm(r.noise_sd))],
        ));
        s = s.figure(Figure::new(
            format!("{id}_seat_rms"),
            "RMS error of each loaded seat's deflection lines, base model against final \
             model; the noise sd for reference.",
            line_plot(&p).map_err(plot_err(span))?,
        ));
    }
    Ok(s)
}

/// Largest |residual| (mm) of a map, over every level.
fn map_max_mm(m: &ResidualMap) -> f64 {
    m.values
        .iter()
        .flatten()
        .flatten()
        .flatten()
        .fold(0.0f64, |a, v| a.max(mm(*v).abs()))
}

fn map_figure(
    id: String,
    what: &str,
    m: &ResidualMap,
    level: usize,
    limit: f64,
    span: Span,
) -> Result<Option<Figure>, ExecError> {
    let Some(grid) = m.values.get(level) else {
        return Ok(None);
    };
    if m.seats.is_empty() || m.offsets.is_empty() {
        return Ok(None);
    }
    let load = m.levels.get(level).copied().unwrap_or(f64::NAN);
    // HeatMap wants values[offset][seat]; the loop's map is [seat][offset].
    let values: Vec<Vec<Option<f64>>> = (0..m.offsets.len())
        .map(|j| {
            (0..m.seats.len())
                .map(|i| grid.get(i).and_then(|row| row.get(j)).copied().flatten())
                .map(|v| v.map(mm))
                .collect()
        })
        .collect();
    let mut h = HeatMap::new(
        format!(
            "Residual, model − measured, {what}, {} kN",
            trimmed(load / 1e3, 2)
        ),
        Axis::plain("loaded seat"),
        Axis::new("offset from the loaded seat", "m"),
        Axis::new("residual", "mm"),
        m.seats.iter().map(|s| *s as f64).collect(),
        m.offsets.clone(),
        values,
    );
    if limit > 0.0 {
        h.limit = Some(limit);
    }
    let svg = heat_map(&h).map_err(plot_err(span))?;
    Ok(Some(Figure::new(
        id,
        format!(
            "Residual map (seat × offset), model − measured, {what}, wheel load {} kN; colour \
             scale ±{} mm, the same for before and after; grey: not measured.",
            trimmed(load / 1e3, 2),
            fixed(limit, 3)
        ),
        svg,
    )))
}

fn maps_section(id: &str, r: &LoopReport, span: Span) -> Result<Section, ExecError> {
    let limit = map_max_mm(&r.map_before).max(map_max_mm(&r.map_after));
    let mut s = Section::new("Closed loop: residual maps before and after").paragraph(format!(
        "Residual (model − measured) per loaded seat and offset, base model and final model, \
         one pair per load level, on one colour scale (±{} mm).",
        fixed(limit, 3)
    ));
    for k in 0..r.map_before.levels.len().max(r.map_after.levels.len()) {
        for (what, tag, m) in [
            ("base model", "before", &r.map_before),
            ("final model", "after", &r.map_after),
        ] {
            if let Some(f) = map_figure(format!("{id}_map_{tag}_l{k}"), what, m, k, limit, span)? {
                s = s.figure(f);
            }
        }
    }
    Ok(s)
}

fn worst_seat_figure(id: &str, w: &WorstSeat, span: Span) -> Result<Figure, ExecError> {
    let mut p = LinePlot::new(
        format!("Deflection lines of seat {}", w.seat),
        Axis::new("offset from the loaded seat", "m"),
        Axis::new("rail deflection", "mm"),
    );
    for (i, b) in w.before.iter().enumerate() {
        let load = trimmed(b.wheel_load / 1e3, 2);
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            b.offsets.iter().zip(v).map(|(x, y)| (*x, mm(*y))).collect()
        };
        p = p.with(Series::markers(
            format!("measured, {load} kN"),
            pts(&b.measured),
        ));
        p = p.with(Series::line(
            format!("base model, {load} kN"),
            pts(&b.simulated),
        ));
        let after = w
            .after
            .iter()
            .find(|a| a.wheel_load == b.wheel_load)
            .or_else(|| w.after.get(i));
        if let Some(a) = after {
            let pa: Vec<(f64, f64)> = a
                .offsets
                .iter()
                .zip(&a.simulated)
                .map(|(x, y)| (*x, mm(*y)))
                .collect();
            p = p.with(Series {
                style: SeriesStyle::LineAndMarkers,
                ..Series::line(format!("final model, {load} kN"), pa)
            });
        }
    }
    Ok(Figure::new(
        format!("{id}_seat{}_lines", file_id(&w.seat.to_string(), 't')),
        format!(
            "Seat {}: measured deflection lines against the base model (RMS {} mm) and the \
             final model (RMS {} mm).",
            w.seat,
            fixed(mm(w.rms_before), 4),
            fixed(mm(w.rms_after), 4)
        ),
        line_plot(&p).map_err(plot_err(span))?,
    ))
}

fn worst_seats_section(id: &str, r: &LoopReport, span: Span) -> Result<Section, ExecError> {
    let mut t = Table::new(
        format!("{id}_worst_seats"),
        "Worst seats of the base model and seats where an effect was located",
    )
    .column("seat", None)
    .column("RMS before", Some("mm"))
    .column("RMS after", Some("mm"))
    .column("factor", None);
    for w in &r.worst_seats {
        t = t.row(vec![
            Cell::num(w.seat as f64, 0),
            Cell::num(mm(w.rms_before), 4),
            Cell::num(mm(w.rms_after), 4),
            if w.rms_after > 0.0 {
                Cell::num(w.rms_before / w.rms_after, 2)
            } else {
                Cell::Empty
            },
        ]);
    }
    let mut s = Section::new("Closed loop: deflection lines of the worst seats").table(t);
    let mut seen = Vec::new();
    for w in &r.worst_seats {
        // One figure per seat (ids must be unique).
        if seen.contains(&w.seat) || (w.before.is_empty() && w.after.is_empty()) {
            continue;
        }
        seen.push(w.seat);
        s = s.figure(worst_seat_figure(id, w, span)?);
    }
    Ok(s)
}

fn stiffness_section(id: &str, r: &LoopReport, span: Span) -> Result<Section, ExecError> {
    let mut t = Table::new(
        format!("{id}_stiffness"),
        "Below-pad stiffness per seat, base model against final model",
    )
    .column("seat", None)
    .column("before", Some("kN/mm"))
    .column("after", Some("kN/mm"))
    .column("change", Some("%"));
    for k in &r.stiffness {
        t = t.row(vec![
            Cell::num(k.seat as f64, 0),
            Cell::num(kn_mm(k.before), 3),
            Cell::num(kn_mm(k.after), 3),
            if k.before > 0.0 {
                Cell::num(100.0 * (k.after / k.before - 1.0), 1)
            } else {
                Cell::Empty
            },
        ]);
    }
    let mut s = Section::new("Closed loop: per-seat stiffness before and after").table(t);
    if !r.stiffness.is_empty() {
        let p = LinePlot::new(
            "Below-pad stiffness per seat",
            Axis::plain("seat"),
            Axis::new("below-pad stiffness", "kN/mm"),
        )
        .with(Series {
            style: SeriesStyle::LineAndMarkers,
            ..Series::line(
                "base model",
                r.stiffness
                    .iter()
                    .map(|k| (k.seat as f64, kn_mm(k.before)))
                    .collect(),
            )
        })
        .with(Series {
            style: SeriesStyle::LineAndMarkers,
            ..Series::line(
                "final model",
                r.stiffness
                    .iter()
                    .map(|k| (k.seat as f64, kn_mm(k.after)))
                    .collect(),
            )
        });
        s = s.figure(Figure::new(
            format!("{id}_stiffness"),
            "Below-pad stiffness per seat: the base calibration against the final model, \
             refitted jointly with the chosen effects.",
            line_plot(&p).map_err(plot_err(span))?,
        ));
    }
    Ok(s)
}
