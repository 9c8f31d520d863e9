//! A stock-LAMMPS input deck per sweep point of a `pair` scene (docs/lammps.md).
//!
//! The deck runs `pair_style granular` between the fine (type 1) and the fixed target
//! (type 2), LAMMPS's velocity Verlet (`fix nve/sphere`, percolate's `integrator = standard`,
//! docs/physics.md §7.1) at the scene's Δt, gravity on the fine and `fix freeze` on the
//! target. Stock LAMMPS refuses `damping coeff_restitution` with a cohesive normal model, so
//! for DMT and JKR the constant-restitution dashpot `−C δ^{1/4} v_n n` (§3.1) is a second
//! pair style overlaid on the same pair: `dpd/ext/tstat` at zero temperature, whose drag is
//! `−γ w^{2s} v_n n` with `w = 1 − r/r_c`. With `r_c = R_f + R_l` (so `w = δ/r_c`),
//! `s = 1/8` and `γ = C r_c^{1/4}` it is the same force, and its random part is
//! `√(2 k_B T γ) = 0`. The granular part then takes `damping velocity` with a zero
//! coefficient (LAMMPS requires a damping model; `none` is refused).
//!
//! What stock LAMMPS cannot express is refused, with the place in the file and a
//! declaration that would be valid: a percolation or collision experiment, rolling or
//! twisting coefficients that percolate makes contact-dependent (§14.4) where LAMMPS takes
//! constants, the `constant` rolling model, and a tangential dashpot on a cohesive law.

use std::fmt::Write as _;
use std::ops::Range;

use crate::diag::Diagnostics;
use crate::dsl::parse::parse_file;
use crate::dsl::syntax::{Item, Setting};
use crate::engine::pair::{SLIDE_CONTACT_TC, STICK_ANGLE_DEG};
use crate::engine::rest::REST_RADIUS_DF;
use crate::physics::contact::damping::restitution::restitution_damping_coefficient;
use crate::physics::contact::normal::jkr::jkr_pull_off_distance;
use crate::physics::contact::rolling::sds::default_rolling_damping;
use crate::physics::pair_start;
use crate::physics::params::PairConstants;
use crate::scene::{
    DampingSpec, Experiment, Integrator, NormalSpec, RollingSpec, Scenario, Scene, TangentialSpec,
    TwistingSpec, VariableValue,
};

/// The oldest LAMMPS release the decks are written for (`pair_style granular` with
/// `dmt`/`jkr`, `dpd/ext/tstat`).
pub const LAMMPS_VERSION: &str = "22Jul2025";

/// Exponent `s` of `dpd/ext/tstat`'s weight `w = 1 − r/r_c`: the drag is `γ w^{2s} v_n`, so
/// `s = 1/8` gives the δ^{1/4} of the constant-restitution dashpot (docs/physics.md §3.1).
pub const DASHPOT_WEIGHT_EXPONENT: f64 = 0.125;

/// Neighbour skin, in d_f: the fine moves less than 1e-3 d_f per step at the stable Δt, so
/// the list is rebuilt every few hundred steps at most.
const SKIN_DF: f64 = 0.1;

/// One sweep point's deck.
#[derive(Clone, Debug, PartialEq)]
pub struct Deck {
    /// Index of the sweep point.
    pub point: usize,
    /// `in.lammps`.
    pub input: String,
    /// `point.json`: the numbers a reader of the deck's trajectory needs to classify the
    /// outcome as percolate does (§14.6), and the swept values.
    pub point_json: String,
}

/// Every point's deck, and what the decks change from the scene (printed as warnings).
#[derive(Clone, Debug, PartialEq)]
pub struct Decks {
    pub decks: Vec<Deck>,
    pub warnings: Vec<String>,
}

/// The granular coefficients and the overlaid dashpot of one scene, SI.
#[derive(Clone, Debug, PartialEq)]
struct PairCoeffs {
    /// `pair_coeff 1 2 granular …` after the types.
    granular: String,
    /// `γ` of `dpd/ext/tstat` (N s m⁻¹), when the normal law is cohesive and damped.
    dashpot_gamma: Option<f64>,
    /// Centre distance at which the contact ends (JKR: beyond touching by δ_c), m.
    separation: f64,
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

/// A number as LAMMPS reads it back exactly: the shortest text that round-trips.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Where in the source a refusal points: the value of `key` in the `contact` block, or the
/// block of `kind`, or the file's start.
struct Places {
    items: Vec<Item>,
}

impl Places {
    fn new(source: &str) -> Self {
        Places {
            items: parse_file(source).map(|f| f.items).unwrap_or_default(),
        }
    }

    fn block(&self, kind: &str) -> Option<(&[Setting], Range<usize>)> {
        self.items.iter().find_map(|item| match item {
            Item::Block { kind: k, body, .. } if k.name == kind => {
                Some((body.as_slice(), k.span.clone()))
            }
            _ => None,
        })
    }

    fn contact_key(&self, key: &str) -> Range<usize> {
        match self.block("contact") {
            Some((body, block)) => body
                .iter()
                .find(|s| s.key.name == key)
                .map_or(block, |s| s.key.span.start..s.value.span.end),
            None => 0..0,
        }
    }

    fn experiment(&self, kind: &str) -> Range<usize> {
        self.block(kind).map_or(0..0, |(_, span)| span)
    }
}

/// The scene's contact as `pair_coeff 1 2 granular` coefficients, or the refusals.
fn pair_coeffs(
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
        DampingSpec::Restitution { restitution } => *restitution,
    });
    let mut ok = true;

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
    })
}

/// The swept variables of a point, as `name = value` (SI numbers).
fn swept(scene: &Scene) -> Vec<(String, String)> {
    scene
        .variables
        .iter()
        .filter(|v| v.swept)
        .map(|v| {
            let value = match &v.value {
                VariableValue::Number(x) => num(*x),
                VariableValue::Text(s) => s.clone(),
            };
            (v.name.clone(), value)
        })
        .collect()
}

/// The deck of one pair point (its coefficients already checked).
fn pair_deck(scenario: &Scenario, scene: &Scene, coeffs: &PairCoeffs) -> Deck {
    let Experiment::Pair {
        drop,
        offset,
        until,
        dt,
        ..
    } = scene.experiment
    else {
        unreachable!("only pair scenes reach the deck writer")
    };
    let c = PairConstants::new(&scene.large, &scene.fine);
    let reach = c.fine_radius + c.large_radius;
    // The checker refuses an offset that misses the target.
    let start = pair_start::start(scene, drop, offset).expect("checked pair start");
    let steps = (until / dt).ceil() as u64;
    let half = 2.0 * reach + drop;
    let swept = swept(scene);
    let mut d = String::new();
    let w = &mut d;
    let _ = writeln!(
        w,
        "# LAMMPS input deck written by percolate {} (`percolate export lammps`)",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        w,
        "# scenario `{}` ({}), sweep point {}{}",
        scenario.name,
        scenario.path.display(),
        scene.point,
        if swept.is_empty() {
            String::new()
        } else {
            format!(
                ": {}",
                swept
                    .iter()
                    .map(|(n, v)| format!("{n} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let _ = writeln!(
        w,
        "# For stock LAMMPS {LAMMPS_VERSION} or later: lmp -in p{P}.lammps. What maps to what: docs/lammps.md.",
        P = scene.point
    );
    let _ = writeln!(
        w,
        "# Writes p{P}-trajectory.txt: every step, the fine's centre relative to the target's, and its velocity (SI).",
        P = scene.point
    );
    let _ = writeln!(w);
    let _ = writeln!(w, "units           si");
    let _ = writeln!(w, "dimension       3");
    let _ = writeln!(w, "atom_style      sphere");
    let _ = writeln!(w, "atom_modify     map array");
    let _ = writeln!(w, "boundary        m m m");
    let _ = writeln!(w, "newton          off");
    let _ = writeln!(w, "comm_modify     vel yes");
    let _ = writeln!(
        w,
        "region          box block {a} {b} {a} {b} {a} {b} units box",
        a = num(-half),
        b = num(half)
    );
    let _ = writeln!(w, "create_box      2 box");
    let _ = writeln!(
        w,
        "# atom 1: the target `{}`, held fixed; atom 2: the fine `{}`, released from rest",
        scene.large.name, scene.fine.name
    );
    let _ = writeln!(w, "create_atoms    2 single 0 0 0 units box");
    let _ = writeln!(
        w,
        "create_atoms    1 single {} {} {} units box",
        num(start.x),
        num(start.y),
        num(start.z)
    );
    for (ty, p) in [(1, &scene.fine), (2, &scene.large)] {
        let _ = writeln!(w, "set             type {ty} diameter {}", num(p.diameter));
        let _ = writeln!(w, "set             type {ty} density {}", num(p.density));
    }
    let _ = writeln!(w, "group           fine type 1");
    let _ = writeln!(w, "group           target type 2");
    let _ = writeln!(w);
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
    let _ = writeln!(
        w,
        "neighbor        {} bin",
        num(SKIN_DF * scene.fine.diameter)
    );
    let _ = writeln!(w, "neigh_modify    delay 0 every 1 check yes");
    let _ = writeln!(w);
    let _ = writeln!(w, "fix             freeze target freeze");
    let _ = writeln!(
        w,
        "fix             gravity fine gravity {} vector 0 0 -1",
        num(scene.scales.g)
    );
    let _ = writeln!(w, "fix             integrate fine nve/sphere");
    let _ = writeln!(w, "timestep        {}", num(dt));
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "variable        r equal sqrt((x[2]-x[1])^2+(y[2]-y[1])^2+(z[2]-z[1])^2)"
    );
    let _ = writeln!(
        w,
        "fix             trajectory all print 1 \"$(step) $(time:%.17g) $(x[2]-x[1]:%.17g) $(y[2]-y[1]:%.17g) $(z[2]-z[1]:%.17g) $(vx[2]:%.17g) $(vy[2]:%.17g) $(vz[2]:%.17g)\" file p{P}-trajectory.txt screen no title \"# step t_s x_m y_m z_m vx vy vz\"",
        P = scene.point
    );
    // percolate's pair run stops once the fine has left the target below its centre and
    // falls (§14.6); the deck does the same, so that it does not integrate a long fall.
    let _ = writeln!(
        w,
        "variable        gone equal \"(z[2] < z[1]) && (v_r > {}) && (vz[2] < 0)\"",
        num(coeffs.separation)
    );
    let _ = writeln!(
        w,
        "fix             gone all halt 1 v_gone > 0.5 error continue"
    );
    let _ = writeln!(w, "thermo          10000");
    let _ = writeln!(w, "run             {steps}");

    let json = serde_json::json!({
        "point": scene.point,
        "swept": swept.iter().map(|(n, v)| (n.clone(), serde_json::Value::String(v.clone()))).collect::<serde_json::Map<_, _>>(),
        "dt_s": dt,
        "until_s": until,
        "steps": steps,
        "reach_m": reach,
        "separation_m": coeffs.separation,
        "d_f_m": scene.fine.diameter,
        "t_c_s": scene.scales.t_c,
        "t_g_s": scene.scales.t_g,
        "slide_contact_tc": SLIDE_CONTACT_TC,
        "stick_angle_deg": STICK_ANGLE_DEG,
        "rest_radius_df": REST_RADIUS_DF,
    });
    Deck {
        point: scene.point,
        input: d,
        point_json: serde_json::to_string_pretty(&json).expect("plain JSON") + "\n",
    }
}

/// Every point's deck, or every reason stock LAMMPS cannot run this scene (with the place in
/// the file and what would be valid).
pub fn decks(scenario: &Scenario) -> Result<Decks, Diagnostics> {
    let places = Places::new(&scenario.source);
    let mut diagnostics = Diagnostics::new();
    diagnostics.add_source(&scenario.path, &scenario.source);
    let mut refuse = |span: Range<usize>, message: String, hints: Vec<String>| {
        diagnostics.error_with(&scenario.path, span, message, hints);
    };
    let mut warnings = Vec::new();
    let mut decks = Vec::new();
    for scene in &scenario.points {
        match scene.experiment {
            Experiment::Pair { integrator, .. } => {
                if integrator != Integrator::Standard {
                    let message = format!(
                        "{}: warning: the deck integrates with LAMMPS's velocity Verlet at the scene's dt, which is percolate's `integrator = standard`; this scene uses `{}`, so compare the deck with a run at `integrator = standard`",
                        scenario.path.display(),
                        match integrator {
                            Integrator::Adaptive { .. } => "adaptive",
                            Integrator::Synchronized => "synchronized",
                            Integrator::Standard => "standard",
                        }
                    );
                    if !warnings.contains(&message) {
                        warnings.push(message);
                    }
                }
                if let Some(coeffs) = pair_coeffs(scene, &places, &mut refuse) {
                    decks.push(pair_deck(scenario, scene, &coeffs));
                }
            }
            Experiment::Percolation { .. } => refuse(
                places.experiment("percolation"),
                "`percolate export lammps` writes decks for `pair` scenes only; a percolation scene (a bed of frozen spheres) is not supported yet".to_string(),
                vec!["valid: a `pair { target, projectile, drop, offset, until, dt }` experiment (e.g. scenarios/two-particle.scn)".to_string()],
            ),
            Experiment::Collision { .. } => refuse(
                places.experiment("collision"),
                "a `collision` experiment is the 1-D normal-collision equation (§12), not a particle simulation, so there is no LAMMPS deck for it".to_string(),
                vec!["valid: a `pair { target, projectile, drop, offset, until, dt }` experiment (e.g. scenarios/two-particle.scn)".to_string()],
            ),
        }
    }
    diagnostics.normalize();
    if diagnostics.has_errors() {
        return Err(diagnostics);
    }
    Ok(Decks { decks, warnings })
}
