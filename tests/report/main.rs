//! The report integration tests in one binary (one link instead of one per file).

mod analytic_tables;
mod browser;
mod bundle;
mod format;
mod plots;
mod run_bundle;
mod scenario_model4;
mod scenario_tables;
mod xlsx;
