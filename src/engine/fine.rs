//! State of one fine and its set of active contacts.

use glam::DVec3;

/// Translational and rotational state of a fine, with the force and torque of the last
/// force evaluation (velocity Verlet needs F(t) at the start of a step, §7.1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FineState {
    /// Centre, m.
    pub position: DVec3,
    /// m/s.
    pub velocity: DVec3,
    /// rad/s.
    pub angular_velocity: DVec3,
    /// Total force (contacts + gravity) at the last evaluation, N.
    pub force: DVec3,
    /// Total torque about the centre at the last evaluation, N m.
    pub torque: DVec3,
    /// Adaptive integrator only (zero and unused for the fixed-step schemes): the last
    /// sub-step proposed by its error control, s (0: none yet).
    pub substep: f64,
    /// Adaptive: the normal-dashpot part of `force`, N.
    pub dashpot: DVec3,
    /// Adaptive: the fixed sub-step of the current impact, s.
    pub impact_step: f64,
    /// Adaptive: time left of the current impact's fixed-step phase, s (an upper bound:
    /// the phase also ends when the contact ends or the fine is captured).
    pub impact_left: f64,
    /// Adaptive: the contact closest to its end has begun to separate (dδ/dt < 0) during
    /// the current impact; its next approach means the fine is captured.
    pub rebounding: bool,
    /// Adaptive: how far the fine's own clock is ahead of the step grid, s (a contact
    /// sub-step is never cut at a grid time, so the state of a fine in contact is the one at
    /// its last sub-step, at most one sub-step ahead).
    pub lead: f64,
    /// Adaptive: every contact below its caps at the last sub-step (reported by the steps
    /// that fall inside a sub-step longer than Δt).
    pub below_caps: bool,
    /// The conservative part of `force` (gravity + the normal law's elastic and cohesive
    /// force, dashpot excluded), N: the energy account's split of each step's impulse.
    pub conservative_force: DVec3,
    /// Work done on the fine since release by every force but gravity and the normal law's
    /// conservative part (dashpots, tangential, rolling and twisting slots), J: −(energy
    /// dissipated + energy held in the slot springs). Only accumulated, never fed back.
    pub nonconservative_work: f64,
}

impl FineState {
    /// Add the non-conservative work of one step of length `h` from the state before it
    /// (`v0`, `w0`, conservative force `fc0`) to `self`, the state after it.
    ///
    /// The step's impulse m Δv splits into the conservative part, by the trapezoid rule
    /// `h (F_c0 + F_c1)/2` (velocity Verlet's own), and the rest, whose work is taken at the
    /// mean velocity; every torque is non-conservative. Then `ΔE_kin = W_c + W_nc` holds
    /// exactly, and `E_kin + E_pot + U − W_nc − E_release` is the error of the conservative
    /// integration alone (second order for Verlet, first for the n_half lag of §7.2).
    #[inline]
    pub fn add_nonconservative_work(
        &mut self,
        h: f64,
        v0: DVec3,
        w0: DVec3,
        fc0: DVec3,
        mass: f64,
        inertia: f64,
    ) {
        let v_mean = 0.5 * (v0 + self.velocity);
        let w_mean = 0.5 * (w0 + self.angular_velocity);
        let impulse = mass * (self.velocity - v0) - 0.5 * h * (fc0 + self.conservative_force);
        self.nonconservative_work +=
            impulse.dot(v_mean) + inertia * (self.angular_velocity - w0).dot(w_mean);
    }

    /// A fine at rest at `position`; call [`crate::engine::integrator::initial_forces`]
    /// (or set `force`) before the first step.
    pub fn at_rest(position: DVec3) -> Self {
        FineState {
            position,
            ..Default::default()
        }
    }
}

/// Most contacts one fine can hold at once. A fine among spheres 7× its size touches at
/// most a handful; overflowing is reported by the step, never silent.
pub const MAX_CONTACTS: usize = 12;

/// The fine's active contacts: sphere id and the law's per-contact history, allocation-free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveContacts<H> {
    ids: [u32; MAX_CONTACTS],
    history: [H; MAX_CONTACTS],
    len: usize,
}

impl<H: Copy + Default> Default for ActiveContacts<H> {
    fn default() -> Self {
        ActiveContacts {
            ids: [0; MAX_CONTACTS],
            history: [H::default(); MAX_CONTACTS],
            len: 0,
        }
    }
}

impl<H: Copy + Default> ActiveContacts<H> {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Sphere ids of the active contacts.
    pub fn ids(&self) -> &[u32] {
        &self.ids[..self.len]
    }
    /// Histories, in the order of [`ids`](Self::ids).
    pub fn histories(&self) -> &[H] {
        &self.history[..self.len]
    }
    /// (id, history) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &H)> {
        self.ids().iter().copied().zip(self.histories())
    }
    /// History of the contact with sphere `id`, if active.
    pub fn get(&self, id: u32) -> Option<&H> {
        self.position(id).map(|k| &self.history[k])
    }
    pub fn clear(&mut self) {
        self.len = 0;
    }

    #[inline]
    pub(crate) fn position(&self, id: u32) -> Option<usize> {
        self.ids[..self.len].iter().position(|&i| i == id)
    }

    /// Append a new contact with empty history; `None` when full.
    #[inline]
    pub(crate) fn push(&mut self, id: u32) -> Option<usize> {
        if self.len == MAX_CONTACTS {
            return None;
        }
        self.ids[self.len] = id;
        self.history[self.len] = H::default();
        self.len += 1;
        Some(self.len - 1)
    }

    #[inline]
    pub(crate) fn history_mut(&mut self, k: usize) -> &mut H {
        &mut self.history[k]
    }

    /// Become a copy of `other`, copying only its live slots (the adaptive integrator's
    /// trial state: a whole copy moves 12 histories per sub-step).
    #[inline]
    pub(crate) fn copy_live_from(&mut self, other: &Self) {
        let n = other.len;
        self.ids[..n].copy_from_slice(&other.ids[..n]);
        self.history[..n].copy_from_slice(&other.history[..n]);
        self.len = n;
    }

    /// Keep only the contacts whose bit is set in `kept` (order preserved).
    #[inline]
    pub(crate) fn retain_mask(&mut self, kept: u32) {
        let mut w = 0;
        for r in 0..self.len {
            if kept & (1 << r) != 0 {
                self.ids[w] = self.ids[r];
                self.history[w] = self.history[r];
                w += 1;
            }
        }
        self.len = w;
    }
}

/// Final state of a fine (§14.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FinalState {
    /// At rest on the bed (retired at detection).
    Trapped,
    /// Centre below the bed bottom (retired at that moment).
    Exited,
    /// Still moving at `until`.
    Free,
}

impl FinalState {
    pub fn as_str(self) -> &'static str {
        match self {
            FinalState::Trapped => "trapped",
            FinalState::Exited => "exited",
            FinalState::Free => "free",
        }
    }
}
