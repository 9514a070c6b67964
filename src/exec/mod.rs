//! exec (under construction).
