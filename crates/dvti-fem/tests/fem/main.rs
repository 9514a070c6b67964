//! The dvti-fem integration tests in one binary (one link).

mod calibration;
#[path = "../common/mod.rs"]
mod common;
mod robustness;
mod table17;
mod zimmermann_fem;
