//! Progress of a sweep's simulations on stderr: only for sweeps of at least
//! [`MIN_RUNS`] simulations and only when stderr is a terminal (never in tests or pipes),
//! so bundles and logs stay free of it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Fewer simulations than this run without a bar.
pub const MIN_RUNS: usize = 4;

/// A bar over `runs` simulations of plan `name`, or `None`.
pub fn sweep_bar(runs: usize, name: &str) -> Option<ProgressBar> {
    if runs < MIN_RUNS || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::with_draw_target(Some(runs as u64), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(format!("simulating {name}"));
    Some(bar)
}
