//! Mindlin tangential spring with history and Coulomb cap (docs/physics.md §4, LAMMPS
//! `tangential mindlin`), with the two-stage rotation of the synchronized Verlet (§7.2.4).

use crate::spec::{Build, DAMPING_MULTIPLIER, FRICTION, Kind, ModelRow, key, with_default};
use crate::units::{DIMENSIONLESS};
use super::TangentialModel;
use crate::physics::contact::slot::{FromSpec, SlotInput, coulomb_cap, rotate_into_tangent_plane};
use crate::physics::params::PairConstants;
use crate::scene::TangentialSpec;
use glam::DVec3;

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "mindlin",
    build: Build::Tangential(|a| TangentialSpec::Mindlin {
        friction: a.number("friction"),
        damping: a.number("damping"),
    }),
    params: &[
        key(
            "friction",
            Kind::Quantity(DIMENSIONLESS),
            FRICTION,
            "sliding friction μ",
        ),
        with_default(
            "damping",
            Kind::Quantity(DIMENSIONLESS),
            "0",
            DAMPING_MULTIPLIER,
            "tangential damping multiplier x_γt",
        ),
    ],
    one_of: &[],
    positional: false,
    doc: "Mindlin spring with history, k_t = 8 G_eff (§4)",
};

/// `mindlin(friction = μ, damping = x_γt)`, k_t = 8 G_eff (§14.4); force `−k_t a ξ − η_t v_t,rel`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mindlin {
    /// k_t, Pa (the spring is k_t a, N/m).
    pub stiffness: f64,
    /// μ.
    pub friction: f64,
    /// x_γt.
    pub damping_ratio: f64,
}

impl FromSpec<TangentialSpec> for Mindlin {
    fn freeze(spec: &TangentialSpec, c: &PairConstants) -> Self {
        // Irrefutable while the slot has one model; a second one makes the `else` reachable.
        #[allow(irrefutable_let_patterns)]
        let TangentialSpec::Mindlin { friction, damping } = *spec else {
            unreachable!("the tangential dispatch hands each model its own spec")
        };
        Mindlin {
            stiffness: 8.0 * c.effective_shear_modulus,
            friction,
            damping_ratio: damping,
        }
    }
}

impl TangentialModel for Mindlin {
    /// The spring ξ (m), kept in the tangent plane.
    type History = DVec3;

    #[inline]
    fn friction(&self) -> f64 {
        self.friction
    }
    #[inline]
    fn damping_ratio(&self) -> f64 {
        self.damping_ratio
    }

    /// §4 steps 1–4 with §7.2.4: rotate ⊥ n_half, `ξ += Δt v_t,rel`, rotate ⊥ n_full (and the
    /// dashpot velocity with it), `F_t = −k_t a ξ − η_t v_t,rel`, cap at μ F_n0.
    #[inline]
    fn force(&self, input: &SlotInput, xi: &mut DVec3) -> DVec3 {
        let k = self.stiffness * input.contact_radius;
        let cap = self.friction * input.cap_force;
        let (rotated, _) = rotate_into_tangent_plane(*xi, input.n_half, k, cap);
        let incremented = rotated + input.dt * input.slip;
        let (spring, turned) = rotate_into_tangent_plane(incremented, input.n_full, k, cap);
        let slip = if turned {
            rotate_into_tangent_plane(input.slip, input.n_full, 1.0, 0.0).0
        } else {
            input.slip
        };
        let damping_force = -input.tangential_damping * slip;
        let force = -k * spring + damping_force;
        let (force, spring) = coulomb_cap(force, damping_force, k, cap, spring);
        *xi = spring;
        force
    }

    #[inline]
    fn below_cap(&self, input: &SlotInput, xi: &DVec3, margin: f64) -> bool {
        let k = self.stiffness * input.contact_radius;
        (k * *xi).length() <= (1.0 - margin) * self.friction * input.cap_force
    }
}
