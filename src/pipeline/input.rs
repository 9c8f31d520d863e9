//! Stage inputs: exactly what each stage function receives, built once from the scene.
//!
//! The stage key is the canonical hash of this value ([`super::key::StageKey::of`]) and the
//! stage function is handed this value and nothing else — not the scene — so nothing a
//! stage reads can escape its key. A stage input holds nothing that depends on where it is
//! used: no sweep-point index, no variable names, no particle or material names, no
//! scenario name. The runner attaches the point when it assembles tables.

use serde::Serialize;

use crate::engine::percolation::{EngineConstants, EngineSettings};
use crate::measure::recording::Recording;
use crate::scene::{BedSpec, ContactSpec, Experiment, Measure, Particle, Scene};

/// What one stage receives.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum StageInput {
    /// `restitution`, `critical_velocity`, `force_curve`, `solver_accuracy`: the 1-D
    /// normal collision (and the static force law) of a physics-only scene.
    Collision(Scene),
    /// The static bed.
    Bed(BedInput),
    /// One fine dropped onto one fixed sphere.
    Pair(Scene),
    /// The percolation engine run (boxed: its recording requests are the largest input; a
    /// box serializes as its content, so the key is the same).
    Percolation(Box<PercolationInput>),
    /// A percolation measurement over the engine's tables.
    Measure(MeasureInput),
}

/// The bed stage's input: its block, the large diameter and the seed (growth), the
/// diameter in the frame of its statistics.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BedInput {
    pub spec: BedSpec,
    /// Large sphere diameter, m (= d_l).
    pub diameter: f64,
    pub seed: u64,
}

/// The engine stage's input: the physics-only scene (its `measures` emptied) and the
/// records the declared measurements need.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PercolationInput {
    pub scene: Scene,
    pub recording: Recording,
    /// The engine's switches and constants as this build runs them (keyed, so that a change
    /// of either recomputes the runs).
    pub settings: EngineSettings,
    pub constants: EngineConstants,
}

/// A percolation measurement's input: its parameters and the few scene numbers it reads.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MeasureInput {
    pub measure: Measure,
    /// d_l, m: the frame of the engine's tables.
    pub d_l: f64,
    /// z0 in d_l (from `trap_depth { below }`, default [`crate::scene::DEFAULT_Z0_DL`]).
    pub z0_dl: f64,
    /// The engine's time step, s (the collision debounce is 10 dt).
    pub dt: f64,
}

/// A particle without its file names (renaming a block changes no result).
pub(super) fn anonymous(particle: &Particle) -> Particle {
    Particle {
        name: String::new(),
        material: String::new(),
        ..particle.clone()
    }
}

/// The scene reduced to what a stage may read: no point, no variables, no names; the
/// measurements, bed, seed, contact and experiment given by the caller.
pub(super) fn reduced(
    scene: &Scene,
    contact: ContactSpec,
    experiment: Experiment,
    bed: Option<BedSpec>,
    seed: u64,
    measures: Vec<Measure>,
) -> Scene {
    Scene {
        point: 0,
        seed,
        variables: Vec::new(),
        scales: scene.scales,
        large: anonymous(&scene.large),
        fine: anonymous(&scene.fine),
        contact,
        // The motion belongs to the bed: a stage without the bed does not see it.
        motion: if bed.is_some() {
            scene.motion
        } else {
            crate::scene::Motion::Static
        },
        bed,
        experiment,
        measures,
    }
}

/// The normal collision's contact: normal law and damping only (the 1-D equation has no
/// tangential, rolling or twisting part).
pub(super) fn normal_only(scene: &Scene, damping: bool) -> ContactSpec {
    ContactSpec {
        normal: scene.contact.normal.clone(),
        damping: if damping {
            scene.contact.damping.clone()
        } else {
            None
        },
        tangential: None,
        rolling: None,
        twisting: None,
    }
}
