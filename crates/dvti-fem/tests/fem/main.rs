//! The dvti-fem integration tests in one binary (one link).

#[path = "../common/mod.rs"]
mod common;
mod calibration;
mod robustness;
mod table17;
mod zimmermann_fem;
