//! The adaptive impact step measured for the scene's own contact law.
//!
//! The adaptive scheme's e_eff error is second order, ≈ A (h/τ)², and A depends on the law
//! and on the impact speed: 0.04–0.35 far above the sticking threshold, growing as
//! ≈ 0.5/√(v/v_cr − 1) towards it, where e_eff ∝ √(v − v_cr) magnifies any error
//! (examples/near_threshold). One A for every impact must cover the threshold's; measuring
//! A(v) lets the many fast impacts take 2–4× fewer sub-steps at the same error. Before a
//! run, head-on impacts of the scene's fine onto one sphere, with gravity, are integrated
//! at the uniform step and at half its count, at speeds from 1.01 v_cr up (from 0.01 to 10
//! v_g without cohesion), against the 1-D normal-collision reference; each
//! gives A(v), and the table ([`ImpactSteps`]) sets h(v) = τ √(tol / (3 A(v))), the margin
//! of 3 the uniform rule keeps over the test grid's worst case.
//!
//! Undamped laws keep the uniform step: their e_eff error is tiny, but the 100-bounce energy
//! drift target (1e-5) needs it.
//!
//! The table moves every adaptive trajectory, and it is made inside the pair and percolation
//! stages, not cached on its own: a change of any constant here must bump
//! [`super::adaptive::REVISION`], which those stages' keys hash.

use super::fine::{ActiveContacts, FineState};
use super::integrator::{initial_forces, step};
use super::step::{IMPACT_NODES, ImpactSteps, StepParams};
use crate::physics::collision::NormalCollision;
use crate::physics::contact::ContactLaw;
use crate::scene::{Integrator, Scene};
use glam::DVec3;

/// Margin of the measured table over its A(v) (the uniform rule's over the grid's worst).
const MARGIN: f64 = 3.0;
/// Calibration speeds over v_cr for a cohesive law: dense near the threshold, where A(v)
/// changes fastest.
const NEAR_THRESHOLD: [f64; 12] = [
    1.01, 1.02, 1.05, 1.1, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0,
];
/// Below this fraction of v_cr an impact takes the far nodes' count (it sticks; see
/// [`impact_steps`]).
const BELOW_THRESHOLD: f64 = 0.99;
/// Calibration speeds over v_g for a law without a threshold (none at the test grid's 0.3
/// and 1 v_g, tests/it/accuracy.rs, so that the grid checks the table between its nodes).
const ABOUT_V_G: [f64; 9] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 2.0, 5.0, 10.0];
/// Slowest sticking threshold calibrated as one, in v_g (the slowest cohesionless node,
/// [`ABOUT_V_G`], is 0.01 v_g).
const MIN_THRESHOLD_VG: f64 = 1e-4;
/// Fastest calibration speed, in v_g.
const MAX_SPEED_VG: f64 = 10.0;
/// Fewest sub-steps per contact time in the table.
const MIN_STEPS: f64 = 8.0;
/// Most, in uniform counts (the threshold's worst nodes need up to ≈ 1.3×).
const MAX_UNIFORM: f64 = 4.0;
/// A pilot impact still in contact after this many contact times has stuck.
const STUCK_AFTER: f64 = 50.0;
/// Incidences (from the normal, degrees) of the oblique pilots of a law with tangential,
/// rolling or twisting springs: the worst oblique error lies where the tangential spring
/// recoils before the contact slides off (≈ 20° at μ 0.3, larger at larger μ), so the
/// incidences span the range.
const OBLIQUE_INCIDENCES: [f64; 4] = [15.0, 25.0, 40.0, 60.0];
/// The oblique pilots aim at this many tolerances of error in the tangential restitution
/// and spin (the estimate's own margin below the 10 × tolerance that tests/it/oblique.rs
/// asserts between nodes and incidences).
const OBLIQUE_SHARE: f64 = 3.0;

const _: () = assert!(NEAR_THRESHOLD.len() < IMPACT_NODES && ABOUT_V_G.len() <= IMPACT_NODES);

/// The impact-step table of `params` for `law` (the scene's, frozen): measured for a damped
/// law under the adaptive integrator, `params.impact_steps` as it is otherwise.
pub fn impact_steps<L: ContactLaw>(law: &L, scene: &Scene, params: &StepParams) -> ImpactSteps {
    let Integrator::Adaptive { tolerance } = params.integrator else {
        return params.impact_steps;
    };
    let uniform = ImpactSteps::for_tolerance(tolerance);
    // Undamped: no dashpot in the law (restitution 1 is frozen as none, contact/frozen.rs).
    if !L::DAMPED {
        return uniform;
    }
    let g = scene.scales.g;
    let reference = NormalCollision::with_mass(scene, params.fine_mass)
        .with_external_force(params.fine_mass * g);
    // A threshold far below every speed a falling fine reaches (Bo = 1e-300, say) is no
    // threshold for the calibration: its speeds would be ~v_cr, whose contacts last
    // ~v^{-1/5} and would take ages to integrate. Such a law is calibrated as cohesionless.
    let v_cr = reference.critical_velocity().v_cr;
    let v_cr = if v_cr >= MIN_THRESHOLD_VG * scene.scales.v_g {
        v_cr
    } else {
        0.0
    };
    // No faster than a fine falling through the bed ever hits a sphere (overlaps grow as
    // v^{4/5}: a soft law at 100 v_cr could push the fine through the sphere's centre).
    let fastest = MAX_SPEED_VG * scene.scales.v_g;
    let mut speeds: Vec<f64> = if v_cr > 0.0 {
        NEAR_THRESHOLD.iter().map(|f| f * v_cr).collect()
    } else {
        ABOUT_V_G.iter().map(|f| f * scene.scales.v_g).collect()
    };
    let first = speeds[0];
    speeds.retain(|&v| v <= fastest.max(first));
    let n_uniform = uniform.uniform;
    let a: Vec<f64> = speeds
        .iter()
        .map(|&v| {
            let e_reference = reference.solve(v).e_eff;
            [n_uniform, (0.5 * n_uniform).ceil()]
                .iter()
                .map(|&n| {
                    let p = pilot_params(params, g, n);
                    let max_time = STUCK_AFTER * law.contact_time(v, p.fine_mass);
                    let e = head_on_impact(law, &p, v, 0.0, max_time).e_eff;
                    (e - e_reference).abs() * n * n
                })
                .fold(0.0, f64::max)
        })
        .collect();
    // With history springs (tangential, rolling, twisting), their oscillation in the
    // contact (≈ 1.3–1.8 times the normal frequency for the default stiffnesses) sets an
    // error of its own: the same A (h/τ)² form, measured on oblique pilots at each speed
    // and estimated from the two counts alone (Richardson: f(n/2) − f(n) ≈ 3 A/n² for a
    // second-order scheme), as there is no 1-D reference for it.
    let a_oblique: Vec<f64> = if std::mem::size_of::<L::History>() > 0 {
        speeds
            .iter()
            .map(|&v| oblique_coefficient(law, params, g, v, n_uniform))
            .collect()
    } else {
        vec![0.0; speeds.len()]
    };
    let mut nodes: Vec<(f64, f64)> = Vec::with_capacity(IMPACT_NODES);
    for (k, &v) in speeds.iter().enumerate() {
        // A node takes the largest A of itself and its neighbours: an error that changes
        // sign between two speeds must not leave one node with an accidental zero.
        let lo = k.saturating_sub(1);
        let hi = (k + 2).min(a.len());
        let a_k = a[lo..hi].iter().copied().fold(0.0, f64::max);
        let a_t = a_oblique[lo..hi].iter().copied().fold(0.0, f64::max);
        let steps = (MARGIN * a_k / tolerance)
            .max(a_t / (OBLIQUE_SHARE * tolerance))
            .sqrt()
            .ceil();
        nodes.push((v, steps.clamp(MIN_STEPS, MAX_UNIFORM * n_uniform)));
    }
    if v_cr > 0.0 {
        // Below the threshold the fine sticks, and whether it does is decided by the
        // energy it keeps, whose error is the far nodes' (≈ A_∞ (h/τ)² of the impact
        // energy, against a margin 1 − (v/v_cr)²): no magnification as for e_eff ∝ √(v −
        // v_cr) above it. Up to 0.99 v_cr the last node's count, then the threshold's.
        let far = nodes.last().map_or(n_uniform, |&(_, n)| n);
        nodes.insert(0, (BELOW_THRESHOLD * v_cr, far));
    }
    let mut table = ImpactSteps {
        len: nodes.len(),
        graded: false,
        ..uniform
    };
    table.nodes[..nodes.len()].copy_from_slice(&nodes);
    table
}

/// The step of a calibration pilot: `n` uniform impact sub-steps per contact time, no cap
/// margin, gravity `g` along −z.
fn pilot_params(params: &StepParams, g: f64, n: f64) -> StepParams {
    StepParams {
        gravity: DVec3::new(0.0, 0.0, -g),
        cap_margin: None,
        impact_steps: ImpactSteps {
            graded: false,
            ..ImpactSteps::uniform(n)
        },
        ..*params
    }
}

/// A of the tangential restitution and spin of oblique impacts at normal speed `v`: the
/// largest `|f(n/2) − f(n)| n²/3` over [`OBLIQUE_INCIDENCES`] and the two outcomes, with
/// n the uniform count; 0 where a pilot sticks.
fn oblique_coefficient<L: ContactLaw>(
    law: &L,
    params: &StepParams,
    g: f64,
    v: f64,
    n_uniform: f64,
) -> f64 {
    let half = (0.5 * n_uniform).ceil();
    let mut worst: f64 = 0.0;
    for incidence in OBLIQUE_INCIDENCES {
        let tangential = v * incidence.to_radians().tan();
        let pilot = |n: f64| {
            let p = pilot_params(params, g, n);
            let max_time = STUCK_AFTER * law.contact_time(v, p.fine_mass);
            oblique_impact(law, &p, v, tangential, max_time)
        };
        let (Some(fine), Some(coarse)) = (pilot(n_uniform), pilot(half)) else {
            continue;
        };
        let a = (fine.0 - coarse.0).abs().max((fine.1 - coarse.1).abs())
            * (n_uniform * n_uniform / 3.0);
        worst = worst.max(a);
    }
    worst
}

/// A fine touching a sphere at the origin on its top (δ = 0 at t = 0) with normal speed
/// `v_n` and tangential speed `v_t` along x: (tangential restitution v_x/v_t, spin
/// R_f ω_y/v_t) once the contact has ended, `None` if it lasts `max_time`.
pub fn oblique_impact<L: ContactLaw>(
    law: &L,
    p: &StepParams,
    v_n: f64,
    v_t: f64,
    max_time: f64,
) -> Option<(f64, f64)> {
    let reach = p.fine_radius + p.sphere_radius;
    let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
    let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach));
    fine.velocity = DVec3::new(v_t, 0.0, -v_n);
    let mut contacts = ActiveContacts::<L::History>::new();
    initial_forces(law, &mut fine, &mut contacts, target, p);
    let max_steps = 4 + (max_time / p.dt).ceil() as u64;
    let mut touched = false;
    for _ in 0..max_steps {
        let events = step(law, &mut fine, &mut contacts, target, p);
        touched |= events.contacts_after > 0 || events.new_contacts > 0;
        if touched && events.contacts_after == 0 {
            return Some((
                fine.velocity.x / v_t,
                p.fine_radius * fine.angular_velocity.y / v_t,
            ));
        }
    }
    None
}

/// One head-on impact of [`head_on_impact`]: its e_eff and the sub-steps it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadOnImpact {
    /// Speed at separation over the impact speed; 0 if the fine has stuck.
    pub e_eff: f64,
    /// Force evaluations (and free-flight segments) of the steps that saw the contact: one
    /// per step for the fixed-step schemes, the sub-steps for the adaptive one.
    pub substeps: u64,
}

/// A fine dropped head-on onto a sphere at the origin under `p` (its gravity pressing the
/// fine in), touching it at speed `v0` a fraction `phase` of a step Δt after a step
/// boundary. e_eff is the speed at separation (δ = 0 on the way out, −δ_c for JKR, from the
/// exact free-flight energy after the step that ended the contact) over v0, as in the 1-D
/// reference; 0 if the fine is still in contact after `max_time`. The calibration's pilot
/// and the benchmark kernel's head-on probe (`bench::kernel`).
pub fn head_on_impact<L: ContactLaw>(
    law: &L,
    p: &StepParams,
    v0: f64,
    phase: f64,
    max_time: f64,
) -> HeadOnImpact {
    let g = -p.gravity.z;
    let reach = p.fine_radius + p.sphere_radius;
    let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
    // Falling freely, the fine reaches δ = 0 at speed v0 after T = (1 + phase) Δt.
    let t_touch = (1.0 + phase) * p.dt;
    let u0 = v0 - g * t_touch;
    let z0 = reach + u0 * t_touch + 0.5 * g * t_touch * t_touch;
    let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, z0));
    fine.velocity = DVec3::new(0.0, 0.0, -u0);
    let mut contacts = ActiveContacts::<L::History>::new();
    initial_forces(law, &mut fine, &mut contacts, target, p);
    let max_steps = 4 + (max_time / p.dt).ceil() as u64;
    let mut touched = false;
    let mut substeps = 0;
    for _ in 0..max_steps {
        let events = step(law, &mut fine, &mut contacts, target, p);
        touched |= events.contacts_after > 0 || events.new_contacts > 0;
        if touched {
            substeps += u64::from(events.substeps);
        }
        if touched && events.contacts_after == 0 {
            let v = fine.velocity.z;
            let lift = fine.position.z - (reach + law.reach());
            return HeadOnImpact {
                e_eff: (v * v + 2.0 * g * lift).max(0.0).sqrt() / v0,
                substeps,
            };
        }
    }
    HeadOnImpact {
        e_eff: 0.0,
        substeps,
    }
}
