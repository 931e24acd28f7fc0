//! The one progress display every long command uses.

use crate::error::Result;
use crate::protocol::Monitor;
use indicatif::{ProgressBar, ProgressStyle};
use std::time::Duration;

/// indicatif spinner: stage name, steps, and the stage's convergence message.
pub(super) struct Bar(pub(super) ProgressBar);

impl Bar {
    pub(super) fn new() -> Self {
        let pb = ProgressBar::new_spinner();
        pb.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {prefix:>9} {pos:>9} steps  {msg}").unwrap());
        pb.enable_steady_tick(Duration::from_millis(200));
        Bar(pb)
    }
}

impl Monitor for Bar {
    fn stage(&self, name: &str) {
        self.0.set_prefix(name.to_string());
        self.0.set_position(0);
    }
    fn tick(&self, step: u64, message: &str) {
        self.0.set_position(step);
        self.0.set_message(message.to_string());
    }
}


/// Run `f` with a spinner that is cleared when `f` returns, whatever it returns.
pub(super) fn with_progress<T>(f: impl FnOnce(&Bar) -> Result<T>) -> Result<T> {
    let bar = Bar::new();
    let res = f(&bar);
    bar.0.finish_and_clear();
    res
}
