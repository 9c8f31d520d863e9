//! One time step of one fine against fixed spheres: LAMMPS velocity Verlet (§7.1), with the
//! synchronized contact frame of Vyas et al. (§7.2), or the adaptive scheme of
//! [`super::adaptive`] (the default).

use super::fine::{ActiveContacts, FineState, MAX_CONTACTS};
use crate::physics::contact::{ContactLaw, Kinematics};
use crate::scene::Integrator;
use glam::DVec3;

pub use super::step::{ImpactSteps, StepEvents, StepParams};

/// How the candidate spheres of a step move (docs/physics.md §16.4). The contact law sees
/// the fine relative to the sphere it touches: `v − u − (R_f + R_s) Ω × n` and `ω − Ω` (the
/// contact point's relative velocity is then the law's slip, `v_t − R_f ω × n`, of a
/// fixed sphere), so every sub-model holds unchanged.
pub trait SphereMotion {
    /// `false` for a bed at rest: the step then compiles to the static bed's, op for op.
    const MOVES: bool;
    /// Centre velocity u and spin Ω of sphere `id` at the step's velocity time level.
    fn motion(&self, id: u32) -> (DVec3, DVec3);
}

/// The static bed: every sphere at rest.
#[derive(Clone, Copy, Debug)]
pub struct AtRest;

impl SphereMotion for AtRest {
    const MOVES: bool = false;
    #[inline(always)]
    fn motion(&self, _: u32) -> (DVec3, DVec3) {
        (DVec3::ZERO, DVec3::ZERO)
    }
}

/// Contact forces at the current state (first force evaluation before the first step,
/// with the velocities taken as they are): fills `fine.force`/`fine.torque`.
pub fn initial_forces<L: ContactLaw>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    spheres: impl FnMut(&mut dyn FnMut(u32, DVec3)),
    params: &StepParams,
) -> StepEvents {
    let mut p = *params;
    p.dt = 0.0;
    contact_forces(law, fine, contacts, spheres, &p, 0.0, &AtRest)
}

/// Advance one fine by Δt. `spheres` must call its argument once per candidate sphere with
/// its id and centre (periodic image already applied); candidates need only include spheres
/// within `R_f + R_s + law.reach()` of the fine. Allocation-free.
///
/// 1. `v ← v + Δt F/(2m)`, `x ← x + Δt v`, `ω ← ω + Δt τ/(2I)`;
/// 2. contact forces at x(t+Δt) with v, ω at t+Δt/2 (frame n_half of §7.2), plus m g;
/// 3. `v ← v + Δt F/(2m)`, `ω ← ω + Δt τ/(2I)`.
#[inline]
pub fn step<L: ContactLaw>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    spheres: impl FnMut(&mut dyn FnMut(u32, DVec3)),
    params: &StepParams,
) -> StepEvents {
    step_with::<L, true>(law, fine, contacts, spheres, params)
}

/// [`step`]; `WORK = false` compiles out the energy account's accumulator
/// ([`FineState::nonconservative_work`] stays as it is; the trajectory is unchanged).
#[inline]
pub fn step_with<L: ContactLaw, const WORK: bool>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    spheres: impl FnMut(&mut dyn FnMut(u32, DVec3)),
    params: &StepParams,
) -> StepEvents {
    step_among::<L, WORK, AtRest>(law, fine, contacts, spheres, params, &AtRest)
}

/// [`step_with`] among spheres that move as `motion` says (the fixed-step schemes only:
/// the adaptive scheme's impact calibration and error estimate assume fixed spheres, and
/// a scene asking for both is refused at check).
#[inline]
pub fn step_among<L: ContactLaw, const WORK: bool, S: SphereMotion>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    spheres: impl FnMut(&mut dyn FnMut(u32, DVec3)),
    params: &StepParams,
    motion: &S,
) -> StepEvents {
    if let Integrator::Adaptive { tolerance } = params.integrator {
        assert!(
            !S::MOVES,
            "the adaptive integrator among moving spheres is refused at check"
        );
        let mut spheres = spheres;
        // A scratch per step: these callers (pair drops, probes) are not the hot path; the
        // percolation engine keeps one per fine.
        return super::adaptive::advance_with::<L, WORK>(
            law,
            fine,
            contacts,
            &mut super::adaptive::Scratch::new(),
            |_, visit| spheres(visit),
            f64::INFINITY,
            params,
            tolerance,
        );
    }
    let (v0, w0, fc0) = (
        fine.velocity,
        fine.angular_velocity,
        fine.conservative_force,
    );
    let half = 0.5 * params.dt;
    fine.velocity += half / params.fine_mass * fine.force;
    fine.position += params.dt * fine.velocity;
    fine.angular_velocity += half / params.fine_inertia * fine.torque;
    let events = contact_forces(law, fine, contacts, spheres, params, params.dt, motion);
    fine.velocity += half / params.fine_mass * fine.force;
    fine.angular_velocity += half / params.fine_inertia * fine.torque;
    if WORK {
        fine.add_nonconservative_work(
            params.dt,
            v0,
            w0,
            fc0,
            params.fine_mass,
            params.fine_inertia,
        );
    }
    events
}

/// Force evaluation: contacts (created, updated, broken) and gravity. `dt` is the
/// history increment (0 for the initial evaluation); `frame_dt` sets n_half.
#[inline]
fn contact_forces<L: ContactLaw, S: SphereMotion>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    mut spheres: impl FnMut(&mut dyn FnMut(u32, DVec3)),
    params: &StepParams,
    frame_dt: f64,
    motion: &S,
) -> StepEvents {
    let mut events = StepEvents {
        contacts_before: contacts.len(),
        max_overlap: f64::NEG_INFINITY,
        ..Default::default()
    };
    let mut force = params.fine_mass * params.gravity;
    let mut conservative = force;
    let mut torque = DVec3::ZERO;
    let mut kept: u32 = 0;
    let mut all_below = true;
    let reach_radius = params.fine_radius + params.sphere_radius;
    let (x, v, w) = (fine.position, fine.velocity, fine.angular_velocity);
    let synchronized = params.integrator == Integrator::Synchronized;
    spheres(&mut |id, centre| {
        let separation = x - centre;
        let r = separation.length();
        let overlap = reach_radius - r;
        let existing = contacts.position(id);
        if !law.touching(overlap, existing.is_some()) {
            return;
        }
        let slot = match existing {
            Some(k) => k,
            None => match contacts.push(id) {
                Some(k) => {
                    events.new_contacts += 1;
                    k
                }
                None => {
                    events.overflow = true;
                    return;
                }
            },
        };
        let n_full = separation / r;
        // The fine relative to the sphere (SphereMotion); the static bed's own values.
        let (v_rel, w_rel, spin) = if S::MOVES {
            let (u, spin) = motion.motion(id);
            (v - u, w - spin, spin)
        } else {
            (v, w, DVec3::ZERO)
        };
        let n_half = if synchronized {
            (separation - 0.5 * frame_dt * v_rel).normalize()
        } else {
            n_full
        };
        let velocity = if S::MOVES {
            v_rel - (params.fine_radius + params.sphere_radius) * spin.cross(n_half)
        } else {
            v_rel
        };
        let kinematics = Kinematics {
            overlap,
            n_full,
            n_half,
            velocity,
            angular_velocity: w_rel,
            dt: params.dt,
        };
        let out = law.compute(&kinematics, contacts.history_mut(slot));
        if let Some(margin) = params.cap_margin {
            all_below &= law.below_caps(&kinematics, &contacts.histories()[slot], margin);
        }
        force += out.force;
        // F_n holds the dashpot −η_n v·n_half (frozen.rs): the rest is the law's U'(δ).
        conservative += (out.normal_force + out.normal_damping * velocity.dot(n_half)) * n_half;
        torque += out.torque;
        kept |= 1 << slot;
        events.max_overlap = events.max_overlap.max(overlap);
    });
    const _: () = assert!(MAX_CONTACTS <= 32);
    contacts.retain_mask(kept);
    fine.force = force;
    fine.conservative_force = conservative;
    fine.torque = torque;
    events.contacts_after = contacts.len();
    events.below_caps = params.cap_margin.is_some() && all_below && !contacts.is_empty();
    events.substeps = 1;
    events
}
