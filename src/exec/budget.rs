//! The memory budget: a run whose estimated peak (see [`super::estimate`]) exceeds it is
//! refused before anything runs, with a diagnostic on the field that makes it large.
//!
//! The default is half of the memory this process may use: the smallest of the machine's
//! physical memory (`/proc/meminfo`), the cgroup limit (`/sys/fs/cgroup/memory.max`) and the
//! address-space limit (`ulimit -v`). Half, because the estimate is an estimate and the
//! machine has other work; `--max-memory` sets another figure.

use super::estimate::{self, bytes, Estimate, Measured};
use super::graph::{build_graph, FileGraph};
use crate::diag::Diagnostic;
use crate::ir;
use std::io::Read;

/// Used when the machine's memory cannot be read, bytes.
const FALLBACK_MACHINE_BYTES: f64 = 8.0 * 1024.0 * 1024.0 * 1024.0;

/// The memory a run may use.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    /// Bytes.
    pub bytes: f64,
    /// Where the figure comes from, for the message.
    pub source: String,
}

fn meminfo_total() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

fn cgroup_limit() -> Option<f64> {
    let text = std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok()?;
    text.trim().parse::<f64>().ok()
}

fn address_space_limit() -> Option<f64> {
    #[cfg(unix)]
    {
        let l = rustix::process::getrlimit(rustix::process::Resource::As);
        l.current.map(|b| b as f64)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

impl Budget {
    /// Half of what this process may use (see the module documentation).
    pub fn machine() -> Budget {
        let limits = [
            ("physical memory", meminfo_total()),
            ("cgroup limit", cgroup_limit()),
            ("address-space limit (ulimit -v)", address_space_limit()),
        ];
        let (what, total) = limits
            .iter()
            .filter_map(|(w, v)| v.map(|v| (*w, v)))
            .filter(|(_, v)| v.is_finite() && *v > 0.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or(("assumed memory", FALLBACK_MACHINE_BYTES));
        Budget {
            bytes: total / 2.0,
            source: format!("half of this machine's {what} of {}", bytes(total)),
        }
    }

    /// A figure given with `--max-memory`.
    pub fn given(text: &str) -> Result<Budget, String> {
        let b = parse_size(text)?;
        Ok(Budget {
            bytes: b,
            source: format!("--max-memory {text}"),
        })
    }
}

/// Parses a size: a number with an optional unit `B`, `k`/`KB`/`KiB`, `M`/`MB`/`MiB`,
/// `G`/`GB`/`GiB`, `T`/`TB`/`TiB` (decimal units are powers of 1000, binary ones of 1024;
/// a bare letter is binary, as `ulimit` and `free` use it).
pub fn parse_size(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{text}` is not a size; write e.g. `8GiB` or `512MiB`"))?;
    let k = 1024f64;
    let factor = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kib" => k,
        "kb" => 1e3,
        "m" | "mib" => k * k,
        "mb" => 1e6,
        "g" | "gib" => k * k * k,
        "gb" => 1e9,
        "t" | "tib" => k * k * k * k,
        "tb" => 1e12,
        other => {
            return Err(format!(
                "unknown size unit `{other}`; use B, KiB, MiB, GiB or TiB"
            ))
        }
    };
    let b = value * factor;
    if !(b.is_finite() && b >= 1e6) {
        return Err(format!(
            "`{text}` is less than a megabyte: too small to run anything"
        ));
    }
    Ok(b)
}

/// This process's peak resident memory so far, bytes (`VmHWM` of `/proc/self/status`; `None`
/// where there is no such file).
pub fn measured_peak() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The estimated peak of everything a file runs, bytes (all its stages at once).
pub fn module_peak(m: &ir::Module, threads: usize) -> f64 {
    graph_peak(&build_graph(m), threads)
}

/// [`module_peak`] of a built graph: the runner runs the whole graph at once and keeps
/// every stage's output until the bundle is assembled, so the peak is that of all its
/// stages (each once), not of the largest unit.
pub fn graph_peak(g: &FileGraph<'_>, threads: usize) -> f64 {
    estimate::peak_bytes(&all_estimates(g), threads)
}

/// The estimate of every stage of the graph, each once, in stage order.
fn all_estimates(g: &FileGraph<'_>) -> Vec<Estimate> {
    let rows = |f: &ir::DataFile| benkelman_size(f);
    (0..g.graph.len())
        .filter_map(|id| g.graph.estimate(id, &rows))
        .collect()
}

/// What a Benkelman file holds (distinct loaded and measured seat numbers, and readings),
/// from a quick scan of its first two columns; `None` when it cannot be read (the stage that
/// reads it reports that). The full reader runs with the stage.
pub fn benkelman_size(file: &ir::DataFile) -> Option<Measured> {
    let kind = crate::input::InputKind::data("a Benkelman CSV");
    let (f, _) = crate::input::open(&file.path, kind).ok()?;
    let reader = std::io::BufReader::new(f.take(kind.limit));
    let mut seats = std::collections::BTreeSet::new();
    let mut points = 0usize;
    for line in std::io::BufRead::split(reader, b'\n') {
        let line = line.ok()?;
        let mut fields = line.split(|&b| b == b',' || b == b';' || b == b'\t');
        let mut numbers = 0;
        for field in fields.by_ref().take(2) {
            let t = String::from_utf8_lossy(field);
            if let Ok(n) = t.trim().parse::<i64>() {
                seats.insert(n);
                numbers += 1;
            }
        }
        points += usize::from(numbers == 2);
    }
    Some(Measured {
        seats: seats.len().max(1),
        points,
    })
}

/// The estimates of everything a file runs, by unit (scenario, study, loop) in declaration
/// order: (unit name, the estimates of the stages it uses).
pub fn module_estimates(m: &ir::Module) -> Vec<(String, Vec<Estimate>)> {
    graph_estimates(&build_graph(m))
}

/// [`module_estimates`] of a built graph.
pub fn graph_estimates(g: &FileGraph<'_>) -> Vec<(String, Vec<Estimate>)> {
    let rows = |f: &ir::DataFile| benkelman_size(f);
    g.units
        .iter()
        .map(|u| {
            let stages = g
                .ids(u)
                .into_iter()
                .filter_map(|id| g.graph.estimate(id, &rows))
                .collect();
            (u.name().to_string(), stages)
        })
        .collect()
}

/// Refuses a unit whose estimated peak exceeds the budget: an error at the field of the stage
/// that needs the most memory.
pub fn check(m: &ir::Module, budget: &Budget, threads: usize) -> Vec<Diagnostic> {
    check_graph(&build_graph(m), budget, threads)
}

/// [`check`] of a built graph.
pub fn check_graph(g: &FileGraph<'_>, budget: &Budget, threads: usize) -> Vec<Diagnostic> {
    let mut units = graph_estimates(g);
    // Units that fit alone may not fit together: the graph runs them at once.
    if units.len() > 1 {
        let fits =
            |(_, e): &(String, Vec<Estimate>)| estimate::peak_bytes(e, threads) <= budget.bytes;
        if units.iter().all(fits) {
            let all = format!("every declaration of `{}` run together", g.name);
            units = vec![(all, all_estimates(g))];
        }
    }
    let mut diags = Vec::new();
    for (unit, stages) in units {
        let peak = estimate::peak_bytes(&stages, threads);
        if peak <= budget.bytes {
            continue;
        }
        let Some(worst) = stages
            .iter()
            .max_by(|a, b| a.peak_bytes.total_cmp(&b.peak_bytes))
        else {
            continue;
        };
        diags.push(
            Diagnostic::error(
                "memory_budget",
                format!(
                    "`{unit}` would need about {} of memory; the budget is {} ({})",
                    bytes(peak),
                    bytes(budget.bytes),
                    budget.source
                ),
            )
            .with_label(
                worst.driver.span,
                format!(
                    "stage `{}`: {} ({})",
                    worst.stage,
                    worst.driver.what,
                    bytes(worst.peak_bytes)
                ),
            )
            .with_help(format!(
                "{}; if this machine really has the memory, raise the budget with \
                 `--max-memory {}`",
                worst.driver.advice,
                size_hint(peak)
            )),
        );
    }
    diags
}

/// A `--max-memory` figure just above `b`.
fn size_hint(b: f64) -> String {
    let gib = (b / 1024f64.powi(3)).ceil().max(1.0);
    format!("{gib:.0}GiB")
}

/// The lines `dvti explain` prints for one unit: each stage's estimate and the peak.
pub fn explain(stages: &[Estimate], threads: usize, budget: &Budget) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(out, "  estimate (memory, work):");
    for e in stages {
        let _ = writeln!(
            out,
            "    {:<40} peak {:>10}  keeps {:>10}  {} flop  ({})",
            e.stage,
            bytes(e.peak_bytes),
            bytes(e.retained_bytes),
            crate::format::significant(e.flops, 2),
            e.driver.what
        );
    }
    let peak = estimate::peak_bytes(stages, threads);
    let verdict = if peak <= budget.bytes {
        "within"
    } else {
        "OVER"
    };
    let _ = writeln!(
        out,
        "    peak of the run {} ({verdict} the budget of {}, {})",
        bytes(peak),
        bytes(budget.bytes),
        budget.source
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_and_decimal_units() {
        assert_eq!(parse_size("8GiB").unwrap(), 8.0 * 1024f64.powi(3));
        assert_eq!(parse_size("8G").unwrap(), 8.0 * 1024f64.powi(3));
        assert_eq!(parse_size("1.5 GB").unwrap(), 1.5e9);
        assert_eq!(parse_size("512MiB").unwrap(), 512.0 * 1024f64.powi(2));
        assert_eq!(parse_size("2000000").unwrap(), 2e6);
        assert!(parse_size("8 parsecs").is_err());
        assert!(parse_size("lots").is_err());
        assert!(parse_size("10k").is_err(), "too small");
    }

    #[test]
    fn the_machine_budget_is_positive_and_named() {
        let b = Budget::machine();
        assert!(b.bytes.is_finite() && b.bytes > 1e6, "{b:?}");
        assert!(b.source.starts_with("half of this machine's"), "{b:?}");
    }
}
