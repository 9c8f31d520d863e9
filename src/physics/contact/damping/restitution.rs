//! Constant-restitution damping `η_n = C δ^{1/4}` (docs/physics.md §3.1, §14.3): built from the
//! Hertz stiffness for every normal law, so cohesion does not change the dashpot.

use crate::spec::{Build, Kind, ModelRow, Range, key};
use crate::units::DIMENSIONLESS;
use super::{DampingConstants, DampingModel, DescribeDamping};
use crate::physics::contact::slot::{FromSpec, NumberFormat};
use crate::physics::params::PairConstants;
use crate::scene::DampingSpec;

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

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "restitution",
    build: Build::Damping(|a| DampingSpec::Restitution {
        restitution: a.number("e"),
    }),
    params: &[key(
        "e",
        Kind::Quantity(DIMENSIONLESS),
        Range {
            lo: Some((0.0, false)),
            hi: Some((1.0, true)),
        },
        "normal restitution of a Hertz impact (§3)",
    )],
    one_of: &[],
    positional: true,
    doc: "constant-restitution damping η_n = C δ^{1/4} (§3.1)",
};

/// `restitution(e)`, frozen with its coefficient C.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Restitution {
    /// C, N s m^-5/4.
    pub coefficient: f64,
}

/// e_n of this model's own spec (the damping dispatch hands each model its own variant).
fn restitution(spec: &DampingSpec) -> f64 {
    let DampingSpec::Restitution { restitution } = *spec else {
        unreachable!("the damping dispatch hands each model its own spec")
    };
    restitution
}

impl FromSpec<DampingSpec, DampingConstants> for Restitution {
    /// Against a frozen sphere C uses the fine's mass m_f (docs/physics.md §14.2); the
    /// normal law's pull-off force plays no part.
    fn freeze(spec: &DampingSpec, c: &DampingConstants) -> Self {
        let c = &c.pair;
        Restitution {
            coefficient: restitution_damping_coefficient(
                restitution(spec),
                c.effective_modulus,
                c.effective_radius,
                c.fine_mass,
            ),
        }
    }
}

impl DescribeDamping for Restitution {
    fn label(spec: &DampingSpec, number: NumberFormat) -> String {
        format!("restitution({})", number(restitution(spec)))
    }
    /// The same C as the 3-D law, with the collision's mass (m_eff two-body, §14.2).
    fn collision_coefficient(spec: &DampingSpec, c: &PairConstants, mass: f64) -> f64 {
        restitution_damping_coefficient(
            restitution(spec),
            c.effective_modulus,
            c.effective_radius,
            mass,
        )
    }
    /// e_n itself: C is chosen so that a Hertz impact rebounds at e_n whatever its speed (§3.4).
    fn hertz_restitution(spec: &DampingSpec) -> Option<f64> {
        Some(restitution(spec))
    }
    /// No: η_n = C δ^{1/4} from the Hertz stiffness alone, whatever the normal law.
    fn from_net_force(_spec: &DampingSpec) -> bool {
        false
    }
}

impl DampingModel for Restitution {
    #[inline]
    fn coefficient(&self, overlap: f64) -> f64 {
        restitution_damping(self.coefficient, overlap)
    }
    /// `G(δ) = (4/5) C δ^{5/4}` for δ > 0, else 0.
    #[inline]
    fn potential(&self, overlap: f64) -> f64 {
        self.potential_and_coefficient(overlap).0
    }
    /// G and η from one fourth root: `G = (4/5) δ η`.
    #[inline]
    fn potential_and_coefficient(&self, overlap: f64) -> (f64, f64) {
        let eta = restitution_damping(self.coefficient, overlap);
        (0.8 * overlap * eta, eta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The impulse is the integral of η_n: compare with a fine midpoint sum.
    #[test]
    fn impulse_is_the_integral_of_the_coefficient() {
        let d = Restitution { coefficient: 0.1 };
        let (a, b) = (1e-7, 3e-6);
        let n = 100_000;
        let h = (b - a) / n as f64;
        let sum: f64 = (0..n)
            .map(|k| d.coefficient(a + (k as f64 + 0.5) * h) * h)
            .sum();
        assert!(
            (d.potential(b) - d.potential(a) - sum).abs() < 1e-9 * sum,
            "{} {sum}",
            d.potential(b) - d.potential(a)
        );
        assert_eq!(d.potential(-1e-6), 0.0);
        assert_eq!(d.potential(0.0), 0.0);
        let (g, eta) = d.potential_and_coefficient(b);
        assert_eq!((g, eta), (d.potential(b), d.coefficient(b)));
    }
}
