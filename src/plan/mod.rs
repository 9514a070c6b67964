//! Planning: the typed stage graph and its generic executor.
//!
//! A [`Stage`] reads IR values it holds and the outputs of other stages through typed
//! [`Handle`]s, and returns a typed output (data only). Its hash covers its kind, its
//! [`Stage::key`] (every value it reads), the bytes of every data file it reads and the hashes
//! of its inputs, so two stages with the same hash compute the same thing: [`Graph::add`]
//! keeps one of them, which shares work across the scenarios, study runs and loops of a file
//! (one calibration per track, one condensation per modal track), and `dvti explain` shows
//! exactly what a change to the scenario invalidates.
//!
//! [`run`] executes a graph level by level, each level's stages in parallel, and collects
//! everything by stage id. The graph is generic over a [`Runtime`] (the stages' record and
//! error types), so this module knows nothing of the solvers: the concrete stages and the
//! IR → graph builder live with their code in `exec`.

mod graph;
mod hash;
mod run;
mod store;

pub use graph::{short, Erased, Graph, Handle, Outputs, Runtime, Stage, StageId, StageInfo};
pub use hash::{data_file, StageHasher};
pub use run::{preview, run, run_with, Done, Observer, Options, Quiet, Status};
pub use store::{Entry, Lookup, Store, StoreError, MARKER};
