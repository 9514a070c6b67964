//! dynamics stage (being written).
