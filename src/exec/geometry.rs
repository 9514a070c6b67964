//! geometry stage (being written).
