//! Runs a file's graph: faer's kernels sequential (bit-identical results whatever the
//! scheduling), every level of independent stages in parallel (see [`crate::plan::run`]),
//! and the progress of long stages on stderr.

use super::progress::{Progress, ProgressHandle};
use super::{Exec, ExecError, Graph, StageCtx};
use crate::plan::{Observer, StageId, StageInfo};

/// A graph that has run: every stage's output, record and wall time.
pub type Done = crate::plan::Done<Exec>;

/// Shows each stage's progress once it runs for a while; the simulations are counted by one
/// sweep instead.
struct Shown {
    sweep: ProgressHandle,
}

impl Observer<Exec> for Shown {
    fn start(&self, _: StageId, info: &StageInfo, ctx: &mut StageCtx) -> Option<Box<dyn Send>> {
        if info.tag == "simulate" {
            return None;
        }
        let p = Progress::start(format!("stage `{}`", info.label), 0, "");
        ctx.progress = p.handle();
        Some(Box::new(p))
    }

    fn finish(&self, _: StageId, info: &StageInfo) {
        if info.tag == "simulate" {
            self.sweep.inc(1);
        }
    }
}

/// Runs every stage of `g` (named `name` in the progress), collecting by stage id.
pub fn run(g: &Graph, name: &str) -> Result<Done, ExecError> {
    run_with(g, name, &crate::plan::Options::default())
}

/// [`run`], reusing and storing stage results as `opts` says ([`crate::plan::run_with`]).
pub fn run_with(g: &Graph, name: &str, opts: &crate::plan::Options<'_>) -> Result<Done, ExecError> {
    // Sequential dense kernels: bit-identical results regardless of thread scheduling.
    faer::set_global_parallelism(faer::Par::Seq);
    let sims = g.stages().filter(|s| s.tag == "simulate").count() as u64;
    let sweep = (sims > 0).then(|| Progress::start(format!("simulating `{name}`"), sims, "runs"));
    let observer = Shown {
        sweep: sweep.as_ref().map(Progress::handle).unwrap_or_default(),
    };
    crate::plan::run_with(g, &observer, opts)
}
