//! From a checked file to a report bundle: plan every scenario and study, run the plans and
//! the loops, and assemble the [`Bundle`] (the caller writes it with [`crate::report::write_bundle`]).

use super::runner::run_plan;
use super::study;
use super::{ExecError, Outcome};
use crate::ir;
use crate::plan::{plan_scenario, plan_study};
use crate::report::{Bundle, Manifest, Section};
use std::collections::BTreeSet;
use std::path::Path;

/// Runs every scenario and study of `module` (in declaration order: scenarios first, then
/// studies) and assembles the bundle. `source_text` is the file as written; the manifest
/// records its canonical (formatted) form and sha256.
pub fn build_bundle(module: &ir::Module, source_text: &str) -> Result<Bundle, ExecError> {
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
        let r = super::closed_loop::run_closed_loop(l)?;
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
    bundle.sections = bundle_sections;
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
    Ok(bundle)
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
