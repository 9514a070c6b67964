//! From a checked file to a report bundle: plan every scenario and study, run the plans and
//! the loops, and assemble the [`Bundle`] (the caller writes it with [`crate::report::write_bundle`]).

use super::progress::Progress;
use super::runner::{check_sections, run_plan};
use super::study;
use super::{ExecError, Outcome};
use crate::diag::Diagnostic;
use crate::ir;
use crate::plan::{plan_scenario, plan_study};
use crate::report::{Bundle, Manifest, Section};
use std::collections::BTreeSet;
use std::path::Path;

/// A built bundle and the warnings of its stages (also listed in the bundle's "Warnings"
/// section), for the CLI to print with their spans.
#[derive(Debug)]
pub struct Built {
    /// The bundle, ready to write.
    pub bundle: Bundle,
    /// Every stage's warnings in stage order, duplicates removed (see [`StageCtx::warn`]).
    ///
    /// [`StageCtx::warn`]: super::StageCtx::warn
    pub warnings: Vec<Diagnostic>,
}

/// Runs every scenario and study of `module` (in declaration order: scenarios first, then
/// studies) and assembles the bundle. `source_text` is the file as written; the manifest
/// records its canonical (formatted) form and sha256. The stages' warnings are in the
/// bundle's "Warnings" section; [`build`] also returns them.
pub fn build_bundle(module: &ir::Module, source_text: &str) -> Result<Bundle, ExecError> {
    build(module, source_text).map(|b| b.bundle)
}

/// [`build_bundle`], with the stages' warnings.
pub fn build(module: &ir::Module, source_text: &str) -> Result<Built, ExecError> {
    let canonical =
        crate::syntax::format_source(source_text).unwrap_or_else(|_| source_text.to_string());
    let name = Path::new(&module.file)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scenario")
        .to_string();
    let mut manifest = Manifest::new(name.clone(), canonical);
    let mut bundle_sections: Vec<Section> = Vec::new();
    let mut all = Outcome::default();
    let mut exports = Vec::new();
    let t0 = std::time::Instant::now();

    for sc in &module.scenarios {
        let plan = plan_scenario(sc);
        let r = run_plan(&plan, &[sc])?;
        let mut head = Section::new(format!("Scenario `{}`", sc.name));
        head = head.paragraph(format!(
            "Stage graph ({} stages): {}.",
            plan.stages.len(),
            plan.stages
                .iter()
                .map(|s| format!("{} `{}`", s.kind.tag(), &s.hash[..12]))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        bundle_sections.push(head);
        let mut secs = r.outcome.sections;
        disambiguate(&mut secs, &bundle_sections, &sc.name);
        bundle_sections.extend(secs);
        all.data.extend(r.outcome.data);
        all.ctx.merge(r.outcome.ctx);
        all.timing.extend(r.outcome.timing);
        exports.extend(r.exports);
    }
    for st in &module.studies {
        let plan = plan_study(st);
        let scenarios: Vec<&ir::Scenario> = st.runs.iter().map(|r| &r.scenario).collect();
        let r = run_plan(&plan, &scenarios)?;
        let summary = study::sections(st, &plan, &r.outputs)?;
        check_sections(st.span, &format!("study `{}`", st.name), &summary.sections)?;
        bundle_sections.push(
            Section::new(format!("Study `{}`", st.name)).paragraph(format!(
                "{} runs, {} stages after sharing identical work.",
                st.runs.len(),
                plan.stages.len()
            )),
        );
        bundle_sections.extend(summary.sections);
        all.data.extend(summary.data);
        all.ctx.merge(r.outcome.ctx);
        all.timing.extend(r.outcome.timing);
    }

    for l in &module.loops {
        let shown = Progress::start(format!("loop `{}`", l.name), 0, "");
        let r = super::closed_loop::run_closed_loop(l)?;
        shown.finish();
        check_sections(l.span, &format!("loop `{}`", l.name), &r.sections)?;
        let mut secs = r.sections;
        disambiguate(&mut secs, &bundle_sections, &l.name);
        bundle_sections.extend(secs);
        all.data.extend(r.data);
        all.ctx.merge(r.ctx);
        all.timing.extend(r.timing);
    }

    // Manifest: inputs (deduplicated, sorted by the manifest), seeds, settings.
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
    let mut bundle = Bundle::new(format!("dvti report: {name}"), manifest);
    let warnings = std::mem::take(&mut all.ctx.warnings);
    if !warnings.is_empty() {
        bundle.sections.push(warnings_section(&warnings));
    }
    bundle.sections.extend(bundle_sections);
    let mut names = BTreeSet::new();
    for (n, v) in all.data {
        // Identical shared stages may report the same data set twice; keep the first.
        if names.insert(n.clone()) {
            bundle.data.push((n, v));
        }
    }
    let mut ex_names = BTreeSet::new();
    for (n, t) in exports {
        if ex_names.insert(n.clone()) {
            bundle.exports.push((n, t));
        }
    }
    bundle
        .add_data("scenario_ir", module)
        .map_err(|e| ExecError::Io(e.to_string()))?;
    for (stage, wall) in &all.timing {
        bundle.timing.push(stage.clone(), *wall);
    }
    bundle.timing.total_s = t0.elapsed().as_secs_f64();
    Ok(Built { bundle, warnings })
}

/// The "Warnings" section: one paragraph per warning (message and help), first in the
/// report so that nobody reads the tables without them.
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
