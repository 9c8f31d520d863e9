//! Observer hooks of the percolation engine: what a measurement may watch while
//! a fine moves, without the engine knowing which measurements exist.
//!
//! As rapier's `PhysicsHooks`/`EventHandler`: every method does nothing by default and
//! `()` is the null observer, so a scene without a measurement pays nothing for it (the
//! engine is generic over the hooks and the empty calls vanish when monomorphised).
//! Fines are independent and run in parallel, so a [`Hooks`] value (shared, read-only)
//! makes one [`FineHooks`] per fine; the engine returns them in fine order and the caller
//! merges them, which keeps records independent of the thread count.

use super::fine::FinalState;
use super::fine::FineState;
use super::grid::BedGrid;
use crate::bed::trajectory::Trajectory;
use glam::DVec3;

/// Makes the per-fine observer of each fine.
pub trait Hooks: Sync {
    type Fine: FineHooks;
    /// The observer of fine `index`.
    fn fine(&self, index: u32) -> Self::Fine;
}

/// The run constants an observer may read (frame, step grid).
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// The bed's neighbour grid (periodic wrap, sphere lookup).
    pub grid: &'a BedGrid,
    /// Δt, s.
    pub dt: f64,
    /// Bed top (highest sphere top), m.
    pub top: f64,
    /// Steps of the run, `⌈until/Δt⌉`.
    pub steps: u64,
    /// `until`, s.
    pub until: f64,
    /// m_f, kg.
    pub fine_mass: f64,
    /// The frame's gravity vector during the current piece, m/s² (the lab's (0, 0, −g) for
    /// a static bed; with the bed's inertial acceleration for a moving one, §16.1).
    pub gravity: DVec3,
    /// Steps of the at-rest window T_w (§14.5): a rest seen at step n began at n − window.
    pub window_steps: u64,
    /// A moving bed's frame interval `(trajectory, k)`: `grid` holds frame k's centres, and
    /// at step n a sphere has moved from there along the trajectory (docs/physics.md §16.4).
    /// `None` for a static bed and for a vibration's frame.
    pub moving: Option<(&'a Trajectory, usize)>,
}

impl Frame<'_> {
    /// The centre at step `n` of sphere `id`, whose grid image is centred at `centre`.
    #[inline]
    pub fn centre_at(&self, id: u32, centre: DVec3, n: u64) -> DVec3 {
        match self.moving {
            None => centre,
            Some((t, k)) => {
                let s = ((n as f64 * self.dt - k as f64 * t.interval) / t.interval).clamp(0.0, 1.0);
                centre + t.at(k, id as usize, s).displacement
            }
        }
    }
}

/// A free-flight jump over `k` whole steps on the exact parabola (no contact possible).
#[derive(Clone, Copy, Debug)]
pub struct Flight {
    /// Step index at the start of the jump.
    pub from: u64,
    /// Steps jumped.
    pub k: u64,
    /// Position and velocity at the start, m and m/s.
    pub x: DVec3,
    pub v: DVec3,
    /// The jump ends at the first step below the bed bottom (the fine exits there).
    pub exits: bool,
}

/// One integrated step (fixed-step Verlet or one adaptive Δt), after contact bookkeeping.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    /// Step index at the end of the step.
    pub n: u64,
    /// In contact with some sphere at the end of the step.
    pub touching: bool,
    /// The at-rest criterion of §14.5 holds (the fine is trapped; only seen when it is not
    /// retired).
    pub resting: bool,
    /// Active contacts at the end of the step.
    pub contacts: usize,
}

/// A free → contact transition (§11.3) at the integrated step ending at `n`.
#[derive(Clone, Copy, Debug)]
pub struct ContactStart {
    pub n: u64,
    /// Velocity before the step (still free flight), m/s.
    pub v_before: DVec3,
    /// The first sphere touched (bed order).
    pub sphere: u32,
    /// Step at which the preceding free flight began (release or the last separation).
    pub free_since: u64,
}

impl ContactStart {
    /// The unit normal of the first sphere touched, from its centre to the fine at
    /// `position` (+z if the sphere is not among the candidates there).
    pub fn normal(&self, frame: &Frame, position: DVec3) -> DVec3 {
        let mut normal = DVec3::Z;
        frame.grid.candidates(position, |id, centre| {
            if id == self.sphere {
                normal = (position - frame.centre_at(id, centre, self.n)).normalize();
            }
        });
        normal
    }
}

/// Observer of one fine. Every method is a no-op by default.
pub trait FineHooks: Send {
    /// Whether the observer reads [`FineState::nonconservative_work`]. Asked once per fine:
    /// without it the engine runs the steps whose accumulator is compiled out (a runtime
    /// answer, so that an absent `Option` observer turns it off).
    #[inline]
    fn nonconservative_work(&self) -> bool {
        false
    }
    /// At release (step 0), after the initial force evaluation.
    #[inline]
    fn on_release(&mut self, _frame: &Frame, _fine: &FineState) {}
    /// After a free-flight jump; `fine` is the state at its end.
    #[inline]
    fn on_flight(&mut self, _frame: &Frame, _flight: &Flight, _fine: &FineState) {}
    /// A contact phase begins.
    #[inline]
    fn on_contact_start(&mut self, _frame: &Frame, _start: &ContactStart, _fine: &FineState) {}
    /// A contact phase ends in separation at the step ending at `n`.
    #[inline]
    fn on_contact_end(&mut self, _frame: &Frame, _n: u64) {}
    /// After an integrated step that neither exits nor retires the fine.
    #[inline]
    fn on_step(&mut self, _frame: &Frame, _step: &Step, _fine: &FineState) {}
    /// The fine's run is over at step `n` (retired, exited or `until`).
    #[inline]
    fn on_end(
        &mut self,
        _frame: &Frame,
        _n: u64,
        _ending: FinalState,
        _fine: &FineState,
        _contacts: usize,
    ) {
    }
}

impl Hooks for () {
    type Fine = ();
    #[inline]
    fn fine(&self, _index: u32) {}
}

impl FineHooks for () {}

/// An optional observer: `None` costs one predictable branch per hook.
impl<H: FineHooks> FineHooks for Option<H> {
    #[inline]
    fn nonconservative_work(&self) -> bool {
        self.as_ref().is_some_and(H::nonconservative_work)
    }
    #[inline]
    fn on_release(&mut self, frame: &Frame, fine: &FineState) {
        if let Some(h) = self {
            h.on_release(frame, fine)
        }
    }
    #[inline]
    fn on_flight(&mut self, frame: &Frame, flight: &Flight, fine: &FineState) {
        if let Some(h) = self {
            h.on_flight(frame, flight, fine)
        }
    }
    #[inline]
    fn on_contact_start(&mut self, frame: &Frame, start: &ContactStart, fine: &FineState) {
        if let Some(h) = self {
            h.on_contact_start(frame, start, fine)
        }
    }
    #[inline]
    fn on_contact_end(&mut self, frame: &Frame, n: u64) {
        if let Some(h) = self {
            h.on_contact_end(frame, n)
        }
    }
    #[inline]
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        if let Some(h) = self {
            h.on_step(frame, step, fine)
        }
    }
    #[inline]
    fn on_end(
        &mut self,
        frame: &Frame,
        n: u64,
        ending: FinalState,
        fine: &FineState,
        contacts: usize,
    ) {
        if let Some(h) = self {
            h.on_end(frame, n, ending, fine, contacts)
        }
    }
}

/// Two observers side by side (nest pairs for more).
impl<A: FineHooks, B: FineHooks> FineHooks for (A, B) {
    #[inline]
    fn nonconservative_work(&self) -> bool {
        self.0.nonconservative_work() || self.1.nonconservative_work()
    }
    #[inline]
    fn on_release(&mut self, frame: &Frame, fine: &FineState) {
        self.0.on_release(frame, fine);
        self.1.on_release(frame, fine);
    }
    #[inline]
    fn on_flight(&mut self, frame: &Frame, flight: &Flight, fine: &FineState) {
        self.0.on_flight(frame, flight, fine);
        self.1.on_flight(frame, flight, fine);
    }
    #[inline]
    fn on_contact_start(&mut self, frame: &Frame, start: &ContactStart, fine: &FineState) {
        self.0.on_contact_start(frame, start, fine);
        self.1.on_contact_start(frame, start, fine);
    }
    #[inline]
    fn on_contact_end(&mut self, frame: &Frame, n: u64) {
        self.0.on_contact_end(frame, n);
        self.1.on_contact_end(frame, n);
    }
    #[inline]
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        self.0.on_step(frame, step, fine);
        self.1.on_step(frame, step, fine);
    }
    #[inline]
    fn on_end(
        &mut self,
        frame: &Frame,
        n: u64,
        ending: FinalState,
        fine: &FineState,
        contacts: usize,
    ) {
        self.0.on_end(frame, n, ending, fine, contacts);
        self.1.on_end(frame, n, ending, fine, contacts);
    }
}
