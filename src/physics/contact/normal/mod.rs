//! Normal slot: the elastic/cohesive normal force F_ne(δ) (docs/physics.md §2).
//!
//! One file per law; each implements [`NormalModel`] and [`FromSpec`]. The frozen law gets
//! the concrete type through `freeze`; [`AnyNormal`] is the same choice as a value, for the
//! code that evaluates the law outside the inner loop (collision solve, stability, energy).
//! What the reports say about a declared law (its name, label and cohesion) is
//! [`DescribeNormal`], implemented in the same file, and read through `NormalSpec::name`,
//! `NormalSpec::label` and `NormalSpec::cohesion`, generated from the same list.

use super::slot::{FromSpec, NumberFormat, slot_models};
use crate::physics::params::PairConstants;
use crate::scene::NormalSpec;
use crate::spec::args::Args;
use crate::spec::{BOND_NUMBER, Key, Kind, SURFACE_ENERGY_RANGE, optional};
use crate::units::{DIMENSIONLESS, SURFACE_ENERGY};
use std::f64::consts::PI;

/// The slot's models, `NormalSpec` variant => module::Type, from the scene's list
/// (`contact_models!`, one line per model with its spec variant). Passes the list to
/// [`slot_models!`](super::slot::slot_models) (`pub mod`, `NormalVisitor`, `freeze`) and
/// builds [`AnyNormal`] from it, the runtime choice used outside the inner loop, and the
/// `NormalSpec` methods that forward to each model's [`DescribeNormal`].
macro_rules! normal_models {
    (; $($variant:ident => $module:ident :: $model:ident),+ $(,)?) => {
        slot_models! {
            NormalSpec => NormalModel, visitor NormalVisitor;
            $($variant => $module::$model),+
        }

        /// The normal law of a scene, resolved from its [`NormalSpec`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum AnyNormal {
            $($variant($model),)+
        }

        impl AnyNormal {
            pub fn new(spec: &NormalSpec, constants: &PairConstants) -> Self {
                match spec {
                    $(NormalSpec::$variant { .. } => {
                        AnyNormal::$variant(FromSpec::freeze(spec, constants))
                    })+
                }
            }
        }

        /// What the reports say about a declared law: each model's [`DescribeNormal`].
        impl NormalSpec {
            /// The law's name in figure legends (`"Hertz"`, `"DMT"`, `"JKR"`).
            pub fn name(&self) -> &'static str {
                match self {
                    $(NormalSpec::$variant { .. } => <$model as DescribeNormal>::NAME,)+
                }
            }
            /// The report text of the declared law, e.g. `dmt, σ = 0.003 J/m²`, its numbers
            /// printed by `number`.
            pub fn label(&self, number: NumberFormat) -> String {
                match self {
                    $(NormalSpec::$variant { .. } => {
                        <$model as DescribeNormal>::label(self, number)
                    })+
                }
            }
            /// The law's cohesion; `None` for a non-cohesive law.
            pub fn cohesion(&self) -> Option<Cohesion> {
                match self {
                    $(NormalSpec::$variant { .. } => <$model as DescribeNormal>::cohesion(self),)+
                }
            }
        }

        impl NormalModel for AnyNormal {
            fn elastic_force(&self, overlap: f64) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.elastic_force(overlap),)+
                }
            }
            fn potential(&self, overlap: f64) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.potential(overlap),)+
                }
            }
            fn contact_radius(&self, overlap: f64) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.contact_radius(overlap),)+
                }
            }
            fn separation_overlap(&self) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.separation_overlap(),)+
                }
            }
            fn cap_force(&self, elastic: f64, damping: f64) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.cap_force(elastic, damping),)+
                }
            }
            fn pull_off_force(&self) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.pull_off_force(),)+
                }
            }
            fn stiffness(&self) -> f64 {
                match self {
                    $(AnyNormal::$variant(m) => m.stiffness(),)+
                }
            }
        }
    };
}

crate::scene::normal_list!(normal_models! {});

// The cohesive laws' shared parameters (`dmt`, `jkr`): exactly one sets σ.

pub(super) const BOND: Key = optional("bond", Kind::Quantity(DIMENSIONLESS), BOND_NUMBER, "");
pub(super) const BOND_DMT: Key =
    optional("bond_dmt", Kind::Quantity(DIMENSIONLESS), BOND_NUMBER, "");
pub(super) const SURFACE_ENERGY_KEY: Key = optional(
    "surface_energy",
    Kind::Quantity(SURFACE_ENERGY),
    SURFACE_ENERGY_RANGE,
    "σ",
);
pub(super) const COHESION: &[&str] = &["bond", "surface_energy", "bond_dmt"];

/// σ of a cohesive normal model, J/m²: given, or from a Bond number through the pull-off
/// force F_c = k π σ r_eff of the law (DMT k = 4, §2.3; JKR k = 3, §2.4); `bond_dmt` always
/// uses the DMT relation. Exactly one of [`COHESION`] is given (checked before building).
pub(super) fn declared_surface_energy(a: &Args, pull_off_factor: f64) -> f64 {
    let pair = a.pair();
    if let Some(s) = a.optional_number("surface_energy") {
        s
    } else if let Some(bo) = a.optional_number("bond_dmt") {
        bo * pair.weight / (4.0 * PI * pair.effective_radius)
    } else {
        let bo = a.number("bond");
        bo * pair.weight / (pull_off_factor * PI * pair.effective_radius)
    }
}

/// What a normal law says about itself outside the contact law, from its declared spec:
/// the reports' text and the cohesion they plot. One impl per model file, next to its
/// `FromSpec`; `spec` is the model's own variant (the generated `NormalSpec` methods
/// dispatch on it), so a variant without an impl does not compile.
pub trait DescribeNormal {
    /// Name in figure legends and per-law lines (`"Hertz"`, `"DMT"`, `"JKR"`).
    const NAME: &'static str;
    /// Report text of the declared law (parameter tables, figure titles), its numbers
    /// printed by `number`.
    fn label(spec: &NormalSpec, number: NumberFormat) -> String;
    /// The law's cohesion; `None` for a non-cohesive law.
    fn cohesion(spec: &NormalSpec) -> Option<Cohesion>;
}

/// The cohesion of a normal law: surface energy and pull-off relation (docs/physics.md §2.2–§2.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cohesion {
    /// σ, J/m².
    pub surface_energy: f64,
    /// k of the pull-off force `F_c = k π σ r_eff`: 4 for DMT (§2.2), 3 for JKR (§2.4).
    pub pull_off_factor: f64,
}

impl Cohesion {
    /// Pull-off force `F_c = k π σ r_eff`, N (the frozen law's `pull_off_force`).
    pub fn pull_off_force(&self, effective_radius: f64) -> f64 {
        self.pull_off_factor * std::f64::consts::PI * self.surface_energy * effective_radius
    }
}

/// A normal elastic/cohesive law of the fine–large contact.
pub trait NormalModel: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// Static normal force F_ne(δ) of an existing contact (no damping), N, repulsive positive.
    fn elastic_force(&self, overlap: f64) -> f64;
    /// Stored (elastic + cohesive) energy of an existing contact at overlap δ, J:
    /// `U(δ) = ∫₀^δ F_ne(s) ds`, so `dU/dδ = F_ne` (the force along the separation r is
    /// `−dU/dr`, with dδ = −dr) and U(0) = 0 where a contact forms (docs/physics.md §2;
    /// the energy account of `measure energy`).
    fn potential(&self, overlap: f64) -> f64;
    /// Contact radius a(δ), m (√(r_eff δ) for Hertz and DMT, §0; the JKR root, §2.4).
    fn contact_radius(&self, overlap: f64) -> f64;
    /// Does a contact exist at overlap δ? A new contact needs δ > 0; an existing one persists
    /// while δ > [`separation_overlap`](Self::separation_overlap).
    #[inline]
    fn touching(&self, overlap: f64, existing: bool) -> bool {
        if existing {
            overlap > self.separation_overlap()
        } else {
            overlap > 0.0
        }
    }
    /// Overlap at which an existing contact breaks: 0, or −δ_c for JKR (§2.4), m.
    #[inline]
    fn separation_overlap(&self) -> f64 {
        0.0
    }
    /// Normal force F_n0 that caps friction, rolling and twisting (§4, Marshall 2009 eq. 43):
    /// `|F_ne + 2F_c|` for cohesive laws, `|F_ne + F_damp|` for non-cohesive Hertz.
    fn cap_force(&self, elastic: f64, damping: f64) -> f64;
    /// Pull-off force (maximum tension) of the law, N: 0, F_c = 4πσr_eff, or 3πσr_eff.
    fn pull_off_force(&self) -> f64;
    /// Hertz prefactor K = (4/3) E_eff √r_eff of the law's elastic part, N m^-3/2.
    fn stiffness(&self) -> f64;

    /// Time scale of a contact entered at normal speed `speed` by a body of mass `mass`:
    /// the Hertz contact time `3.2181 (m²/(K² v))^{1/5}` (§8) at the larger of `speed` and
    /// the cohesive speed `√(2 F_c δ_c/m)`, δ_c = (F_c/K)^{2/3} (the well of a captured
    /// fine), s. Sets the sub-step of the adaptive integrator inside an impact.
    fn contact_time(&self, speed: f64, mass: f64) -> f64 {
        let k = self.stiffness();
        let f_c = self.pull_off_force();
        let cohesive = (2.0 * f_c * (f_c / k).powf(2.0 / 3.0) / mass).sqrt();
        let v = speed.max(cohesive).max(f64::MIN_POSITIVE);
        crate::physics::params::HERTZ_TIME_CONSTANT * (mass * mass / (k * k * v)).powf(0.2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `dU/dδ = F_ne` for every law: a central difference of the potential against the
    /// force. Step h = 1e-4 δ: truncation error h² F''/6 ≈ 1e-9 relative, round-off
    /// ε U / h ≈ 1e-12; the bound 1e-6 of max(|F|, F_c) leaves room for JKR's radius
    /// solve (Newton-polished to ~1e-15).
    #[test]
    fn potential_derivative_is_the_force() {
        // Glass fine on a glass sphere (d_l = 4 mm, d_f = d_l/7, E = 10 MPa), σ of Bo ≈ 8.
        let (k, r, e) = (4.0 / 3.0 * 5.1e6 * 2.86e-4f64.sqrt(), 2.86e-4, 5.1e6);
        let sigma = 1.3e-5;
        let laws = [
            AnyNormal::Hertz(Hertz {
                stiffness: k,
                effective_radius: r,
            }),
            AnyNormal::Dmt(Dmt {
                stiffness: k,
                effective_radius: r,
                pull_off: dmt::dmt_pull_off_force(sigma, r),
            }),
            AnyNormal::Jkr(Jkr {
                modulus: e,
                effective_radius: r,
                surface_energy: sigma,
                pull_off_distance: jkr::jkr_pull_off_distance(sigma, r, e),
            }),
        ];
        for law in laws {
            let scale_force = |d: f64| law.elastic_force(d).abs().max(law.pull_off_force());
            let lowest = law.separation_overlap() * 0.99;
            let mut overlaps: Vec<f64> = (1..=40).map(|i| 1e-8 * 1.4f64.powi(i)).collect();
            if lowest < 0.0 {
                overlaps.extend((1..10).map(|i| lowest * i as f64 / 10.0));
            }
            for d in overlaps {
                let h = 1e-4 * d.abs();
                let slope = (law.potential(d + h) - law.potential(d - h)) / (2.0 * h);
                let f = law.elastic_force(d);
                assert!(
                    (slope - f).abs() <= 1e-6 * scale_force(d),
                    "{law:?} at δ = {d:e}: dU/dδ = {slope:e}, F = {f:e}"
                );
            }
            // U(0) = 0 up to round-off of G(a₀) − G(a₀) (JKR), ~1e-18 of F_c δ_c here.
            assert!(law.potential(0.0).abs() < 1e-24, "{law:?}: U(0) = 0");
        }
    }
}
