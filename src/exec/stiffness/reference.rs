//! The dissertation's printed Model 1 values a measurement is compared with: the set its
//! `benkelman(…, reference = …)` declares ([`crate::ir::printed`]), never one chosen by the
//! data file's name.

pub use crate::ir::printed::{Population, PrintedSet, Table17Row, TABLE27, TABLE30_TOTAL, TABLE31};
