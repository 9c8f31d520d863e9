//! Measurements: each turns physics or engine output into tables and summary scalars.
//! One file per measurement; every one returns a plain [`MeasureOutput`].

pub mod collisions;
pub mod contact_fraction;
pub mod critical_velocity;
pub mod energy;
pub mod force_curve;
pub mod horizontal_velocity;
pub mod positions;
pub mod recording;
pub mod restitution;
pub mod trap_depth;
pub mod trapping_probability;

use crate::tables::Table;

/// A scalar result for `summary.parquet` (one column per name).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Scalar {
    Number(f64),
    Text(String),
}

/// What a measurement produces for one sweep point.
#[derive(Clone, Debug, Default)]
pub struct MeasureOutput {
    /// Named tables, e.g. `("restitution", …)`; rows carry a `point` column.
    pub tables: Vec<(String, Table)>,
    /// Summary scalars in column order, e.g. `("v_cr_ms", …)`.
    pub scalars: Vec<(String, Scalar)>,
}
