//! Damping slot: the normal dashpot coefficient η_n(δ) (docs/physics.md §3).

use super::slot::slot_models;
use crate::scene::DampingSpec;

// The slot's models, one line each: `DampingSpec` variant => module::Type (`slot_models!`
// in slot.rs generates `pub mod`, `DampingVisitor`, `freeze` and `freeze_optional`).
slot_models! {
    DampingSpec => DampingModel, visitor DampingVisitor, none NoDamping;
    Restitution => restitution::Restitution,
}

/// A normal damping law: `F_damp = −η_n(δ) v_n`.
pub trait DampingModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// η_n at overlap δ, N s/m (0 for δ ≤ 0, including the JKR tensile branch).
    fn coefficient(&self, overlap: f64) -> f64;
    /// `∫_{δ₀}^{δ₁} η_n(δ) dδ`, N s: the normal impulse of the dashpot while the overlap goes
    /// from δ₀ to δ₁ (`F_damp = −η_n v_n = η_n δ̇`), exact whatever the path in time. The
    /// adaptive integrator uses it instead of a quadrature of η_n δ̇, which converges only
    /// as h^{5/4} at δ = 0 where η_n ∝ δ^{1/4} is not smooth.
    fn impulse(&self, overlap0: f64, overlap1: f64) -> f64;
}

/// No normal damping (elastic); costs nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoDamping;

impl DampingModel for NoDamping {
    #[inline(always)]
    fn coefficient(&self, _overlap: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn impulse(&self, _overlap0: f64, _overlap1: f64) -> f64 {
        0.0
    }
}
