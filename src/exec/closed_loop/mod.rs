//! The loop stage (issue 6): a `loop` block's measured data against its base model, the
//! residual's structure tests, the candidate effects fitted and chosen by evidence
//! (dvti-loop), and the report sections: errors before and after, the evidence table, the
//! chosen effects with intervals and locations, residual maps and the worst seats' lines.

mod dynamic;
pub mod dynamic_report;
pub mod report;
pub(crate) mod run;
mod tables;

pub use run::run_closed_loop;
