//! Damping slot: the normal dashpot coefficient η_n(δ) (docs/physics.md §3).
//!
//! One file per law; each implements [`DampingModel`], `FromSpec` and [`DescribeDamping`]
//! (its report label and what the 1-D two-body collision solve needs), read through
//! `DampingSpec::label`, `DampingSpec::collision_coefficient` and
//! `DampingSpec::hertz_restitution`, generated from the slot's list.

use super::slot::{NumberFormat, slot_models};
use crate::physics::params::PairConstants;
use crate::scene::DampingSpec;

/// The slot's models, `DampingSpec` variant => module::Type, from the scene's list
/// (`contact_models!`, one line per model with its spec variant). Passes the list
/// to [`slot_models!`](super::slot::slot_models) (`pub mod`, `DampingVisitor`, `freeze`,
/// `freeze_optional`) and generates the `DampingSpec` methods that forward to each model's
/// [`DescribeDamping`].
macro_rules! damping_models {
    (; $($variant:ident => $module:ident :: $model:ident),+ $(,)?) => {
        slot_models! {
            DampingSpec => DampingModel, visitor DampingVisitor, none NoDamping,
                constants DampingConstants;
            $($variant => $module::$model),+
        }

        /// What the reports and the 1-D collision solve read of a declared damping law:
        /// each model's [`DescribeDamping`].
        impl DampingSpec {
            /// The report text of the declared law, e.g. `restitution(0.8)`, its numbers
            /// printed by `number`.
            pub fn label(&self, number: NumberFormat) -> String {
                match self {
                    $(DampingSpec::$variant { .. } => {
                        <$model as DescribeDamping>::label(self, number)
                    })+
                }
            }
            /// C of `η_n = C δ^{1/4}` for a body of mass `mass` (see
            /// [`DescribeDamping::collision_coefficient`]), N s m^-5/4.
            pub fn collision_coefficient(&self, c: &PairConstants, mass: f64) -> f64 {
                match self {
                    $(DampingSpec::$variant { .. } => {
                        <$model as DescribeDamping>::collision_coefficient(self, c, mass)
                    })+
                }
            }
            /// e_eff of a Hertz impact when it is the same at every speed (see
            /// [`DescribeDamping::hertz_restitution`]).
            pub fn hertz_restitution(&self) -> Option<f64> {
                match self {
                    $(DampingSpec::$variant { .. } => {
                        <$model as DescribeDamping>::hertz_restitution(self)
                    })+
                }
            }
            /// Whether η_n is built from the normal law's net force (see
            /// [`DescribeDamping::from_net_force`]).
            pub fn from_net_force(&self) -> bool {
                match self {
                    $(DampingSpec::$variant { .. } => {
                        <$model as DescribeDamping>::from_net_force(self)
                    })+
                }
            }
        }
    };
}

crate::scene::damping_list!(damping_models! {});

/// What a damping law is frozen from: the pair's constants and the pull-off force F_c of the
/// contact's normal law (0 for Hertz; for DMT the constant of `F_ne = K δ^{3/2} − F_c`), which
/// a dashpot built from the net force needs (`restitution_net`, docs/physics.md §3.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampingConstants {
    pub pair: PairConstants,
    /// F_c of the normal law, N.
    pub pull_off_force: f64,
}

/// What a damping law says about itself outside the contact law, from its declared spec:
/// the reports' text and the dashpot of the 1-D two-body collision solve. One impl per
/// model file, next to its `FromSpec`; `spec` is the model's own variant (the generated
/// `DampingSpec` methods dispatch on it), so a variant without an impl does not compile.
pub trait DescribeDamping {
    /// Report text of the declared law (the parameter table), its numbers printed by `number`.
    fn label(spec: &DampingSpec, number: NumberFormat) -> String;
    /// C of `η_n = C δ^{1/4}` in the 1-D collision of a body of mass `mass` with a fixed
    /// wall, the form the solve integrates (docs/physics.md §3, §12): the two-body collision
    /// uses the reduced mass m_eff, a fine against a frozen sphere m_f (§14.2), N s m^-5/4.
    fn collision_coefficient(spec: &DampingSpec, c: &PairConstants, mass: f64) -> f64;
    /// Effective restitution of a Hertz impact when it is the same at every impact speed
    /// (§3.4), the exact reference of the solver-accuracy table; `None` when it depends on
    /// the speed (the table then compares with a tighter solve).
    fn hertz_restitution(spec: &DampingSpec) -> Option<f64>;
    /// Whether η_n is built from the normal law's net elastic force F_ne (`restitution_net`:
    /// `η_n = C √(max(0, F_ne)/(K δ))`, which is C δ^{1/4} for Hertz) rather than from the
    /// Hertz stiffness alone; the 1-D collision solve then uses that form with the C of
    /// [`DescribeDamping::collision_coefficient`] (docs/physics.md §3.2).
    fn from_net_force(spec: &DampingSpec) -> bool;
}

/// A normal damping law: `F_damp = −η_n(δ) v_n`.
pub trait DampingModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// Whether the law dissipates at all ([`NoDamping`] does not): the adaptive integrator
    /// skips its implicit dashpot drift and its impact-step calibration without one.
    const DAMPED: bool = true;
    /// η_n at overlap δ, N s/m (0 for δ ≤ 0, including the JKR tensile branch).
    fn coefficient(&self, overlap: f64) -> f64;
    /// `G(δ) = ∫_0^δ η_n(s) ds`, N s (0 for δ ≤ 0): the dashpot's normal impulse while the
    /// overlap goes from δ₀ to δ₁ is `G(δ₁) − G(δ₀)` (`F_damp = −η_n v_n = η_n δ̇`), exact
    /// whatever the path in time. The adaptive integrator uses it instead of a quadrature of
    /// η_n δ̇, which converges only as h^{5/4} at δ = 0 where η_n ∝ δ^{1/4} is not smooth.
    fn potential(&self, overlap: f64) -> f64;
    /// `(G(δ), η_n(δ))` together (the adaptive drift's Newton step needs both at one
    /// overlap; a law may share their common root).
    #[inline]
    fn potential_and_coefficient(&self, overlap: f64) -> (f64, f64) {
        (self.potential(overlap), self.coefficient(overlap))
    }
}

/// No normal damping (elastic); costs nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoDamping;

impl DampingModel for NoDamping {
    const DAMPED: bool = false;
    #[inline(always)]
    fn coefficient(&self, _overlap: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn potential(&self, _overlap: f64) -> f64 {
        0.0
    }
}
