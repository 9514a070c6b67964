//! The summary at the top of every bundle: what was run, the headline results in the
//! dissertation's layouts with its printed values and the differences beside them, and the
//! declared stand-ins that qualify them (the stages' warnings follow in their own section).
//!
//! The printed values come only from a declared `reference` (a scenario's Table 35 case, a
//! study's Table 40, a measurement's Model 1 set), never from a name. Tables other sections
//! mark as headline ([`Table::headline`]) are moved here by the bundle's assembly, so each is
//! shown once, first.

use crate::exec::dynamics::SimulationResult;
use crate::ir::{self, GeometryKind, Model, StiffnessKind};
use crate::report::{Cell, Section, Table};
use dvti_dyn::WheelStatistics;

/// One scenario of the file and its simulation, if it ran one.
pub struct Ran<'a> {
    /// The scenario.
    pub scenario: &'a ir::Scenario,
    /// Its simulation's result.
    pub result: Option<&'a SimulationResult>,
}

/// The leading wheel's statistics of a run (the wheel the DLF tables report).
fn leading<'a>(r: &Ran<'a>) -> Option<&'a WheelStatistics> {
    r.result.and_then(SimulationResult::reference)
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Static => "1 (static)",
        Model::Rigid => "2 (rigid)",
        Model::QuasiStatic => "3 (quasi-static)",
        Model::Flexible => "4 (flexible)",
        Model::ClosedForm => "closed form",
    }
}

/// Where a geometry comes from: measured (a file) or a synthetic realisation.
fn geometry_origin(g: &ir::Geometry) -> String {
    match &g.kind {
        GeometryKind::Psd { spectrum, seed, .. } => {
            format!("synthetic ({}, seed {seed})", spectrum.name)
        }
        GeometryKind::Wagon { file, .. } | GeometryKind::Excitation { file } => {
            format!("measured ({})", file.written)
        }
        GeometryKind::ScaleSd { source, sd } => format!(
            "{} scaled to sd {} mm",
            geometry_origin(source),
            crate::format::fixed(sd * 1e3, 2)
        ),
        GeometryKind::Sum(parts) => parts
            .iter()
            .map(geometry_origin)
            .collect::<Vec<_>>()
            .join(" + "),
        GeometryKind::Cut { source, .. } | GeometryKind::Ramp { source, .. } => {
            geometry_origin(source)
        }
    }
}

fn synthetic(g: &ir::Geometry) -> bool {
    match &g.kind {
        GeometryKind::Psd { .. } => true,
        GeometryKind::Wagon { .. } | GeometryKind::Excitation { .. } => false,
        GeometryKind::ScaleSd { source, .. }
        | GeometryKind::Cut { source, .. }
        | GeometryKind::Ramp { source, .. } => synthetic(source),
        GeometryKind::Sum(parts) => parts.iter().any(synthetic),
    }
}

/// The declared per-seat stiffness of a track, in words, when it is a stand-in.
fn stiffness_stand_in(s: &ir::StiffnessSource) -> Option<String> {
    match &s.kind {
        StiffnessKind::StandIn {
            sd,
            mean,
            seats,
            seed,
            ..
        } => Some(format!(
            "a declared stand-in ({seats} seats drawn with mean {} mm and sd {} mm, seed {seed})",
            crate::format::fixed(mean * 1e3, 2),
            crate::format::fixed(sd * 1e3, 2)
        )),
        StiffnessKind::Benkelman { .. } => None,
    }
}

/// One line saying what the file runs.
fn what_was_run(runs: &[Ran<'_>], studies: &[&ir::Study], loops: usize, arrays: &[&str]) -> String {
    let mut parts = Vec::new();
    if !runs.is_empty() {
        let names: Vec<String> = runs
            .iter()
            .map(|r| format!("`{}`", r.scenario.name))
            .collect();
        parts.push(format!(
            "{} scenario{} ({})",
            runs.len(),
            if runs.len() == 1 { "" } else { "s" },
            names.join(", ")
        ));
    }
    for s in studies {
        parts.push(format!(
            "study `{}` ({} runs over {} speeds, {} geometry and {} stiffness levels)",
            s.name,
            s.runs.len(),
            s.speeds.len(),
            s.geometries.len(),
            s.stiffnesses.len()
        ));
    }
    if loops > 0 {
        parts.push(format!(
            "{loops} closed loop{}",
            if loops == 1 { "" } else { "s" }
        ));
    }
    for a in arrays {
        parts.push(format!("trackside array `{a}`"));
    }
    format!(
        "This bundle runs {}. The headline results come first, in the dissertation's layouts \
         where one exists and beside its printed values where a `reference` declares them; \
         every table is also in `tables/` (CSV) and `tables.xlsx`.",
        parts.join("; ")
    )
}

/// The simulated scenarios' key settings and headline numbers, one row each (the summary's
/// last table, after the comparisons).
pub fn runs_table(runs: &[Ran<'_>]) -> Option<Table> {
    // Closed-form scenarios have their own tables; this one is of the simulations.
    let runs: Vec<&Ran<'_>> = runs.iter().filter(|r| r.result.is_some()).collect();
    if runs.is_empty() {
        return None;
    }
    let mut t = Table::new(
        "summary_runs",
        "What was run: each scenario's model, track, geometry and speed, and the leading \
         wheel's CV and DLF of the filtered wheel load",
    )
    .column("scenario", None)
    .column("model", None)
    .column("track", None)
    .column("geometry", None)
    .column("V", Some("km/h"))
    .column("CV", Some("%"))
    .column("DLF", Some("%"))
    .column("printed case", None);
    for r in runs {
        let sc = r.scenario;
        let w = leading(r);
        let num = |v: Option<f64>, d: u8| {
            v.filter(|v| v.is_finite())
                .map_or(Cell::Empty, |v| Cell::num(v, d))
        };
        t = t.row(vec![
            Cell::text(&sc.name),
            Cell::text(model_name(sc.model)),
            sc.track
                .as_ref()
                .map_or(Cell::Empty, |t| Cell::text(&t.name)),
            sc.geometry.as_ref().map_or_else(
                || Cell::text(if sc.vehicle.is_some() { "perfect" } else { "" }),
                |g| Cell::text(geometry_origin(g)),
            ),
            num(sc.speed.filter(|_| r.result.is_some()).map(|v| v * 3.6), 0),
            num(w.map(|w| w.cv_percent), 1),
            num(w.map(|w| w.dlf_percent), 1),
            sc.reference.map_or(Cell::Empty, |c| {
                Cell::text(format!("thesis.{}", c.case.name))
            }),
        ]);
    }
    Some(t)
}

/// The printed tables the scenarios' references name, in the order of
/// [`ir::printed::CASES`].
fn printed_tables(runs: &[Ran<'_>]) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for c in ir::printed::CASES {
        let used = runs.iter().any(|r| {
            r.scenario
                .reference
                .is_some_and(|x| x.case.table == c.table)
        });
        if used && !out.contains(&c.table) {
            out.push(c.table);
        }
    }
    out
}

fn distinct(items: impl Iterator<Item = &'static str>) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for i in items {
        if !out.contains(&i) {
            out.push(i);
        }
    }
    out
}

/// One printed table (e.g. Table 35) in its layout: DLF and CV per row case, and per column
/// case dvti's value, the dissertation's and the difference.
fn comparison(table: &'static str, runs: &[Ran<'_>]) -> Table {
    let cases: Vec<&ir::printed::PrintedCase> = ir::printed::CASES
        .iter()
        .filter(|c| c.table == table)
        .collect();
    let rows = distinct(cases.iter().map(|c| c.row));
    let cols = distinct(cases.iter().map(|c| c.column));
    let caption = cases.first().map_or("", |c| c.caption);
    let id = format!(
        "summary_{}",
        super::file_id(&table.to_ascii_lowercase().replace(' ', ""), 't')
    );
    let mut t = Table::new(
        id,
        format!(
            "{table} layout ({caption}): dvti's leading wheel beside the dissertation's printed \
             values, Δ = dvti − dissertation (percentage points)"
        ),
    )
    .column("quantity", None)
    .column("case", None);
    for c in &cols {
        t = t
            .column(format!("{c} dvti"), Some("%"))
            .column(format!("{c} dissertation"), Some("%"))
            .column(format!("{c} Δ"), Some("%"));
    }
    for (q, pick) in [
        (
            "DLF",
            (|w: &WheelStatistics| w.dlf_percent) as fn(&WheelStatistics) -> f64,
        ),
        ("CV", |w: &WheelStatistics| w.cv_percent),
    ] {
        for row in &rows {
            let mut cells = vec![Cell::text(q), Cell::text(*row)];
            for col in &cols {
                let case = cases.iter().find(|c| c.row == *row && c.column == *col);
                let printed = case.map(|c| {
                    if q == "DLF" {
                        c.dlf_percent
                    } else {
                        c.cv_percent
                    }
                });
                let ours = case
                    .and_then(|c| {
                        runs.iter()
                            .find(|r| r.scenario.reference.is_some_and(|x| x.case.name == c.name))
                    })
                    .and_then(leading)
                    .map(pick)
                    .filter(|v| v.is_finite());
                let cell = |v: Option<f64>| v.map_or(Cell::Empty, |v| Cell::num(v, 1));
                cells.extend([
                    cell(ours),
                    cell(printed),
                    cell(ours.zip(printed).map(|(a, b)| a - b)),
                ]);
            }
            t = t.row(cells);
        }
    }
    t
}

/// Which scenario fills which printed cell, and the wheel the values are of.
fn comparison_note(table: &str, runs: &[Ran<'_>]) -> String {
    let cells: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            let c = r.scenario.reference?.case;
            (c.table == table).then(|| format!("{} {} = `{}`", c.column, c.row, r.scenario.name))
        })
        .collect();
    let wheel = runs
        .iter()
        .find_map(leading)
        .map_or(String::new(), |w| format!(" of wheel `{}`", w.wheel));
    format!(
        "{table}: the cells are the scenarios' declared `reference`s ({}); dvti's values are \
         the filtered wheel load's CV and DLF{wheel} over the evaluation window.",
        cells.join(", ")
    )
}

/// The summary section of a file's runs with the comparisons of the scenarios' printed
/// cases; the assembly then moves in the headline tables other sections mark and appends
/// [`runs_table`].
pub fn section(runs: &[Ran<'_>], studies: &[&ir::Study], loops: usize, arrays: &[&str]) -> Section {
    let mut s = Section::new("Summary").paragraph(what_was_run(runs, studies, loops, arrays));
    for table in printed_tables(runs) {
        s = s
            .paragraph(comparison_note(table, runs))
            .table(comparison(table, runs).headline());
    }
    s
}

/// The declared stand-ins that qualify the results: synthetic geometry and per-seat stiffness
/// drawn from statistics, one paragraph per kind and source.
pub fn stand_ins(runs: &[Ran<'_>], studies: &[&ir::Study]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut push = |s: String| {
        if !out.contains(&s) {
            out.push(s);
        }
    };
    // One paragraph per synthetic geometry, naming the scenarios that run on it.
    let mut geometries: Vec<(String, Vec<String>)> = Vec::new();
    for r in runs {
        let sc = r.scenario;
        if let Some(g) = sc.geometry.as_ref().filter(|g| synthetic(g)) {
            let origin = geometry_origin(g);
            let name = format!("`{}`", sc.name);
            match geometries.iter_mut().find(|(o, _)| *o == origin) {
                Some((_, names)) => names.push(name),
                None => geometries.push((origin, vec![name])),
            }
        }
        if let Some(t) = &sc.track {
            if let Some(d) = t.stiffness.as_ref().and_then(stiffness_stand_in) {
                push(format!(
                    "Track `{}`: the per-seat stiffness is {d}.",
                    t.name
                ));
            }
        }
    }
    for (origin, names) in geometries {
        push(format!(
            "Geometry of {}: {origin}, a declared stand-in for measured geometry (same sd, not \
             the same shape, so the wheel-load statistics are comparable in size only).",
            names.join(", ")
        ));
    }
    for st in studies {
        // Only the levels the study's runs use.
        let geo: Vec<String> = st
            .geometries
            .iter()
            .filter(|g| st.runs.iter().any(|r| r.y == g.index))
            .filter(|g| synthetic(&g.geometry))
            .map(|g| format!("Y = {}", g.index))
            .collect();
        let stiff: Vec<String> = st
            .stiffnesses
            .iter()
            .filter(|z| st.runs.iter().any(|r| r.z == z.index))
            .filter(|z| stiffness_stand_in(&z.stiffness).is_some())
            .map(|z| format!("Z = {}", z.index))
            .collect();
        if !geo.is_empty() || !stiff.is_empty() {
            push(format!(
                "Study `{}`: declared stand-ins for unpublished data, in the levels its runs \
                 use: synthetic geometry at {}; stiffness drawn from statistics at {}.",
                st.name,
                if geo.is_empty() {
                    "no level".into()
                } else {
                    geo.join(", ")
                },
                if stiff.is_empty() {
                    "no level".into()
                } else {
                    stiff.join(", ")
                }
            ));
        }
    }
    out
}
