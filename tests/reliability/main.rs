//! Reliability: hostile but realistic input and circumstances. Nothing the user owns is lost,
//! nothing runs away, and nothing false is reported as a result: errors point at their cause,
//! nonsense is refused, garbage is never reported as success.
//!
//! One test binary; each concern is a module.

mod budget;
mod bundle;
mod campaign;
mod values;
