//! From a checked file to a report bundle: build the file's stage graph, run it, and
//! assemble the [`Bundle`] from the outputs: a pure function of the graph's outputs
//! ([`assemble`]). The caller writes it with [`crate::report::write_bundle`].
//!
//! The bundle opens with a summary ([`sections::summary`]): what was run, the headline
//! results beside the dissertation's printed values, then the warnings and the declared
//! stand-ins. Each declaration (scenario, study, loop) then reports on the stages it uses, in
//! its own order; a stage shared by several scenarios (the same track's modes, the same
//! geometry) is reported once, by the first, and the others refer to it. Its inputs, seeds,
//! settings and warnings are counted once per declaration in the same order (the manifest
//! keeps one of each).

use super::sections::summary::Ran;
use super::sections::{self, Part, ScenarioView};
use crate::diag::Diagnostic;
use crate::exec::{build_graph, Done, ExecError, FileGraph, StageCtx, Unit};
use crate::ir;
use crate::plan::StageId;
use crate::report::{Bundle, Manifest, Section};
use std::collections::{BTreeMap, BTreeSet};

/// A built bundle and the warnings of its stages (also listed in the bundle's "Warnings"
/// section), for the CLI to print with their spans.
#[derive(Debug)]
pub struct Built {
    /// The bundle, ready to write.
    pub bundle: Bundle,
    /// Every stage's warnings in stage order, duplicates removed (see [`StageCtx::warn`]).
    pub warnings: Vec<Diagnostic>,
}

/// Runs every scenario, study and loop of `module` and assembles the bundle. `source_text`
/// is the file as written; the manifest records its canonical (formatted) form and sha256.
/// The stages' warnings are in the bundle's "Warnings" section; [`build`] also returns them.
pub fn build_bundle(module: &ir::Module, source_text: &str) -> Result<Bundle, ExecError> {
    build(module, source_text).map(|b| b.bundle)
}

/// [`build_bundle`], with the stages' warnings.
pub fn build(module: &ir::Module, source_text: &str) -> Result<Built, ExecError> {
    build_graph_bundle(module, source_text, &build_graph(module))
}

/// [`build`] of a graph already built from `module` (by [`build_graph`]).
pub fn build_graph_bundle(
    module: &ir::Module,
    source_text: &str,
    g: &FileGraph<'_>,
) -> Result<Built, ExecError> {
    let t0 = std::time::Instant::now();
    let done = crate::exec::run(&g.graph, &g.name)?;
    let mut built = assemble(module, source_text, g, &done)?;
    built.bundle.timing.total_s = t0.elapsed().as_secs_f64();
    Ok(built)
}

/// Refuses the report of a stage (`what`, e.g. "stage `fem-track t`", declared at `span`)
/// when a table holds NaN or infinity: such a value is a failure of the stage, never a
/// result (the bundle writer checks again, [`crate::report::Table::validate`]).
pub fn check_sections(
    span: crate::syntax::Span,
    what: &str,
    sections: &[Section],
) -> Result<(), ExecError> {
    for t in sections.iter().flat_map(|s| &s.tables) {
        if let Err(e) = t.check_finite() {
            return Err(ExecError::at(
                span,
                "non_finite",
                format!("{what} produced a non-finite result: {e}"),
                "the inputs of this declaration drive the solver outside what it can represent; \
                 check its values and data",
            ));
        }
    }
    Ok(())
}

/// What the declarations of a file report, gathered in declaration order.
#[derive(Default)]
struct Gathered {
    sections: Vec<Section>,
    data: Vec<(String, serde_json::Value)>,
    exports: Vec<(String, String)>,
    ctx: StageCtx,
    /// The stages already reported: the sections' titles, the scenario that reported them and
    /// the index of the first of them in `sections`.
    reported: BTreeMap<StageId, (Vec<String>, String, usize)>,
}

impl Gathered {
    /// Counts the records of `ids`' stages for one declaration, in its order.
    fn records(&mut self, done: &Done, ids: &[StageId]) {
        for &i in ids {
            if let Some(c) = done.ctx.get(i) {
                self.ctx.merge(c.clone());
            }
        }
    }
}

/// The bundle of a file whose graph has run: a pure function of the graph's outputs.
pub fn assemble(
    module: &ir::Module,
    source_text: &str,
    g: &FileGraph<'_>,
    done: &Done,
) -> Result<Built, ExecError> {
    let canonical =
        crate::syntax::format_source(source_text).unwrap_or_else(|_| source_text.to_string());
    let mut all = Gathered::default();
    let mut ran = Vec::new();
    let mut studies = Vec::new();
    let mut loops = 0;
    let mut arrays = Vec::new();
    for u in &g.units {
        let ids = g.ids(u);
        match u {
            Unit::Scenario { scenario, stages } => {
                let view = ScenarioView {
                    sc: scenario,
                    stages,
                    done,
                };
                let parts = sections::scenario(&view)?;
                scenario_unit(&mut all, g, scenario, &ids, parts)?;
                let result = match stages.simulate {
                    Some(h) => done.get(h),
                    None => None,
                };
                ran.push(Ran { scenario, result });
            }
            Unit::Study { study, runs } => {
                studies.push(*study);
                let summary = sections::study::sections(study, runs, done)?;
                check_sections(
                    study.span,
                    &format!("study `{}`", study.name),
                    &summary.sections,
                )?;
                all.sections
                    .push(
                        Section::new(format!("Study `{}`", study.name)).paragraph(format!(
                            "{} runs, {} stages after sharing identical work.",
                            study.runs.len(),
                            ids.len()
                        )),
                    );
                all.sections.extend(summary.sections);
                all.data.extend(summary.data);
            }
            Unit::Loop { l, stage } => {
                loops += 1;
                let out = done.get(*stage).ok_or_else(|| {
                    ExecError::at(
                        l.span,
                        "internal",
                        format!("loop `{}` has no output", l.name),
                        "this is a bug in dvti's report assembly",
                    )
                })?;
                let part = sections::closed_loop::part(l, out)?;
                check_sections(l.span, &format!("loop `{}`", l.name), &part.sections)?;
                let mut secs = part.sections;
                disambiguate(&mut secs, &all.sections, &l.name);
                all.sections.extend(secs);
                all.data.extend(part.data);
            }
            Unit::Trackside { t, stage } => {
                let out = done.get(*stage).ok_or_else(|| {
                    ExecError::at(
                        t.span,
                        "internal",
                        format!("trackside `{}` has no output", t.name),
                        "this is a bug in dvti's report assembly",
                    )
                })?;
                arrays.push(t.name.as_str());
                let part = sections::trackside::part(t, out)?;
                check_sections(t.span, &format!("trackside `{}`", t.name), &part.sections)?;
                let mut secs = part.sections;
                disambiguate(&mut secs, &all.sections, &t.name);
                all.sections.extend(secs);
                all.data.extend(part.data);
            }
        }
        all.records(done, &ids);
    }
    let manifest = manifest(Manifest::new(g.name.clone(), canonical), &all)?;
    let mut summary = sections::summary::section(&ran, &studies, loops, &arrays);
    move_headlines(&mut summary, &mut all.sections);
    summary.tables.extend(sections::summary::runs_table(&ran));
    let stand_ins = sections::summary::stand_ins(&ran, &studies);
    let mut head = vec![summary];
    if !stand_ins.is_empty() {
        let mut s = Section::new("Declared stand-ins");
        for p in stand_ins {
            s = s.paragraph(p);
        }
        head.push(s);
    }
    finish(module, g, done, manifest, all, head)
}

/// Moves every headline table ([`crate::report::Table::headline`]) of `sections` into the
/// summary, leaving a pointer where it was: each table is shown once, first.
fn move_headlines(summary: &mut Section, sections: &mut [Section]) {
    for s in sections.iter_mut() {
        let (moved, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut s.tables)
            .into_iter()
            .partition(|t| t.headline);
        s.tables = kept;
        if !moved.is_empty() {
            let ids: Vec<String> = moved.iter().map(|t| format!("`{}`", t.id)).collect();
            s.paragraphs.push(format!(
                "Table{} {} of this section {} in the summary at the top.",
                if ids.len() == 1 { "" } else { "s" },
                ids.join(", "),
                if ids.len() == 1 { "is" } else { "are" }
            ));
            let from = s.title.clone();
            for mut t in moved {
                t.caption = format!("{} (from “{from}”)", t.caption.trim_end());
                summary.tables.push(t);
            }
        }
    }
}

/// A scenario's head section and its parts, each checked at the stage it reports on.
fn scenario_unit(
    all: &mut Gathered,
    g: &FileGraph<'_>,
    sc: &ir::Scenario,
    ids: &[StageId],
    parts: Vec<(StageId, Part)>,
) -> Result<(), ExecError> {
    let listed: Vec<String> = ids
        .iter()
        .filter_map(|&i| g.graph.info(i))
        .map(|s| format!("{} `{}`", s.tag, crate::plan::short(&s.hash)))
        .collect();
    let mut head = Section::new(format!("Scenario `{}`", sc.name)).detail(format!(
        "Stage graph ({} stages): {}.",
        ids.len(),
        listed.join(", ")
    ));
    let mut secs: Vec<Section> = Vec::new();
    for (id, mut part) in parts {
        if let Some((titles, first, at)) = all.reported.get(&id) {
            // The same stage (hash) as an earlier scenario's: its sections are that one's.
            let titles: Vec<String> = titles.iter().map(|t| format!("“{t}”")).collect();
            head = head.paragraph(format!(
                "Shared with scenario `{first}` (the same stage): see {} above.",
                titles.join(", ")
            ));
            if let Some(s) = all.sections.get_mut(*at) {
                s.paragraphs.push(format!(
                    "Also used by scenario `{}` (the same stage, reported once).",
                    sc.name
                ));
            }
            part.sections.clear();
        } else if !part.sections.is_empty() {
            let titles = part.sections.iter().map(|s| s.title.clone()).collect();
            // The head section comes first, then the parts' sections in order.
            let at = all.sections.len() + 1 + secs.len();
            all.reported.insert(id, (titles, sc.name.clone(), at));
        }
        if let Some(info) = g.graph.info(id) {
            check_sections(
                info.span,
                &format!("stage `{}`", info.label),
                &part.sections,
            )?;
        }
        secs.extend(part.sections);
        all.data.extend(part.data);
        all.exports.extend(part.exports);
    }
    disambiguate(&mut secs, &all.sections, &sc.name);
    all.sections.push(head);
    all.sections.extend(secs);
    Ok(())
}

/// The manifest's inputs (deduplicated, sorted by the manifest), seeds and settings.
fn manifest(mut manifest: Manifest, all: &Gathered) -> Result<Manifest, ExecError> {
    let mut seen = BTreeSet::new();
    for (written, path) in &all.ctx.inputs {
        if seen.insert(written.clone()) {
            manifest
                .add_input_file(written, path)
                .map_err(|e| ExecError::Io(format!("cannot hash input {written}: {e}")))?;
        }
    }
    for (n, s) in &all.ctx.seeds {
        manifest.add_seed(n.clone(), *s);
    }
    for (n, v) in &all.ctx.settings {
        manifest.add_settings(n.clone(), v.clone());
    }
    Ok(manifest)
}

/// The bundle: the summary, the warnings, the declared stand-ins, the declarations'
/// sections, data (each name once), exports, the IR and the stages' wall times.
fn finish(
    module: &ir::Module,
    g: &FileGraph<'_>,
    done: &Done,
    manifest: Manifest,
    mut all: Gathered,
    mut head: Vec<Section>,
) -> Result<Built, ExecError> {
    let mut bundle = Bundle::new(format!("dvti report: {}", g.name), manifest);
    let warnings = std::mem::take(&mut all.ctx.warnings);
    if !warnings.is_empty() {
        head.insert(1.min(head.len()), warnings_section(&warnings));
    }
    bundle.sections.extend(head);
    bundle.sections.extend(all.sections);
    let mut names = BTreeSet::new();
    for (n, v) in all.data {
        // A stage shared by several declarations may report the same data set; keep the first.
        if names.insert(n.clone()) {
            bundle.data.push((n, v));
        }
    }
    let mut ex_names = BTreeSet::new();
    for (n, t) in all.exports {
        if ex_names.insert(n.clone()) {
            bundle.exports.push((n, t));
        }
    }
    bundle
        .add_data("scenario_ir", module)
        .map_err(|e| ExecError::Io(e.to_string()))?;
    for (info, wall) in g.graph.stages().zip(&done.wall) {
        bundle.timing.push(info.label.clone(), *wall);
    }
    Ok(Built { bundle, warnings })
}

/// The "Warnings" section: one paragraph per warning (message and help), right after the
/// summary so that nobody reads the tables without them.
fn warnings_section(warnings: &[Diagnostic]) -> Section {
    let mut s = Section::new("Warnings").paragraph(format!(
        "The run adjusted {} declared value{} (also printed by `dvti run`):",
        warnings.len(),
        if warnings.len() == 1 { "" } else { "s" }
    ));
    for w in warnings {
        let help = w.help.as_deref().map_or(String::new(), |h| format!(" {h}"));
        s = s.paragraph(format!("Warning `{}`: {}.{help}", w.code, w.message));
    }
    s
}

/// Two scenarios of one file may report the same track (e.g. calibrated two ways): prefix a
/// table or figure id that is already taken with the scenario's name, so every file in the
/// bundle has its own name.
fn disambiguate(new: &mut [Section], existing: &[Section], scenario: &str) {
    let mut tables: BTreeSet<String> = existing
        .iter()
        .flat_map(|s| s.tables.iter().map(|t| t.id.clone()))
        .collect();
    let mut figures: BTreeSet<String> = existing
        .iter()
        .flat_map(|s| s.figures.iter().map(|f| f.id.clone()))
        .collect();
    for s in new.iter_mut() {
        for t in &mut s.tables {
            if !tables.insert(t.id.clone()) {
                t.id = format!("{scenario}_{}", t.id);
                tables.insert(t.id.clone());
            }
        }
        for f in &mut s.figures {
            if !figures.insert(f.id.clone()) {
                f.id = format!("{scenario}_{}", f.id);
                figures.insert(f.id.clone());
            }
        }
    }
}
