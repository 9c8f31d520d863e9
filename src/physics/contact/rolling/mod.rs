//! Rolling slot: rolling resistance torque (docs/physics.md §5).

use super::slot::SlotInput;
use crate::physics::params::PairConstants;
use crate::scene::RollingSpec;
use glam::DVec3;

/// The slot's models, one line each: `RollingSpec variant => module::Type`. A line declares
/// the model's file and freezes that variant into the type ([`FromSpec`]); a variant without
/// a line (or a line without a variant) does not compile.
macro_rules! rolling_models {
    ($($variant:ident => $module:ident :: $model:ident),* $(,)?) => {
        $(
            pub mod $module;
            pub use $module::$model;
        )*

        /// Freezes a declared rolling spec and hands the model to `visitor`.
        pub(crate) fn freeze<V: RollingVisitor>(
            spec: &RollingSpec,
            c: &PairConstants,
            visitor: V,
        ) -> V::Output {
            match spec {
                $(RollingSpec::$variant { .. } => visitor.visit($model::freeze(spec, c)),)*
            }
        }
    };
}

rolling_models! {
    Sds => sds::Sds,
    Constant => constant::Constant,
}

/// A rolling model built from its scene spec and the pair's constants.
pub trait FromSpec: RollingModel {
    /// `spec` is this model's own variant (the dispatch of `freeze` guarantees it).
    fn freeze(spec: &RollingSpec, c: &PairConstants) -> Self;
}

/// Receives the frozen rolling model as a concrete type.
pub(crate) trait RollingVisitor {
    type Output;
    fn visit<R: RollingModel>(self, model: R) -> Self::Output;
}

/// A rolling-resistance model: the pseudo-force F_r (torque `r_eff n × F_r`), with history.
pub trait RollingModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    type History: Copy + Default + Send + Sync + std::fmt::Debug + PartialEq;
    /// Pseudo-force F_r; updates the spring.
    fn pseudo_force(&self, input: &SlotInput, history: &mut Self::History) -> DVec3;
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
