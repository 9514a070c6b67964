//! Reliability: hostile but realistic input and circumstances. Nothing the user owns is lost,
//! nothing runs away, and nothing false is reported as a result.

mod budget;
mod bundle;
mod campaign;
