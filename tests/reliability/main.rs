//! Reliability regressions: inputs a hostile but realistic user gives the tool, and what it
//! must do with them (point at the cause, refuse nonsense, never report garbage as success).
//!
//! One test binary; each concern is a module.

mod values;
