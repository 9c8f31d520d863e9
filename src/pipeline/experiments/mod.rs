//! Each experiment's run, one file per experiment: the stages it plans, their inputs and the
//! compute functions of its own stages (the measurements' computes are their files'). What
//! the experiment accepts and checks is its file under `src/experiment/`.

pub mod collision;
pub mod pair;
pub mod percolation;

use crate::scene::{Experiment, Scene};

use super::stage::{Plan, PlannedStage};

impl Plan {
    /// Plan every point of `scenes`.
    pub fn of(scenes: &[Scene]) -> Plan {
        let mut plan = Plan::default();
        for scene in scenes {
            plan.add_scene(scene);
        }
        plan
    }

    /// Append the stages of one scene, in dependency order: its experiment's.
    pub fn add_scene(&mut self, scene: &Scene) {
        match &scene.experiment {
            Experiment::Collision { .. } => collision::plan(self, scene),
            Experiment::Pair { .. } => pair::plan(self, scene),
            Experiment::Percolation { .. } => percolation::plan(self, scene),
        }
    }
}

/// The stages of one scene, in dependency order.
pub fn plan_scene(scene: &Scene) -> Vec<PlannedStage> {
    let mut plan = Plan::default();
    plan.add_scene(scene);
    plan.stages
}
