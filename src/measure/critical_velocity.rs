//! `measure critical_velocity`: v_cr, the smallest head-on impact speed that rebounds
//! (docs/physics.md §12), in m/s and in units of v_g = √(g d_l).

use crate::spec::{MeasureRow};
use super::{MeasureOutput, Scalar};
use crate::physics::collision::NormalCollision;
use crate::scene::Scene;
use crate::tables::schema;

/// Its row in the language (`percolate list`).
pub const ROW: MeasureRow = MeasureRow {
    name: "critical_velocity",
    experiment: "collision",
    params: &[],
    doc: "v_cr, the smallest speed that rebounds",
};

pub fn critical_velocity(scene: &Scene) -> MeasureOutput {
    let v_cr = NormalCollision::from_scene(scene).critical_velocity().v_cr;
    MeasureOutput {
        tables: vec![],
        scalars: vec![
            (schema::summary::V_CR_MS.into(), Scalar::Number(v_cr)),
            (
                schema::summary::V_CR_VG.into(),
                Scalar::Number(v_cr / scene.scales.v_g),
            ),
        ],
    }
}
