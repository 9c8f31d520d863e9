//! `measure trajectory`: the sampled motion of the fine of a pair experiment (docs/physics.md §10).
//! The pair stage records it (`crate::pipeline::experiments::pair`) and writes its particle files
//! on assembly; this file declares it.

use crate::spec::{EXPORT, MeasureRow};

/// Its row in the language (`percolate list`).
pub const ROW: MeasureRow = MeasureRow {
    name: "trajectory",
    experiment: "pair",
    params: &[EXPORT],
    doc: "sampled motion of the fine",
};

/// The particle files of `measure trajectory { export }`.
pub fn exports(measure: &crate::scene::Measure) -> &[crate::scene::Export] {
    measure.exports("export")
}
