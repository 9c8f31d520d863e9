//! The stages a scene can need, with their code versions and the scene parts they read.
//!
//! Bump a stage's `version` whenever its algorithm or output format changes: the key changes
//! and old cache entries are simply never read again.

use crate::scene::{Experiment, Measure, Scene};

use super::key::StageKey;

/// A kind of stage. Only the stages that a scene's measurements need are planned.
#[derive(Clone, Debug, PartialEq)]
pub enum StageKind {
    /// e_eff against v0 from the 1-D normal-collision equation.
    Restitution,
    /// v_cr by bracketing and bisection of the 1-D equation.
    CriticalVelocity,
    /// The static normal force law over the requested overlaps.
    ForceCurve,
    /// The 1-D solver's cost against its error (report only).
    SolverAccuracy,
}

impl StageKind {
    pub fn name(&self) -> &'static str {
        match self {
            StageKind::Restitution => "restitution",
            StageKind::CriticalVelocity => "critical_velocity",
            StageKind::ForceCurve => "force_curve",
            StageKind::SolverAccuracy => "solver_accuracy",
        }
    }

    /// Code version: bump when the stage's algorithm or output changes.
    pub fn version(&self) -> u32 {
        match self {
            StageKind::Restitution => 1,
            StageKind::CriticalVelocity => 1,
            StageKind::ForceCurve => 1,
            StageKind::SolverAccuracy => 1,
        }
    }

    /// The key: name, version, the canonical scene parts this stage reads, input keys.
    pub fn key(&self, scene: &Scene, inputs: &[StageKey]) -> StageKey {
        let builder = StageKey::builder(self.name(), self.version())
            .value("large", &scene.large)
            .value("fine", &scene.fine)
            .value("scales", &scene.scales);
        let builder = match self {
            StageKind::Restitution => builder
                .value("normal", &scene.contact.normal)
                .value("damping", &scene.contact.damping)
                .value("speeds", collision_speeds(scene)),
            StageKind::CriticalVelocity => builder
                .value("normal", &scene.contact.normal)
                .value("damping", &scene.contact.damping),
            StageKind::ForceCurve => {
                let overlaps = scene.measures.iter().find_map(|m| match m {
                    Measure::ForceCurve { overlaps } => Some(overlaps),
                    _ => None,
                });
                builder.value("normal", &scene.contact.normal).value("overlaps", &overlaps)
            }
            StageKind::SolverAccuracy => builder.value("damping", &scene.contact.damping),
        };
        inputs.iter().fold(builder, |b, k| b.input(k)).finish()
    }
}

fn collision_speeds(scene: &Scene) -> &[f64] {
    match &scene.experiment {
        Experiment::Collision { speeds } => speeds,
        _ => &[],
    }
}

/// One planned stage of one sweep point.
#[derive(Clone, Debug)]
pub struct PlannedStage {
    pub kind: StageKind,
    pub point: usize,
    pub key: StageKey,
}

/// The stages of one scene, in dependency order.
pub fn plan_scene(scene: &Scene) -> Vec<PlannedStage> {
    let mut kinds = Vec::new();
    if let Experiment::Collision { .. } = scene.experiment {
        for measure in &scene.measures {
            match measure {
                Measure::Restitution => kinds.push(StageKind::Restitution),
                Measure::CriticalVelocity => kinds.push(StageKind::CriticalVelocity),
                Measure::ForceCurve { .. } => kinds.push(StageKind::ForceCurve),
                _ => {}
            }
        }
        if kinds.iter().any(|k| matches!(k, StageKind::Restitution | StageKind::CriticalVelocity)) {
            kinds.push(StageKind::SolverAccuracy);
        }
    }
    kinds
        .into_iter()
        .map(|kind| PlannedStage { key: kind.key(scene, &[]), kind, point: scene.point })
        .collect()
}
