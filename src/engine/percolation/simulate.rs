//! One fine's run from release to retirement or `until` (docs/physics.md §14.5): exact
//! free-flight jumps, integrated contact steps, rest detection, and the observer's hooks.

use super::context::Context;
use super::error::{self, EngineError};
use super::flight::{first_step_below, free_flight_steps, parabola};
use super::release::release_position;
use super::{BLOW_UP_OVERLAP_DF, EngineStats, FinalState, FineRecord};
use crate::engine::adaptive;
use crate::engine::fine::{ActiveContacts, FineState, MAX_CONTACTS};
use crate::engine::hooks::{ContactStart, FineHooks, Flight, Frame, Step};
use crate::engine::integrator::{initial_forces, step_with};
use crate::physics::contact::ContactLaw;
use crate::scene::{Integrator, Scene};
use glam::DVec3;
use std::sync::atomic::Ordering;

/// Contact steps between two looks at the abort flag (cheap; bounds the wasted work after
/// another fine blew up).
const ABORT_CHECK_STEPS: u64 = 4096;

/// Simulate fine `index` from release to retirement or `until`, observed by `hooks`. One
/// function on purpose: it is the per-fine step loop (free flight, a step, contact
/// bookkeeping, rest and exit tests), kept whole so that the compiler keeps the fine's
/// state local across them; its phases are marked by comments.
pub(super) fn simulate_fine<L: ContactLaw, H: FineHooks>(
    ctx: &Context<'_, L>,
    scene: &Scene,
    mut hooks: H,
    index: u32,
) -> Result<(FineRecord, EngineStats, H), EngineError> {
    // The step's constants; a moving bed changes only their gravity, piece by piece.
    let mut params = ctx.params;
    let dt = params.dt;
    let forcing = &ctx.forcing;
    let (gravity, mut piece_end) = forcing.piece(0);
    params.gravity = gravity;
    // The bound on the frame gravity's size for free flight (|g| is −g_z for the lab's).
    let mut g = if forcing.is_static() {
        -gravity.z
    } else {
        gravity.length()
    };
    let grid = ctx.grid;
    let mut frame = Frame {
        grid,
        dt,
        top: ctx.top,
        steps: ctx.steps,
        until: ctx.until,
        fine_mass: params.fine_mass,
        gravity,
        window_steps: ctx.window_steps,
    };
    let start = release_position(ctx.seed, index, ctx.box_xy, ctx.z_release);
    let mut fine = FineState::at_rest(start);
    // The energy account's accumulator only when an observer of this fine reads it.
    let work = hooks.nonconservative_work();
    let mut contacts = ActiveContacts::<L::History>::new();
    // The adaptive step's working memory, reused by every step of this fine.
    let mut scratch = adaptive::Scratch::<L::History>::new();
    initial_forces(
        ctx.law,
        &mut fine,
        &mut contacts,
        |visit: &mut dyn FnMut(u32, DVec3)| grid.candidates(start, &mut *visit),
        &params,
    );

    let mut record = FineRecord {
        fine: index,
        position: start,
        state: FinalState::Free,
        t_end: ctx.until,
        collisions: 0,
        contacts_at_end: 0,
        z_release: ctx.z_release,
    };
    let mut stats = EngineStats {
        fines: 1,
        ..Default::default()
    };
    let mut n: u64 = 0;
    let mut anchor = fine.position;
    let mut anchor_step: u64 = 0;
    // Step at which the current rest began (the at-rest criterion of §14.5 holds since).
    let mut rest_since: Option<u64> = None;
    // Step at which the current free flight began (release, or the last separation).
    let mut free_since: u64 = 0;
    let mut exited = false;
    hooks.on_release(&frame, &fine);
    let blow_up = |n: u64, cause: String, fine: &FineState| {
        error::blow_up(
            scene,
            |at, visit| ctx.grid.candidates(at, visit),
            index,
            n as f64 * dt,
            cause,
            fine,
            ctx.z_release,
        )
    };

    while n < ctx.steps {
        if n >= piece_end {
            let (gravity, end) = forcing.piece(n);
            params.gravity = gravity;
            frame.gravity = gravity;
            g = gravity.length();
            piece_end = end;
        }
        let p = &params;
        let gravity = p.gravity;
        if contacts.is_empty() && fine.lead == 0.0 && ctx.settings.exact_free_flight {
            let mut k =
                free_flight_steps(grid.clearance(fine.position), fine.velocity.length(), g, dt);
            // A jump stays inside the piece of constant frame gravity.
            k = k.min(ctx.steps - n).min(piece_end - n);
            if k >= 1 {
                let (x, v) = (fine.position, fine.velocity);
                let mut end = parabola(x, v, gravity, k as f64 * dt);
                // The centre passes the bed bottom inside the jump: stop at the first step
                // below it, as fixed stepping would.
                if end.z < ctx.bottom {
                    k = first_step_below(x, v, gravity, dt, k, ctx.bottom);
                    end = parabola(x, v, gravity, k as f64 * dt);
                }
                let exits = end.z < ctx.bottom;
                let flight = Flight {
                    from: n,
                    k,
                    x,
                    v,
                    exits,
                };
                fine.position = end;
                fine.velocity = v + gravity * (k as f64 * dt);
                n += k;
                stats.free_flight_jumps += 1;
                stats.steps_skipped += k;
                anchor = fine.position;
                anchor_step = n;
                hooks.on_flight(&frame, &flight, &fine);
                if exits {
                    exited = true;
                    break;
                }
                continue;
            }
        }

        let v_before = fine.velocity;
        let events = if let Integrator::Adaptive { tolerance } = p.integrator {
            // Adaptive sub-steps: candidates re-queried as the fine moves.
            let query =
                |at: DVec3, visit: &mut dyn FnMut(u32, DVec3)| grid.candidates(at, &mut *visit);
            // The energy account's accumulator only when an observer reads it.
            let events = if work {
                adaptive::advance_with::<L, true>(
                    ctx.law,
                    &mut fine,
                    &mut contacts,
                    &mut scratch,
                    query,
                    grid.margin(),
                    p,
                    tolerance,
                )
            } else {
                adaptive::advance_with::<L, false>(
                    ctx.law,
                    &mut fine,
                    &mut contacts,
                    &mut scratch,
                    query,
                    grid.margin(),
                    p,
                    tolerance,
                )
            };
            if events.failed {
                return Err(blow_up(
                    n + 1,
                    "the adaptive step size collapsed inside a contact".into(),
                    &fine,
                ));
            }
            events
        } else {
            // One velocity-Verlet step. Candidates are searched at x(t+Δt), computed exactly
            // as the step computes it (same operations, same bits).
            let predicted =
                fine.position + dt * (fine.velocity + 0.5 * dt / p.fine_mass * fine.force);
            let spheres =
                |visit: &mut dyn FnMut(u32, DVec3)| grid.candidates(predicted, &mut *visit);
            let events = if work {
                step_with::<L, true>(ctx.law, &mut fine, &mut contacts, spheres, p)
            } else {
                step_with::<L, false>(ctx.law, &mut fine, &mut contacts, spheres, p)
            };
            debug_assert_eq!(predicted, fine.position);
            events
        };
        n += 1;
        stats.contact_steps += u64::from(events.substeps);
        stats.max_overlap = stats.max_overlap.max(events.max_overlap);
        if n.is_multiple_of(ABORT_CHECK_STEPS) && ctx.abort.load(Ordering::Relaxed) {
            return Err(EngineError::Aborted);
        }

        if !(fine.position.is_finite() && fine.velocity.is_finite()) {
            return Err(blow_up(
                n,
                "its position or velocity is not finite".into(),
                &fine,
            ));
        }
        if events.max_overlap > ctx.blow_up_overlap {
            return Err(blow_up(
                n,
                format!(
                    "overlap {:.3e} m = {:.3} d_f exceeds {BLOW_UP_OVERLAP_DF} d_f",
                    events.max_overlap,
                    events.max_overlap / (2.0 * p.fine_radius)
                ),
                &fine,
            ));
        }
        if events.overflow {
            return Err(EngineError::ContactOverflow {
                fine: index,
                t: n as f64 * dt,
                max: MAX_CONTACTS,
            });
        }
        let touching = events.contacts_after > 0;
        if events.contacts_before == 0 && (touching || events.new_contacts > 0) {
            record.collisions += 1;
            let start = ContactStart {
                n,
                v_before,
                sphere: contacts
                    .ids()
                    .first()
                    .copied()
                    .unwrap_or(events.first_sphere),
                free_since,
            };
            hooks.on_contact_start(&frame, &start, &fine);
        }
        if (events.contacts_before > 0 || events.new_contacts > 0) && !touching {
            free_since = n;
            hooks.on_contact_end(&frame, n);
        }
        if fine.position.z < ctx.bottom {
            exited = true;
            break;
        }
        // At rest (§14.5): in contact, every spring below its cap, and within the anchor ball
        // for a whole window T_w; the anchor resets when any of these fails.
        if !touching || !events.below_caps || (fine.position - anchor).length() > ctx.rest_radius {
            anchor = fine.position;
            anchor_step = n;
            rest_since = None;
        } else if rest_since.is_none() && n - anchor_step >= ctx.window_steps {
            rest_since = Some(n);
        }
        // A moving bed can release a resting fine again: only a static bed retires it.
        if rest_since.is_some() && ctx.settings.retire && forcing.is_static() {
            break;
        }
        let step = Step {
            n,
            touching,
            resting: rest_since.is_some(),
            contacts: contacts.len(),
        };
        hooks.on_step(&frame, &step, &fine);
    }

    let (state, t_end) = if exited {
        (FinalState::Exited, n as f64 * dt)
    } else if let Some(s) = rest_since {
        (FinalState::Trapped, s as f64 * dt)
    } else {
        (FinalState::Free, ctx.until)
    };
    stats.steps_retired = ctx.steps - n;
    record.position = grid.wrap(fine.position);
    record.state = state;
    record.t_end = t_end;
    record.contacts_at_end = contacts.len() as u32;
    hooks.on_end(&frame, n, state, &fine, contacts.len());
    Ok((record, stats, hooks))
}
