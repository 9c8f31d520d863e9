//! Progress and stage messages: an indicatif bar on a terminal, plain lines otherwise,
//! nothing with `--quiet`. Warnings are always printed to stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

use serde::Serialize;

/// One line of `run.json` (and of the terminal summary).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StageRecord {
    pub stage: String,
    pub point: Option<usize>,
    pub key: String,
    pub hit: bool,
    /// Seconds spent in this run (reading the cache on a hit, computing on a miss).
    pub seconds: f64,
    /// Seconds the stage took when it was computed: this run's on a miss, the cache entry's
    /// record on a hit (what the result cost, wherever it was made).
    pub compute_seconds: f64,
}

pub struct Progress {
    quiet: bool,
    terminal: bool,
    bar: Mutex<Option<ProgressBar>>,
    /// "point k of N" of the stage being computed, shown in front of its bar.
    context: Mutex<String>,
}

impl Progress {
    pub fn new(quiet: bool) -> Self {
        Progress {
            quiet,
            terminal: std::io::stderr().is_terminal(),
            bar: Mutex::new(None),
            context: Mutex::new(String::new()),
        }
    }

    /// A progress reporter that prints nothing (tests, library use).
    pub fn silent() -> Self {
        Progress {
            quiet: true,
            terminal: false,
            bar: Mutex::new(None),
            context: Mutex::new(String::new()),
        }
    }

    pub fn is_quiet(&self) -> bool {
        self.quiet
    }

    pub fn stage_started(&self, _stage: &str, _point: Option<usize>) {}

    /// The sweep point whose stage runs next, for the bar: "point k of N" (1-based).
    pub fn set_point(&self, point: usize, points: usize) {
        *self.context.lock().unwrap() = if points > 1 {
            format!("point {} of {points}: ", point + 1)
        } else {
            String::new()
        };
    }

    pub fn stage_finished(&self, record: &StageRecord) {
        if self.quiet {
            return;
        }
        let point = record
            .point
            .map(|p| format!(" point {p}"))
            .unwrap_or_default();
        let status = if record.hit { "cached" } else { "ran" };
        self.println(&format!(
            "  {:<22}{:<10} {:<7} {:>9.3} s  {}",
            record.stage,
            point,
            status,
            record.seconds,
            &record.key[..12]
        ));
    }

    pub fn warn(&self, message: &str) {
        self.println_always(&format!("warning: {message}"));
    }

    pub fn info(&self, message: &str) {
        if !self.quiet {
            self.println(message);
        }
    }

    /// Every line this prints goes through the terminal escaper (`diag::escape_controls`):
    /// stage names are ours, but warnings quote cache paths and parse errors of damaged
    /// files, which may hold any byte.
    fn println(&self, line: &str) {
        let line = &crate::diag::escape_controls_in_lines(line);
        let bar = self.bar.lock().unwrap();
        match bar.as_ref() {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    fn println_always(&self, line: &str) {
        let line = &crate::diag::escape_controls_in_lines(line);
        let bar = self.bar.lock().unwrap();
        match bar.as_ref() {
            Some(b) if !b.is_hidden() => b.println(line),
            _ => eprintln!("{line}"),
        }
    }

    /// Start a bar of `total` units of work (e.g. fines) for long stages; hidden when
    /// quiet or not a terminal. Returns a handle whose `inc` is cheap and thread-safe.
    pub fn start_work(&self, label: &str, total: u64) -> WorkBar {
        let bar = if self.quiet || !self.terminal {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("  {msg} [{bar:30}] {pos}/{len} ({eta} left)")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b.set_message(format!("{}{label}", self.context.lock().unwrap()));
            b
        };
        *self.bar.lock().unwrap() = Some(bar.clone());
        WorkBar { bar }
    }

    pub fn end_work(&self) {
        if let Some(b) = self.bar.lock().unwrap().take() {
            b.finish_and_clear();
        }
    }
}

/// A handle on the current bar.
#[derive(Clone)]
pub struct WorkBar {
    bar: ProgressBar,
}

impl WorkBar {
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
    }

    /// `done` units finished in all (a running total from several threads: the bar never
    /// moves back, and never past its length).
    pub fn set_done(&self, done: u64) {
        let len = self.bar.length().unwrap_or(u64::MAX);
        let at = done.min(len);
        if at > self.bar.position() {
            self.bar.set_position(at);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The engine reports running totals from several threads, in any order: the bar only
    /// moves forward and never past its length (it used to add the totals up).
    #[test]
    fn running_totals_never_pass_the_length() {
        let bar = WorkBar {
            bar: ProgressBar::hidden(),
        };
        bar.bar.set_length(100);
        for done in [1, 3, 2, 50, 49, 100, 100] {
            bar.set_done(done);
        }
        assert_eq!(bar.bar.position(), 100);
        bar.set_done(250);
        assert_eq!(bar.bar.position(), 100);
    }
}
