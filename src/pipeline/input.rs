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
fn anonymous(particle: &Particle) -> Particle {
    Particle {
        name: String::new(),
        material: String::new(),
        ..particle.clone()
    }
}

/// The scene reduced to what a stage may read: no point, no variables, no names; the
/// measurements, bed, seed, contact and experiment given by the caller.
fn reduced(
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
        bed,
        experiment,
        measures,
    }
}

/// The normal collision's contact: normal law and damping only (the 1-D equation has no
/// tangential, rolling or twisting part).
fn normal_only(scene: &Scene, damping: bool) -> ContactSpec {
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

/// The 1-D collision scene of `restitution` (over `speeds`), `critical_velocity` and
/// `solver_accuracy` (no speeds). The same physics gives the same key whichever
/// experiment asked for it (a percolation scene's v_cr shares the collision scene's).
pub fn collision(scene: &Scene, speeds: Vec<f64>) -> StageInput {
    StageInput::Collision(reduced(
        scene,
        normal_only(scene, true),
        Experiment::Collision { speeds },
        None,
        0,
        Vec::new(),
    ))
}

/// `solver_accuracy`: Hertz at this scene's e_n and E (the law is not read).
pub fn solver_accuracy(scene: &Scene) -> StageInput {
    let mut contact = normal_only(scene, true);
    contact.normal = crate::scene::NormalSpec::Hertz;
    StageInput::Collision(reduced(
        scene,
        contact,
        Experiment::Collision { speeds: Vec::new() },
        None,
        0,
        Vec::new(),
    ))
}

/// `force_curve`: the undamped law at the requested overlaps (`measure` is the scene's
/// `force_curve`).
pub fn force_curve(scene: &Scene, measure: &Measure) -> StageInput {
    StageInput::Collision(reduced(
        scene,
        normal_only(scene, false),
        Experiment::Collision { speeds: Vec::new() },
        None,
        0,
        vec![measure.clone()],
    ))
}

/// The bed stage. `None` if the scene declares no bed.
pub fn bed(scene: &Scene) -> Option<StageInput> {
    Some(StageInput::Bed(BedInput {
        spec: scene.bed.clone()?,
        diameter: scene.large.diameter,
        seed: scene.seed,
    }))
}

/// The pair stage: the scene's physics and which of `trajectory` / `outcome` it records.
pub fn pair(scene: &Scene) -> StageInput {
    // Which of them is recorded, not how it is exported (files written on assembly).
    let measures = scene
        .measures
        .iter()
        .filter(|m| {
            m.is(crate::measure::trajectory::ROW.name) || m.is(crate::measure::outcome::ROW.name)
        })
        .map(Measure::without_exports)
        .collect();
    StageInput::Pair(reduced(
        scene,
        scene.contact.clone(),
        scene.experiment.clone(),
        None,
        0,
        measures,
    ))
}

/// The measurements that `trapping_probability` needs, at their registry defaults
/// ([`crate::dsl::defaults::measure`]) when the file does not declare them.
pub fn implied_measures(scene: &Scene) -> Vec<Measure> {
    let mut measures = scene.measures.clone();
    let trapping_probability = crate::measure::trapping_probability::ROW.name;
    if measures.iter().any(|m| m.is(trapping_probability)) {
        for needed in ["collisions", "horizontal_velocity", "trap_depth"] {
            if !measures.iter().any(|m| m.keyword() == needed) {
                measures.push(crate::dsl::defaults::measure(needed, &scene.scales));
            }
        }
    }
    // trapping_probability reads the other measurements' outputs, so it comes last.
    measures.sort_by_key(|m| m.is(trapping_probability));
    measures
}

/// What the engine records for the scene's measurements, the implied ones included (those
/// `trapping_probability` reads: `collisions`, `horizontal_velocity`), so that a measurement
/// asks only for itself.
pub fn recording(scene: &Scene) -> Recording {
    let mut implied = scene.clone();
    implied.measures = implied_measures(scene);
    Recording::of(&implied, &EngineSettings::default())
}

/// The percolation engine stage.
pub fn percolation(scene: &Scene) -> StageInput {
    StageInput::Percolation(Box::new(PercolationInput {
        recording: recording(scene),
        settings: EngineSettings::default(),
        constants: EngineConstants::CURRENT,
        scene: reduced(
            scene,
            scene.contact.clone(),
            scene.experiment.clone(),
            scene.bed.clone(),
            scene.seed,
            Vec::new(),
        ),
    }))
}

/// z0 of the scene in d_l: its `trap_depth { below }`, else [`crate::scene::DEFAULT_Z0_DL`].
pub fn z0_dl(scene: &Scene) -> f64 {
    scene.z0_dl()
}

/// A percolation measurement stage.
pub fn measure(scene: &Scene, measure: Measure) -> StageInput {
    let dt = scene.experiment.dt().unwrap_or(0.0);
    // Exports are written on assembly: not part of the measurement's input.
    let measure = measure.without_exports();
    StageInput::Measure(MeasureInput {
        measure,
        d_l: scene.scales.d_l,
        z0_dl: z0_dl(scene),
        dt,
    })
}
