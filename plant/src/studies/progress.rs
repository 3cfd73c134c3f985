//! Progress of long studies (the sweep, a mission, the benchmark) on a terminal: a bar on
//! standard error while it is a terminal, nothing when it is not (a log, a pipe, CI) or when
//! the caller's output is a machine-readable report.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// Whether to show progress: standard error is a terminal and no machine-readable report.
pub fn wanted(machine_readable: bool) -> bool {
    !machine_readable && std::io::stderr().is_terminal()
}

/// A bar of `len` steps, or nothing when not `shown`. Safe to share between threads.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// `what` names the work ("sweep"); `unit` the steps ("cells").
    pub fn new(len: u64, what: &str, unit: &str, shown: bool) -> Self {
        let bar = shown.then(|| {
            let bar = ProgressBar::new(len);
            // The template is a constant: a failure to parse it is a programming error caught
            // by the tests, and then the default style is kept.
            if let Ok(style) = ProgressStyle::with_template(&format!(
                "{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{elapsed}} (eta {{eta}}) {{msg}}"
            )) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(what.to_string());
            bar.enable_steady_tick(Duration::from_millis(250));
            bar
        });
        Progress { bar }
    }

    /// One step done.
    pub fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
        }
    }

    /// Sets the position (steps done).
    pub fn set(&self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        }
    }

    /// Names what runs now.
    pub fn say(&self, message: &str) {
        if let Some(b) = &self.bar {
            b.set_message(message.to_string());
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(self) {
        if let Some(b) = self.bar {
            b.finish_and_clear();
        }
    }

    pub fn is_shown(&self) -> bool {
        self.bar.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hidden_progress_draws_nothing_and_a_shown_one_counts() {
        let hidden = Progress::new(3, "sweep", "cells", false);
        hidden.inc();
        assert!(!hidden.is_shown());
        hidden.finish();
        let shown = Progress::new(3, "sweep", "cells", true);
        shown.inc();
        shown.inc();
        assert_eq!(shown.bar.as_ref().map(|b| b.position()), Some(2));
        shown.finish();
        assert!(!wanted(true), "a JSON report never gets a bar");
    }

    #[test]
    fn the_template_parses() {
        assert!(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} cells {elapsed} (eta {eta}) {msg}"
            )
            .is_ok()
        );
    }
}
