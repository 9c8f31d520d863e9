//! `measure outcome`: how a pair experiment ends, rebound, stick, slide_trap or slide_detach
//! (docs/physics.md §10). The pair stage classifies it (`crate::pipeline::experiments::pair`);
//! this file declares it.

use crate::spec::{MeasureRow};

/// Its row in the language (`percolate list`).
pub const ROW: MeasureRow = MeasureRow {
    name: "outcome",
    experiment: "pair",
    params: &[],
    doc: "rebound, stick, slide_trap or slide_detach",
};
