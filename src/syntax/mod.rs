//! syntax (under construction).
