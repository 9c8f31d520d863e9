//! Tangential slot: sliding friction with a history spring (docs/physics.md §4).

use super::slot::{SlotInput, slot_models};
use crate::scene::TangentialSpec;

// The slot's models are listed with their spec variants (`contact_models!` in the scene);
// `slot_models!` in slot.rs generates `pub mod`, `ROWS`, `TangentialVisitor` and `freeze`.
// No `none`: the frozen law handles a frictionless contact itself, as it also drops the
// twisting slot.
crate::scene::tangential_list!(slot_models! {
    TangentialSpec => TangentialModel, visitor TangentialVisitor
});
use glam::DVec3;

/// A tangential model: force on the fine at the contact point, with its own history.
pub trait TangentialModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    type History: Copy + Default + Send + Sync + std::fmt::Debug + PartialEq;
    /// Sliding friction μ (for the twisting cap, §6).
    fn friction(&self) -> f64;
    /// Tangential damping multiplier x_γt (η_t = x_γt η_n).
    fn damping_ratio(&self) -> f64;
    /// Tangential force F_t on the fine; updates the spring.
    fn force(&self, input: &SlotInput, history: &mut Self::History) -> DVec3;
    /// Elastic spring force below `(1 − margin)` of its cap μ F_n0 (§14.5).
    fn below_cap(&self, input: &SlotInput, history: &Self::History, margin: f64) -> bool;
}

/// Frictionless: no force, no history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoTangential;

impl TangentialModel for NoTangential {
    type History = ();
    #[inline(always)]
    fn friction(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn damping_ratio(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn force(&self, _: &SlotInput, _: &mut ()) -> DVec3 {
        DVec3::ZERO
    }
    #[inline(always)]
    fn below_cap(&self, _: &SlotInput, _: &(), _: f64) -> bool {
        true
    }
}
