//! Rolling slot: rolling resistance torque (docs/physics.md §5).

use super::slot::{SlotInput, slot_models};
use crate::scene::RollingSpec;
use glam::DVec3;

// The slot's models are listed with their spec variants (`contact_models!` in the scene);
// `slot_models!` in slot.rs generates `pub mod`, `ROWS`, `RollingVisitor`, `freeze` and
// `freeze_optional`.
crate::scene::rolling_list!(slot_models! {
    RollingSpec => RollingModel, visitor RollingVisitor, none NoRolling
});

/// A rolling-resistance model: the pseudo-force F_r (torque `r_eff n × F_r`), with history.
pub trait RollingModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    type History: Copy + Default + Send + Sync + std::fmt::Debug + PartialEq;
    /// Pseudo-force F_r; updates the spring.
    fn pseudo_force(&self, input: &SlotInput, history: &mut Self::History) -> DVec3;
    /// [`Self::pseudo_force`] and the dashpot γ_r that F_r holds linearly in v_roll at this
    /// step (`F_r = … − γ_r v_roll`; 0 when the cap acts or the model has no dashpot), N s/m:
    /// the adaptive integrator treats that part implicitly in ω (docs/physics.md §7.3).
    #[inline]
    fn pseudo_force_and_damping(
        &self,
        input: &SlotInput,
        history: &mut Self::History,
    ) -> (DVec3, f64) {
        (self.pseudo_force(input, history), 0.0)
    }
    /// Elastic spring below `(1 − margin)` of its cap μ_r F_n0.
    fn below_cap(&self, input: &SlotInput, history: &Self::History, margin: f64) -> bool;
}

/// No rolling resistance: no torque, no history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoRolling;

impl RollingModel for NoRolling {
    type History = ();
    #[inline(always)]
    fn pseudo_force(&self, _: &SlotInput, _: &mut ()) -> DVec3 {
        DVec3::ZERO
    }
    #[inline(always)]
    fn below_cap(&self, _: &SlotInput, _: &(), _: f64) -> bool {
        true
    }
}
