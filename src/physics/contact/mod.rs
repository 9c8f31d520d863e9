//! Contact mechanics between a fine and a fixed large sphere, LAMMPS `pair_style granular`
//! style: five slots (normal, damping, tangential, rolling, twisting), one small file per
//! sub-model, each behind its slot's trait (see the slot folders).
//!
//! The engine never sees the slots. The checker's [`ContactSpec`](crate::scene::ContactSpec)
//! is turned once per scene into a frozen, monomorphised [`ContactLaw`] and handed to the
//! engine through [`ContactVisitor`], so the inner loop never asks "is rolling enabled?",
//! and a contact's [`ContactLaw::History`] holds only what its declared sub-models need.

use glam::DVec3;

/// Kinematics of one fine–sphere contact at one step (docs/physics.md §0, §7.2).
/// The large sphere j is fixed (v_j = ω_j = 0).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// Overlap δ = R_i + R_j − |x_ij| at t+Δt (negative when apart).
    pub overlap: f64,
    /// Unit normal from the sphere to the fine at t+Δt.
    pub n_full: DVec3,
    /// Unit normal at the velocities' time level: `normalize(x_ij − Δt/2 v_ij)` for the
    /// synchronized Verlet (§7.2), equal to `n_full` for the standard ordering (§7.1).
    pub n_half: DVec3,
    /// Fine velocity (relative velocity, the sphere is fixed).
    pub velocity: DVec3,
    /// Fine angular velocity.
    pub angular_velocity: DVec3,
    /// Time step Δt.
    pub dt: f64,
}

/// What a contact applies to the fine at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactOutput {
    /// Total force on the fine, N.
    pub force: DVec3,
    /// Total torque on the fine about its centre, N m.
    pub torque: DVec3,
    /// Scalar normal force F_n (elastic + cohesive + damping), positive = repulsive.
    pub normal_force: f64,
    /// Normal dashpot η_n of this step, N s/m: the force holds `−η_n v_n n`, which the
    /// adaptive integrator treats implicitly in v_n.
    pub normal_damping: f64,
    /// Rolling dashpot in the torque, N m s: the torque holds `−b (ω − (ω·n) n)` with
    /// `b = γ_r r_eff²` (§5, 0 at the cap), which the adaptive integrator treats implicitly
    /// in ω.
    pub rolling_damping: f64,
}

/// A frozen, specialised contact model for one scene.
pub trait ContactLaw: Send + Sync + Clone + std::fmt::Debug {
    /// Per-contact history; `()` parts for absent sub-models cost nothing.
    type History: Copy + Default + Send + Sync + std::fmt::Debug + PartialEq;

    /// Whether the normal dashpot is present (its [`damping::DampingModel::DAMPED`]).
    const DAMPED: bool;

    /// Does a contact exist at this overlap? `existing` = it existed at the previous step
    /// (JKR persists down to δ = −δ_c; Hertz and DMT need δ > 0).
    fn touching(&self, overlap: f64, existing: bool) -> bool;

    /// The most negative overlap at which an existing contact can persist (δ_c for JKR,
    /// 0 otherwise), m. The neighbour search must find spheres this far away.
    fn reach(&self) -> f64;

    /// Force and torque on the fine; updates the history (§4–§7.2).
    fn compute(&self, kinematics: &Kinematics, history: &mut Self::History) -> ContactOutput;

    /// True when the sliding and rolling springs of the history are below their Coulomb caps
    /// by the relative `margin` (docs/physics.md §14.5: a stuck contact cannot creep). Twisting is
    /// not part of it: twist cannot move the fine (see the frozen law's implementation).
    fn below_caps(&self, kinematics: &Kinematics, history: &Self::History, margin: f64) -> bool;

    /// Time scale of a contact entered at normal speed `speed` by a fine of mass `mass`
    /// (see [`normal::NormalModel::contact_time`]), s.
    fn contact_time(&self, speed: f64, mass: f64) -> f64;

    /// Normal dashpot potential `G(δ) = ∫_0^δ η_n`, N s: the impulse from δ₀ to δ₁ is
    /// `G(δ₁) − G(δ₀)` (see [`damping::DampingModel::potential`]).
    fn damping_potential(&self, overlap: f64) -> f64;

    /// `(G(δ), η_n(δ))` at one overlap (the adaptive integrator's Newton iteration for its
    /// symmetric drift).
    fn damping_potential_and_coefficient(&self, overlap: f64) -> (f64, f64);

    /// Normal dashpot η_n at `overlap`, N s/m: the derivative of
    /// [`Self::damping_potential`].
    fn damping_coefficient(&self, overlap: f64) -> f64;
}

/// Receives the scene's contact law as a concrete type (the one generic dispatch point).
pub trait ContactVisitor {
    type Output;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Self::Output;
}

pub mod damping;
mod frozen;
pub mod normal;
pub mod rolling;
pub mod slot;
pub mod tangential;
pub mod twisting;

pub use frozen::{ContactHistory, FrozenLaw, visit_contact_law};
