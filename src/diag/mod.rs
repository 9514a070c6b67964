//! diag (under construction).
