//! `measure restitution`: effective restitution e_eff(v0) of the head-on normal collision
//! (docs/physics.md §3, §12), solved with the two-body reduced mass (§14.2).

use crate::spec::{MeasureRow};
use rayon::prelude::*;

use super::MeasureOutput;
use crate::physics::collision::NormalCollision;
use crate::scene::{Experiment, Scene};
use crate::tables::Table;
use crate::tables::schema::restitution as rest;

/// Its row in the language (`percolate list`).
pub const ROW: MeasureRow = MeasureRow {
    name: "restitution",
    experiment: "collision",
    params: &[],
    doc: "e_eff against impact speed",
};

pub fn restitution(scene: &Scene) -> MeasureOutput {
    let speeds: &[f64] = match &scene.experiment {
        Experiment::Collision { speeds } => speeds,
        _ => &[],
    };
    let collision = NormalCollision::from_scene(scene);
    // Independent solves: parallel, collected in speed order (deterministic).
    let solutions: Vec<_> = speeds.par_iter().map(|&v0| collision.solve(v0)).collect();
    let v_g = scene.scales.v_g;
    let table = Table::new()
        .f64(rest::V0_MS, solutions.iter().map(|s| s.v0).collect())
        .f64(rest::V0_VG, solutions.iter().map(|s| s.v0 / v_g).collect())
        .f64(rest::E_EFF, solutions.iter().map(|s| s.e_eff).collect())
        .bool(rest::STUCK, solutions.iter().map(|s| s.stuck).collect())
        // Null for a fine that sticks: its contact never ends (docs/outputs.md, "Tables": no NaN).
        .opt_f64(
            rest::CONTACT_TIME_S,
            solutions
                .iter()
                .map(|s| Some(s.contact_time).filter(|t| t.is_finite()))
                .collect(),
        )
        .f64(
            rest::MAX_OVERLAP_M,
            solutions.iter().map(|s| s.max_overlap).collect(),
        )
        .u64(
            rest::SOLVER_STEPS,
            solutions.iter().map(|s| s.steps as u64).collect(),
        );
    MeasureOutput {
        tables: vec![(rest::TABLE.into(), table)],
        scalars: vec![],
    }
}
