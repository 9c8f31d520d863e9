//! JKR in the LAMMPS convention (docs/physics.md §2.4), E ≡ E_eff, R ≡ r_eff.

use crate::spec::{Build, Key, ModelRow};
use super::{BOND, BOND_DMT, SURFACE_ENERGY_KEY, COHESION, declared_surface_energy};
use super::{Cohesion, DescribeNormal, NormalModel};
use crate::physics::contact::slot::{FromSpec, NumberFormat};
use crate::scene::NormalSpec;
use crate::physics::params::PairConstants;
use std::f64::consts::PI;

/// JKR overlap of contact radius a: `δ = a²/R − 2√(πσa/E)` (§2.4).
#[inline]
pub fn jkr_overlap(a: f64, r: f64, e: f64, sigma: f64) -> f64 {
    a * a / r - 2.0 * (PI * sigma * a / e).sqrt()
}

/// JKR force of contact radius a: `F_ne = 4Ea³/(3R) − √(16πσE a³)` (§2.4).
#[inline]
pub fn jkr_force_of_radius(a: f64, r: f64, e: f64, sigma: f64) -> f64 {
    let a3 = a * a * a;
    4.0 * e * a3 / (3.0 * r) - (16.0 * PI * sigma * e * a3).sqrt()
}

/// Contact radius on the stable branch (a > a_d) for overlap δ: the LAMMPS closed form
/// (§2.4: t0…t6), polished by two Newton steps on δ(a) because the closed form carries
/// ~1e-8 relative round-off.
#[inline]
pub fn jkr_contact_radius(overlap: f64, r: f64, e: f64, sigma: f64) -> f64 {
    let dr = overlap * r;
    let t0 = sigma * sigma * r.powi(4) * e;
    let t1 = 27.0 * PI * PI * t0;
    let t2 = 8.0 * dr * dr * dr * e * e * e;
    let t3 = 4.0 * dr * dr * e;
    let t4 = (t1 + t2 + 3.0 * 3f64.sqrt() * PI * (t0 * (t1 + 2.0 * t2)).max(0.0).sqrt()).cbrt();
    let t5 = t3 / t4 + t4 / e;
    let t6 = (2.0 * dr + t5).max(0.0).sqrt();
    let mut a = (t6
        + (4.0 * dr - t5 + 6.0 * 6f64.sqrt() * PI * sigma * r * r / (e * t6))
            .max(0.0)
            .sqrt())
        / 6f64.sqrt();
    if sigma > 0.0 {
        // Newton on δ(a) − δ; dδ/da = 2a/R − √(πσ/(E a)) > 0 on the stable branch.
        for _ in 0..2 {
            let slope = 2.0 * a / r - (PI * sigma / (e * a)).sqrt();
            if slope > 0.0 {
                a -= (jkr_overlap(a, r, e, sigma) - overlap) / slope;
            }
        }
    }
    a
}

/// Antiderivative of `F(a) dδ/da` in the contact radius (§2.4, with c = √(πσ/E)):
/// `G(a) = 8Ea⁵/(15R²) − (8/3)(Ec/R) a^{7/2} + 2Ec² a²`, from
/// `F = 4Ea³/(3R) − 4Ec a^{3/2}` and `dδ/da = 2a/R − c a^{−1/2}`.
#[inline]
fn jkr_energy_of_radius(a: f64, r: f64, e: f64, sigma: f64) -> f64 {
    let c = (PI * sigma / e).sqrt();
    8.0 * e * a.powi(5) / (15.0 * r * r) - 8.0 / 3.0 * e * c / r * a.powf(3.5)
        + 2.0 * e * c * c * a * a
}

/// JKR stored energy `U(δ) = ∫₀^δ F_ne ds = G(a(δ)) − G(a₀)`, a₀ = (2cR)^{2/3} the radius at
/// δ = 0 where a contact forms (§2.4); valid on the stable branch (δ > −δ_c). U(−δ_c) > 0 is
/// the energy the hysteresis loses when the contact breaks, J.
#[inline]
pub fn jkr_potential(overlap: f64, r: f64, e: f64, sigma: f64) -> f64 {
    let a = jkr_contact_radius(overlap, r, e, sigma);
    let a0 = (2.0 * (PI * sigma / e).sqrt() * r).powf(2.0 / 3.0);
    jkr_energy_of_radius(a, r, e, sigma) - jkr_energy_of_radius(a0, r, e, sigma)
}

/// k of the JKR pull-off force `F_c,JKR = k π σ R` (§2.4).
pub const JKR_PULL_OFF_FACTOR: f64 = 3.0;

/// JKR pull-off force `F_c,JKR = 3πσR` (§2.4), N.
#[inline]
pub fn jkr_pull_off_force(sigma: f64, r: f64) -> f64 {
    JKR_PULL_OFF_FACTOR * PI * sigma * r
}

/// Separation overlap magnitude `δ_c = (3π²σ²R/(16E²))^{1/3}` (LAMMPS `pulloff_distance`, §2.4).
#[inline]
pub fn jkr_pull_off_distance(sigma: f64, r: f64, e: f64) -> f64 {
    (3.0 * PI * PI * sigma * sigma * r / (16.0 * e * e)).cbrt()
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "jkr",
    build: Build::Normal(|a| NormalSpec::Jkr {
        surface_energy: declared_surface_energy(a, 3.0),
    }),
    params: &[
        Key {
            doc: "pull-off Bond number: σ = Bo m_f g/(3π r_eff)",
            ..BOND
        },
        SURFACE_ENERGY_KEY,
        Key {
            doc: "DMT-equivalent Bond number: σ = Bo m_f g/(4π r_eff)",
            ..BOND_DMT
        },
    ],
    one_of: COHESION,
    positional: false,
    doc: "JKR with hysteresis (§2.4)",
};

/// JKR with surface energy σ and its hysteresis (contact persists down to δ = −δ_c).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jkr {
    /// E_eff, Pa.
    pub modulus: f64,
    /// r_eff, m.
    pub effective_radius: f64,
    /// σ, J/m².
    pub surface_energy: f64,
    /// δ_c, m.
    pub pull_off_distance: f64,
}

impl Jkr {
    pub fn new(c: &PairConstants, surface_energy: f64) -> Self {
        Jkr {
            modulus: c.effective_modulus,
            effective_radius: c.effective_radius,
            surface_energy,
            pull_off_distance: jkr_pull_off_distance(
                surface_energy,
                c.effective_radius,
                c.effective_modulus,
            ),
        }
    }
}

/// σ of this model's own spec (the normal dispatch hands each model its own variant).
fn surface_energy(spec: &NormalSpec) -> f64 {
    let NormalSpec::Jkr { surface_energy } = *spec else {
        unreachable!("the normal dispatch hands each model its own spec")
    };
    surface_energy
}

impl FromSpec<NormalSpec> for Jkr {
    fn freeze(spec: &NormalSpec, c: &PairConstants) -> Self {
        Jkr::new(c, surface_energy(spec))
    }
}

impl DescribeNormal for Jkr {
    const NAME: &'static str = "JKR";
    fn label(spec: &NormalSpec, number: NumberFormat) -> String {
        format!("jkr, σ = {} J/m²", number(surface_energy(spec)))
    }
    fn cohesion(spec: &NormalSpec) -> Option<Cohesion> {
        Some(Cohesion {
            surface_energy: surface_energy(spec),
            pull_off_factor: JKR_PULL_OFF_FACTOR,
        })
    }
}

impl NormalModel for Jkr {
    /// Force on the stable branch, valid for an existing contact (δ > −δ_c).
    #[inline]
    fn elastic_force(&self, overlap: f64) -> f64 {
        let a = self.contact_radius(overlap);
        jkr_force_of_radius(a, self.effective_radius, self.modulus, self.surface_energy)
    }
    #[inline]
    fn potential(&self, overlap: f64) -> f64 {
        jkr_potential(
            overlap,
            self.effective_radius,
            self.modulus,
            self.surface_energy,
        )
    }
    #[inline]
    fn contact_radius(&self, overlap: f64) -> f64 {
        jkr_contact_radius(
            overlap,
            self.effective_radius,
            self.modulus,
            self.surface_energy,
        )
    }
    #[inline]
    fn separation_overlap(&self) -> f64 {
        -self.pull_off_distance
    }
    /// `F_n0 = |F_JKR(a) + 6πσR|` (§4).
    #[inline]
    fn cap_force(&self, elastic: f64, _damping: f64) -> f64 {
        (elastic + 2.0 * self.pull_off_force()).abs()
    }
    fn pull_off_force(&self) -> f64 {
        jkr_pull_off_force(self.surface_energy, self.effective_radius)
    }
    fn stiffness(&self) -> f64 {
        4.0 / 3.0 * self.modulus * self.effective_radius.sqrt()
    }
}
