//! Derived contact constants of a fine–large pair (docs/physics.md §1, §8, §14.1).

use crate::scene::Particle;

/// Effective constants of the fine–large contact, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairConstants {
    /// `r_eff = R_l R_f/(R_l + R_f)`, m.
    pub effective_radius: f64,
    /// `E_eff = 1/((1−ν_l²)/E_l + (1−ν_f²)/E_f)`, Pa.
    pub effective_modulus: f64,
    /// `G_eff = 1/(2(2−ν_l)(1+ν_l)/E_l + 2(2−ν_f)(1+ν_f)/E_f)`, Pa (LAMMPS mindlin, §1).
    pub effective_shear_modulus: f64,
    /// Hertz prefactor `K = (4/3) E_eff √r_eff`, N m^-3/2.
    pub hertz_stiffness: f64,
    /// Fine mass m_f, kg.
    pub fine_mass: f64,
    /// Large-sphere mass m_l, kg.
    pub large_mass: f64,
    /// Fine moment of inertia `0.4 m_f R_f²`, kg m².
    pub fine_inertia: f64,
    /// Fine radius, m.
    pub fine_radius: f64,
    /// Large radius, m.
    pub large_radius: f64,
}

impl PairConstants {
    pub fn new(large: &Particle, fine: &Particle) -> Self {
        let (rl, rf) = (large.radius(), fine.radius());
        let effective_radius = rl * rf / (rl + rf);
        let effective_modulus = 1.0
            / ((1.0 - large.poisson.powi(2)) / large.young
                + (1.0 - fine.poisson.powi(2)) / fine.young);
        let shear = |p: &Particle| 2.0 * (2.0 - p.poisson) * (1.0 + p.poisson) / p.young;
        let effective_shear_modulus = 1.0 / (shear(large) + shear(fine));
        PairConstants {
            effective_radius,
            effective_modulus,
            effective_shear_modulus,
            hertz_stiffness: 4.0 / 3.0 * effective_modulus * effective_radius.sqrt(),
            fine_mass: fine.mass(),
            large_mass: large.mass(),
            fine_inertia: fine.inertia(),
            fine_radius: rf,
            large_radius: rl,
        }
    }

    /// Two-body reduced mass `m_l m_f/(m_l + m_f)` (the `collision` experiment, §14.2).
    pub fn reduced_mass(&self) -> f64 {
        self.large_mass * self.fine_mass / (self.large_mass + self.fine_mass)
    }

    /// Elastic Hertz contact duration of mass `mass` hitting head-on at `speed`:
    /// `t_c = 2.9432 δ_max/v0 = 3.2181 (m²/(K² v0))^{1/5}` (§8). The constant is
    /// `2 ∫₀¹ dx/√(1−x^{5/2}) · (5/4)^{2/5}`.
    pub fn hertz_contact_time(&self, mass: f64, speed: f64) -> f64 {
        HERTZ_TIME_CONSTANT * (mass * mass / (self.hertz_stiffness.powi(2) * speed)).powf(0.2)
    }
}

/// Largest overlap Hertz's small-contact theory covers here, in d_f: at 10 % the contact
/// radius a = √(r_eff δ) is half of r_eff (Johnson, Contact Mechanics, §4.2: a ≪ R). The
/// percolation engine stops a run past it; the collision report flags it.
pub const MAX_HERTZ_OVERLAP_DF: f64 = 0.10;

/// Reach margin of the percolation engine's neighbour grid beyond contact, in d_l (the
/// free-flight distance a fine is guaranteed anywhere in the voids; larger margins lengthen
/// candidate lists). The checker sizes the grid with it as the engine does.
pub const GRID_MARGIN_DL: f64 = 0.05;

/// `2 (5/4)^{2/5} ∫₀¹ dx/√(1−x^{5/2})` = `(4/5)(5/4)^{2/5} B(2/5, 1/2)` = 3.2181… (docs/physics.md §8).
pub const HERTZ_TIME_CONSTANT: f64 = 3.218_065_459_719_043_5;

/// Pieces of constant frame gravity per period of a vibrating bed (docs/physics.md §16.1):
/// with 256, the staircase's position error is at most (2/3)(π/256)² ≈ 1.0e-4 of the
/// amplitude, and a vibration needs at least 256 steps per period.
pub const VIBRATION_PIECES_PER_PERIOD: f64 = 256.0;
