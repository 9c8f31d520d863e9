//! The runner: the one place that computes stage keys' cache status, reads and writes
//! the store, and times stages. Stage functions themselves are pure.

use std::time::Instant;

use super::key::StageKey;
use super::progress::Progress;
pub use super::progress::StageRecord;
use super::store::{Artifacts, Lookup, Store};

/// A stage that failed: which stage, which point, and the message.
#[derive(Debug)]
pub struct StageError {
    pub stage: String,
    pub point: Option<usize>,
    pub message: String,
}

impl std::fmt::Display for StageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.point {
            Some(p) => write!(
                f,
                "stage `{}` failed at sweep point {p}: {}",
                self.stage, self.message
            ),
            None => write!(f, "stage `{}` failed: {}", self.stage, self.message),
        }
    }
}

pub struct Runner<'a> {
    store: &'a Store,
    pub records: Vec<StageRecord>,
    pub warnings: Vec<String>,
    progress: &'a Progress,
}

impl<'a> Runner<'a> {
    pub fn new(store: &'a Store, progress: &'a Progress) -> Self {
        Runner {
            store,
            records: Vec::new(),
            warnings: Vec::new(),
            progress,
        }
    }

    pub fn progress(&self) -> &Progress {
        self.progress
    }

    /// Return the cached outputs of `key` decoded by `decode`, or compute them (the value
    /// and its artifacts), store the artifacts and return the value as computed — a fresh
    /// result is never decoded back. An entry that fails verification or decoding is
    /// recomputed.
    pub fn run<T>(
        &mut self,
        stage: &str,
        point: Option<usize>,
        key: StageKey,
        compute: impl FnOnce(&Progress) -> Result<(T, Artifacts), String>,
        decode: impl Fn(&Artifacts) -> Result<T, String>,
    ) -> Result<(T, f64), StageError> {
        let started = Instant::now();
        let problem = match self.store.get(&key) {
            Lookup::Hit(artifacts) => match decode(&artifacts) {
                Ok(value) => {
                    let cost = artifacts.compute_seconds;
                    self.finish(stage, point, key, true, started, cost);
                    return Ok((value, cost));
                }
                Err(why) => Some(format!("unreadable content ({why})")),
            },
            Lookup::Miss => None,
            Lookup::Corrupt(why) => Some(why),
        };
        if let Some(why) = problem {
            let message = format!("cache entry of `{stage}` is corrupt ({why}); recomputing");
            self.progress.warn(&message);
            self.warnings.push(message);
        }
        let fail = |message| StageError {
            stage: stage.to_string(),
            point,
            message,
        };
        self.progress.stage_started(stage, point);
        let (value, mut artifacts) = compute(self.progress).map_err(fail)?;
        artifacts.compute_seconds = started.elapsed().as_secs_f64();
        if let Err(e) = self.store.put(stage, &key, &artifacts) {
            let message = format!(
                "could not write the cache entry of `{stage}` ({e}); continuing without it"
            );
            self.progress.warn(&message);
            self.warnings.push(message);
        }
        self.finish(stage, point, key, false, started, artifacts.compute_seconds);
        Ok((value, artifacts.compute_seconds))
    }

    fn finish(
        &mut self,
        stage: &str,
        point: Option<usize>,
        key: StageKey,
        hit: bool,
        started: Instant,
        compute_seconds: f64,
    ) {
        let record = StageRecord {
            stage: stage.to_string(),
            point,
            key: key.hex(),
            hit,
            seconds: started.elapsed().as_secs_f64(),
            compute_seconds,
        };
        self.progress.stage_finished(&record);
        self.records.push(record);
    }
}
