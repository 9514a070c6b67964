//! The workspace's small dense and banded solvers: symmetric positive definite banded
//! matrices (the seat-ordered track stiffness, the least-squares normal equations of
//! parameters ordered along the track) and small dense systems (normal equations of a few
//! hundred parameters, the reduced systems of gapped seats). Deterministic loop orders, no
//! allocation inside the solves.

mod banded;
mod dense;

pub use banded::{Banded, BandedFactor};
pub use dense::{cholesky, cholesky_solve, lu_solve, lu_solve_in_place};
