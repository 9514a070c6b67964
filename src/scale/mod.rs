//! Work beyond one run on one machine: the stage cache, shards of a file's graph and their
//! merge, and Slurm job arrays.
//!
//! All of it is one mechanism: a stage's result is stored under its content hash in a
//! [`Store`] ([`crate::plan::run_with`]). `dvti run --cache DIR` reads and writes a store; a
//! shard (`dvti run --shard I/N`) computes the stages of its runs and writes every result its
//! runs use into its bundle's store; `dvti merge` reads the shards' stores and assembles the
//! bundle with the same report code as `dvti run`, computing only what no shard stored.
//! Reports are pure functions of stage outputs and records, and stored outputs give every
//! value back exactly, so the merged bundle is byte-identical to a single run's (except
//! `timing.json`).

pub mod shard;
pub mod slurm;

use crate::diag::SourceMap;
use crate::exec::{Done, ExecError, FileGraph, Unit};
use crate::ir;
use crate::plan::{Options, StageId, Store};
use crate::report::bundle::{assemble, Built};
use sha2::{Digest, Sha256};

/// A fingerprint of every source text a check loaded (the spans of stored warnings point
/// into them, so such a record is reused only with the same texts).
pub fn sources_key(sources: &SourceMap) -> String {
    let mut h = Sha256::new();
    for f in sources.files() {
        h.update((f.name.len() as u64).to_le_bytes());
        h.update(f.name.as_bytes());
        h.update((f.text.len() as u64).to_le_bytes());
        h.update(f.text.as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The program as stage entries record it: dvti's version and the commit it was built from.
pub fn producer() -> String {
    format!(
        "dvti {} {}",
        env!("CARGO_PKG_VERSION"),
        crate::report::manifest::BUILD_COMMIT
    )
}

/// The stages whose outputs the reports read: a scenario's analyses, track, geometry,
/// vehicle, impact ladder and simulation (its modal track when `track_modes` is reported),
/// a study's simulations and vehicle modes, a loop's stage. Everything else is needed only
/// for its record, or as the input of a stage that runs.
pub fn reported(g: &FileGraph<'_>) -> Vec<StageId> {
    let mut v = Vec::new();
    for u in &g.units {
        match u {
            Unit::Scenario { scenario, stages } => {
                v.extend(stages.closed_forms.iter().map(|h| h.id()));
                v.extend(stages.measurement.map(|h| h.id()));
                v.extend(stages.track.map(|h| h.id()));
                v.extend(stages.geometry.map(|h| h.id()));
                v.extend(stages.vehicle.map(|h| h.id()));
                v.extend(stages.simulate.map(|h| h.id()));
                v.extend(stages.impact.map(|h| h.id()));
                if crate::report::sections::wants(&scenario.reports, ir::Report::TrackModes) {
                    v.extend(stages.track_modes.map(|h| h.id()));
                }
            }
            Unit::Study { runs, .. } => {
                for (_, s) in runs {
                    v.extend(s.simulate.map(|h| h.id()));
                    v.extend(s.vehicle.map(|h| h.id()));
                }
            }
            Unit::Loop { stage, .. } => v.push(stage.id()),
            Unit::Trackside { stage, .. } => v.push(stage.id()),
        }
    }
    v.sort_unstable();
    v.dedup();
    v
}

/// Every stage a declaration of the file uses (the bundle counts their records).
pub fn used(g: &FileGraph<'_>) -> Vec<StageId> {
    let mut v: Vec<StageId> = g.units.iter().flat_map(|u| g.ids(u)).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The options of a run of `g` with `cache` and the `extra` stores (see [`build_bundle`]).
pub fn options<'a>(
    g: &FileGraph<'_>,
    sources: &str,
    cache: Option<&'a Store>,
    extra: &'a [Store],
) -> Options<'a> {
    let mut read: Vec<&Store> = extra.iter().collect();
    read.extend(cache);
    Options {
        scope: Some(used(g)),
        demand: Some(reported(g)),
        read,
        write: cache,
        sink: None,
        sources: sources.to_string(),
        producer: producer(),
    }
}

/// What `dvti explain --cache DIR` adds: which stages a run with that cache would compute
/// (the others are read from it), and why stored results would not be used.
pub fn explain_cache(g: &FileGraph<'_>, sources: &str, cache: &Store) -> String {
    use std::fmt::Write as _;
    let opts = options(g, sources, Some(cache), &[]);
    let (status, rejected) = crate::plan::preview(&g.graph, &opts);
    let runs: Vec<usize> = (0..status.len())
        .filter(|&i| status[i] == crate::plan::Status::Ran)
        .collect();
    let mut out = format!(
        "with cache {}: {} of {} stages run, the others are read from it\n",
        cache.dir().display(),
        runs.len(),
        status.len()
    );
    for i in runs {
        if let Some(s) = g.graph.info(i) {
            let _ = writeln!(
                out,
                "  runs [{i}] {:<14} {}  {}",
                s.tag,
                crate::plan::short(&s.hash),
                s.label
            );
        }
    }
    for (i, why) in rejected {
        let _ = writeln!(out, "  not trusted [{i}]: {why}");
    }
    out
}

/// Runs the file's graph reading and writing `cache` (when given) and reading `extra`
/// stores (a merge's shards), computing only what they lack, and assembles the bundle.
pub fn build_bundle(
    module: &ir::Module,
    source_text: &str,
    g: &FileGraph<'_>,
    sources: &str,
    cache: Option<&Store>,
    extra: &[Store],
) -> Result<(Built, Done), ExecError> {
    let t0 = std::time::Instant::now();
    let opts = options(g, sources, cache, extra);
    let done = crate::exec::runner::run_with(&g.graph, &g.name, &opts)?;
    check_stored(g, &done)?;
    let mut built = assemble(module, source_text, g, &done)?;
    built.bundle.timing.total_s = t0.elapsed().as_secs_f64();
    Ok((built, done))
}

/// Fails when a result could not be written to a store (a cache the run could not fill
/// would silently cost the next run its work; a shard would be incomplete).
pub fn check_stored(g: &FileGraph<'_>, done: &Done) -> Result<(), ExecError> {
    match done.store_errors.first() {
        None => Ok(()),
        Some((id, e)) => {
            let label = g.graph.info(*id).map_or(String::new(), |s| s.label.clone());
            Err(ExecError::Io(format!(
                "cannot store the result of stage `{label}`: {e}"
            )))
        }
    }
}

/// What a store held but could not be trusted (those stages were recomputed): one line per
/// stage, or per reason when many stages share it (a cache of another build, say).
pub fn rejected_lines(g: &FileGraph<'_>, done: &Done) -> Vec<String> {
    let label = |id: usize| g.graph.info(id).map_or(String::new(), |s| s.label.clone());
    let mut by_why: Vec<(String, Vec<usize>)> = Vec::new();
    for (id, why) in &done.rejected {
        match by_why.iter_mut().find(|(w, _)| w == why) {
            Some((_, ids)) => ids.push(*id),
            None => by_why.push((why.clone(), vec![*id])),
        }
    }
    let mut out = Vec::new();
    for (why, ids) in by_why {
        if ids.len() <= 3 {
            for id in ids {
                out.push(format!(
                    "stored result of stage `{}` not used, recomputed: {why}",
                    label(id)
                ));
            }
        } else {
            out.push(format!(
                "{} stored results not used, recomputed (e.g. stage `{}`): {why}",
                ids.len(),
                label(ids[0])
            ));
        }
    }
    out
}
