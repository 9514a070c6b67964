//! Progress of long stages on stderr, never in the bundle.
//!
//! A [`Progress`] reports one piece of work (a stage, a calibration, a sweep of simulations):
//! on a terminal an indicatif bar (a spinner when the amount of work is unknown) that appears
//! only once the work has run for [`SHOW_AFTER`], so quick stages draw nothing; when stderr is
//! not a terminal (a log, CI) a plain line every [`PLAIN_EVERY`]:
//!
//! ```text
//! dvti: calibrating track `t`: step 12/100, RMS 0.181 mm, 40 s
//! ```
//!
//! `DVTI_PROGRESS=off` silences both (`=plain` forces the plain lines on a terminal). The
//! work updates the position through a cheap shared handle ([`ProgressHandle`], also carried
//! in [`super::StageCtx::progress`]); a background thread draws, so drawing never slows the
//! work and the output does not depend on how fast it runs.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Work shorter than this draws no bar.
pub const SHOW_AFTER: Duration = Duration::from_secs(1);

/// Interval of the plain lines when stderr is not a terminal.
pub const PLAIN_EVERY: Duration = Duration::from_secs(10);

/// How the progress of this process is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Bar,
    Plain,
    Off,
}

fn mode() -> Mode {
    match std::env::var("DVTI_PROGRESS").as_deref() {
        Ok("off" | "0" | "false") => Mode::Off,
        Ok("plain") => Mode::Plain,
        _ if std::io::stderr().is_terminal() => Mode::Bar,
        _ => Mode::Plain,
    }
}

/// What the work shares with the drawing thread.
#[derive(Debug)]
struct Shared {
    label: String,
    unit: &'static str,
    total: AtomicU64,
    position: AtomicU64,
    message: Mutex<String>,
    done: Mutex<bool>,
    wake: Condvar,
}

/// A handle to update a running [`Progress`] from the work (cheap to clone, `Sync`; inert when
/// no progress is shown).
#[derive(Debug, Clone, Default)]
pub struct ProgressHandle(Option<Arc<Shared>>);

impl ProgressHandle {
    /// Sets the amount of work (0: unknown, a spinner).
    pub fn set_total(&self, total: u64) {
        if let Some(s) = &self.0 {
            s.total.store(total, Ordering::Relaxed);
        }
    }

    /// Sets how much is done.
    pub fn set_position(&self, position: u64) {
        if let Some(s) = &self.0 {
            s.position.store(position, Ordering::Relaxed);
        }
    }

    /// Adds `n` to what is done.
    pub fn inc(&self, n: u64) {
        if let Some(s) = &self.0 {
            s.position.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// Sets the note shown after the count (e.g. the current RMS residual).
    pub fn set_message(&self, message: impl Into<String>) {
        if let Some(s) = &self.0 {
            if let Ok(mut m) = s.message.lock() {
                *m = message.into();
            }
        }
    }
}

/// One piece of work whose progress is shown until [`Progress::finish`] (or drop).
#[derive(Debug)]
pub struct Progress {
    handle: ProgressHandle,
    drawer: Option<JoinHandle<()>>,
}

impl Progress {
    /// Starts showing the progress of `label` (e.g. "calibrating track `t`"): `total` units
    /// of work (`unit`, e.g. "runs"; 0 = unknown).
    pub fn start(label: impl Into<String>, total: u64, unit: &'static str) -> Progress {
        let timing = Timing {
            show_after: SHOW_AFTER,
            every: PLAIN_EVERY,
        };
        Progress::start_with(
            label.into(),
            total,
            unit,
            mode(),
            timing,
            Box::new(|l| eprintln!("{l}")),
        )
    }

    fn start_with(
        label: String,
        total: u64,
        unit: &'static str,
        mode: Mode,
        timing: Timing,
        sink: Sink,
    ) -> Progress {
        if mode == Mode::Off {
            return Progress {
                handle: ProgressHandle(None),
                drawer: None,
            };
        }
        let shared = Arc::new(Shared {
            label,
            unit,
            total: AtomicU64::new(total),
            position: AtomicU64::new(0),
            message: Mutex::new(String::new()),
            done: Mutex::new(false),
            wake: Condvar::new(),
        });
        let s = shared.clone();
        let drawer = std::thread::Builder::new()
            .name("dvti-progress".into())
            .spawn(move || draw(&s, mode, timing, sink))
            .ok();
        Progress {
            handle: ProgressHandle(Some(shared)),
            drawer,
        }
    }

    /// The handle the work updates.
    pub fn handle(&self) -> ProgressHandle {
        self.handle.clone()
    }

    /// Stops showing the progress (the bar is cleared; a plain log gets a closing line if it
    /// got any line at all).
    pub fn finish(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        if let Some(s) = &self.handle.0 {
            if let Ok(mut d) = s.done.lock() {
                *d = true;
            }
            s.wake.notify_all();
        }
        if let Some(t) = self.drawer.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Waits up to `d` for the work to finish; true when it has.
fn wait(s: &Shared, d: Duration) -> bool {
    let Ok(done) = s.done.lock() else {
        return true;
    };
    match s.wake.wait_timeout_while(done, d, |done| !*done) {
        Ok((done, _)) => *done,
        Err(_) => true,
    }
}

/// "step 12/100 (12 %), RMS 0.18 mm" (no total: "12 steps").
fn count(s: &Shared) -> String {
    let (pos, total) = (
        s.position.load(Ordering::Relaxed),
        s.total.load(Ordering::Relaxed),
    );
    let unit = if s.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", s.unit)
    };
    let mut out = match pos.saturating_mul(100).checked_div(total) {
        Some(pct) => format!("{pos}/{total}{unit} ({pct} %)"),
        None if unit.is_empty() => String::new(),
        None => format!("{pos}{unit}"),
    };
    if let Ok(m) = s.message.lock() {
        if !m.is_empty() {
            if !out.is_empty() {
                out.push_str(", ");
            }
            out.push_str(&m);
        }
    }
    out
}

/// When drawing starts and how often a plain line is written.
#[derive(Debug, Clone, Copy)]
struct Timing {
    show_after: Duration,
    every: Duration,
}

/// Where plain lines go (`eprintln!`, so a test harness captures them).
type Sink = Box<dyn FnMut(String) + Send>;

fn draw(s: &Shared, mode: Mode, timing: Timing, sink: Sink) {
    let t0 = Instant::now();
    if wait(s, timing.show_after) {
        return;
    }
    match mode {
        Mode::Bar => draw_bar(s),
        Mode::Plain => draw_plain(s, t0, timing, sink),
        Mode::Off => {}
    }
}

fn draw_bar(s: &Shared) {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_prefix(s.label.clone());
    // The style follows whether the amount of work is known (a bar) or not (a spinner).
    let mut styled_total = None;
    loop {
        let total = s.total.load(Ordering::Relaxed);
        if styled_total != Some(total) {
            let template = if total > 0 {
                bar.set_length(total);
                "{spinner} {prefix} [{bar:30}] {msg}, {elapsed} (eta {eta})"
            } else {
                "{spinner} {prefix} {msg} {elapsed}"
            };
            if let Ok(style) = ProgressStyle::with_template(template) {
                bar.set_style(style.progress_chars("=> "));
            }
            styled_total = Some(total);
        }
        bar.set_position(s.position.load(Ordering::Relaxed));
        bar.set_message(count(s));
        bar.tick();
        if wait(s, Duration::from_millis(100)) {
            break;
        }
    }
    bar.finish_and_clear();
}

fn draw_plain(s: &Shared, t0: Instant, timing: Timing, mut sink: Sink) {
    let mut line = |what: &str| sink(format!("dvti: {}: {what}", s.label));
    let mut printed = false;
    let mut next = timing.every.saturating_sub(timing.show_after);
    loop {
        if wait(s, next) {
            break;
        }
        let c = count(s);
        let secs = t0.elapsed().as_secs();
        line(&if c.is_empty() {
            format!("{secs} s")
        } else {
            format!("{c}, {secs} s")
        });
        printed = true;
        next = timing.every;
    }
    if printed {
        line(&format!("done in {} s", t0.elapsed().as_secs()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shared(unit: &'static str) -> Arc<Shared> {
        Arc::new(Shared {
            label: "calibrating".into(),
            unit,
            total: AtomicU64::new(0),
            position: AtomicU64::new(0),
            message: Mutex::new(String::new()),
            done: Mutex::new(false),
            wake: Condvar::new(),
        })
    }

    #[test]
    fn counts_read_well() {
        let s = shared("steps");
        let h = ProgressHandle(Some(s.clone()));
        assert_eq!(count(&s), "0 steps");
        h.set_total(100);
        h.inc(12);
        h.set_message("RMS 0.18 mm");
        assert_eq!(count(&s), "12/100 steps (12 %), RMS 0.18 mm");
        let bare = shared("");
        assert_eq!(count(&bare), "");
    }

    #[test]
    fn a_log_gets_a_periodic_line_and_a_closing_one() {
        let lines = Arc::new(Mutex::new(Vec::new()));
        let sink_lines = lines.clone();
        let timing = Timing {
            show_after: Duration::from_millis(10),
            every: Duration::from_millis(40),
        };
        let p = Progress::start_with(
            "stage `track t`".into(),
            100,
            "steps",
            Mode::Plain,
            timing,
            Box::new(move |l| sink_lines.lock().unwrap().push(l)),
        );
        p.handle().set_position(12);
        std::thread::sleep(Duration::from_millis(150));
        p.finish();
        let lines = lines.lock().unwrap();
        assert!(lines.len() >= 3, "{lines:?}");
        assert!(
            lines[0].starts_with("dvti: stage `track t`: 12/100 steps (12 %), "),
            "{lines:?}"
        );
        assert!(
            lines
                .last()
                .unwrap()
                .starts_with("dvti: stage `track t`: done in "),
            "{lines:?}"
        );
    }

    #[test]
    fn quick_work_writes_nothing() {
        let lines = Arc::new(Mutex::new(Vec::new()));
        let sink_lines = lines.clone();
        let timing = Timing {
            show_after: Duration::from_secs(5),
            every: Duration::from_secs(10),
        };
        let t0 = Instant::now();
        let p = Progress::start_with(
            "quick".into(),
            0,
            "",
            Mode::Plain,
            timing,
            Box::new(move |l| sink_lines.lock().unwrap().push(l)),
        );
        p.finish();
        assert!(
            t0.elapsed() < Duration::from_secs(1),
            "finish does not wait for a draw"
        );
        assert!(lines.lock().unwrap().is_empty());
    }

    #[test]
    fn finishing_stops_the_drawer_at_once() {
        let t0 = Instant::now();
        let p = Progress::start("quick work", 3, "runs");
        p.handle().inc(3);
        p.finish();
        assert!(
            t0.elapsed() < SHOW_AFTER,
            "finish must not wait for the first draw"
        );
    }
}
