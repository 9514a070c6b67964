//! `dvti run --cache DIR`, `dvti run --shard I/N`, `dvti merge OUT SHARD…` and
//! `dvti slurm FILE --tasks N`: the command-line side of [`crate::scale`].

use super::run::{render_exec_error, render_report_error, Scale};
use crate::diag::text::{escape_line, path_line};
use crate::diag::{render_terminal, Diagnostic, SourceMap};
use crate::exec::FileGraph;
use crate::input::InputKind;
use crate::plan::{Status, Store};
use crate::report::{check_output, write_bundle_with, WriteOptions};
use crate::resolve::check_files;
use crate::scale::shard::{self, ShardId, ShardInfo};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The cache and shard of a run, checked before anything runs.
pub struct OpenedScale {
    /// The stage cache.
    pub cache: Option<Store>,
    /// The shard to run.
    pub shard: Option<ShardId>,
}

/// Parses `--shard` and opens `--cache`; on a bad value prints the diagnostic and returns the
/// exit code (nothing was run or written).
pub fn open_scale(scale: &Scale, color: bool) -> Result<OpenedScale, ExitCode> {
    let fail = |d: Diagnostic| {
        eprint!("{}", render_terminal(&[d], color));
        eprintln!("dvti run: nothing was run");
        ExitCode::FAILURE
    };
    let shard = match scale.shard.as_deref().map(shard::parse_shard) {
        None => None,
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => {
            return Err(fail(
                Diagnostic::error("bad_shard", format!("--shard {e}"))
                    .with_help("write --shard I/N with 0 ≤ I < N, e.g. --shard 0/4 … --shard 3/4"),
            ))
        }
    };
    let cache = match &scale.cache {
        None => None,
        Some(dir) => match Store::open(dir) {
            Ok(s) => Some(s),
            Err(e) => {
                return Err(fail(
                    Diagnostic::error("cache_refused", format!("--cache: {e}")).with_help(e.help()),
                ))
            }
        },
    };
    Ok(OpenedScale { cache, shard })
}

/// Prints how much of the graph a store saved and every stored result it did not trust.
pub fn report_reuse(cmd: &str, g: &FileGraph<'_>, done: &crate::exec::Done) {
    for l in crate::scale::rejected_lines(g, done) {
        eprintln!("{cmd}: note: {}", escape_line(&l));
    }
    let count = |s: Status| done.status.iter().filter(|x| **x == s).count();
    eprintln!(
        "{cmd}: {} stages computed, {} read from stores ({} records only)",
        count(Status::Ran),
        count(Status::Loaded) + count(Status::Recorded),
        count(Status::Recorded)
    );
}

/// What a shard run needs.
pub struct ShardJob<'a> {
    /// The scenario file.
    pub file: &'a Path,
    /// Its sources.
    pub sources: &'a SourceMap,
    /// Its graph.
    pub graph: &'a FileGraph<'a>,
    /// Which shard.
    pub shard: ShardId,
    /// The shared stage cache.
    pub cache: Option<&'a Store>,
    /// `--out` (default `out/<stem>.shard-I-of-N`).
    pub out: Option<&'a Path>,
}

/// Runs one shard and writes its bundle.
pub fn run_shard(job: &ShardJob<'_>, color: bool) -> ExitCode {
    let cmd = "dvti run";
    let s = job.shard;
    let out = job.out.map_or_else(
        || {
            let stem = job
                .file
                .file_stem()
                .map_or("bundle".into(), |x| x.to_string_lossy());
            Path::new("out").join(format!("{stem}.shard-{}-of-{}", s.index, s.count))
        },
        Path::to_path_buf,
    );
    let file = std::path::absolute(job.file).unwrap_or_else(|_| job.file.to_path_buf());
    let key = crate::scale::sources_key(job.sources);
    let info = ShardInfo::new(file, job.graph, key.clone(), s);
    let g = job.graph;
    let (scope, _) = shard::scope(g, s);
    let reported = crate::scale::reported(g);
    let demand: Vec<usize> = reported
        .into_iter()
        .filter(|i| scope.binary_search(i).is_ok())
        .collect();
    let written = shard::write(&out, &info, |sink| {
        let opts = crate::plan::Options {
            scope: Some(scope.clone()),
            demand: Some(demand.clone()),
            read: job.cache.into_iter().collect(),
            write: job.cache,
            sink: Some(sink),
            sources: key.clone(),
            producer: crate::scale::producer(),
        };
        let done = crate::exec::runner::run_with(&g.graph, &g.name, &opts)?;
        crate::scale::check_stored(g, &done)?;
        report_reuse(cmd, g, &done);
        Ok(())
    });
    match written {
        Ok(Ok(())) => {
            println!(
                "{cmd}: shard {s} ({} runs, {} stages) written to {}",
                info.runs,
                info.stages,
                path_line(&out)
            );
            ExitCode::SUCCESS
        }
        Ok(Err(e)) => {
            eprint!("{}", render_exec_error(e, job.sources, color));
            eprintln!("{cmd}: shard {s} failed; no shard bundle was written");
            ExitCode::FAILURE
        }
        Err(e) => {
            let d = Diagnostic::error("shard_write", e.to_string()).with_help(
                "name a new folder, an empty one, or an earlier shard bundle with --out",
            );
            eprint!("{}", render_terminal(&[d], color));
            eprintln!("{cmd}: shard {s}: nothing was written");
            ExitCode::FAILURE
        }
    }
}

/// Runs `dvti merge OUT SHARD…` (with an optional cache to fill and read).
pub fn merge(out: &Path, shards: &[PathBuf], cache: Option<&Path>) -> ExitCode {
    let cmd = "dvti merge";
    let color = super::run::color();
    let interrupts = super::signals::Interrupts::install();
    let fail = |d: Diagnostic| {
        eprint!("{}", render_terminal(&[d], color));
        eprintln!("{cmd}: nothing was written");
        ExitCode::FAILURE
    };
    let mut opened = Vec::new();
    for p in shards {
        match shard::open(p) {
            Ok(o) => opened.push(o),
            Err(d) => return fail(*d),
        }
    }
    if let Err(d) = shard::check_set(&opened) {
        return fail(*d);
    }
    let Some(first) = opened.first() else {
        return ExitCode::FAILURE;
    };
    let file = first.info.file.clone();
    let cache = match cache.map(Store::open) {
        None => None,
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => {
            return fail(
                Diagnostic::error("cache_refused", format!("--cache: {e}")).with_help(e.help()),
            )
        }
    };
    let checked = check_files(&[file.as_path()]);
    if !checked.diagnostics.is_empty() {
        eprint!("{}", render_terminal(&checked.diagnostics, color));
    }
    let (Some(module), false) = (checked.modules.first(), checked.has_errors()) else {
        eprintln!(
            "{cmd}: {} no longer checks; nothing was written",
            path_line(&file)
        );
        return ExitCode::FAILURE;
    };
    let text = match crate::input::read(&file, InputKind::SCENARIO).map(String::from_utf8) {
        Ok(Ok(t)) => t,
        _ => {
            eprintln!("{cmd}: cannot read {}", path_line(&file));
            return ExitCode::FAILURE;
        }
    };
    let graph = crate::exec::build_graph(module);
    if graph.graph.fingerprint() != first.info.graph {
        return fail(
            Diagnostic::error(
                "shards_stale",
                format!(
                    "{} or its data changed since the shards ran (scenario hash {} now, {} in the shards)",
                    file.display(),
                    crate::plan::short(&graph.graph.fingerprint()),
                    crate::plan::short(&first.info.graph)
                ),
            )
            .with_help("rerun the shards of the current file"),
        );
    }
    if let Err(e) = check_output(out) {
        eprint!("{}", render_report_error(&e, color));
        eprintln!("{cmd}: nothing was written");
        return ExitCode::FAILURE;
    }
    let stores: Vec<Store> = opened.into_iter().map(|o| o.store).collect();
    let key = crate::scale::sources_key(&checked.sources);
    let built = crate::scale::build_bundle(module, &text, &graph, &key, cache.as_ref(), &stores);
    let bundle = match built {
        Ok((b, done)) => {
            report_reuse(cmd, &graph, &done);
            super::run::print_warnings(&b.warnings, &checked.sources, color);
            b.bundle
        }
        Err(e) => {
            eprint!("{}", render_exec_error(e, &checked.sources, color));
            eprintln!("{cmd}: failed; no bundle was written");
            return ExitCode::FAILURE;
        }
    };
    interrupts.defer();
    let stop = || interrupts.requested().is_some();
    match write_bundle_with(
        &bundle,
        out,
        &WriteOptions {
            stop_requested: &stop,
        },
    ) {
        Ok(w) => {
            for n in &w.notes {
                eprintln!("{cmd}: note: {}", escape_line(n));
            }
            println!("{cmd}: bundle written to {}", path_line(&w.path));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprint!("{}", render_report_error(&e, color));
            eprintln!("{cmd}: cannot write the bundle");
            ExitCode::FAILURE
        }
    }
}

/// What `dvti slurm` is asked for.
pub struct SlurmArgs<'a> {
    /// The scenario file.
    pub file: &'a Path,
    /// Tasks of the array (shards).
    pub tasks: usize,
    /// Cores per task.
    pub cpus: usize,
    /// Work folder (default `out/<stem>.slurm`).
    pub work: Option<&'a Path>,
    /// Merged bundle (default `out/<stem>`).
    pub out: Option<&'a Path>,
    /// Partition.
    pub partition: Option<&'a str>,
    /// Submit with `sbatch`.
    pub submit: bool,
}

/// The marker of a folder `dvti slurm` made.
const SLURM_MARKER: &str = ".dvti-slurm";

/// Creates (or reuses, when dvti made it) the work folder of a split.
fn prepare_work(work: &Path) -> Result<(), Box<Diagnostic>> {
    let refuse = |why: String| {
        Box::new(Diagnostic::error("work_refused", why).with_help(
            "name a new or empty folder with --work (dvti creates it), or one `dvti slurm` made",
        ))
    };
    match std::fs::symlink_metadata(work) {
        Ok(m) if !m.is_dir() => return Err(refuse(format!("{} is not a folder", work.display()))),
        Ok(_) if !work.join(SLURM_MARKER).is_file() => {
            let empty = std::fs::read_dir(work).is_ok_and(|mut d| d.next().is_none());
            if !empty {
                return Err(refuse(format!(
                    "{} holds other files and was not made by `dvti slurm`; nothing was changed",
                    work.display()
                )));
            }
        }
        _ => {}
    }
    let io = |e: std::io::Error| refuse(format!("{}: {e}", work.display()));
    std::fs::create_dir_all(work.join("logs")).map_err(io)?;
    std::fs::write(work.join(SLURM_MARKER), "dvti slurm work folder\n").map_err(io)?;
    Ok(())
}

/// Submits `script` with `sbatch --parsable` (plus `extra` options); the job id.
fn sbatch(script: &Path, extra: &[String]) -> Result<String, Box<Diagnostic>> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(extra)
        .arg(script)
        .output()
        .map_err(|e| {
            Diagnostic::error("sbatch", format!("cannot run sbatch: {e}")).with_help(
                "install Slurm's client commands (sbatch, squeue) and put them on PATH, or submit the written scripts yourself",
            )
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if !out.status.success() || id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Diagnostic::error(
            "sbatch",
            format!(
                "sbatch refused {}: {}",
                script.display(),
                escape_line(String::from_utf8_lossy(&out.stderr).trim())
            ),
        )
        .with_help("check the resources the script asks for against the cluster's limits")
        .into());
    }
    Ok(id)
}

/// Runs `dvti slurm FILE --tasks N [--submit]`.
pub fn slurm(a: &SlurmArgs<'_>) -> ExitCode {
    let cmd = "dvti slurm";
    let color = super::run::color();
    let fail = |d: Diagnostic| {
        eprint!("{}", render_terminal(&[d], color));
        ExitCode::FAILURE
    };
    if a.tasks == 0 || a.cpus == 0 {
        return fail(
            Diagnostic::error(
                "bad_tasks",
                "--tasks and --cpus-per-task must be at least 1",
            )
            .with_help("e.g. --tasks 4"),
        );
    }
    let checked = check_files(&[a.file]);
    if !checked.diagnostics.is_empty() {
        eprint!("{}", render_terminal(&checked.diagnostics, color));
    }
    let (Some(module), false) = (checked.modules.first(), checked.has_errors()) else {
        return ExitCode::FAILURE;
    };
    let g = crate::exec::build_graph(module);
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let stem = a
        .file
        .file_stem()
        .map_or("bundle".into(), |s| s.to_string_lossy());
    let plan = crate::scale::slurm::Plan {
        dvti: std::env::current_exe().unwrap_or_else(|_| PathBuf::from("dvti")),
        file: abs(a.file),
        tasks: a.tasks,
        cpus: a.cpus,
        work: abs(&a.work.map_or_else(
            || Path::new("out").join(format!("{stem}.slurm")),
            Path::to_path_buf,
        )),
        out: abs(&a
            .out
            .map_or_else(|| Path::new("out").join(&*stem), Path::to_path_buf)),
        partition: a.partition.map(str::to_string),
    };
    if let Err(d) = prepare_work(&plan.work) {
        return fail(*d);
    }
    // The tasks share one cache: make it now, so that no two tasks race to create it.
    if let Err(e) = Store::open(&plan.work.join("cache")) {
        return fail(Diagnostic::error("cache_refused", e.to_string()).with_help(e.help()));
    }
    let name = format!("dvti-{stem}");
    let task = crate::scale::slurm::task_resources(&g, a.tasks, a.cpus);
    let merge = crate::scale::slurm::resources(&g, &crate::scale::used(&g), 1);
    let array_path = plan.work.join("array.sbatch");
    let merge_path = plan.work.join("merge.sbatch");
    let scripts = [
        (
            &array_path,
            crate::scale::slurm::array_script(&plan, &name, &task),
        ),
        (
            &merge_path,
            crate::scale::slurm::merge_script(&plan, &name, &merge),
        ),
    ];
    for (p, text) in &scripts {
        if let Err(e) = std::fs::write(p, text) {
            return fail(Diagnostic::error(
                "work_refused",
                format!("{}: {e}", p.display()),
            ));
        }
    }
    let runs = crate::scale::shard::runs(&g).len();
    println!(
        "{cmd}: {} tasks over {runs} runs, each {} cores, up to {} MiB and {} min (estimated peak {:.0} MiB, {:.2e} flop)",
        a.tasks,
        a.cpus,
        task.mem_mib,
        task.minutes,
        task.peak_bytes / (1024.0 * 1024.0),
        task.flops
    );
    println!(
        "{cmd}: wrote {} and {}",
        path_line(&array_path),
        path_line(&merge_path)
    );
    if !a.submit {
        println!(
            "{cmd}: submit with: id=$(sbatch --parsable {}) && sbatch --dependency=afterok:$id {}",
            path_line(&array_path),
            path_line(&merge_path)
        );
        return ExitCode::SUCCESS;
    }
    let array = match sbatch(&array_path, &[]) {
        Ok(id) => id,
        Err(d) => return fail(*d),
    };
    let merged = match sbatch(&merge_path, &[format!("--dependency=afterok:{array}")]) {
        Ok(id) => id,
        Err(d) => return fail(*d),
    };
    println!(
        "{cmd}: submitted array job {array} (tasks 0-{}) and merge job {merged}",
        a.tasks - 1
    );
    println!("array_job={array} merge_job={merged}");
    println!(
        "{cmd}: the bundle will be written to {}",
        path_line(&plan.out)
    );
    ExitCode::SUCCESS
}
