//! The read-only constants of a percolation run that every fine's simulation and its error
//! diagnosis share (a leaf, so that `simulate` and `error` do not import each other).

use super::EngineSettings;
use crate::engine::grid::BedGrid;
use crate::engine::step::StepParams;
use crate::physics::contact::ContactLaw;
use std::sync::atomic::AtomicBool;

/// Read-only constants of the run, shared by all fines.
pub(super) struct Context<'a, L: ContactLaw> {
    pub law: &'a L,
    pub grid: &'a BedGrid,
    pub params: StepParams,
    pub settings: &'a EngineSettings,
    pub seed: u64,
    pub box_xy: [f64; 2],
    pub z_release: f64,
    /// Velocity of the fines at release, m/s: at rest relative to the bed, so the bed's
    /// mean velocity at t = 0 (zero for a static bed and for the frame of a vibration).
    pub release_velocity: glam::DVec3,
    pub top: f64,
    pub bottom: f64,
    pub steps: u64,
    pub until: f64,
    pub window_steps: u64,
    /// The frame gravity, piece by piece (constant for a static bed).
    pub forcing: super::motion::Forcing,
    /// Retire fines that come to rest: asked for, and the bed never moves (a moving bed
    /// can release a resting fine again).
    pub retire: bool,
    pub rest_radius: f64,
    pub blow_up_overlap: f64,
    /// Set when some fine failed: the others stop early instead of finishing a doomed run.
    pub abort: AtomicBool,
}
