//! Constant-restitution damping `η_n = C δ^{1/4}` (physics.md §3.1, §14.3): built from the
//! Hertz stiffness for every normal law, so cohesion does not change the dashpot.

use super::DampingModel;

/// `C = 2√(5/6) (−ln e_n)/√(π² + ln² e_n) · √(2 E_eff √r_eff m)` (§3.1), N s m^-5/4.
/// `m` = m_eff for the two-body collision, m_f against a frozen sphere (§14.2).
#[inline]
pub fn restitution_damping_coefficient(
    restitution: f64,
    effective_modulus: f64,
    effective_radius: f64,
    mass: f64,
) -> f64 {
    let ln_e = restitution.ln();
    2.0 * (5.0f64 / 6.0).sqrt() * (-ln_e) / (std::f64::consts::PI.powi(2) + ln_e * ln_e).sqrt()
        * (2.0 * effective_modulus * effective_radius.sqrt() * mass).sqrt()
}

/// `η_n = C δ^{1/4}` for δ > 0, else 0 (§3.1).
#[inline]
pub fn restitution_damping(coefficient: f64, overlap: f64) -> f64 {
    if overlap > 0.0 {
        coefficient * overlap.sqrt().sqrt()
    } else {
        0.0
    }
}

/// `restitution(e)`, frozen with its coefficient C.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Restitution {
    /// C, N s m^-5/4.
    pub coefficient: f64,
}

impl DampingModel for Restitution {
    #[inline]
    fn coefficient(&self, overlap: f64) -> f64 {
        restitution_damping(self.coefficient, overlap)
    }
}
