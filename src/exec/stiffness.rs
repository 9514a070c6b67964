//! stiffness stage (being written).
