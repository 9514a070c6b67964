//! The dvti-loop integration tests in one binary (one link).

#[path = "../common/mod.rs"]
mod common;
#[path = "../cosim_fixture/mod.rs"]
mod cosim_fixture;
mod dynamic_cosim;
mod dynamic_flat;
mod dynamic_joint;
mod fixture_files;
#[path = "../../../dvti-dyn/tests/common/mod.rs"]
mod loco;
mod loop_cases;
mod model_checks;
mod real_data;
mod robustness;
