//! DMT: Hertz plus a constant pull-off inside the contact (docs/physics.md §2.2).

use crate::spec::{Build, Key, ModelRow};
use super::{BOND, BOND_DMT, SURFACE_ENERGY_KEY, COHESION, declared_surface_energy};
use super::{Cohesion, DescribeNormal, NormalModel};
use crate::physics::contact::slot::{FromSpec, NumberFormat};
use crate::scene::NormalSpec;
use super::hertz::{hertz_contact_radius, hertz_force, hertz_potential};
use crate::physics::params::PairConstants;
use std::f64::consts::PI;

/// k of the DMT pull-off force `F_c = k π σ r_eff` (§2.2).
pub const DMT_PULL_OFF_FACTOR: f64 = 4.0;

/// DMT pull-off force `F_c = 4π σ r_eff` (§2.2), N.
#[inline]
pub fn dmt_pull_off_force(surface_energy: f64, effective_radius: f64) -> f64 {
    DMT_PULL_OFF_FACTOR * PI * surface_energy * effective_radius
}

/// DMT elastic force `F_ne = K δ^{3/2} − F_c` for δ > 0, 0 for δ ≤ 0 (jump of F_c at δ = 0, §2.2).
#[inline]
pub fn dmt_force(stiffness: f64, pull_off: f64, overlap: f64) -> f64 {
    if overlap > 0.0 {
        hertz_force(stiffness, overlap) - pull_off
    } else {
        0.0
    }
}

/// DMT stored energy `U = (2/5) K δ^{5/2} − F_c δ` for δ > 0, else 0 (∫ of [`dmt_force`]:
/// the cohesive well is −F_c δ), J.
#[inline]
pub fn dmt_potential(stiffness: f64, pull_off: f64, overlap: f64) -> f64 {
    if overlap > 0.0 {
        hertz_potential(stiffness, overlap) - pull_off * overlap
    } else {
        0.0
    }
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "dmt",
    build: Build::Normal(|a| NormalSpec::Dmt {
        surface_energy: declared_surface_energy(a, 4.0),
    }),
    params: &[
        Key {
            doc: "Bond number F_c/W: σ = Bo m_f g/(4π r_eff)",
            ..BOND
        },
        SURFACE_ENERGY_KEY,
        Key {
            doc: "same as `bond` for DMT",
            ..BOND_DMT
        },
    ],
    one_of: COHESION,
    positional: false,
    doc: "Hertz plus constant pull-off 4πσ r_eff (§2.2)",
};

/// DMT with surface energy σ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dmt {
    /// K, N m^-3/2.
    pub stiffness: f64,
    /// r_eff, m.
    pub effective_radius: f64,
    /// F_c = 4πσr_eff, N.
    pub pull_off: f64,
}

impl Dmt {
    pub fn new(c: &PairConstants, surface_energy: f64) -> Self {
        Dmt {
            stiffness: c.hertz_stiffness,
            effective_radius: c.effective_radius,
            pull_off: dmt_pull_off_force(surface_energy, c.effective_radius),
        }
    }
}

/// σ of this model's own spec (the normal dispatch hands each model its own variant).
fn surface_energy(spec: &NormalSpec) -> f64 {
    let NormalSpec::Dmt { surface_energy } = *spec else {
        unreachable!("the normal dispatch hands each model its own spec")
    };
    surface_energy
}

impl FromSpec<NormalSpec> for Dmt {
    fn freeze(spec: &NormalSpec, c: &PairConstants) -> Self {
        Dmt::new(c, surface_energy(spec))
    }
}

impl DescribeNormal for Dmt {
    const NAME: &'static str = "DMT";
    fn label(spec: &NormalSpec, number: NumberFormat) -> String {
        format!("dmt, σ = {} J/m²", number(surface_energy(spec)))
    }
    fn cohesion(spec: &NormalSpec) -> Option<Cohesion> {
        Some(Cohesion {
            surface_energy: surface_energy(spec),
            pull_off_factor: DMT_PULL_OFF_FACTOR,
        })
    }
}

impl NormalModel for Dmt {
    #[inline]
    fn elastic_force(&self, overlap: f64) -> f64 {
        dmt_force(self.stiffness, self.pull_off, overlap)
    }
    #[inline]
    fn potential(&self, overlap: f64) -> f64 {
        dmt_potential(self.stiffness, self.pull_off, overlap)
    }
    #[inline]
    fn contact_radius(&self, overlap: f64) -> f64 {
        hertz_contact_radius(self.effective_radius, overlap)
    }
    /// `F_n0 = |F_ne + 2F_c| = K δ^{3/2} + F_c` (§4; σ = 0 gives K δ^{3/2}).
    #[inline]
    fn cap_force(&self, elastic: f64, _damping: f64) -> f64 {
        (elastic + 2.0 * self.pull_off).abs()
    }
    fn pull_off_force(&self) -> f64 {
        self.pull_off
    }
    fn stiffness(&self) -> f64 {
        self.stiffness
    }
}
