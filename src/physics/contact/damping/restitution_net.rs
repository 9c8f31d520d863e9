//! Constant-restitution damping built from the net normal force, the other reading of LAMMPS's
//! `damping coeff_restitution` (docs/physics.md §3.2):
//! `η_n = damp · √(m · max(0, K δ^{3/2} − F_c)/δ)`, `damp = √(3/2)·2√(5/6)(−ln e)/√(π² + ln² e)`.
//! For Hertz (F_c = 0) it is [`restitution`](super::restitution)'s `C δ^{1/4}`; with DMT it
//! vanishes until the Hertz force exceeds the pull-off force F_c. Defined for the laws whose
//! force is `K δ^{3/2} − F_c` (`hertz`, `dmt`): the checker refuses it with `jkr`, and with
//! the adaptive integrator (calibrated and verified for `C δ^{1/4}` only).

use super::restitution::restitution_damping_coefficient;
use super::{DampingConstants, DampingModel, DescribeDamping};
use crate::physics::contact::slot::{FromSpec, NumberFormat};
use crate::physics::params::PairConstants;
use crate::scene::DampingSpec;
use crate::spec::{Build, Kind, ModelRow, Range, key};
use crate::units::DIMENSIONLESS;

/// LAMMPS's `damp = √(3/2)·2√(5/6)·(−ln e)/√(π² + ln² e)` of `coeff_restitution`.
#[inline]
pub fn lammps_damp(restitution: f64) -> f64 {
    let ln_e = restitution.ln();
    1.5f64.sqrt() * 2.0 * (5.0f64 / 6.0).sqrt() * (-ln_e)
        / (std::f64::consts::PI.powi(2) + ln_e * ln_e).sqrt()
}

/// `η_n = damp · √(m · max(0, K δ^{3/2} − F_c)/δ)` for δ > 0, else 0, N s/m, straight from
/// the definition (the frozen model evaluates the same in the form `C √(√δ − F_c/(K δ))`).
pub fn net_restitution_damping(
    restitution: f64,
    mass: f64,
    stiffness: f64,
    pull_off_force: f64,
    overlap: f64,
) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    let net = (stiffness * overlap.powf(1.5) - pull_off_force).max(0.0);
    lammps_damp(restitution) * (mass * net / overlap).sqrt()
}

/// Its row in the language (`percolate list`): keyword, parameters and constructor.
pub const ROW: ModelRow = ModelRow {
    name: "restitution_net",
    build: Build::Damping(|a| DampingSpec::RestitutionNet {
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
    doc: "restitution damping from the net force, η_n ∝ √(max(0, Kδ^{3/2} − F_c)/δ) (§3.2; hertz, dmt; synchronized, standard)",
};

/// `restitution_net(e)`, frozen: `η_n = C √(max(0, √δ − a/δ))`, a = F_c/K.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestitutionNet {
    /// C = damp √(m K), the C of `restitution(e)` with the same mass, N s m^-5/4.
    pub coefficient: f64,
    /// a = F_c/K, m^{3/2}: the dashpot acts where δ^{3/2} > a.
    pub threshold: f64,
}

/// e_n of this model's own spec (the damping dispatch hands each model its own variant).
fn restitution(spec: &DampingSpec) -> f64 {
    let DampingSpec::RestitutionNet { restitution } = *spec else {
        unreachable!("the damping dispatch hands each model its own spec")
    };
    restitution
}

impl FromSpec<DampingSpec, DampingConstants> for RestitutionNet {
    /// C with the fine's mass m_f against a frozen sphere (docs/physics.md §14.2), as
    /// `restitution` freezes it; a from the normal law's pull-off force.
    fn freeze(spec: &DampingSpec, c: &DampingConstants) -> Self {
        let pair = &c.pair;
        RestitutionNet {
            coefficient: restitution_damping_coefficient(
                restitution(spec),
                pair.effective_modulus,
                pair.effective_radius,
                pair.fine_mass,
            ),
            threshold: c.pull_off_force / pair.hertz_stiffness,
        }
    }
}

impl DescribeDamping for RestitutionNet {
    fn label(spec: &DampingSpec, number: NumberFormat) -> String {
        format!("restitution_net({})", number(restitution(spec)))
    }
    /// C = damp √(m K) with the collision's mass (m_eff two-body, §14.2): the same as
    /// `restitution`'s; the solve builds η_n from the net force with it.
    fn collision_coefficient(spec: &DampingSpec, c: &PairConstants, mass: f64) -> f64 {
        restitution_damping_coefficient(
            restitution(spec),
            c.effective_modulus,
            c.effective_radius,
            mass,
        )
    }
    /// e_n: for Hertz the law is `restitution`'s (§3.4).
    fn hertz_restitution(spec: &DampingSpec) -> Option<f64> {
        Some(restitution(spec))
    }
    fn from_net_force(_spec: &DampingSpec) -> bool {
        true
    }
}

/// Nodes (positive half) and weights of 10-point Gauss–Legendre on [−1, 1].
const GAUSS_10: [(f64, f64); 5] = [
    (0.148_874_338_981_631_2, 0.295_524_224_714_752_9),
    (0.433_395_394_129_247_2, 0.269_266_719_309_996_3),
    (0.679_409_568_299_024_4, 0.219_086_362_515_982),
    (0.865_063_366_688_984_5, 0.149_451_349_150_580_6),
    (0.973_906_528_517_171_7, 0.066_671_344_308_688_1),
];

/// `∫_0^T 4 t² √(3 + 3t² + t⁴) dt`: the dimensionless impulse of the net dashpot (see
/// [`RestitutionNet::potential`]). The integrand is analytic with its nearest singularities
/// 1.27 off the real axis, so 10-point Gauss–Legendre on panels [0, 1/2], then doubling in
/// length, is exact to round-off.
fn scaled_impulse(t_end: f64) -> f64 {
    let f = |t: f64| {
        let t2 = t * t;
        4.0 * t2 * (3.0 + t2 * (3.0 + t2)).sqrt()
    };
    let (mut sum, mut a, mut width) = (0.0, 0.0, 0.5f64);
    while a < t_end {
        let b = (a + width).min(t_end);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        sum += half
            * GAUSS_10
                .iter()
                .map(|&(x, w)| w * (f(mid - half * x) + f(mid + half * x)))
                .sum::<f64>();
        a = b;
        width = a.max(0.5);
    }
    sum
}

impl DampingModel for RestitutionNet {
    #[inline]
    fn coefficient(&self, overlap: f64) -> f64 {
        if overlap <= 0.0 {
            return 0.0;
        }
        let root = overlap.sqrt();
        let s = root - self.threshold / overlap;
        if s > 0.0 {
            self.coefficient * s.sqrt()
        } else {
            0.0
        }
    }
    /// `G(δ) = ∫_0^δ η_n ds`: `(4/5) C δ^{5/4}` without pull-off, else 0 up to
    /// δ₀ = a^{2/3} and beyond it `C δ₀^{5/4} ∫_0^T 4t²√(3 + 3t² + t⁴) dt` with
    /// `T = √(√(δ/δ₀) − 1)` (s = δ₀ (1 + t²)²), by quadrature.
    fn potential(&self, overlap: f64) -> f64 {
        if overlap <= 0.0 {
            return 0.0;
        }
        if self.threshold <= 0.0 {
            return 0.8 * self.coefficient * overlap * overlap.sqrt().sqrt();
        }
        let onset = self.threshold.powf(2.0 / 3.0);
        if overlap <= onset {
            return 0.0;
        }
        let t_end = ((overlap / onset).sqrt() - 1.0).max(0.0).sqrt();
        self.coefficient * onset * onset.sqrt().sqrt() * scaled_impulse(t_end)
    }
}

#[cfg(test)]
mod tests {
    use super::super::restitution::Restitution;
    use super::*;

    /// The baseline pair of docs/physics.md §1: glass, E = 10 MPa, d_l = 4 mm, d_f = d_l/7.
    fn pair() -> PairConstants {
        let glass = |name: &str, d: f64| crate::scene::Particle {
            name: name.into(),
            material: "glass".into(),
            diameter: d,
            density: 2500.0,
            young: 1e7,
            poisson: 0.17,
        };
        PairConstants::new(&glass("large", 4e-3), &glass("fine", 4e-3 / 7.0))
    }

    fn frozen(e: f64, pull_off_force: f64) -> RestitutionNet {
        FromSpec::freeze(
            &DampingSpec::RestitutionNet { restitution: e },
            &DampingConstants {
                pair: pair(),
                pull_off_force,
            },
        )
    }

    /// Without pull-off the net dashpot is `restitution`'s C δ^{1/4}: damp √(m K) = C, since
    /// √(3/2)·√(4/3) = √2 (§3.2), both from the definition and as frozen.
    #[test]
    fn without_pull_off_it_is_the_hertz_dashpot() {
        let c = pair();
        for e in [0.2, 0.5, 0.8, 0.95] {
            let hertz: Restitution = FromSpec::freeze(
                &DampingSpec::Restitution { restitution: e },
                &DampingConstants {
                    pair: c,
                    pull_off_force: 0.0,
                },
            );
            let net = frozen(e, 0.0);
            let damp_c = lammps_damp(e) * (c.fine_mass * c.hertz_stiffness).sqrt();
            assert!((damp_c / hertz.coefficient - 1.0).abs() < 1e-14, "{e}");
            for overlap in [1e-9, 3e-7, 1e-5, 2e-4] {
                let reference = hertz.coefficient(overlap);
                let defined =
                    net_restitution_damping(e, c.fine_mass, c.hertz_stiffness, 0.0, overlap);
                assert!((defined / reference - 1.0).abs() < 1e-13, "{e} {overlap}");
                assert_eq!(net.coefficient(overlap), reference, "{e} {overlap}");
                assert!((net.potential(overlap) / hertz.potential(overlap) - 1.0).abs() < 1e-15);
            }
        }
    }

    /// η_n = 0 wherever the Hertz force does not exceed F_c, and for δ ≤ 0.
    #[test]
    fn no_dashpot_below_the_pull_off_force() {
        let c = pair();
        let f_c = 1e-4;
        let net = frozen(0.8, f_c);
        let onset = (f_c / c.hertz_stiffness).powf(2.0 / 3.0);
        for overlap in [-1e-6, 0.0, 1e-3 * onset, 0.5 * onset, 0.999_999 * onset] {
            assert_eq!(net.coefficient(overlap), 0.0, "{overlap}");
            assert_eq!(net.potential(overlap), 0.0, "{overlap}");
            assert_eq!(
                net_restitution_damping(0.8, c.fine_mass, c.hertz_stiffness, f_c, overlap),
                0.0
            );
        }
        // At the onset itself only round-off is left: η_n starts from 0 continuously.
        assert!(net.coefficient(onset) < 1e-5 * net.coefficient(2.0 * onset));
        assert!(net.coefficient(1.000_001 * onset) > 0.0);
    }

    /// One overlap by hand: e = 0.8, m = 1e-6 kg, K = 1e6 N m^-3/2, F_c = 1e-3 N, δ = 1e-4 m:
    /// Kδ^{3/2} = 1e-6·1e6 = 1 N, net 0.999 N, √(m·0.999/δ) = √(9.99e-3) = 0.099_950 N s/m;
    /// ln 0.8 = −0.223_144, damp = 1.224_745·1.825_742·0.223_144/√(9.869_604 + 0.049_793)
    /// = √5·0.223_144/3.149_507 = 0.498_964/3.149_507 = 0.158_426; η_n = 0.015_835 N s/m.
    #[test]
    fn a_value_by_hand() {
        let eta = net_restitution_damping(0.8, 1e-6, 1e6, 1e-3, 1e-4);
        assert!((lammps_damp(0.8) - 0.158_426).abs() < 1e-6, "{}", lammps_damp(0.8));
        assert!((eta - 0.015_835).abs() < 1e-6, "{eta}");
        // The frozen form gives the same with C = damp √(m K), a = F_c/K.
        let frozen = RestitutionNet {
            coefficient: lammps_damp(0.8) * (1e-6f64 * 1e6).sqrt(),
            threshold: 1e-3 / 1e6,
        };
        assert!((frozen.coefficient(1e-4) / eta - 1.0).abs() < 1e-13);
    }

    /// G is the integral of η_n: against a fine midpoint sum in δ (independent of the
    /// substitution the quadrature uses), just past the onset and far beyond it.
    #[test]
    fn potential_is_the_integral_of_the_coefficient() {
        let c = pair();
        let f_c = 2e-4;
        let net = frozen(0.6, f_c);
        let onset = (f_c / c.hertz_stiffness).powf(2.0 / 3.0);
        for end in [1.01 * onset, 1.5 * onset, 4.0 * onset, 300.0 * onset] {
            let n = 400_000;
            let h = (end - onset) / n as f64;
            let sum: f64 = (0..n)
                .map(|k| net.coefficient(onset + (k as f64 + 0.5) * h) * h)
                .sum();
            let g = net.potential(end);
            // The midpoint sum's own error is largest at the √ onset of η_n.
            assert!((g / sum - 1.0).abs() < 2e-7, "{end}: {g} {sum}");
        }
        // Continuous at the onset and increasing.
        assert_eq!(net.potential(onset), 0.0);
        assert!(net.potential(1.000_001 * onset) >= 0.0);
        assert!(net.potential(2.0 * onset) > net.potential(1.5 * onset));
    }
}
