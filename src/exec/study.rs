//! study stage (being written).
