//! Constant directional torque rolling resistance (Ai et al. 2011, model A; docs/physics.md §5.1).

use crate::spec::{Build, FRICTION, Kind, ModelRow, key};
use crate::units::{DIMENSIONLESS};
use super::RollingModel;
use crate::physics::contact::slot::{FromSpec, SlotInput};
use crate::physics::params::PairConstants;
use crate::scene::RollingSpec;
use glam::DVec3;

/// Pseudo-force of model A, `F_r = −μ_r F_n0 v̂_roll`, so that the torque `r_eff n × F_r`
/// is `M_r = −μ_r r_eff F_n0 ω̂_⊥` (Ai et al. 2011 eq. 4, with ω_rel's rolling part
/// `ω_⊥ = n × v_roll / r_eff`; its twist is the twisting slot's). Regularised at ω → 0:
/// the magnitude is at most `I_f |ω_⊥| / (r_eff Δt)`, the torque that stops the rolling in
/// one step, so that the torque never reverses ω_⊥ on its own and a stopped fine stays at
/// rest instead of chattering (docs/physics.md §5.1).
#[inline]
pub fn constant_rolling_force(
    friction: f64,
    cap_force: f64,
    rolling_velocity: DVec3,
    inertia: f64,
    effective_radius: f64,
    dt: f64,
) -> DVec3 {
    let speed = rolling_velocity.length();
    if speed == 0.0 {
        return DVec3::ZERO;
    }
    // |ω_⊥| = |v_roll| / r_eff; the stopping torque I |ω_⊥| / Δt over the lever r_eff.
    let stopping = inertia * speed / (effective_radius * effective_radius * dt);
    let magnitude = (friction * cap_force).min(stopping);
    -magnitude / speed * rolling_velocity
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "constant",
    build: Build::Rolling(|a| RollingSpec::Constant {
        friction: a.number("friction"),
    }),
    params: &[key(
        "friction",
        Kind::Quantity(DIMENSIONLESS),
        FRICTION,
        "rolling friction μ_r",
    )],
    one_of: &[],
    positional: false,
    doc: "constant directional torque μ_r r_eff F_n0 (Ai et al. 2011 model A, §5.1)",
};

/// `constant(friction = μ_r)`: constant directional rolling torque μ_r r_eff F_n0, no history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constant {
    /// μ_r.
    pub friction: f64,
    /// I_f, kg m² (the regularisation).
    pub inertia: f64,
    /// r_eff, m.
    pub effective_radius: f64,
}

impl FromSpec<RollingSpec> for Constant {
    fn freeze(spec: &RollingSpec, c: &PairConstants) -> Self {
        let RollingSpec::Constant { friction } = *spec else {
            unreachable!("the rolling dispatch hands each model its own spec")
        };
        Constant {
            friction,
            inertia: c.fine_inertia,
            effective_radius: c.effective_radius,
        }
    }
}

impl RollingModel for Constant {
    type History = ();

    #[inline]
    fn pseudo_force(&self, input: &SlotInput, _: &mut ()) -> DVec3 {
        constant_rolling_force(
            self.friction,
            input.cap_force,
            input.rolling_velocity,
            self.inertia,
            self.effective_radius,
            input.dt,
        )
    }

    /// At or below its cap: the regularised torque is below μ_r F_n0 only while it is
    /// stopping the rolling, i.e. when the fine (nearly) rests.
    #[inline]
    fn below_cap(&self, input: &SlotInput, _: &(), margin: f64) -> bool {
        let force = self.pseudo_force(input, &mut ());
        force.length() <= (1.0 - margin) * self.friction * input.cap_force
    }
}
