//! A scenario run the way `percolate run` runs it, for the tests that check a measurement's
//! published tables: its stages through a fresh cache, then its tables and report.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use percolate::pipeline::{self, Progress, Store};
use percolate::scene::Scenario;
use percolate::tables::{Table, read_parquet};

/// An empty folder `group/tag` under the test target's temporary folder.
pub fn temp_dir(group: &str, tag: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(tag);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `scenario` through its stages (cache `dir/cache`) and the report into `dir/out`.
pub fn run(dir: &Path, scenario: &Scenario) -> PathBuf {
    let store = Store::new(dir.join("cache"));
    let stages = pipeline::run_stages(scenario, &store, &Progress::silent())
        .unwrap_or_else(|e| panic!("{e}"));
    let out = dir.join("out");
    percolate::report::write_outputs(scenario, &stages.outputs, &stages.records, &out)
        .unwrap_or_else(|e| panic!("{e}"));
    out
}

/// The published table `name` of a run's output folder.
pub fn read(out: &Path, name: &str) -> Table {
    read_parquet(&out.join(format!("{name}.parquet"))).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A numeric column (floats or counts) as f64.
pub fn numbers(t: &Table, name: &str) -> Vec<f64> {
    percolate::report::context::numbers(t, name).unwrap_or_else(|| panic!("column {name}"))
}
