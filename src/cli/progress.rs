//! The one progress display every long command uses.

use crate::error::Result;
use crate::protocol::Monitor;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a plain progress line is printed where stderr is not a terminal (a job log, CI).
const PLAIN_EVERY: Duration = Duration::from_secs(30);

/// indicatif spinner: stage name, steps, and the stage's convergence message. Where stderr is
/// not a terminal indicatif draws nothing, so a plain line goes to stderr instead: at each
/// stage's start and every [`PLAIN_EVERY`] (stage, step, the stage's message, elapsed).
pub(super) struct Bar(pub(super) ProgressBar, Option<Plain>);

struct Plain {
    start: Instant,
    last: Mutex<(Instant, String)>,
}

impl Bar {
    pub(super) fn new() -> Self {
        let pb = ProgressBar::new_spinner();
        pb.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {prefix:>9} {pos:>9} steps  {msg}").unwrap());
        pb.enable_steady_tick(Duration::from_millis(200));
        let plain = (!std::io::stderr().is_terminal()).then(|| Plain { start: Instant::now(), last: Mutex::new((Instant::now(), String::new())) });
        Bar(pb, plain)
    }
}

impl Monitor for Bar {
    fn stage(&self, name: &str) {
        self.0.set_prefix(name.to_string());
        self.0.set_position(0);
        if let Some(p) = &self.1 {
            let mut last = p.last.lock().unwrap_or_else(|e| e.into_inner());
            *last = (Instant::now(), name.to_string());
            eprintln!("[{:.0} s] {name}: started", p.start.elapsed().as_secs_f64());
        }
    }
    fn tick(&self, step: u64, message: &str) {
        self.0.set_position(step);
        self.0.set_message(message.to_string());
        if let Some(p) = &self.1 {
            let mut last = p.last.lock().unwrap_or_else(|e| e.into_inner());
            if last.0.elapsed() >= PLAIN_EVERY {
                last.0 = Instant::now();
                eprintln!("[{:.0} s] {}: step {step}, {message}", p.start.elapsed().as_secs_f64(), last.1);
            }
        }
    }
}


/// Run `f` with a spinner that is cleared when `f` returns, whatever it returns.
pub(super) fn with_progress<T>(f: impl FnOnce(&Bar) -> Result<T>) -> Result<T> {
    let bar = Bar::new();
    let res = f(&bar);
    bar.0.finish_and_clear();
    res
}
