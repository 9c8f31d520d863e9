//! The runner: the one place that computes stage keys' cache status, reads and writes
//! the store, and times stages. Stage functions themselves are pure.

use serde::Serialize;
use std::time::Instant;

use super::key::StageKey;
use super::progress::Progress;
use super::store::{Artifacts, Lookup, Store};

/// One line of `run.json` (and of the terminal summary).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StageRecord {
    pub stage: String,
    pub point: Option<usize>,
    pub key: String,
    pub hit: bool,
    /// Seconds spent in this run (reading the cache on a hit, computing on a miss).
    pub seconds: f64,
}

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

    /// Return the cached outputs of `key`, or compute, store and return them.
    pub fn run(
        &mut self,
        stage: &str,
        point: Option<usize>,
        key: StageKey,
        compute: impl FnOnce(&Progress) -> Result<Artifacts, String>,
    ) -> Result<Artifacts, StageError> {
        let started = Instant::now();
        match self.store.get(&key) {
            Lookup::Hit(artifacts) => {
                self.finish(stage, point, key, true, started);
                return Ok(artifacts);
            }
            Lookup::Miss => {}
            Lookup::Corrupt(why) => {
                let message = format!("cache entry of `{stage}` is corrupt ({why}); recomputing");
                self.progress.warn(&message);
                self.warnings.push(message);
            }
        }
        self.progress.stage_started(stage, point);
        let mut artifacts = compute(self.progress).map_err(|message| StageError {
            stage: stage.to_string(),
            point,
            message,
        })?;
        artifacts.compute_seconds = started.elapsed().as_secs_f64();
        if let Err(e) = self.store.put(stage, &key, &artifacts) {
            let message = format!(
                "could not write the cache entry of `{stage}` ({e}); continuing without it"
            );
            self.progress.warn(&message);
            self.warnings.push(message);
        }
        self.finish(stage, point, key, false, started);
        Ok(artifacts)
    }

    fn finish(
        &mut self,
        stage: &str,
        point: Option<usize>,
        key: StageKey,
        hit: bool,
        started: Instant,
    ) {
        let record = StageRecord {
            stage: stage.to_string(),
            point,
            key: key.hex(),
            hit,
            seconds: started.elapsed().as_secs_f64(),
        };
        self.progress.stage_finished(&record);
        self.records.push(record);
    }
}
