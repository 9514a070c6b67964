//! data (under construction).
