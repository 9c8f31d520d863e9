//! What the tangential, rolling and twisting slots see of one contact at one step.

use glam::DVec3;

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
