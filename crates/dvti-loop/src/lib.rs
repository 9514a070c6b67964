//! Closing the loop with measured data (under construction).
