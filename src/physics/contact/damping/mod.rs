//! Damping slot: the normal dashpot coefficient η_n(δ) (physics.md §3).

pub mod restitution;

pub use restitution::Restitution;

/// A normal damping law: `F_damp = −η_n(δ) v_n`.
pub trait DampingModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// η_n at overlap δ, N s/m (0 for δ ≤ 0, including the JKR tensile branch).
    fn coefficient(&self, overlap: f64) -> f64;
}

/// No normal damping (elastic); costs nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoDamping;

impl DampingModel for NoDamping {
    #[inline(always)]
    fn coefficient(&self, _overlap: f64) -> f64 {
        0.0
    }
}
