//! ir (under construction).
