//! Progress bars on stderr for work that takes longer than a second. Nothing is drawn when stderr
//! is not a terminal, so logs and test output stay clean.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Work shorter than this shows no bar at all.
const QUIET_FOR: Duration = Duration::from_secs(1);

pub struct Progress {
    label: String,
    total: u64,
    start: Instant,
    bar: Option<ProgressBar>,
    terminal: bool,
}

impl Progress {
    /// `total` is in the caller's units (steps, micrometres of plate travel, …).
    pub fn new(label: impl Into<String>, total: u64) -> Self {
        Progress {
            label: label.into(),
            total,
            start: Instant::now(),
            bar: None,
            terminal: std::io::stderr().is_terminal(),
        }
    }

    pub fn set(&mut self, position: u64, message: impl FnOnce() -> String) {
        if !self.terminal {
            return;
        }
        if self.bar.is_none() && self.start.elapsed() >= QUIET_FOR {
            let bar = ProgressBar::new(self.total);
            let style =
                // The ETA extrapolates the rate so far: rough while a stage starts.
                ProgressStyle::with_template("{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg} (ETA {eta})")
                    .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(self.label.clone());
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(position.min(self.total));
            bar.set_message(message());
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
