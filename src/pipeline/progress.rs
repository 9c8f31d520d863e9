//! Progress and stage messages: an indicatif bar on a terminal, plain lines otherwise,
//! nothing with `--quiet`. Warnings are always printed to stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

use super::runner::StageRecord;

pub struct Progress {
    quiet: bool,
    terminal: bool,
    bar: Mutex<Option<ProgressBar>>,
}

impl Progress {
    pub fn new(quiet: bool) -> Self {
        Progress {
            quiet,
            terminal: std::io::stderr().is_terminal(),
            bar: Mutex::new(None),
        }
    }

    /// A progress reporter that prints nothing (tests, library use).
    pub fn silent() -> Self {
        Progress {
            quiet: true,
            terminal: false,
            bar: Mutex::new(None),
        }
    }

    pub fn is_quiet(&self) -> bool {
        self.quiet
    }

    pub fn stage_started(&self, _stage: &str, _point: Option<usize>) {}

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

    fn println(&self, line: &str) {
        let bar = self.bar.lock().unwrap();
        match bar.as_ref() {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    fn println_always(&self, line: &str) {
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
                ProgressStyle::with_template("  {msg:<22} [{bar:30}] {pos}/{len} ({eta} left)")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b.set_message(label.to_string());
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
}
