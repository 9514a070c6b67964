//! The `dvti` command line: argument parsing (clap) and the one place where diagnostics are
//! rendered (miette's fancy handler).

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod check;
mod diff;
mod explain;
mod fmt;
mod lsp;
mod run;
mod scale;
mod signals;

pub use run::render_exec_error;

/// dvti: dynamic vehicle-track interaction from declarative `.dvti` scenarios.
#[derive(Debug, Parser)]
#[command(name = "dvti", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Parse, resolve and type-check files and read the data files they name; print every
    /// diagnostic.
    Check {
        /// `.dvti` files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Memory budget the runs are checked against (as for `dvti run`).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
    },
    /// Format files canonically (one statement per line, stable order, comments kept).
    Fmt {
        /// Only report files that are not formatted; exit non-zero if any.
        #[arg(long)]
        check: bool,
        /// `.dvti` files to format.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Compile a scenario into its stage graph, execute it and write a report bundle.
    Run {
        /// The scenario file.
        file: PathBuf,
        /// Where the bundle goes (default: `out/<file stem>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Memory the run may use, e.g. `16GiB` (default: half of this machine's memory).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
        /// A stage cache: results found there are read, not recomputed; results computed
        /// are stored there (created if absent; off by default).
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
        /// Run only shard I of N (0 ≤ I < N) and write a shard bundle for `dvti merge`
        /// (default --out: `out/<stem>.shard-I-of-N`).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
    },
    /// Assemble the report bundle of a scenario from its shard bundles (every shard of one
    /// `--shard I/N` split), computing only what no shard stored.
    Merge {
        /// Where the bundle goes.
        out: PathBuf,
        /// The shard bundles.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// A stage cache to read and fill as well.
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
    },
    /// Write the Slurm job array of a split (task i runs shard i/N into a shared stage
    /// cache; a job that depends on the array merges) sized from the plan's estimate, and
    /// with --submit submit it with sbatch and print the job ids.
    Slurm {
        /// The scenario file.
        file: PathBuf,
        /// Tasks of the array (shards).
        #[arg(long)]
        tasks: usize,
        /// Cores per task.
        #[arg(long, default_value_t = 1)]
        cpus_per_task: usize,
        /// Where the scripts, shards, cache and logs go (default `out/<stem>.slurm`; on a
        /// file system every node sees).
        #[arg(long, value_name = "DIR")]
        work: Option<PathBuf>,
        /// Where the merged bundle goes (default `out/<stem>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Slurm partition (default: the cluster's).
        #[arg(long)]
        partition: Option<String>,
        /// Submit the array and the merge with sbatch.
        #[arg(long)]
        submit: bool,
    },
    /// Close the loop with measured data: run the file's `loop` blocks (base model fit,
    /// residual structure tests, candidate effects chosen by held-out error and BIC) and
    /// write a report bundle with the errors before and after.
    Loop {
        /// The file with `loop` blocks.
        file: PathBuf,
        /// Where the bundle goes (default: `out/<file stem>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Memory the run may use, e.g. `16GiB` (default: half of this machine's memory).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
    },
    /// Print the compiled stage graph (stages, inputs, content hashes).
    Explain {
        /// The scenario file.
        file: PathBuf,
        /// Also say which stages a run with this stage cache would compute.
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
    },
    /// A language server on stdin/stdout (LSP 3.17) for editors: diagnostics as you type,
    /// hover, completion, formatting.
    Lsp,
    /// What a change means: two `.dvti` files (or `REV:FILE FILE`) resolved and compared
    /// value by value, or two bundles compared by inputs, stages and table cells.
    Diff {
        /// Two files, `REV:FILE FILE`, or two bundle folders (with --git: git's 7 arguments).
        #[arg(required = true, num_args = 2..=7)]
        sides: Vec<String>,
        /// Output format: `text` or `markdown` (for a pull-request comment).
        #[arg(long, default_value = "text", value_parser = ["text", "markdown"])]
        format: String,
        /// Exit 1 when the meaning differs (bundles: a table cell beyond the tolerance), 0
        /// otherwise.
        #[arg(long)]
        exit_code: bool,
        /// Take git's external-diff arguments (`diff.dvti.command = dvti diff --git`).
        #[arg(long)]
        git: bool,
        /// Bundles: absolute tolerance of every table cell.
        #[arg(long, default_value_t = 0.0, value_name = "X")]
        abs_tol: f64,
        /// Bundles: relative tolerance (fraction of the larger magnitude).
        #[arg(long, default_value_t = 0.0, value_name = "X")]
        rel_tol: f64,
        /// Bundles: absolute tolerance for a column or unit, e.g. `DLF=0.5` or `kN=0.1`.
        #[arg(long = "tol", value_name = "KEY=X", value_parser = diff::parse_tol)]
        tol: Vec<(String, f64)>,
        /// Bundles: compare only these table columns (comma-separated), e.g. `DLF,DLF_p`.
        #[arg(long, value_delimiter = ',', value_name = "COLUMNS")]
        columns: Vec<String>,
        /// Bundles: write the moved cells and both bundles' figures side by side here.
        #[arg(long, value_name = "FILE.html")]
        html: Option<PathBuf>,
    },
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { files, max_memory } => check::run(&files, max_memory.as_deref()),
        Command::Fmt { check, files } => fmt::run(&files, check),
        Command::Run {
            file,
            out,
            max_memory,
            cache,
            shard,
        } => run::run(
            &file,
            out.as_deref(),
            max_memory.as_deref(),
            run::Mode::Run,
            &run::Scale { cache, shard },
        ),
        Command::Slurm {
            file,
            tasks,
            cpus_per_task,
            work,
            out,
            partition,
            submit,
        } => scale::slurm(&scale::SlurmArgs {
            file: &file,
            tasks,
            cpus: cpus_per_task,
            work: work.as_deref(),
            out: out.as_deref(),
            partition: partition.as_deref(),
            submit,
        }),
        Command::Merge { out, shards, cache } => scale::merge(&out, &shards, cache.as_deref()),
        Command::Loop {
            file,
            out,
            max_memory,
        } => run::run(
            &file,
            out.as_deref(),
            max_memory.as_deref(),
            run::Mode::Loop,
            &run::Scale::default(),
        ),
        Command::Explain { file, cache } => explain::run(&file, cache.as_deref()),
        Command::Lsp => lsp::run(),
        Command::Diff {
            sides,
            format,
            exit_code,
            git,
            abs_tol,
            rel_tol,
            tol,
            columns,
            html,
        } => diff::run(
            &sides,
            &diff::Options {
                markdown: format == "markdown",
                exit_code,
                git,
                tolerance: crate::diff::bundle::Tolerance {
                    abs: abs_tol,
                    rel: rel_tol,
                    by_key: tol.into_iter().collect(),
                    only: columns,
                },
                html,
            },
        ),
    }
}
