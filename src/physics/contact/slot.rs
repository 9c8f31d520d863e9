//! What the tangential, rolling and twisting slots see of one contact at one step, and the
//! shape every slot shares: a one-line-per-model list ([`slot_models!`]) and [`FromSpec`].

use crate::physics::params::PairConstants;
use glam::DVec3;

/// A sub-model built from its scene spec and the pair's constants: the one place where a
/// model's frozen parameters are derived from the declared ones. `Constants` is what the slot
/// freezes from: the pair's constants, or for the damping slot those with the normal law's
/// pull-off force (`damping::DampingConstants`).
pub trait FromSpec<Spec, Constants = PairConstants>: Sized {
    /// `spec` is this model's own variant (the slot's generated `freeze` dispatches on it).
    fn freeze(spec: &Spec, c: &Constants) -> Self;
}

/// The constants a slot freezes from: [`PairConstants`] unless the slot names its own.
macro_rules! slot_constants {
    () => {
        $crate::physics::params::PairConstants
    };
    ($constants:ty) => {
        $constants
    };
}
pub(crate) use slot_constants;

/// How a report prints a number in a model's label (`report::context::fmt_number(x, 4)`):
/// the physics layer does not format numbers, the report hands its formatter in.
pub type NumberFormat<'a> = &'a dyn Fn(f64) -> String;

/// A slot's models, `Spec variant => module::Type`, as the scene's list hands them over
/// (`contact_models!`: one line per model, with its variant's fields). Each declares the
/// model's file (`pub mod`, `pub use`), collects its row in the language (`ROWS`, from the
/// file's `ROW`) and makes the match arm that freezes that variant into the concrete type
/// through [`FromSpec`], so the engine gets a monomorphised law.
///
/// Generates the slot's visitor trait (`visit<M: Model>`), `freeze(spec, c, visitor)` and,
/// for a slot that may be left out (`none NoModel`), `freeze_optional(Option<&Spec>, …)`.
/// A slot whose models freeze from more than the pair's constants names them
/// (`constants Type`, the `Constants` of [`FromSpec`]).
macro_rules! slot_models {
    (
        $spec:ident => $trait_:ident, visitor $visitor:ident $(, none $none:ident)?
            $(, constants $constants:ty)?;
        $($variant:ident => $module:ident :: $model:ident),+ $(,)?
    ) => {
        $(
            pub mod $module;
            pub use $module::$model;
        )+

        /// What the slot's models freeze from.
        pub(crate) type SlotConstants = $crate::physics::contact::slot::slot_constants!($($constants)?);

        /// The slot's rows in the language, in list order (each model's file declares its own).
        pub const ROWS: &[&$crate::spec::ModelRow] = &[$(&$module::ROW),+];

        /// Receives this slot's frozen model as a concrete type.
        pub(crate) trait $visitor {
            type Output;
            fn visit<M: $trait_>(self, model: M) -> Self::Output;
        }

        /// Freezes a declared spec with the pair's constants and hands the model to `visitor`.
        pub(crate) fn freeze<V: $visitor>(
            spec: &$spec,
            c: &SlotConstants,
            visitor: V,
        ) -> V::Output {
            match spec {
                $($spec::$variant { .. } => visitor.visit(
                    <$model as $crate::physics::contact::slot::FromSpec<$spec, SlotConstants>>::freeze(spec, c),
                ),)+
            }
        }

        $(
            #[doc = concat!("[`freeze`], with a slot left out (`None`) as [`", stringify!($none), "`].")]
            pub(crate) fn freeze_optional<V: $visitor>(
                spec: Option<&$spec>,
                c: &SlotConstants,
                visitor: V,
            ) -> V::Output {
                match spec {
                    None => visitor.visit($none),
                    Some(spec) => freeze(spec, c, visitor),
                }
            }
        )?
    };
}
pub(crate) use slot_models;

/// Per-step contact quantities shared by the history-carrying slots (§4–§7.2).
#[derive(Clone, Copy, Debug)]
pub struct SlotInput {
    /// Δt, s.
    pub dt: f64,
    /// Normal at the velocities' time level (§7.2); all velocity projections use it.
    pub n_half: DVec3,
    /// Normal at t+Δt; springs are rotated into its tangent plane after the increment (§7.2.4).
    pub n_full: DVec3,
    /// Contact radius a, m.
    pub contact_radius: f64,
    /// F_n0 of the Coulomb caps (§4), N.
    pub cap_force: f64,
    /// Normal dashpot η_n, N s/m.
    pub normal_damping: f64,
    /// Contact-point slip velocity v_t,rel (§0), m/s.
    pub slip: DVec3,
    /// Rolling velocity `v_roll = r_eff ω × n` (§5), m/s.
    pub rolling_velocity: DVec3,
    /// Twist rate `Ω_tw = ω·n` (§6), rad/s.
    pub twist_rate: f64,
    /// Sliding friction μ of the tangential model (0 without one; the twisting cap uses it).
    pub friction: f64,
    /// Tangential dashpot η_t = x_γt η_n (0 without a tangential model), N s/m.
    pub tangential_damping: f64,
}

/// Rotate a history spring into the tangent plane of `n`, keeping its length, when its
/// normal part matters: `|ξ·n| k > 1e-10 cap` (LAMMPS `EPSILON`, §4 step 1).
/// Returns the rotated spring and whether it was rotated.
#[inline]
pub fn rotate_into_tangent_plane(xi: DVec3, n: DVec3, stiffness: f64, cap: f64) -> (DVec3, bool) {
    let normal_part = xi.dot(n);
    if normal_part.abs() * stiffness > 1e-10 * cap {
        let length = xi.length();
        let projected = xi - normal_part * n;
        let plen = projected.length();
        if plen > 0.0 {
            return (projected * (length / plen), true);
        }
        return (DVec3::ZERO, true);
    }
    (xi, false)
}

/// Coulomb cap of a spring–dashpot–slider (the sliding spring §4 step 4, the rolling spring §5):
/// if `|F| > cap`, scale F onto the cap and reset the spring to the capped elastic part,
/// `ξ = −(F − F_d)/k`. Returns (F, ξ).
#[inline]
pub fn coulomb_cap(
    force: DVec3,
    damping_force: DVec3,
    spring_stiffness: f64,
    cap: f64,
    xi: DVec3,
) -> (DVec3, DVec3) {
    let magnitude = force.length();
    if magnitude <= cap {
        return (force, xi);
    }
    let capped = if magnitude > 0.0 {
        force * (cap / magnitude)
    } else {
        DVec3::ZERO
    };
    let xi = if spring_stiffness > 0.0 {
        -(capped - damping_force) / spring_stiffness
    } else {
        DVec3::ZERO
    };
    (capped, xi)
}
