//! One fine's run from release to retirement or `until` (docs/physics.md §14.5): exact
//! free-flight jumps, integrated contact steps, rest detection, and the observer's hooks.
//!
//! A run is resumable ([`FineRun::advance`] up to a step, then again), so that fines in a
//! moving bed can all be advanced through one frame interval of the bed's trajectory with
//! that interval's candidate grid before the next is built (docs/physics.md §16.4); a
//! static bed advances each fine once, to `until`.

use super::context::Context;
use super::error::{self, EngineError};
use super::flight::{first_step_below, free_flight_steps, parabola};
use super::release::release_position;
use super::{BLOW_UP_OVERLAP_DF, EngineStats, FinalState, FineRecord};
use crate::bed::trajectory::Trajectory;
use crate::engine::adaptive;
use crate::engine::fine::{ActiveContacts, FineState, MAX_CONTACTS};
use crate::engine::grid::BedGrid;
use crate::engine::hooks::{ContactStart, FineHooks, Flight, Frame, Step};
use crate::engine::integrator::{SphereMotion, StepParams, initial_forces, step_among, step_with};
use crate::physics::contact::ContactLaw;
use crate::scene::{Integrator, Scene};
use glam::DVec3;
use std::sync::atomic::Ordering;

/// Contact steps between two looks at the abort flag (cheap; bounds the wasted work after
/// another fine blew up).
const ABORT_CHECK_STEPS: u64 = 4096;

/// The spheres a fine meets over a stretch of steps: the static bed's grid, or the grid of
/// one frame of a moving bed with the trajectory to the next frame.
#[derive(Clone, Copy)]
pub(super) struct Spheres<'a> {
    pub grid: &'a BedGrid,
    pub moving: Option<Interval<'a>>,
}

/// Frame interval `k` of a moving bed, `[t_k, t_k + h]`.
#[derive(Clone, Copy)]
pub(super) struct Interval<'a> {
    pub trajectory: &'a Trajectory,
    pub k: usize,
    /// t_k, s.
    pub t0: f64,
    /// How far any sphere strays from its frame-k centre in the interval, m
    /// ([`Trajectory::stray`]): the grid was built with this much more margin, and free
    /// flight keeps this much more clearance.
    pub stray: f64,
}

impl Interval<'_> {
    /// Fraction of the interval at time `t`.
    #[inline]
    fn s(&self, t: f64) -> f64 {
        ((t - self.t0) / self.trajectory.interval).clamp(0.0, 1.0)
    }

    /// Centre of sphere `id` at time `t`, continuous in time (not wrapped), m.
    #[inline]
    fn centre(&self, id: u32, t: f64) -> DVec3 {
        let i = id as usize;
        self.trajectory.frames[self.k].positions[i]
            + self.trajectory.at(self.k, i, self.s(t)).displacement
    }
}

/// The velocities of the spheres of an interval at one time (the step's velocity level).
struct MovingAt<'a> {
    interval: Interval<'a>,
    s: f64,
}

impl SphereMotion for MovingAt<'_> {
    const MOVES: bool = true;
    #[inline]
    fn motion(&self, id: u32) -> (DVec3, DVec3) {
        let m = self
            .interval
            .trajectory
            .at(self.interval.k, id as usize, self.s);
        (m.velocity, m.spin)
    }
}

/// What the hooks see of the run: its constants, the spheres' grid and the step's gravity.
fn hook_frame<'a, L: ContactLaw>(
    ctx: &Context<'_, L>,
    grid: &'a BedGrid,
    params: &StepParams,
    moving: Option<(&'a Trajectory, usize)>,
) -> Frame<'a> {
    Frame {
        grid,
        dt: params.dt,
        top: ctx.top,
        steps: ctx.steps,
        until: ctx.until,
        fine_mass: params.fine_mass,
        gravity: params.gravity,
        window_steps: ctx.window_steps,
        moving,
    }
}

/// One fine's state between stretches: the loop's locals, kept whole.
pub(super) struct FineRun<L: ContactLaw, H> {
    params: StepParams,
    piece_end: u64,
    /// The bound on the frame gravity's size for free flight.
    g: f64,
    fine: FineState,
    contacts: ActiveContacts<L::History>,
    scratch: adaptive::Scratch<L::History>,
    hooks: H,
    work: bool,
    record: FineRecord,
    stats: EngineStats,
    n: u64,
    anchor: DVec3,
    anchor_step: u64,
    /// Among moving spheres: the sphere whose frame holds the anchor.
    anchor_sphere: Option<u32>,
    /// Step at which the current rest began (the at-rest criterion of §14.5 holds since).
    rest_since: Option<u64>,
    /// Step at which the current free flight began (release, or the last separation).
    free_since: u64,
    exited: bool,
    /// Exited or retired: nothing more to integrate.
    done: bool,
    index: u32,
}

impl<L: ContactLaw, H: FineHooks> FineRun<L, H> {
    /// Fine `index` at its release, observed by `hooks`.
    pub(super) fn start(ctx: &Context<'_, L>, mut hooks: H, index: u32) -> Self {
        // The step's constants; a moving bed changes only their gravity, piece by piece.
        let mut params = ctx.params;
        let forcing = &ctx.forcing;
        let (gravity, piece_end) = forcing.piece(0);
        params.gravity = gravity;
        // The bound on the frame gravity's size for free flight (|g| is −g_z for the lab's).
        let g = if forcing.is_static() {
            -gravity.z
        } else {
            gravity.length()
        };
        let grid = ctx.grid;
        let frame = hook_frame(ctx, grid, &params, None);
        let start = release_position(ctx.seed, index, ctx.box_xy, ctx.z_release);
        let mut fine = FineState::at_rest(start);
        // At rest relative to the bed (§16.4); the static bed's fines at rest.
        if ctx.release_velocity != DVec3::ZERO {
            fine.velocity = ctx.release_velocity;
        }
        // The energy account's accumulator only when an observer of this fine reads it.
        let work = hooks.nonconservative_work();
        let mut contacts = ActiveContacts::<L::History>::new();
        initial_forces(
            ctx.law,
            &mut fine,
            &mut contacts,
            |visit: &mut dyn FnMut(u32, DVec3)| grid.candidates(start, &mut *visit),
            &params,
        );
        let record = FineRecord {
            fine: index,
            position: start,
            state: FinalState::Free,
            t_end: ctx.until,
            collisions: 0,
            contacts_at_end: 0,
            z_release: ctx.z_release,
        };
        hooks.on_release(&frame, &fine);
        FineRun {
            params,
            piece_end,
            g,
            anchor: fine.position,
            fine,
            contacts,
            // The adaptive step's working memory, reused by every step of this fine.
            scratch: adaptive::Scratch::<L::History>::new(),
            hooks,
            work,
            record,
            stats: EngineStats {
                fines: 1,
                ..Default::default()
            },
            n: 0,
            anchor_step: 0,
            anchor_sphere: None,
            rest_since: None,
            free_since: 0,
            exited: false,
            done: false,
            index,
        }
    }

    /// Whether the fine has exited or been retired.
    pub(super) fn done(&self) -> bool {
        self.done
    }

    /// Advance the fine to step `stop` (≤ the run's steps) among `spheres`, or until it
    /// exits or is retired. One function on purpose: it is the per-fine step loop (free
    /// flight, a step, contact bookkeeping, rest and exit tests), kept whole so that the
    /// compiler keeps the fine's state local across them; its phases are marked by comments.
    pub(super) fn advance(
        &mut self,
        ctx: &Context<'_, L>,
        scene: &Scene,
        spheres: Spheres<'_>,
        stop: u64,
    ) -> Result<(), EngineError> {
        if self.done {
            return Ok(());
        }
        // The loop's scalars as locals, written back when the stretch ends.
        let (mut params, mut piece_end, mut g) = (self.params, self.piece_end, self.g);
        let (mut n, mut anchor, mut anchor_step) = (self.n, self.anchor, self.anchor_step);
        let mut anchor_sphere = self.anchor_sphere;
        let (mut rest_since, mut free_since) = (self.rest_since, self.free_since);
        let mut exited = false;
        let mut retired = false;
        let (work, index) = (self.work, self.index);
        let FineRun {
            fine,
            contacts,
            scratch,
            hooks,
            record,
            stats,
            ..
        } = self;
        let dt = params.dt;
        let forcing = &ctx.forcing;
        let grid = spheres.grid;
        // Free flight keeps the spheres' own stray as extra clearance.
        let stray = spheres.moving.map_or(0.0, |m| m.stray);
        let moving = spheres.moving.map(|m| (m.trajectory, m.k));
        let mut frame = hook_frame(ctx, grid, &params, moving);
        let blow_up = |n: u64, cause: String, fine: &FineState| {
            error::blow_up(
                scene,
                |at, visit| grid.candidates(at, visit),
                index,
                n as f64 * dt,
                cause,
                fine,
                ctx.z_release,
            )
        };
        let stop = stop.min(ctx.steps);

        while n < stop {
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
                let mut k = free_flight_steps(
                    grid.clearance(fine.position) - stray,
                    fine.velocity.length(),
                    g,
                    dt,
                );
                // A jump stays inside the stretch and the piece of constant frame gravity.
                k = k.min(stop - n).min(piece_end - n);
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
                    hooks.on_flight(&frame, &flight, fine);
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
                        fine,
                        contacts,
                        scratch,
                        query,
                        grid.margin(),
                        p,
                        tolerance,
                    )
                } else {
                    adaptive::advance_with::<L, false>(
                        ctx.law,
                        fine,
                        contacts,
                        scratch,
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
                        fine,
                    ));
                }
                events
            } else {
                // One velocity-Verlet step. Candidates are searched at x(t+Δt), computed exactly
                // as the step computes it (same operations, same bits).
                let predicted =
                    fine.position + dt * (fine.velocity + 0.5 * dt / p.fine_mass * fine.force);
                let events = if let Some(interval) = spheres.moving {
                    // Among moving spheres: centres at t+Δt, velocities at t+Δt/2 (§16.4).
                    let trajectory = interval.trajectory;
                    let s_full = interval.s((n + 1) as f64 * dt);
                    let moved = |visit: &mut dyn FnMut(u32, DVec3)| {
                        grid.candidates(predicted, |id, centre| {
                            let m = trajectory.at(interval.k, id as usize, s_full);
                            visit(id, centre + m.displacement)
                        })
                    };
                    let motion = MovingAt {
                        interval,
                        s: interval.s((n as f64 + 0.5) * dt),
                    };
                    step_among::<L, false, _>(ctx.law, fine, contacts, moved, p, &motion)
                } else {
                    let spheres =
                        |visit: &mut dyn FnMut(u32, DVec3)| grid.candidates(predicted, &mut *visit);
                    if work {
                        step_with::<L, true>(ctx.law, fine, contacts, spheres, p)
                    } else {
                        step_with::<L, false>(ctx.law, fine, contacts, spheres, p)
                    }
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
                    fine,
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
                    fine,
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
                hooks.on_contact_start(&frame, &start, fine);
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
            // for a whole window T_w; the anchor resets when any of these fails. Among moving
            // spheres the ball moves with the first sphere touched (at rest relative to the bed
            // it sits on, §16.4), and a change of that sphere resets it.
            let here = match spheres.moving {
                Some(interval) if touching => {
                    let id = contacts.ids()[0];
                    if anchor_sphere != Some(id) {
                        anchor_sphere = Some(id);
                        rest_since = None;
                        anchor_step = n;
                        anchor = fine.position - interval.centre(id, n as f64 * dt);
                    }
                    fine.position - interval.centre(id, n as f64 * dt)
                }
                _ => fine.position,
            };
            if !touching || !events.below_caps || (here - anchor).length() > ctx.rest_radius {
                anchor = here;
                anchor_step = n;
                rest_since = None;
                if !touching {
                    anchor_sphere = None;
                }
            } else if rest_since.is_none() && n - anchor_step >= ctx.window_steps {
                rest_since = Some(n);
            }
            // A moving bed can release a resting fine again: only a static bed retires it.
            if rest_since.is_some() && ctx.retire {
                retired = true;
                break;
            }
            let step = Step {
                n,
                touching,
                resting: rest_since.is_some(),
                contacts: contacts.len(),
            };
            hooks.on_step(&frame, &step, fine);
        }

        self.params = params;
        self.piece_end = piece_end;
        self.g = g;
        self.n = n;
        self.anchor = anchor;
        self.anchor_step = anchor_step;
        self.anchor_sphere = anchor_sphere;
        self.rest_since = rest_since;
        self.free_since = free_since;
        self.exited = exited;
        self.done = exited || retired;
        Ok(())
    }

    /// The fine's outcome once it is done or the run reached `until`; `grid` is the grid of
    /// the spheres at the end (the hooks' frame).
    pub(super) fn finish(
        self,
        ctx: &Context<'_, L>,
        grid: &BedGrid,
    ) -> (FineRecord, EngineStats, H) {
        let FineRun {
            params,
            fine,
            contacts,
            mut hooks,
            mut record,
            mut stats,
            n,
            rest_since,
            exited,
            ..
        } = self;
        let dt = params.dt;
        let frame = hook_frame(ctx, grid, &params, None);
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
        (record, stats, hooks)
    }
}

/// Simulate fine `index` from release to retirement or `until` on a static bed.
pub(super) fn simulate_fine<L: ContactLaw, H: FineHooks>(
    ctx: &Context<'_, L>,
    scene: &Scene,
    hooks: H,
    index: u32,
) -> Result<(FineRecord, EngineStats, H), EngineError> {
    let mut run = FineRun::<L, H>::start(ctx, hooks, index);
    let spheres = Spheres {
        grid: ctx.grid,
        moving: None,
    };
    run.advance(ctx, scene, spheres, ctx.steps)?;
    Ok(run.finish(ctx, ctx.grid))
}
