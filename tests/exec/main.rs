//! The exec integration tests in one binary (one link instead of one per file).

mod dynamics_bundle;
mod dynamics_flexible;
mod dynamics_modes;
mod dynamics_quasi_static;
mod dynamics_rigid;
mod dynamics_support;
mod dynamics_track_solver;
mod error_fixtures;
mod geometry_psd;
mod geometry_wagon;
mod loop_dynamic;
mod loop_report;
mod loop_voids;
mod static_calibration;
mod static_closed_form;
mod static_input;
mod static_stand_in;
mod static_support;
mod static_table17;
mod study_tables;
mod trackside;
mod trackside_gen;
mod trackside_vibration;
mod wagon_wiener;
