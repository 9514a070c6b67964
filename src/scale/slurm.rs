//! Slurm job arrays: the `sbatch` scripts of a split (task `i` of the array runs shard
//! `i/N` into a shared stage cache, a job that depends on the array merges), with the
//! resources each task needs from the plan's estimate ([`crate::exec::estimate`]).
//!
//! dvti writes the scripts and, when asked, hands them to the user's `sbatch`; the
//! scheduling is Slurm's. Every task reads and fills one cache, so a rerun of the array after
//! a failed or cancelled task recomputes only what no task stored.

use super::shard::{self, ShardId};
use crate::exec::{estimate, FileGraph};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What a split needs to know besides the graph.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The dvti binary the tasks run (absolute).
    pub dvti: PathBuf,
    /// The scenario file (absolute).
    pub file: PathBuf,
    /// How many tasks (shards).
    pub tasks: usize,
    /// Cores per task.
    pub cpus: usize,
    /// Where the shards, the cache, the scripts and the logs go (absolute).
    pub work: PathBuf,
    /// Where the merged bundle goes (absolute).
    pub out: PathBuf,
    /// A partition to submit to (`None`: the cluster's default).
    pub partition: Option<String>,
}

/// The resources of one task, from the estimates of its shard's stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resources {
    /// Memory to ask for, MiB (estimated peak × 1.5 + 256 MiB for the process and slack).
    pub mem_mib: u64,
    /// Wall time to ask for, minutes.
    pub minutes: u64,
    /// Estimated peak memory, bytes.
    pub peak_bytes: f64,
    /// Estimated floating-point work, flop.
    pub flops: f64,
}

/// The floating-point rate a task is sized with, flop/s per core: half the slowest rate
/// measured against the estimate on the development machine (3e9 flop/s for the long Table 37
/// runs, 5.8e8 for short 60 m runs, whose per-run overhead the estimate does not count), so
/// the requested time is an upper bound on comparable nodes.
pub const ASSUMED_FLOPS_PER_CORE: f64 = 3.0e8;

/// Sizes a task that runs the stages `ids` on `cpus` cores.
pub fn resources(g: &FileGraph<'_>, ids: &[usize], cpus: usize) -> Resources {
    let rows = |f: &crate::ir::DataFile| crate::exec::budget::benkelman_size(f);
    let est: Vec<estimate::Estimate> = ids
        .iter()
        .filter_map(|&i| g.graph.estimate(i, &rows))
        .collect();
    let peak = estimate::peak_bytes(&est, cpus);
    let flops: f64 = est.iter().map(|e| e.flops).sum();
    let mem_mib = ((peak * 1.5) / (1024.0 * 1024.0)).ceil() as u64 + 256;
    let seconds = flops / (ASSUMED_FLOPS_PER_CORE * cpus.max(1) as f64);
    let minutes = ((seconds / 60.0).ceil() as u64).max(5) + 5;
    Resources {
        mem_mib,
        minutes,
        peak_bytes: peak,
        flops,
    }
}

/// The largest resources of any task of the split (an array asks the same of every task).
pub fn task_resources(g: &FileGraph<'_>, tasks: usize, cpus: usize) -> Resources {
    (0..tasks.max(1))
        .map(|index| {
            let (ids, _) = shard::scope(
                g,
                ShardId {
                    index,
                    count: tasks.max(1),
                },
            );
            resources(g, &ids, cpus)
        })
        .fold(
            Resources {
                mem_mib: 0,
                minutes: 0,
                peak_bytes: 0.0,
                flops: 0.0,
            },
            |a, b| Resources {
                mem_mib: a.mem_mib.max(b.mem_mib),
                minutes: a.minutes.max(b.minutes),
                peak_bytes: a.peak_bytes.max(b.peak_bytes),
                flops: a.flops.max(b.flops),
            },
        )
}

/// `p` quoted for a POSIX shell.
pub fn quote(p: &Path) -> String {
    let s = p.to_string_lossy();
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// `HH:MM:00` for Slurm's `--time`.
fn time(minutes: u64) -> String {
    format!("{:02}:{:02}:00", minutes / 60, minutes % 60)
}

/// The header lines common to both scripts.
fn header(
    plan: &Plan,
    name: &str,
    res: &Resources,
    cpus: usize,
    log: &str,
    array: Option<usize>,
) -> String {
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(s, "# Written by `dvti slurm` for {}.", plan.file.display());
    let _ = writeln!(s, "#SBATCH --job-name={name}");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={cpus}");
    let _ = writeln!(s, "#SBATCH --mem={}M", res.mem_mib);
    let _ = writeln!(s, "#SBATCH --time={}", time(res.minutes));
    let _ = writeln!(
        s,
        "#SBATCH --output={}",
        plan.work.join("logs").join(log).display()
    );
    if let Some(p) = &plan.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    // `#SBATCH` lines count only before the first command.
    if let Some(n) = array {
        let _ = writeln!(s, "#SBATCH --array=0-{}", n.saturating_sub(1));
    }
    s.push_str("set -eu\nexport RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n");
    s
}

/// The shard bundle folder of task `i`.
pub fn shard_dir(plan: &Plan, i: usize) -> PathBuf {
    plan.work.join(format!("shard-{i}"))
}

/// The array script: task `i` runs shard `i/N` with the shared cache.
pub fn array_script(plan: &Plan, name: &str, res: &Resources) -> String {
    let mut s = header(plan, name, res, plan.cpus, "shard-%a.out", Some(plan.tasks));
    let _ = writeln!(
        s,
        "exec {} run {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{}\" --out {}\"${{SLURM_ARRAY_TASK_ID}}\" --cache {}",
        quote(&plan.dvti),
        quote(&plan.file),
        plan.tasks,
        quote(&plan.work.join("shard-")),
        quote(&plan.work.join("cache")),
    );
    s
}

/// The merge script (submitted to run after every task of the array succeeded).
pub fn merge_script(plan: &Plan, name: &str, res: &Resources) -> String {
    let mut s = header(plan, &format!("{name}-merge"), res, 1, "merge.out", None);
    let shards: Vec<String> = (0..plan.tasks)
        .map(|i| quote(&shard_dir(plan, i)))
        .collect();
    let _ = writeln!(
        s,
        "exec {} merge {} {} --cache {}",
        quote(&plan.dvti),
        quote(&plan.out),
        shards.join(" "),
        quote(&plan.work.join("cache")),
    );
    s
}
