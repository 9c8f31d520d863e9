//! The one mapping of a scene's contact law onto `pair_style granular` coefficients (and the
//! overlaid zero-temperature `dpd/ext/tstat` dashpot of a cohesive law), shared by the pair and
//! the percolation decks (docs/lammps.md).
//!
//! Stock LAMMPS refuses `damping coeff_restitution` with a cohesive normal model, so for DMT
//! and JKR the constant-restitution dashpot `−C δ^{1/4} v_n n` (docs/physics.md §3.1) is a
//! second pair style overlaid on the same pair: `dpd/ext/tstat` at zero temperature, whose
//! drag is `−γ w^{2s} v_n n` with `w = 1 − r/r_c`. With `r_c = R_f + R_l` (so `w = δ/r_c`),
//! `s = 1/8` and `γ = C r_c^{1/4}` it is the same force, and its random part is
//! `√(2 k_B T γ) = 0`. The granular part then takes `damping velocity` with a zero
//! coefficient (LAMMPS requires a damping model; `none` is refused).
//!
//! What stock LAMMPS cannot express is refused, with the place in the file and a declaration
//! that would be valid: rolling or twisting coefficients that percolate makes
//! contact-dependent (§14.4) where LAMMPS takes constants, the `constant` rolling model, and a
//! tangential dashpot on a cohesive law.

use std::fmt::Write as _;
use std::ops::Range;

use super::{Places, num};
use crate::physics::contact::damping::restitution::restitution_damping_coefficient;
use crate::physics::contact::normal::jkr::jkr_pull_off_distance;
use crate::physics::contact::rolling::sds::default_rolling_damping;
use crate::physics::params::PairConstants;
use crate::scene::{DampingSpec, NormalSpec, RollingSpec, Scene, TangentialSpec, TwistingSpec};

/// Exponent `s` of `dpd/ext/tstat`'s weight `w = 1 − r/r_c`: the drag is `γ w^{2s} v_n`, so
/// `s = 1/8` gives the δ^{1/4} of the constant-restitution dashpot (docs/physics.md §3.1).
pub const DASHPOT_WEIGHT_EXPONENT: f64 = 0.125;

/// The granular coefficients and the overlaid dashpot of one scene, SI.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct PairCoeffs {
    /// `pair_coeff 1 2 granular …` after the types.
    pub granular: String,
    /// `γ` of `dpd/ext/tstat` (N s m⁻¹), when the normal law is cohesive and damped.
    pub dashpot_gamma: Option<f64>,
    /// Centre distance at which the contact ends (JKR: beyond touching by δ_c), m.
    pub separation: f64,
    /// `R_f + R_l`, m: where the contact (and the dashpot) begins.
    pub reach: f64,
}

/// Young's modulus and Poisson ratio of one material that LAMMPS mixes into the same
/// `E_eff` and `G_eff` as the fine–large pair (docs/physics.md §1): LAMMPS mixes the pair's
/// single `E, ν` as if both spheres were of it. With `r = G_eff/E_eff`,
/// `ν = (1 − 4r)/(1 − 2r)` and `E = 2(1 − ν²) E_eff`; equal materials give back their own.
pub fn equivalent_material(c: &PairConstants) -> (f64, f64) {
    let r = c.effective_shear_modulus / c.effective_modulus;
    let nu = (1.0 - 4.0 * r) / (1.0 - 2.0 * r);
    (2.0 * (1.0 - nu * nu) * c.effective_modulus, nu)
}

/// The scene's contact as `pair_coeff 1 2 granular` coefficients, or the refusals.
pub(super) fn pair_coeffs(
    scene: &Scene,
    places: &Places,
    refuse: &mut dyn FnMut(Range<usize>, String, Vec<String>),
) -> Option<PairCoeffs> {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let (young, poisson) =
        if (scene.large.young, scene.large.poisson) == (scene.fine.young, scene.fine.poisson) {
            (scene.fine.young, scene.fine.poisson)
        } else {
            equivalent_material(&c)
        };
    let reach = c.fine_radius + c.large_radius;
    let contact = &scene.contact;
    let restitution = contact.damping.as_ref().map(|d| match d {
        DampingSpec::Restitution { restitution } | DampingSpec::RestitutionNet { restitution } => {
            *restitution
        }
    });
    let mut ok = true;
    // The dashpot from the net force is LAMMPS's own coeff_restitution for Hertz (§3.2);
    // stock LAMMPS refuses that with a cohesive law, and the overlaid drag is C δ^{1/4}.
    if let Some(e) = contact
        .damping
        .as_ref()
        .filter(|d| d.from_net_force())
        .and_then(|d| d.hertz_restitution())
        && !matches!(contact.normal, NormalSpec::Hertz)
    {
        ok = false;
        refuse(
            places.contact_key("damping"),
            "stock LAMMPS has no dashpot built from the net cohesive force: its `damping coeff_restitution` refuses a cohesive normal law, and the drag percolate overlays is C δ^{1/4} (docs/physics.md §3.2)".to_string(),
            vec![format!(
                "valid for LAMMPS: `damping = restitution({})`, or `normal = hertz`",
                num(e)
            )],
        );
    }

    // Normal slot and its damping (§2, §3).
    let (normal, cohesive, separation) = match contact.normal {
        // Non-cohesive: LAMMPS's own coeff_restitution is the same dashpot (§3.2), with
        // m_eff = m_f against the frozen target (§3.4).
        NormalSpec::Hertz => (
            match restitution {
                Some(e) => format!(
                    "hertz/material {} {} {} damping coeff_restitution",
                    num(young),
                    num(e),
                    num(poisson)
                ),
                None => format!(
                    "hertz/material {} 0 {} damping velocity",
                    num(young),
                    num(poisson)
                ),
            },
            false,
            reach,
        ),
        NormalSpec::Dmt { surface_energy } => (
            format!(
                "dmt {} 0 {} {} damping velocity",
                num(young),
                num(poisson),
                num(surface_energy)
            ),
            true,
            reach,
        ),
        NormalSpec::Jkr { surface_energy } => (
            format!(
                "jkr {} 0 {} {} damping velocity",
                num(young),
                num(poisson),
                num(surface_energy)
            ),
            true,
            reach + jkr_pull_off_distance(surface_energy, c.effective_radius, c.effective_modulus),
        ),
    };
    let dashpot_gamma = match restitution {
        Some(e) if cohesive => {
            let coefficient = restitution_damping_coefficient(
                e,
                c.effective_modulus,
                c.effective_radius,
                c.fine_mass,
            );
            Some(coefficient * reach.powf(0.25))
        }
        _ => None,
    };

    // Tangential slot (§4): LAMMPS requires one; `linear_nohistory 0 0` is no force.
    let tangential = match contact.tangential {
        None => "tangential linear_nohistory 0 0".to_string(),
        Some(TangentialSpec::Mindlin { friction, damping }) => {
            if damping != 0.0 && cohesive {
                ok = false;
                refuse(
                    places.contact_key("tangential"),
                    format!(
                        "stock LAMMPS cannot give a tangential dashpot (damping = {damping}) with a cohesive normal law: its tangential damping is x_γt times the granular normal damping, which is zero here because the normal dashpot is overlaid as a separate pair style"
                    ),
                    vec![format!(
                        "valid for LAMMPS: `tangential = mindlin(friction = {friction})` (damping 0), or `normal = hertz` with `damping = restitution(e)`"
                    )],
                );
            }
            format!("tangential mindlin NULL {} {}", num(damping), num(friction))
        }
    };

    // Rolling slot (§5): LAMMPS's sds takes constant k_r and γ_r.
    let rolling = match contact.rolling {
        None => String::new(),
        Some(RollingSpec::Sds {
            friction,
            stiffness: Some(k),
            damping: Some(gamma),
        }) => format!(" rolling sds {} {} {}", num(k), num(gamma), num(friction)),
        Some(RollingSpec::Sds {
            friction,
            stiffness,
            damping,
        }) => {
            ok = false;
            // A suggestion: the §5 default k_r = 100 N/m (the Mindlin spring of a resting
            // contact) and half of critical for it, unless the file gives its own.
            let k = stiffness.unwrap_or(100.0);
            let gamma = damping
                .unwrap_or_else(|| default_rolling_damping(k, c.fine_inertia, c.effective_radius));
            refuse(
                places.contact_key("rolling"),
                "stock LAMMPS `rolling sds` takes a constant stiffness and damping; percolate's defaults (k_r = k_t a, γ_r half of critical, §14.4) change with the contact radius".to_string(),
                vec![format!(
                    "valid for LAMMPS: `rolling = sds(friction = {friction}, stiffness = {k} N/m, damping = {gamma:.4e} N*s/m)` (k_r = 100 N/m is §5's suggested value, γ_r half of critical for it)"
                )],
            );
            String::new()
        }
        Some(RollingSpec::Constant { friction }) => {
            ok = false;
            refuse(
                places.contact_key("rolling"),
                "stock LAMMPS has no constant-torque rolling model (`constant`, §5.1)".to_string(),
                vec![format!(
                    "valid for LAMMPS: `rolling = sds(friction = {friction}, stiffness = 100 N/m, damping = {:.4e} N*s/m)`, or no rolling resistance",
                    default_rolling_damping(100.0, c.fine_inertia, c.effective_radius)
                )],
            );
            String::new()
        }
    };

    // Twisting slot (§6): LAMMPS's marshall uses 0.5·k_t·a² with k_t = 8 G_eff.
    let twisting = match contact.twisting {
        None => String::new(),
        Some(TwistingSpec::Marshall { lammps_stiffness }) => {
            if !lammps_stiffness {
                ok = false;
                refuse(
                    places.contact_key("twisting"),
                    "stock LAMMPS `twisting marshall` has the spring 0.5·8G_eff·a²; percolate's default is the Marshall-consistent 4 G_eff a³ (§6, §14.4)".to_string(),
                    vec!["valid for LAMMPS: `twisting = marshall(lammps_stiffness = true)`".to_string()],
                );
            } else if contact.tangential.is_none() {
                ok = false;
                refuse(
                    places.contact_key("twisting"),
                    "LAMMPS `twisting marshall` takes its coefficients from the tangential model, and this contact has none".to_string(),
                    vec!["valid for LAMMPS: add `tangential = mindlin(friction = …)`, or leave twisting out".to_string()],
                );
            }
            " twisting marshall".to_string()
        }
    };

    ok.then(|| PairCoeffs {
        granular: format!("{normal} {tangential}{rolling}{twisting}"),
        dashpot_gamma,
        separation,
        reach,
    })
}

/// The `pair_style` and `pair_coeff` lines of the fine–large pair (types 1 and 2, whichever is
/// which: the pair is symmetric), with the dashpot overlaid when the law is cohesive.
pub(super) fn write_pair_style(w: &mut String, coeffs: &PairCoeffs) {
    let reach = coeffs.reach;
    match coeffs.dashpot_gamma {
        Some(gamma) => {
            let _ = writeln!(
                w,
                "# the constant-restitution dashpot -C delta^(1/4) v_n as a zero-temperature dpd/ext/tstat drag"
            );
            let _ = writeln!(
                w,
                "pair_style      hybrid/overlay granular dpd/ext/tstat 0 0 {} 1",
                num(reach)
            );
            let _ = writeln!(w, "pair_coeff      1 1 none");
            let _ = writeln!(w, "pair_coeff      2 2 none");
            let _ = writeln!(w, "pair_coeff      1 2 granular {}", coeffs.granular);
            let _ = writeln!(
                w,
                "pair_coeff      1 2 dpd/ext/tstat {} 0 {} 0 {}",
                num(gamma),
                num(DASHPOT_WEIGHT_EXPONENT),
                num(reach)
            );
        }
        None => {
            // `hybrid` with one style, so that the pairs that never meet can be `none`.
            let _ = writeln!(w, "pair_style      hybrid granular");
            let _ = writeln!(w, "pair_coeff      1 1 none");
            let _ = writeln!(w, "pair_coeff      2 2 none");
            let _ = writeln!(w, "pair_coeff      1 2 granular {}", coeffs.granular);
        }
    }
}
