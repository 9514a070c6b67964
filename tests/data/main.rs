//! The data integration tests in one binary (one link instead of one per file).

mod benkelman;
mod excitation;
mod fuzz;
mod strain;
mod wagon;
mod wheel_load;
