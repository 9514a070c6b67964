//! Reliability regressions: what a hostile but realistic user found, one module per area.
//!
//! - `display`: no raw byte of an input reaches the terminal or a report; files are opened
//!   safely (devices, FIFOs, binary and oversized files); CR-only line ends; messages that
//!   agree; provenance that depends neither on the run's git nor on its working directory.

mod display;
