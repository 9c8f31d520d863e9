//! Why a percolation run stops, with the cause named: a fine released inside a
//! sphere (before any step), a time step too large for the stiffness, or a material so soft
//! that the physical overlap passes the blow-up bound.

use super::context::Context;
use super::{BLOW_UP_OVERLAP_DF, release_position};
use crate::engine::fine::FineState;
use crate::physics::contact::ContactLaw;
use crate::physics::contact::normal::{AnyNormal, NormalModel};
use crate::physics::params::PairConstants;
use crate::physics::stability::{MAX_DT_CONTACT_TIMES, contact_time_scale};
use crate::scene::{Integrator, Scene};
use glam::DVec3;

/// Energy a fine may appear to gain before a blow-up counts as numerical, as a share of the
/// energy it released by falling (plus m_f g d_f): contacts only dissipate, so a state
/// holding more than its release energy was made by the integrator; 1 % is far above the
/// adaptive scheme's error (≤ 1e-6 m_f g d_l per contact, docs/performance.md) and far below what an
/// unresolved impact creates.
const ENERGY_GAIN_SHARE: f64 = 0.01;

/// Why a run stopped.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EngineError {
    #[error("the scene's experiment is `{0}`, not `percolation`")]
    NotPercolation(&'static str),
    #[error("percolation needs {what}, got {value}")]
    Invalid { what: &'static str, value: f64 },
    #[error("numerical blow-up of fine {fine} at t = {t:.6e} s: {cause}; {hint}")]
    BlowUp {
        fine: u32,
        t: f64,
        cause: String,
        dt: f64,
        dt_tc: f64,
        /// What to change, from the diagnosed cause (dt, soft material, tolerance).
        hint: String,
    },
    #[error(
        "fine {fine} is released inside bed sphere {sphere}: its centre at z = {z:.4e} m \
         overlaps it by {overlap:.3e} m = {overlap_df:.3} d_f before any step; the release \
         plane (`release = {release:.4e} m` above the highest bed centre) must clear the bed: \
         use release ≥ R_l + R_f = {reach:.4e} m (e.g. `release = d_f + d_l`)"
    )]
    ReleaseOverlap {
        fine: u32,
        sphere: u32,
        z: f64,
        overlap: f64,
        overlap_df: f64,
        release: f64,
        reach: f64,
    },
    #[error(
        "fine {fine} at t = {t:.6e} s touches more than {max} bed spheres at once (contact \
         overflow): the bed overlaps or the fine is inside it; check the bed (its maximum overlap) \
         and reduce dt"
    )]
    ContactOverflow { fine: u32, t: f64, max: usize },
    /// Internal: this fine was stopped because another one failed (never returned).
    #[error("stopped because another fine failed")]
    Aborted,
}

/// The error for fine `fine` if its release point overlaps a bed sphere.
pub(super) fn release_overlap<L: ContactLaw>(
    ctx: &Context<'_, L>,
    scene: &Scene,
    fine: u32,
    release: f64,
) -> Option<EngineError> {
    let at = release_position(ctx.seed, fine, ctx.box_xy, ctx.z_release);
    let reach = ctx.params.fine_radius + ctx.params.sphere_radius;
    let mut worst: Option<(u32, f64)> = None;
    ctx.grid.candidates(at, |id, centre| {
        let overlap = reach - (at - centre).length();
        if overlap > 0.0 && worst.is_none_or(|(_, o)| overlap > o) {
            worst = Some((id, overlap));
        }
    });
    let (sphere, overlap) = worst?;
    Some(EngineError::ReleaseOverlap {
        fine,
        sphere,
        z: at.z,
        overlap,
        overlap_df: overlap / scene.scales.d_f,
        release,
        reach,
    })
}

/// The blow-up of fine `index` at time `t`, with its cause diagnosed from the fine's energy:
/// kinetic + gravitational + the normal law's stored energy U(δ) of every overlap. Contacts
/// only dissipate, so that energy cannot exceed the release energy m_f g z_release; if it
/// does, the integrator made it (a dt too large for the stiffness, named with t_c and the
/// largest safe step), else the overlap is what the force law gives (a soft material).
/// `spheres(at, visit)` visits the spheres near `at` (the bed's grid, or the pair's target),
/// so that the percolation and the pair engines diagnose alike.
pub(crate) fn blow_up(
    scene: &Scene,
    mut spheres: impl FnMut(DVec3, &mut dyn FnMut(u32, DVec3)),
    index: u32,
    t: f64,
    cause: String,
    fine: &FineState,
    z_release: f64,
) -> EngineError {
    let dt = scene.experiment.dt().unwrap_or(f64::NAN);
    let integrator = scene
        .experiment
        .integrator()
        .unwrap_or(Integrator::Synchronized);
    let scales = &scene.scales;
    let c = PairConstants::new(&scene.large, &scene.fine);
    let law = AnyNormal::new(&scene.contact.normal, &c);
    let reach = c.fine_radius + c.large_radius;
    let mut stored = 0.0;
    if fine.position.is_finite() {
        spheres(fine.position, &mut |_, centre| {
            let overlap = reach - (fine.position - centre).length();
            if overlap > 0.0 {
                stored += law.potential(overlap);
            }
        });
    }
    let g = scales.g;
    let energy = 0.5 * c.fine_mass * fine.velocity.length_squared()
        + 0.5 * c.fine_inertia * fine.angular_velocity.length_squared()
        + c.fine_mass * g * fine.position.z
        + stored;
    let fall = c.fine_mass * g * (z_release - fine.position.z).max(0.0);
    let allowed =
        c.fine_mass * g * z_release + ENERGY_GAIN_SHARE * (fall + c.fine_mass * g * scales.d_f);
    let tau = contact_time_scale(scene);
    let safe = MAX_DT_CONTACT_TIMES * tau;
    let hint = if let Integrator::Adaptive { tolerance } = integrator {
        if energy.is_finite() && energy <= allowed {
            soft_hint(&c)
        } else {
            format!(
                "the adaptive integrator (tolerance {tolerance:e}) did not resolve the contact \
                 (the fine holds {:.3e} J more than its release energy): tighten the tolerance, \
                 e.g. `integrator = adaptive(tolerance = {:e})`, or use a fixed step \
                 dt ≤ {safe:.3e} s",
                energy - c.fine_mass * g * z_release,
                tolerance / 10.0
            )
        }
    } else if energy.is_finite() && energy <= allowed && dt <= safe {
        soft_hint(&c)
    } else {
        format!(
            "the time step dt = {dt:.4e} s ({:.3} t_c) is too large for the stiffness \
             (t_c = {:.4e} s, contact time {tau:.4e} s; the fine gained energy): reduce dt to \
             at most the largest safe step {safe:.4e} s = {MAX_DT_CONTACT_TIMES} × the contact \
             time, e.g. dt = 0.05 t_c, or use `integrator = adaptive`",
            dt / scales.t_c,
            scales.t_c
        )
    };
    EngineError::BlowUp {
        fine: index,
        t,
        cause,
        dt,
        dt_tc: dt / scales.t_c,
        hint,
    }
}

/// The overlap is physical: the force law, not the step, lets the fine sink this deep.
fn soft_hint(c: &PairConstants) -> String {
    format!(
        "the overlap is physical, not numerical (the fine's energy, with the normal law's \
         stored energy, stays within its release energy): the material is too soft for the \
         small-overlap contact model (E_eff = {:.3e} Pa; the bound is {BLOW_UP_OVERLAP_DF} d_f); \
         raise `young` (the overlap scales as E^(-2/5)) or weaken the cohesion; a smaller dt \
         will not help",
        c.effective_modulus,
    )
}
