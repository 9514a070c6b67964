//! The stage graph: typed handles, the [`Stage`] trait and the [`Graph`] that hashes and
//! deduplicates stages as they are added.

use super::hash::StageHasher;
use crate::syntax::Span;
use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::marker::PhantomData;
use std::sync::Arc;

/// Index of a stage in its [`Graph`] (stages are numbered in the order they were added, so
/// every stage's inputs have smaller ids).
pub type StageId = usize;

/// What a graph's stages run with: the per-stage record they write (inputs read, seeds,
/// warnings, progress), their error type, and what their estimates are computed from.
///
/// The graph is generic over it so that `plan` knows nothing of the solvers: `exec`
/// implements it once.
pub trait Runtime: 'static {
    /// The record a stage writes while it runs (one per stage, merged in stage order).
    type Ctx: Default + Send;
    /// Why a stage failed.
    type Error: Send;
    /// What estimates read besides the stage itself (e.g. quick scans of data files).
    type Env: ?Sized + Sync;
    /// The cost of a stage, known before it runs.
    type Estimate;

    /// Serialises a stage's record for a [`super::Store`] (`None`: it cannot be stored, and
    /// the stage always runs).
    fn encode_ctx(ctx: &Self::Ctx) -> Option<Vec<u8>> {
        let _ = ctx;
        None
    }

    /// Reads back what [`Runtime::encode_ctx`] wrote (`None`: not a record of this runtime).
    fn decode_ctx(bytes: &[u8]) -> Option<Self::Ctx> {
        let _ = bytes;
        None
    }

    /// True when the record points into the source text (warnings with spans): such a
    /// record is reused only with the same sources.
    fn ctx_has_spans(ctx: &Self::Ctx) -> bool {
        let _ = ctx;
        false
    }
}

/// A typed reference to the output of a stage of a graph: the stage's id and its output type.
/// Only [`Graph::add`] makes handles, so the type always matches the stage.
pub struct Handle<T> {
    id: StageId,
    _output: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    /// The stage's id.
    pub fn id(self) -> StageId {
        self.id
    }
}

impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Handle<T> {}

impl<T> PartialEq for Handle<T> {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}

impl<T> Eq for Handle<T> {}

impl<T> std::fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Handle({})", self.id)
    }
}

/// One unit of work of a graph.
///
/// A stage holds what it reads of the IR (SI values) and [`Handle`]s to the stages whose
/// outputs it reads; [`Stage::run`] reads nothing else. Its hash is its [`Stage::key`] plus
/// the hashes of its inputs, so two stages with the same hash compute the same output and the
/// graph runs them once. The key therefore covers every value the output depends on; the
/// name and spans of the declaration that first created the stage are used only to label
/// its messages (a shared stage is labelled by its first declaration).
pub trait Stage<R: Runtime>: Send + Sync + 'static {
    /// What the stage produces (data only: the report is made from it later).
    type Output: Send + Sync + 'static;

    /// Short kind name (`fem-track`, `track-modes`), for `dvti explain` and timing records.
    fn tag(&self) -> &'static str;

    /// Human-readable label (`track section4_inside`).
    fn label(&self) -> String;

    /// The declaration the stage comes from (its errors are labelled there).
    fn span(&self) -> Span;

    /// The stages whose outputs [`Stage::run`] reads, in the order it reads them.
    fn inputs(&self) -> Vec<StageId>;

    /// Hashes every value [`Stage::run`] reads besides its inputs' outputs and its
    /// [`Stage::files`].
    fn key(&self, h: &mut StageHasher);

    /// Data files the stage reads: (path as written, sha256 of the bytes). Hashed with the
    /// key and listed by `dvti explain`.
    fn files(&self) -> Vec<(String, String)> {
        Vec::new()
    }

    /// Runs the stage on its inputs' outputs.
    fn run(&self, inputs: &Outputs<'_>, ctx: &mut R::Ctx) -> Result<Self::Output, R::Error>;

    /// What the stage will cost, from its own values, before anything runs.
    fn estimate(&self, env: &R::Env) -> R::Estimate;

    /// Serialises the output for a [`super::Store`], every value exactly (`None`, the
    /// default: the output is not stored, and the stage runs whenever its output is read).
    fn encode(&self, out: &Self::Output) -> Option<Vec<u8>> {
        let _ = out;
        None
    }

    /// Reads back what [`Stage::encode`] wrote (`None` when the bytes are not such an output:
    /// the stage then runs).
    fn decode(&self, bytes: &[u8]) -> Option<Self::Output> {
        let _ = bytes;
        None
    }
}

/// The type-erased output of a stage.
pub type Erased = Arc<dyn Any + Send + Sync>;

/// What a running stage can read: the outputs of the stages before it.
#[derive(Clone, Copy)]
pub struct Outputs<'a> {
    slots: &'a [Option<Erased>],
}

impl<'a> Outputs<'a> {
    /// Outputs by stage id (`None` where a stage has not run).
    pub fn new(slots: &'a [Option<Erased>]) -> Self {
        Outputs { slots }
    }

    /// The output behind `h`, if that stage has run.
    pub fn get<T: Send + Sync + 'static>(&self, h: Handle<T>) -> Option<&'a T> {
        self.slots.get(h.id)?.as_ref()?.downcast_ref::<T>()
    }

    /// The output behind `h` as a shared pointer (to keep it in another output).
    pub fn arc<T: Send + Sync + 'static>(&self, h: Handle<T>) -> Option<Arc<T>> {
        let any = self.slots.get(h.id)?.as_ref()?.clone();
        any.downcast::<T>().ok()
    }
}

/// A stage behind its trait object, with the output erased.
trait Node<R: Runtime>: Send + Sync {
    fn run_erased(&self, inputs: &Outputs<'_>, ctx: &mut R::Ctx) -> Result<Erased, R::Error>;
    fn estimate_erased(&self, env: &R::Env) -> R::Estimate;
    fn encode_erased(&self, out: &Erased) -> Option<Vec<u8>>;
    fn decode_erased(&self, bytes: &[u8]) -> Option<Erased>;
}

impl<R: Runtime, S: Stage<R>> Node<R> for S {
    fn run_erased(&self, inputs: &Outputs<'_>, ctx: &mut R::Ctx) -> Result<Erased, R::Error> {
        let out: Erased = Arc::new(self.run(inputs, ctx)?);
        Ok(out)
    }

    fn estimate_erased(&self, env: &R::Env) -> R::Estimate {
        self.estimate(env)
    }

    fn encode_erased(&self, out: &Erased) -> Option<Vec<u8>> {
        self.encode(out.downcast_ref::<S::Output>()?)
    }

    fn decode_erased(&self, bytes: &[u8]) -> Option<Erased> {
        let out: Erased = Arc::new(self.decode(bytes)?);
        Some(out)
    }
}

/// What the graph knows of a stage without running it.
#[derive(Debug, Clone, PartialEq)]
pub struct StageInfo {
    /// Kind name.
    pub tag: &'static str,
    /// Label.
    pub label: String,
    /// Input stage ids.
    pub inputs: Vec<StageId>,
    /// Data files read: (path as written, sha256).
    pub files: Vec<(String, String)>,
    /// Content hash (hex sha256) of kind, key, files and input hashes.
    pub hash: String,
    /// The declaration the stage comes from.
    pub span: Span,
}

struct Entry<R: Runtime> {
    node: Box<dyn Node<R>>,
    info: StageInfo,
    output: TypeId,
}

/// A stage graph in dependency order: every stage's inputs come before it, and no two stages
/// have the same hash.
pub struct Graph<R: Runtime> {
    entries: Vec<Entry<R>>,
    by_hash: HashMap<String, StageId>,
}

impl<R: Runtime> Default for Graph<R> {
    fn default() -> Self {
        Graph {
            entries: Vec::new(),
            by_hash: HashMap::new(),
        }
    }
}

impl<R: Runtime> Graph<R> {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a stage, or returns the stage already in the graph with the same hash (its work
    /// is shared).
    pub fn add<S: Stage<R>>(&mut self, stage: S) -> Handle<S::Output> {
        let inputs = stage.inputs();
        let files = stage.files();
        let mut h = StageHasher::new(stage.tag());
        stage.key(&mut h);
        for (path, sha) in &files {
            h.text(path);
            h.text(sha);
        }
        for &i in &inputs {
            h.text(self.entries.get(i).map_or("", |e| e.info.hash.as_str()));
        }
        let hash = h.finish();
        let output = TypeId::of::<S::Output>();
        if let Some(&id) = self.by_hash.get(&hash) {
            if self.entries.get(id).is_some_and(|e| e.output == output) {
                return Handle {
                    id,
                    _output: PhantomData,
                };
            }
        }
        let id = self.entries.len();
        let info = StageInfo {
            tag: stage.tag(),
            label: stage.label(),
            inputs,
            files,
            hash: hash.clone(),
            span: stage.span(),
        };
        self.entries.push(Entry {
            node: Box::new(stage),
            info,
            output,
        });
        self.by_hash.entry(hash).or_insert(id);
        Handle {
            id,
            _output: PhantomData,
        }
    }

    /// Number of stages.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the graph has no stage.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// What the graph knows of stage `id`.
    pub fn info(&self, id: StageId) -> Option<&StageInfo> {
        self.entries.get(id).map(|e| &e.info)
    }

    /// Every stage's info, by id.
    pub fn stages(&self) -> impl Iterator<Item = &StageInfo> {
        self.entries.iter().map(|e| &e.info)
    }

    /// The estimate of stage `id`.
    pub fn estimate(&self, id: StageId, env: &R::Env) -> Option<R::Estimate> {
        self.entries.get(id).map(|e| e.node.estimate_erased(env))
    }

    /// Runs stage `id` (the runner calls this once every input has run).
    pub(crate) fn run_stage(
        &self,
        id: StageId,
        outputs: &Outputs<'_>,
        ctx: &mut R::Ctx,
    ) -> Option<Result<Erased, R::Error>> {
        self.entries
            .get(id)
            .map(|e| e.node.run_erased(outputs, ctx))
    }

    /// Stage `id`'s output serialised for a store (`None`: not stored).
    pub(crate) fn encode(&self, id: StageId, out: &Erased) -> Option<Vec<u8>> {
        self.entries.get(id)?.node.encode_erased(out)
    }

    /// Stage `id`'s output read back from a store.
    pub(crate) fn decode(&self, id: StageId, bytes: &[u8]) -> Option<Erased> {
        self.entries.get(id)?.node.decode_erased(bytes)
    }

    /// A fingerprint of the whole graph: the sha256 of every stage's hash in order (two
    /// graphs with the same fingerprint compute the same things in the same order).
    pub fn fingerprint(&self) -> String {
        let mut h = StageHasher::new("graph");
        for e in &self.entries {
            h.text(&e.info.hash);
        }
        h.finish()
    }

    /// `roots` and every stage they depend on, directly or not, in id order.
    pub fn closure(&self, roots: &[StageId]) -> Vec<StageId> {
        let mut keep = vec![false; self.entries.len()];
        let mut stack: Vec<StageId> = roots.to_vec();
        while let Some(i) = stack.pop() {
            match keep.get_mut(i) {
                Some(k) if !*k => {
                    *k = true;
                    stack.extend(self.entries[i].info.inputs.iter().copied());
                }
                _ => {}
            }
        }
        (0..keep.len()).filter(|&i| keep[i]).collect()
    }

    /// The text `dvti explain` prints for the graph: one line per stage with its kind, hash
    /// prefix and label, then its inputs and the files it reads.
    pub fn explain(&self, name: &str) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "graph {name} ({} stages)", self.entries.len());
        for (i, e) in self.entries.iter().enumerate() {
            let s = &e.info;
            let _ = writeln!(out, "  [{i}] {:<14} {}  {}", s.tag, short(&s.hash), s.label);
            if !s.inputs.is_empty() {
                let ins: Vec<String> = s.inputs.iter().map(|j| format!("[{j}]")).collect();
                let _ = writeln!(out, "        needs {}", ins.join(" "));
            }
            for (path, sha) in &s.files {
                let _ = writeln!(out, "        reads {path} (sha256 {})", short(sha));
            }
        }
        out
    }
}

/// The first 12 characters of a hex hash (the whole text when shorter).
pub fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}
