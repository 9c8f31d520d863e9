//! Spring–dashpot–slider rolling resistance (docs/physics.md §5, LAMMPS `rolling sds`).

use crate::spec::{Build, FRICTION, Kind, ModelRow, ROLLING_DAMPING, ROLLING_STIFFNESS, key, optional};
use crate::units::{DIMENSIONLESS, SURFACE_ENERGY, DAMPING_COEFFICIENT};
use super::RollingModel;
use crate::physics::params::PairConstants;
use crate::scene::RollingSpec;
use crate::physics::contact::slot::{FromSpec, SlotInput, coulomb_cap, rotate_into_tangent_plane};
use glam::DVec3;

/// Default rolling spring `k_r = k_t a`, the contact's current Mindlin spring (§14.4), N/m.
#[inline]
pub fn default_rolling_stiffness(tangential_stiffness: f64, contact_radius: f64) -> f64 {
    tangential_stiffness * contact_radius
}

/// Default rolling dashpot: half of critical, `γ_r = 0.5 · 2√(k_r I_f)/r_eff` (§5, §14.4), N s/m.
#[inline]
pub fn default_rolling_damping(stiffness: f64, inertia: f64, effective_radius: f64) -> f64 {
    (stiffness * inertia).sqrt() / effective_radius
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "sds",
    build: Build::Rolling(|a| RollingSpec::Sds {
        friction: a.number("friction"),
        stiffness: a.optional_number("stiffness"),
        damping: a.optional_number("damping"),
    }),
    params: &[
        key(
            "friction",
            Kind::Quantity(DIMENSIONLESS),
            FRICTION,
            "rolling friction μ_r",
        ),
        optional(
            "stiffness",
            Kind::Quantity(SURFACE_ENERGY),
            ROLLING_STIFFNESS,
            "k_r in N/m (= J/m^2); default k_t a",
        ),
        optional(
            "damping",
            Kind::Quantity(DAMPING_COEFFICIENT),
            ROLLING_DAMPING,
            "γ_r in N s/m; default half of critical",
        ),
    ],
    one_of: &[],
    positional: false,
    doc: "rolling spring–dashpot–slider (§5)",
};

/// `sds(friction = μ_r, stiffness = k_r, damping = γ_r)`: `F_r = −k_r ξ_r − γ_r v_roll`,
/// `|F_r| ≤ μ_r F_n0`; torque `r_eff n × F_r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sds {
    /// μ_r.
    pub friction: f64,
    /// Fixed k_r, N/m; `None` = k_t a.
    pub stiffness: Option<f64>,
    /// Fixed γ_r, N s/m; `None` = half critical.
    pub damping: Option<f64>,
    /// k_t = 8 G_eff for the default k_r, Pa.
    pub tangential_stiffness: f64,
    /// I_f, kg m² (for the default γ_r).
    pub inertia: f64,
    /// r_eff, m.
    pub effective_radius: f64,
}

impl Sds {
    /// (k_r, γ_r) at contact radius a.
    #[inline]
    pub fn coefficients(&self, contact_radius: f64) -> (f64, f64) {
        let k = self.stiffness.unwrap_or_else(|| {
            default_rolling_stiffness(self.tangential_stiffness, contact_radius)
        });
        let gamma = self
            .damping
            .unwrap_or_else(|| default_rolling_damping(k, self.inertia, self.effective_radius));
        (k, gamma)
    }
}

impl FromSpec<RollingSpec> for Sds {
    fn freeze(spec: &RollingSpec, c: &PairConstants) -> Self {
        let RollingSpec::Sds {
            friction,
            stiffness,
            damping,
        } = *spec
        else {
            unreachable!("the rolling dispatch hands each model its own spec")
        };
        Sds {
            friction,
            stiffness,
            damping,
            tangential_stiffness: 8.0 * c.effective_shear_modulus,
            inertia: c.fine_inertia,
            effective_radius: c.effective_radius,
        }
    }
}

impl RollingModel for Sds {
    /// ξ_r, m.
    type History = DVec3;

    /// Rotate ⊥ n_half, `ξ_r += Δt v_roll`, rotate ⊥ n_full (§5, §7.2.5), then
    /// `F_r = −k_r ξ_r − γ_r v_roll` (unrotated v_roll) capped at μ_r F_n0 with
    /// `ξ_r = −(F_r + γ_r v_roll)/k_r` on capping.
    #[inline]
    fn pseudo_force(&self, input: &SlotInput, xi: &mut DVec3) -> DVec3 {
        self.pseudo_force_and_damping(input, xi).0
    }

    /// γ_r while the spring is below its cap; at the cap |F_r| = μ_r F_n0 does not grow
    /// with v_roll, so 0.
    #[inline]
    fn pseudo_force_and_damping(&self, input: &SlotInput, xi: &mut DVec3) -> (DVec3, f64) {
        let (k, gamma) = self.coefficients(input.contact_radius);
        let cap = self.friction * input.cap_force;
        let (rotated, _) = rotate_into_tangent_plane(*xi, input.n_half, k, cap);
        let incremented = rotated + input.dt * input.rolling_velocity;
        let (spring, _) = rotate_into_tangent_plane(incremented, input.n_full, k, cap);
        let damping_force = -gamma * input.rolling_velocity;
        let force = -k * spring + damping_force;
        let below = force.length() <= cap;
        let (force, spring) = coulomb_cap(force, damping_force, k, cap, spring);
        *xi = spring;
        (force, if below { gamma } else { 0.0 })
    }

    #[inline]
    fn below_cap(&self, input: &SlotInput, xi: &DVec3, margin: f64) -> bool {
        let (k, _) = self.coefficients(input.contact_radius);
        (k * *xi).length() <= (1.0 - margin) * self.friction * input.cap_force
    }
}
