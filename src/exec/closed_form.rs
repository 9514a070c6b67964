//! closed_form stage (being written).
