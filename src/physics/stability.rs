//! The largest time step the fixed-step schemes resolve: checked with the scene,
//! before any work.

use crate::physics::contact::normal::{AnyNormal, NormalModel};
use crate::physics::params::PairConstants;
use crate::scene::{Integrator, Scene};

/// Largest Δt of `synchronized` and `standard`, in contact time scales: velocity Verlet
/// resolves a Hertz impact with ≳ 3 steps per contact (at 0.4 t_c the bench's paper point
/// blows up with 5 % d_f overlaps).
pub const MAX_DT_CONTACT_TIMES: f64 = 0.3;

/// Shortest contact time scale of the scene: the Hertz contact time at v_g, or of the
/// cohesive well when cohesion is stronger (see [`NormalModel::contact_time`]), s.
pub fn contact_time_scale(scene: &Scene) -> f64 {
    let c = PairConstants::new(&scene.large, &scene.fine);
    AnyNormal::new(&scene.contact.normal, &c).contact_time(scene.scales.v_g, c.fine_mass)
}

/// An error message when the experiment's dt exceeds the largest safe step of its fixed-step
/// scheme; `None` when it is safe, or for the adaptive scheme (its sub-steps are its own, Δt
/// is only the grid of samples and rest windows).
pub fn time_step_error(scene: &Scene) -> Option<String> {
    let (dt, integrator) = (scene.experiment.dt()?, scene.experiment.integrator()?);
    if matches!(integrator, Integrator::Adaptive { .. }) {
        return None;
    }
    let tau = contact_time_scale(scene);
    let safe = MAX_DT_CONTACT_TIMES * tau;
    (dt > safe).then(|| {
        format!(
            "dt = {dt:.4e} s is above the largest safe step of the fixed-step scheme, \
             {safe:.4e} s = {MAX_DT_CONTACT_TIMES} × the contact time {tau:.4e} s \
             (t_c = {:.4e} s): contacts would not be resolved and fines could pass through \
             spheres; use dt ≤ {safe:.3e} s (e.g. `dt = 0.1 t_c`) or `integrator = adaptive`",
            scene.scales.t_c
        )
    })
}
