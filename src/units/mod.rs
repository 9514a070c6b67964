//! units (under construction).
