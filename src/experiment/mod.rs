//! The experiments a scenario can declare: each file holds its block's row (keys, which keys
//! name the particles, whether it runs in a bed), builds the scene's [`Experiment`] from the
//! checked keys and checks it against its scene. [`ROWS`] is the one list the checker, the
//! grammar's block names and `percolate list` read.
//!
//! What an experiment runs is the pipeline's: its stages are planned in
//! `pipeline::experiments` and its report is built in `report` (docs/extending.md).

pub mod collision;
pub mod pair;
pub mod percolation;

use crate::spec::{ExperimentRow, Key, Kind, Range, key, with_default};
use crate::units::TIME;

/// Every experiment, in listing order.
pub const ROWS: &[&ExperimentRow] = &[&collision::ROW, &pair::ROW, &percolation::ROW];

/// The experiment `keyword`'s row.
pub fn row(keyword: &str) -> Option<&'static ExperimentRow> {
    ROWS.iter().copied().find(|r| r.block.keyword == keyword)
}

/// Time steps and durations, up to ~4 months simulated.
const TIME_STEP: Range = Range::above(0.0, 1e7);
const DURATION: Range = Range::above(0.0, 1e7);

/// `dt` of the time-stepped experiments.
const DT: Key = key(
    "dt",
    Kind::Quantity(TIME),
    TIME_STEP,
    "time step, e.g. `0.1 t_c`",
);
/// `until` of the time-stepped experiments.
const UNTIL: Key = key("until", Kind::Quantity(TIME), DURATION, "simulated time");
/// The integrator of the time-stepped experiments (`adaptive(tolerance = …)` is read by the
/// checker with its own parameter row).
const INTEGRATOR: Key = with_default(
    "integrator",
    Kind::Choice(&["adaptive", "synchronized", "standard"]),
    "adaptive",
    Range::ANY,
    "time integration: `adaptive` or `adaptive(tolerance = 1e-4)` (per-fine sub-steps, \
     error per impact ≈ tolerance), or the paper's fixed-step velocity Verlet, \
     `synchronized` (§7.2) or `standard` (§7.1)",
);

/// `dt > until`: the run would be a single step past its end.
fn step_longer_than_run(dt: f64, until: f64) -> Option<(&'static str, String)> {
    (dt > until).then(|| {
        (
            "dt",
            format!(
                "dt = {dt:.4e} s is longer than `until` = {until:.4e} s: the run would be a \
                 single step past its end; use dt ≤ until (e.g. `dt = 0.1 t_c`)"
            ),
        )
    })
}
