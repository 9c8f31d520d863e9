//! Hertz: `F_ne = K δ^{3/2}` (docs/physics.md §2.1).

use crate::spec::{Build, ModelRow};
use super::{Cohesion, DescribeNormal, NormalModel};
use crate::physics::contact::slot::{FromSpec, NumberFormat};
use crate::scene::NormalSpec;
use crate::physics::params::PairConstants;

/// Hertz elastic force `F_ne = K δ^{3/2}` for δ > 0, else 0; K = (4/3) E_eff √r_eff (§2.1).
#[inline]
pub fn hertz_force(stiffness: f64, overlap: f64) -> f64 {
    if overlap > 0.0 {
        stiffness * overlap * overlap.sqrt()
    } else {
        0.0
    }
}

/// Hertz elastic energy `U = (2/5) K δ^{5/2}` for δ > 0, else 0 (∫ of [`hertz_force`]), J.
#[inline]
pub fn hertz_potential(stiffness: f64, overlap: f64) -> f64 {
    if overlap > 0.0 {
        0.4 * stiffness * overlap * overlap * overlap.sqrt()
    } else {
        0.0
    }
}

/// Hertz/DMT contact radius `a = √(r_eff δ)` (§0), 0 for δ ≤ 0.
#[inline]
pub fn hertz_contact_radius(effective_radius: f64, overlap: f64) -> f64 {
    (effective_radius * overlap.max(0.0)).sqrt()
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "hertz",
    build: Build::Normal(|_| NormalSpec::Hertz),
    params: &[],
    one_of: &[],
    positional: false,
    doc: "Hertz, no cohesion (§2.1)",
};

/// Non-cohesive Hertz (`hertz/material` in LAMMPS).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    /// K = (4/3) E_eff √r_eff, N m^-3/2.
    pub stiffness: f64,
    /// r_eff, m.
    pub effective_radius: f64,
}

impl Hertz {
    pub fn new(c: &PairConstants) -> Self {
        Hertz {
            stiffness: c.hertz_stiffness,
            effective_radius: c.effective_radius,
        }
    }
}

impl FromSpec<NormalSpec> for Hertz {
    fn freeze(spec: &NormalSpec, c: &PairConstants) -> Self {
        let NormalSpec::Hertz = *spec else {
            unreachable!("the normal dispatch hands each model its own spec")
        };
        Hertz::new(c)
    }
}

impl DescribeNormal for Hertz {
    const NAME: &'static str = "Hertz";
    fn label(_spec: &NormalSpec, _number: NumberFormat) -> String {
        "hertz".into()
    }
    fn cohesion(_spec: &NormalSpec) -> Option<Cohesion> {
        None
    }
}

impl NormalModel for Hertz {
    #[inline]
    fn elastic_force(&self, overlap: f64) -> f64 {
        hertz_force(self.stiffness, overlap)
    }
    #[inline]
    fn potential(&self, overlap: f64) -> f64 {
        hertz_potential(self.stiffness, overlap)
    }
    #[inline]
    fn contact_radius(&self, overlap: f64) -> f64 {
        hertz_contact_radius(self.effective_radius, overlap)
    }
    /// LAMMPS non-cohesive rule `F_n0 = |F_ne + F_damp|` (damping included, §4).
    #[inline]
    fn cap_force(&self, elastic: f64, damping: f64) -> f64 {
        (elastic + damping).abs()
    }
    fn pull_off_force(&self) -> f64 {
        0.0
    }
    fn stiffness(&self) -> f64 {
        self.stiffness
    }
}
