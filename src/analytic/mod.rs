//! analytic (under construction).
