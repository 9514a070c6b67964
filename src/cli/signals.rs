//! SIGINT, SIGTERM and SIGHUP: stop at once while computing, stop cleanly while writing.
//!
//! While a run computes, nothing is on disk yet, so a signal ends the process right away
//! (exit status 128 + signal, as a shell reports it). From the moment the bundle is written,
//! a signal only records a stop request: the writer polls it between files, removes its
//! temporary folder and returns, and a swap that has begun is finished first. dvti thus never
//! leaves a half-written folder behind because of a signal (SIGKILL or a power cut can still;
//! the next run cleans up after those).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use signal_hook::consts::signal::{SIGHUP, SIGINT, SIGTERM};

const SIGNALS: [i32; 3] = [SIGINT, SIGTERM, SIGHUP];

/// The process's handling of termination signals.
pub struct Interrupts {
    /// True while a signal should end the process at once.
    immediate: Arc<AtomicBool>,
    /// The last signal received, 0 for none.
    received: Arc<AtomicUsize>,
}

impl Interrupts {
    /// Installs the handlers, starting in the "stop at once" mode. If they cannot be installed
    /// the signals keep their default action, which is also safe before writing.
    pub fn install() -> Interrupts {
        let immediate = Arc::new(AtomicBool::new(true));
        let received = Arc::new(AtomicUsize::new(0));
        for sig in SIGNALS {
            // The shutdown must be registered before the flag (signal-hook runs them in order).
            let _ = signal_hook::flag::register_conditional_shutdown(
                sig,
                128 + sig,
                Arc::clone(&immediate),
            );
            let _ = signal_hook::flag::register_usize(
                sig,
                Arc::clone(&received),
                usize::try_from(sig).unwrap_or(0),
            );
        }
        Interrupts {
            immediate,
            received,
        }
    }

    /// From now on a signal only requests a stop (the write phase).
    pub fn defer(&self) {
        self.immediate.store(false, Ordering::SeqCst);
    }

    /// The signal that asked to stop, if any.
    pub fn requested(&self) -> Option<i32> {
        match self.received.load(Ordering::SeqCst) {
            0 => None,
            s => i32::try_from(s).ok(),
        }
    }
}
