//! The generic executor: runs a graph level by level (a stage's level is one more than its
//! deepest input's), the stages of a level in parallel with rayon, and keeps every output,
//! record and wall time by stage id, so nothing depends on scheduling.
//!
//! Errors are those of a sequential run in id order: when stages fail, the one with the
//! smallest id is reported, and once a stage has failed only stages with smaller ids still run
//! (a later one could not change which error is reported).

use super::graph::{Erased, Graph, Handle, Outputs, Runtime, StageId, StageInfo};
use rayon::prelude::*;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the runner tells its caller about each stage (e.g. to show progress).
pub trait Observer<R: Runtime>: Sync {
    /// Called on the thread that runs stage `id`, just before it runs. It may put a progress
    /// handle into `ctx`; the returned guard is dropped once the stage has run.
    fn start(&self, id: StageId, info: &StageInfo, ctx: &mut R::Ctx) -> Option<Box<dyn Send>>;

    /// Called once stage `id` has run, whether it succeeded or not.
    fn finish(&self, id: StageId, info: &StageInfo) {
        let _ = (id, info);
    }
}

/// An observer that shows nothing.
pub struct Quiet;

impl<R: Runtime> Observer<R> for Quiet {
    fn start(&self, _: StageId, _: &StageInfo, _: &mut R::Ctx) -> Option<Box<dyn Send>> {
        None
    }
}

/// A graph that has run: every stage's output, record and wall time, by stage id.
pub struct Done<R: Runtime> {
    outputs: Vec<Option<Erased>>,
    /// The record each stage wrote, by stage id.
    pub ctx: Vec<R::Ctx>,
    /// Wall time of each stage, by stage id.
    pub wall: Vec<Duration>,
}

impl<R: Runtime> Done<R> {
    /// The output behind `h`.
    pub fn get<T: Send + Sync + 'static>(&self, h: Handle<T>) -> Option<&T> {
        Outputs::new(&self.outputs).get(h)
    }

    /// The output behind `h` as a shared pointer.
    pub fn arc<T: Send + Sync + 'static>(&self, h: Handle<T>) -> Option<Arc<T>> {
        Outputs::new(&self.outputs).arc(h)
    }

    /// How many stages ran.
    pub fn ran(&self) -> usize {
        self.outputs.iter().filter(|o| o.is_some()).count()
    }
}

/// The level of every stage: 0 without inputs, else one more than its deepest input.
fn levels<R: Runtime>(g: &Graph<R>) -> Vec<usize> {
    let mut level = Vec::with_capacity(g.len());
    for info in g.stages() {
        let l = info
            .inputs
            .iter()
            .filter_map(|&j| level.get(j).copied())
            .map(|l: usize| l + 1)
            .max()
            .unwrap_or(0);
        level.push(l);
    }
    level
}

/// One stage's result as the runner collects it.
struct Ran<R: Runtime> {
    id: StageId,
    result: Result<Erased, R::Error>,
    ctx: R::Ctx,
    wall: Duration,
}

/// Runs every stage of `g` (see the module documentation for the order and the errors).
pub fn run<R: Runtime>(g: &Graph<R>, observer: &dyn Observer<R>) -> Result<Done<R>, R::Error> {
    let n = g.len();
    let level = levels(g);
    let depth = level.iter().copied().max().map_or(0, |d| d + 1);
    let mut outputs: Vec<Option<Erased>> = vec![None; n];
    let mut ctx: Vec<R::Ctx> = (0..n).map(|_| R::Ctx::default()).collect();
    let mut wall = vec![Duration::ZERO; n];
    let mut failed: Option<(StageId, R::Error)> = None;
    for l in 0..depth {
        let limit = failed.as_ref().map_or(n, |(id, _)| *id);
        let ids: Vec<StageId> = (0..limit).filter(|&i| level[i] == l).collect();
        let ready = Outputs::new(&outputs);
        let ran: Vec<Ran<R>> = ids
            .par_iter()
            .filter_map(|&id| {
                let info = g.info(id)?;
                let mut c = R::Ctx::default();
                let guard = observer.start(id, info, &mut c);
                let t0 = Instant::now();
                let result = g.run_stage(id, &ready, &mut c)?;
                let wall = t0.elapsed();
                drop(guard);
                observer.finish(id, info);
                Some(Ran {
                    id,
                    result,
                    ctx: c,
                    wall,
                })
            })
            .collect();
        for r in ran {
            wall[r.id] = r.wall;
            ctx[r.id] = r.ctx;
            match r.result {
                Ok(o) => outputs[r.id] = Some(o),
                Err(e) => {
                    if failed.as_ref().is_none_or(|(id, _)| r.id < *id) {
                        failed = Some((r.id, e));
                    }
                }
            }
        }
    }
    match failed {
        Some((_, e)) => Err(e),
        None => Ok(Done { outputs, ctx, wall }),
    }
}
