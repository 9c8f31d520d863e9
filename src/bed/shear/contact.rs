//! The large–large contact: Hertz with constant-restitution damping and a Mindlin spring
//! with Coulomb cap, as LAMMPS `pair_style granular` computes it with
//! `hertz/material … damping coeff_restitution tangential mindlin NULL x_γt μ`
//! (docs/physics.md §2.1, §3.1–§3.2, §4, §17.2), in the standard velocity-Verlet ordering (§7.1).
//!
//! These are the fine–large formulas of `physics::contact` written for two moving spheres:
//! `bed` is a leaf of the pipeline and may not import `physics` (tests/it/layers.rs); the
//! integration test `bed_shear` checks the two agree.

use glam::DVec3;

/// Materials of the bed spheres (one material for all of them), SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// E, Pa.
    pub youngs_modulus: f64,
    /// ν.
    pub poisson_ratio: f64,
    /// e_n of a Hertz impact.
    pub restitution: f64,
    /// Sliding friction μ.
    pub friction: f64,
    /// x_γt: tangential dashpot as a multiple of the normal one (§4).
    pub tangential_damping: f64,
}

/// Constants of one pair of spheres, derived once when the pair is listed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairConstants {
    /// Hertz `K = (4/3) E_eff √r_eff`, N m^-3/2 (§2.1).
    pub hertz: f64,
    /// Dashpot `C` of `η_n = C δ^{1/4}` with the two-body `m_eff` (§3.1), N s m^-5/4.
    pub damping: f64,
    /// `k_t √r_eff` with `k_t = 8 G_eff`: the spring `k_t a` is this times √δ (§4), N m^-3/2.
    pub tangential: f64,
}

impl PairConstants {
    /// For spheres of radii `r_i`, `r_j` and masses `m_i`, `m_j` of one material: `E_eff =
    /// E/(2(1−ν²))`, `G_eff = E/(4(2−ν)(1+ν))` (LAMMPS `hertz/material`, `mindlin NULL`, §1).
    pub fn new(material: &Material, r_i: f64, r_j: f64, m_i: f64, m_j: f64) -> Self {
        let (e, nu) = (material.youngs_modulus, material.poisson_ratio);
        let effective_modulus = e / (2.0 * (1.0 - nu * nu));
        let effective_shear_modulus = e / (4.0 * (2.0 - nu) * (1.0 + nu));
        let effective_radius = r_i * r_j / (r_i + r_j);
        let effective_mass = m_i * m_j / (m_i + m_j);
        PairConstants {
            hertz: 4.0 / 3.0 * effective_modulus * effective_radius.sqrt(),
            damping: restitution_damping_coefficient(
                material.restitution,
                effective_modulus,
                effective_radius,
                effective_mass,
            ),
            tangential: 8.0 * effective_shear_modulus * effective_radius.sqrt(),
        }
    }
}

/// `C = 2√(5/6) (−ln e_n)/√(π² + ln² e_n) · √(2 E_eff √r_eff m_eff)` (§3.1; 0 at e_n = 1).
#[inline]
pub fn restitution_damping_coefficient(
    restitution: f64,
    effective_modulus: f64,
    effective_radius: f64,
    effective_mass: f64,
) -> f64 {
    let ln_e = restitution.ln();
    2.0 * (5.0f64 / 6.0).sqrt() * (-ln_e) / (std::f64::consts::PI.powi(2) + ln_e * ln_e).sqrt()
        * (2.0 * effective_modulus * effective_radius.sqrt() * effective_mass).sqrt()
}

/// One contact's geometry and half-step kinematics (§0, §7.1).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// `x_i − x_j` to the nearest image of j, m.
    pub separation: DVec3,
    /// `v_i − v_j` (image velocity of j), m/s.
    pub velocity: DVec3,
    pub spin_i: DVec3,
    pub spin_j: DVec3,
    pub radius_i: f64,
    pub radius_j: f64,
    /// Δt of the history increment (0 to evaluate without advancing the spring), s.
    pub dt: f64,
}

/// What one contact applies.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Force on i (−force on j), N.
    pub force: DVec3,
    pub torque_i: DVec3,
    pub torque_j: DVec3,
    /// Hertz energy `(2/5) K δ^{5/2}`, J.
    pub elastic_energy: f64,
    /// Overlap δ, m.
    pub overlap: f64,
}

/// Force of one listed pair; `None` (and the spring `xi` reset) when the spheres do not touch.
///
/// `F_n = K δ^{3/2} − C δ^{1/4} v_n` (§2.1, §3.1), `v_n = v_ij·n`; slip
/// `v_t,rel = v_ij − v_n n − (R_i ω_i + R_j ω_j) × n`; spring rotated into the tangent plane
/// when `|ξ·n| k_t a > 1e-10 μ F_n0`, `ξ += Δt v_t,rel`, `F_t = −k_t a ξ − x_γt η_n v_t,rel`,
/// capped at `μ F_n0` with `F_n0 = |F_n|` and the spring reset to the capped elastic part
/// (§4, LAMMPS `hertz/material`); torques `τ = −(R − δ/2) n × F_t` on both (§0).
#[inline]
pub fn contact_force(
    c: &PairConstants,
    material: &Material,
    k: &Kinematics,
    xi: &mut DVec3,
) -> Option<ContactForce> {
    let r2 = k.separation.length_squared();
    let reach = k.radius_i + k.radius_j;
    if r2 >= reach * reach {
        *xi = DVec3::ZERO;
        return None;
    }
    let r = r2.sqrt();
    let overlap = reach - r;
    let n = k.separation / r;
    let root_overlap = overlap.sqrt();
    let elastic = c.hertz * overlap * root_overlap;
    let eta_n = c.damping * root_overlap.sqrt();
    let v_n = k.velocity.dot(n);
    let normal = elastic - eta_n * v_n;
    let cap = material.friction * normal.abs();

    let slip = k.velocity - v_n * n - (k.radius_i * k.spin_i + k.radius_j * k.spin_j).cross(n);
    let stiffness = c.tangential * root_overlap;
    let normal_part = xi.dot(n);
    if normal_part.abs() * stiffness > 1e-10 * cap {
        let length = xi.length();
        let projected = *xi - normal_part * n;
        let plen = projected.length();
        *xi = if plen > 0.0 {
            projected * (length / plen)
        } else {
            DVec3::ZERO
        };
    }
    *xi += k.dt * slip;
    let damping_force = -material.tangential_damping * eta_n * slip;
    let mut tangential = -stiffness * *xi + damping_force;
    let magnitude = tangential.length();
    if magnitude > cap {
        tangential = if magnitude > 0.0 {
            tangential * (cap / magnitude)
        } else {
            DVec3::ZERO
        };
        *xi = if stiffness > 0.0 {
            -(tangential - damping_force) / stiffness
        } else {
            DVec3::ZERO
        };
    }
    let arm = n.cross(tangential);
    Some(ContactForce {
        force: normal * n + tangential,
        torque_i: -(k.radius_i - 0.5 * overlap) * arm,
        torque_j: -(k.radius_j - 0.5 * overlap) * arm,
        elastic_energy: 0.4 * elastic * overlap,
        overlap,
    })
}

/// Elastic Hertz contact time of a head-on impact at `speed`,
/// `t_c = 3.2181 (m_eff²/(K² v))^{1/5}` (§8), s.
pub fn hertz_contact_time(c: &PairConstants, effective_mass: f64, speed: f64) -> f64 {
    HERTZ_TIME_CONSTANT * (effective_mass * effective_mass / (c.hertz * c.hertz * speed)).powf(0.2)
}

/// Peak overlap of that impact, `δ_max = (5 m_eff v²/(4K))^{2/5}` (§8), m.
pub fn hertz_peak_overlap(c: &PairConstants, effective_mass: f64, speed: f64) -> f64 {
    (1.25 * effective_mass * speed * speed / c.hertz).powf(0.4)
}

/// `2 (5/4)^{2/5} ∫₀¹ dx/√(1−x^{5/2})` (§8; the constant of `physics::params`).
pub const HERTZ_TIME_CONSTANT: f64 = 3.218_065_459_719_043_5;
