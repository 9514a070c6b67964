//! Reliability: hostile but realistic input and circumstances. Nothing the user owns is lost,
//! nothing runs away, and nothing false is reported as a result: errors point at their cause,
//! nonsense is refused, garbage is never reported as success, and no raw input byte reaches
//! a terminal or a report.
//!
//! One test binary; each concern is a module.

mod budget;
mod bundle;
mod campaign;
mod display;
mod dlf;
mod graph;
mod reference;
mod scale;
mod slurm;
mod values;
