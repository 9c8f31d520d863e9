//! Marshall twisting resistance (docs/physics.md §6, LAMMPS `twisting marshall`).

use crate::spec::{Build, Kind, ModelRow, Range, with_default};
use super::TwistingModel;
use crate::physics::contact::slot::{FromSpec, SlotInput};
use crate::physics::params::PairConstants;
use crate::scene::TwistingSpec;

/// Twisting spring: Marshall-consistent `k_tw = 4 G_eff a³` (default, §14.4), or LAMMPS's
/// `0.5 · 8G_eff · a²` (`lammps_stiffness`; explicitly unstable at the paper's step, §6), N m.
#[inline]
pub fn twisting_stiffness(shear_modulus: f64, contact_radius: f64, lammps: bool) -> f64 {
    if lammps {
        0.5 * 8.0 * shear_modulus * contact_radius * contact_radius
    } else {
        4.0 * shear_modulus * contact_radius.powi(3)
    }
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "marshall",
    build: Build::Twisting(|a| TwistingSpec::Marshall {
        lammps_stiffness: a.flag("lammps_stiffness"),
    }),
    params: &[with_default(
        "lammps_stiffness",
        Kind::Bool,
        "false",
        Range::ANY,
        "use LAMMPS's k_tw = 0.5·8G_eff·a² instead of 4 G_eff a³",
    )],
    one_of: &[],
    positional: false,
    doc: "Marshall twisting (§6)",
};

/// `marshall`: `τ_tw = −k_tw ξ_tw − γ_tw Ω_tw`, `γ_tw = 0.5 η_t a²`, cap `μ_tw F_n0`,
/// `μ_tw = (2/3) a μ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Marshall {
    /// G_eff, Pa.
    pub shear_modulus: f64,
    /// LAMMPS's stiffness instead of Marshall's.
    pub lammps_stiffness: bool,
}

impl FromSpec<TwistingSpec> for Marshall {
    fn freeze(spec: &TwistingSpec, c: &PairConstants) -> Self {
        // Irrefutable while the slot has one model; a second one makes the `else` reachable.
        #[allow(irrefutable_let_patterns)]
        let TwistingSpec::Marshall { lammps_stiffness } = *spec else {
            unreachable!("the twisting dispatch hands each model its own spec")
        };
        Marshall {
            shear_modulus: c.effective_shear_modulus,
            lammps_stiffness,
        }
    }
}

impl TwistingModel for Marshall {
    /// ξ_tw, rad.
    type History = f64;

    /// `ξ_tw += Δt Ω_tw`; on capping `τ_tw = μ_tw F_n0 sgn τ`, `ξ_tw = −(τ_tw + γ_tw Ω)/k_tw`.
    /// This is §6's `τ_tw = −μ_tw F_n0 sgn Ω` whenever the torque opposes the twist, and stays
    /// defined when Ω = 0 while a shrinking contact lowers the cap (the same rule as §4's cap).
    #[inline]
    fn torque(&self, input: &SlotInput, xi: &mut f64) -> f64 {
        let a = input.contact_radius;
        let k = twisting_stiffness(self.shear_modulus, a, self.lammps_stiffness);
        let gamma = 0.5 * input.tangential_damping * a * a;
        let cap = 2.0 / 3.0 * a * input.friction * input.cap_force;
        let omega = input.twist_rate;
        *xi += input.dt * omega;
        let torque = -k * *xi - gamma * omega;
        if torque.abs() > cap {
            let capped = cap.copysign(torque);
            *xi = if k > 0.0 {
                -(capped + gamma * omega) / k
            } else {
                0.0
            };
            return capped;
        }
        torque
    }

    #[inline]
    fn below_cap(&self, input: &SlotInput, xi: &f64, margin: f64) -> bool {
        let a = input.contact_radius;
        let k = twisting_stiffness(self.shear_modulus, a, self.lammps_stiffness);
        (k * xi).abs() <= (1.0 - margin) * 2.0 / 3.0 * a * input.friction * input.cap_force
    }
}
