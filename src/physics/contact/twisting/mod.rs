//! Twisting slot: resistance to spin about the contact normal (docs/physics.md §6).

use super::slot::{SlotInput, slot_models};
use crate::scene::TwistingSpec;

// The slot's models are listed with their spec variants (`contact_models!` in the scene);
// `slot_models!` in slot.rs generates `pub mod`, `ROWS`, `TwistingVisitor`, `freeze` and
// `freeze_optional`.
crate::scene::twisting_list!(slot_models! {
    TwistingSpec => TwistingModel, visitor TwistingVisitor, none NoTwisting
});

/// A twisting model: scalar torque τ_tw about n (applied as `τ_tw n`), with history.
pub trait TwistingModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    type History: Copy + Default + Send + Sync + std::fmt::Debug + PartialEq;
    /// τ_tw, N m; updates the spring.
    fn torque(&self, input: &SlotInput, history: &mut Self::History) -> f64;
    /// Elastic spring below `(1 − margin)` of its cap μ_tw F_n0.
    fn below_cap(&self, input: &SlotInput, history: &Self::History, margin: f64) -> bool;
}

/// No twisting resistance: no torque, no history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoTwisting;

impl TwistingModel for NoTwisting {
    type History = ();
    #[inline(always)]
    fn torque(&self, _: &SlotInput, _: &mut ()) -> f64 {
        0.0
    }
    #[inline(always)]
    fn below_cap(&self, _: &SlotInput, _: &(), _: f64) -> bool {
        true
    }
}
