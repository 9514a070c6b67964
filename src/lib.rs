//! # dvti — dynamic vehicle-track interaction
//!
//! Engineers describe a track and a train in `.dvti` files; dvti compiles each scenario into
//! a graph of solver stages, executes it and writes a reproducible report bundle.
//!
//! The pipeline, one module per step, with typed data between them:
//!
//! 1. [`syntax`]: `grammar/dvti.pest` → pest pairs → AST with spans (compared by content through `EraseSpans`);
//!    also the canonical formatter.
//! 2. [`resolve`]: names, imports (`stdlib/` and other files), `extends`, units and
//!    dimensions → the typed [`ir`]. Every error is collected, not only the first.
//! 3. [`plan`]: IR → a graph of solver stages with content hashes.
//! 4. [`exec`]: runs the stages by calling the solvers, which are plain functions over plain
//!    structs in their own crates (re-exported under [`solve`]); solver errors carry no span,
//!    `exec` attaches the span of the declaration that caused them.
//! 5. [`report`]: the only module that writes files: the report bundle (markdown, HTML with
//!    inline SVG, CSV, JSON, manifest), written to a temporary folder and renamed at the end.
//!
//! Around the pipeline: [`units`] (dimensions and quantities), [`diag`] (miette diagnostics),
//! [`data`] (readers for the field's file formats), [`input`] (the one safe way every input
//! file is opened), [`analytic`] (closed-form track formulas) and [`cli`] (the `dvti` binary;
//! the only place diagnostics are rendered).

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod analytic;
pub mod cli;
pub mod data;
pub mod diag;
pub mod diff;
pub mod exec;
pub mod format;
pub mod input;
pub mod ir;
pub mod lsp;
pub mod plan;
pub mod report;
pub mod resolve;
pub mod scale;
pub mod syntax;
pub mod units;

/// The solver crates: plain functions over plain structs, no I/O.
pub mod solve {
    pub use dvti_dyn as dynamics;
    pub use dvti_fem as fem;
    pub use dvti_signal as signal;
}
