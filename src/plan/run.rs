//! The generic executor: runs a graph level by level (a stage's level is one more than its
//! deepest input's), the stages of a level in parallel with rayon, and keeps every output,
//! record and wall time by stage id, so nothing depends on scheduling.
//!
//! With [`Options`] a run reads stage results from [`Store`]s instead of computing them:
//! walking the graph from its last stage to its first, a stage whose output is wanted (by
//! the caller or by a stage that runs) is loaded when a store has it and runs otherwise; a
//! stage whose output nobody reads needs only its record. So a warm cache runs nothing, and
//! a changed field runs exactly the stages downstream of it. Every stage that runs is
//! written to the cache, and every stage of the scope to the sink (a shard's bundle).
//!
//! Errors are those of a sequential run in id order: when stages fail, the one with the
//! smallest id is reported, and once a stage has failed only stages with smaller ids still run
//! (a later one could not change which error is reported).

use super::graph::{Erased, Graph, Handle, Outputs, Runtime, StageId, StageInfo};
use super::store::{Entry, Lookup, Store};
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

/// How a run may reuse stored results and what it must produce (the default: compute
/// every stage, store nothing).
#[derive(Default)]
pub struct Options<'a> {
    /// The stages whose records are wanted (`None`: every stage).
    pub scope: Option<Vec<StageId>>,
    /// The stages whose outputs are wanted (`None`: every stage of the scope).
    pub demand: Option<Vec<StageId>>,
    /// Stores results are read from, first hit first.
    pub read: Vec<&'a Store>,
    /// Where the result of every stage that runs is written (the cache).
    pub write: Option<&'a Store>,
    /// Where the result of every stage of the scope is written, run or loaded (a shard).
    pub sink: Option<&'a Store>,
    /// Fingerprint of the source texts (records with spans are reused only with it).
    pub sources: String,
    /// The program writing and reading entries ([`Entry::producer`]).
    pub producer: String,
}

/// What became of a stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Outside the scope and read by nothing.
    Skipped,
    /// Computed.
    Ran,
    /// Output and record read from a store.
    Loaded,
    /// Only the record read from a store (nothing reads the output).
    Recorded,
}

/// A graph that has run: every stage's output, record and wall time, by stage id.
pub struct Done<R: Runtime> {
    outputs: Vec<Option<Erased>>,
    /// The record each stage wrote, by stage id.
    pub ctx: Vec<R::Ctx>,
    /// Wall time of each stage, by stage id (zero for a stage read from a store).
    pub wall: Vec<Duration>,
    /// What became of each stage, by stage id.
    pub status: Vec<Status>,
    /// Store entries found but not trusted: (stage, why); those stages were recomputed.
    pub rejected: Vec<(StageId, String)>,
    /// Entries that could not be written: (stage, why).
    pub store_errors: Vec<(StageId, String)>,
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

    /// How many stages have an output (ran or loaded).
    pub fn ran(&self) -> usize {
        self.outputs.iter().filter(|o| o.is_some()).count()
    }

    /// How many stages were computed.
    pub fn computed(&self) -> usize {
        self.status.iter().filter(|s| **s == Status::Ran).count()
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
    stored: Option<String>,
}

/// Runs every stage of `g` (see the module documentation for the order and the errors).
pub fn run<R: Runtime>(g: &Graph<R>, observer: &dyn Observer<R>) -> Result<Done<R>, R::Error> {
    run_with(g, observer, &Options::default())
}

/// A flag per stage: true for the listed ids (all when `None`).
fn flags(n: usize, ids: Option<&[StageId]>) -> Vec<bool> {
    match ids {
        None => vec![true; n],
        Some(ids) => {
            let mut v = vec![false; n];
            for &i in ids {
                if let Some(f) = v.get_mut(i) {
                    *f = true;
                }
            }
            v
        }
    }
}

/// The first trusted entry of stage `hash` in `read`; untrusted ones are noted in
/// `rejected`.
fn lookup<R: Runtime>(
    read: &[&Store],
    hash: &str,
    opts: &Options<'_>,
    why: &mut Vec<String>,
) -> Option<(Entry, R::Ctx)> {
    let sources = opts.sources.as_str();
    for s in read {
        match s.get(hash) {
            Lookup::Missing => {}
            Lookup::Rejected(w) => why.push(format!("{}: {w}", s.dir().display())),
            Lookup::Found(e) if e.producer != opts.producer => why.push(format!(
                "{}: written by another build ({})",
                s.dir().display(),
                e.producer
            )),
            Lookup::Found(e) => match R::decode_ctx(&e.ctx) {
                Some(c) if e.sources == sources || !R::ctx_has_spans(&c) => return Some((e, c)),
                Some(_) => {}
                None => why.push(format!("{}: its record is unreadable", s.dir().display())),
            },
        }
    }
    None
}

/// Decides, from the last stage to the first, which stages load, record or run.
struct Planned<R: Runtime> {
    status: Vec<Status>,
    outputs: Vec<Option<Erased>>,
    ctx: Vec<R::Ctx>,
    entries: Vec<Option<Entry>>,
    rejected: Vec<(StageId, String)>,
}

fn plan<R: Runtime>(g: &Graph<R>, opts: &Options<'_>) -> Planned<R> {
    let n = g.len();
    let scope = flags(n, opts.scope.as_deref());
    let mut want = match &opts.demand {
        None => scope.clone(),
        Some(d) => flags(n, Some(d)),
    };
    let mut p = Planned {
        status: vec![Status::Skipped; n],
        outputs: vec![None; n],
        ctx: (0..n).map(|_| R::Ctx::default()).collect(),
        entries: vec![None; n],
        rejected: Vec::new(),
    };
    for i in (0..n).rev() {
        if !scope[i] && !want[i] {
            continue;
        }
        let Some(info) = g.info(i) else { continue };
        let mut why = Vec::new();
        let found = lookup::<R>(&opts.read, &info.hash, opts, &mut why);
        let mut runs = true;
        if let Some((e, c)) = found {
            let out = if want[i] {
                e.output.as_deref().and_then(|b| g.decode(i, b))
            } else {
                None
            };
            if want[i] && e.output.is_some() && out.is_none() {
                why.push("its output is unreadable".into());
            }
            if !want[i] || out.is_some() {
                p.status[i] = if out.is_some() {
                    Status::Loaded
                } else {
                    Status::Recorded
                };
                p.outputs[i] = out;
                p.ctx[i] = c;
                p.entries[i] = Some(e);
                runs = false;
            }
        }
        if runs {
            p.status[i] = Status::Ran;
            for &j in &info.inputs {
                if let Some(w) = want.get_mut(j) {
                    *w = true;
                }
            }
        }
        p.rejected.extend(why.into_iter().map(|w| (i, w)));
    }
    p
}

/// What [`run_with`] would do with each stage, without running anything (`dvti explain
/// --cache`), and the stored entries it would not trust.
pub fn preview<R: Runtime>(
    g: &Graph<R>,
    opts: &Options<'_>,
) -> (Vec<Status>, Vec<(StageId, String)>) {
    let p = plan(g, opts);
    (p.status, p.rejected)
}

/// Writes the result of stage `id` to the stores that take it; the first error, if any.
fn store<R: Runtime>(
    g: &Graph<R>,
    id: StageId,
    out: &Erased,
    ctx: &R::Ctx,
    opts: &Options<'_>,
) -> Option<String> {
    let info = g.info(id)?;
    let enc = R::encode_ctx(ctx)?;
    let entry = Entry {
        producer: opts.producer.clone(),
        sources: opts.sources.clone(),
        ctx: enc,
        output: g.encode(id, out),
    };
    for s in opts.write.iter().chain(opts.sink.iter()) {
        if let Err(e) = s.put(&info.hash, &entry) {
            return Some(e.to_string());
        }
    }
    None
}

/// Runs the stages of `g` that `opts` leaves to compute (see the module documentation).
pub fn run_with<R: Runtime>(
    g: &Graph<R>,
    observer: &dyn Observer<R>,
    opts: &Options<'_>,
) -> Result<Done<R>, R::Error> {
    let n = g.len();
    let level = levels(g);
    let depth = level.iter().copied().max().map_or(0, |d| d + 1);
    let Planned {
        status,
        mut outputs,
        mut ctx,
        entries,
        rejected,
    } = plan(g, opts);
    let mut store_errors = Vec::new();
    if let Some(sink) = opts.sink {
        for (i, e) in entries.iter().enumerate() {
            if let (Some(e), Some(info)) = (e, g.info(i)) {
                if let Err(err) = sink.put(&info.hash, e) {
                    store_errors.push((i, err.to_string()));
                }
            }
        }
    }
    let mut wall = vec![Duration::ZERO; n];
    let mut failed: Option<(StageId, R::Error)> = None;
    for l in 0..depth {
        let limit = failed.as_ref().map_or(n, |(id, _)| *id);
        let ids: Vec<StageId> = (0..limit)
            .filter(|&i| level[i] == l && status[i] == Status::Ran)
            .collect();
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
                let stored = match &result {
                    Ok(out) => store(g, id, out, &c, opts),
                    Err(_) => None,
                };
                Some(Ran {
                    id,
                    result,
                    ctx: c,
                    wall,
                    stored,
                })
            })
            .collect();
        for r in ran {
            wall[r.id] = r.wall;
            ctx[r.id] = r.ctx;
            if let Some(e) = r.stored {
                store_errors.push((r.id, e));
            }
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
        None => Ok(Done {
            outputs,
            ctx,
            wall,
            status,
            rejected,
            store_errors,
        }),
    }
}
