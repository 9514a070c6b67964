//! resolve (under construction).
