//! The adaptive integrator (docs/physics.md §7.3): one Δt of one fine in sub-steps of its own.
//!
//! Fines never interact, so each fine can take its own steps inside the global grid of Δt
//! (the grid only times samples, rest windows and snapshots):
//!
//! - **Free flight** follows the exact parabola `x + v τ + ½ g τ²`. The first touch of any
//!   candidate sphere is located on it (root of `|x(τ) − c|² = (R_f + R_s)²`), so every
//!   contact starts at δ = 0 and no fine can pass through a sphere inside a step.
//! - **In contact**, kick–drift–kick velocity Verlet with the normal force along the current
//!   normal, and the normal dashpot implicit in the end velocity
//!   (`(I + h/(2m) Σ η_n n nᵀ) Δv = h/(2m) F`), which makes the dissipation second order
//!   (the explicit half-step dashpot of §7 is first order).
//! - **Step size** from the local position error of Verlet, `h² |a₁ − a₀| / 6` (the h³ ȧ/6
//!   Taylor term), kept below `tolerance · d_f`; a resting contact has `a₁ ≈ a₀` and takes the
//!   whole remaining Δt in one sub-step, an impact takes many.
//! - **Impacts** take a fixed sub-step τ/n from their contact time ([`impact_substeps`]),
//!   graded near the contact's ends ([`graded_step`], docs/physics.md §7.3 item 4) so that no
//!   fixed step is cut where the force law is not smooth.
//! - **Contact end** (δ down to the law's separation overlap: 0, or −δ_c for JKR) and the onset
//!   of a further contact are located by cubic Hermite interpolation of δ over the sub-step
//!   and the sub-step is redone up to the event, so the cohesive and elastic forces act for
//!   the right duration.
//!
//! The conservative part of the normal force is integrated symplectically between two
//! located events at δ = 0, where the Hertz force and its gradient vanish, so an elastic
//! bounce conserves energy far beyond the order of the scheme; the damping error is second
//! order and controlled by the tolerance.

use super::fine::{ActiveContacts, FineState, MAX_CONTACTS};
use super::step::{ImpactSteps, StepEvents, StepParams};
use crate::physics::contact::{ContactLaw, Kinematics};
use glam::{DMat3, DVec3};

/// Revision of the scheme's trajectories, hashed into the keys of the pair and percolation
/// stages that use it (`pipeline::stage`): bump it whenever a change moves any adaptive
/// trajectory. 6: the rolling dashpot implicit in the end spin (the torque's
/// `−γ_r r_eff² P⊥ ω`), and the impact steps of a law with history springs also measured on
/// oblique pilots ([`super::calibrate`]); 5: a sticking threshold below 1e-4 v_g is calibrated as cohesionless
/// (`calibrate`); 4: the impact's fixed-step phase runs to the contact's end or to the
/// fine's capture (at most [`IMPACT_SPAN`]) instead of a fixed 1.5 τ; 3: one Newton iteration of the symmetric drift instead of two, and the
/// dashpot impulse as a difference of cached potentials G(δ₁) − G(δ₀) (the same scheme to
/// O(h³) and to round-off); 2: the symmetric (trapezoidal) dashpot drift and the impact
/// step measured per law and impact speed ([`super::calibrate`]), ungraded for damped laws;
/// 1: the impact step graded near contact ends ([`graded_step`]); 0 (implicit): the scheme
/// before it.
pub const REVISION: u32 = 6;

/// Candidate spheres kept from one neighbour query (a fine among spheres 7× its size sees a
/// handful; more is reported as overflow).
const MAX_CANDIDATES: usize = 48;
/// Secant/Hermite refinements of one event before the sub-step is accepted as it is.
const EVENT_ITERATIONS: usize = 12;
/// Sub-steps of one Δt after which the step is declared failed (step-size collapse).
const MAX_SUBSTEPS: u32 = 200_000;
/// Largest growth of the sub-step from one sub-step to the next.
const GROWTH: f64 = 4.0;
/// A ratio (tolerance / error) at and above which the proposal 0.9 ∛ratio exceeds [`GROWTH`]
/// (0.9 ∛100 = 4.18).
const GROWTH_CAPPED: f64 = 100.0;
const _: () = assert!(0.9 * 4.6 > GROWTH && 4.6 * 4.6 * 4.6 < GROWTH_CAPPED);
/// An event is located when δ is within this many R_f of its target (the force error it
/// leaves is F_c × 1e-10 R_f: 1e-8 of the impact energy at Bo = 1000, 0.3 v_g).
const EVENT_TOLERANCE_RF: f64 = 1e-10;
/// Newton iterations of the symmetric drift (from the explicit drift's O(h²) guess).
const DRIFT_ITERATIONS: usize = 1;

/// Neighbour spheres of one query: id, centre (periodic image in the fine's frame).
struct Candidates {
    ids: [u32; MAX_CANDIDATES],
    centres: [DVec3; MAX_CANDIDATES],
    len: usize,
    /// Where the query was made; valid while the fine stays within `margin` of it.
    at: DVec3,
    overflow: bool,
    /// Whether a query has filled the list (a new [`Scratch`] holds none).
    filled: bool,
}

impl Candidates {
    fn empty() -> Self {
        Candidates {
            ids: [0; MAX_CANDIDATES],
            centres: [DVec3::ZERO; MAX_CANDIDATES],
            len: 0,
            at: DVec3::ZERO,
            overflow: false,
            filled: false,
        }
    }
    /// The spheres `query` lists at `at`, replacing the list (the buffer is reused: zeroing
    /// it per step was a measurable share of the run).
    fn refill(&mut self, at: DVec3, query: &mut impl FnMut(DVec3, &mut dyn FnMut(u32, DVec3))) {
        self.len = 0;
        self.at = at;
        self.overflow = false;
        self.filled = true;
        query(at, &mut |id, centre| {
            if self.len == MAX_CANDIDATES {
                self.overflow = true;
            } else {
                self.ids[self.len] = id;
                self.centres[self.len] = centre;
                self.len += 1;
            }
        });
    }
    fn centre(&self, id: u32) -> Option<DVec3> {
        self.ids[..self.len]
            .iter()
            .position(|&i| i == id)
            .map(|k| self.centres[k])
    }
}

/// One force evaluation with a fixed contact set.
struct Evaluation {
    /// All forces on the fine (gravity, contacts with their dashpots at the given velocity).
    force: DVec3,
    torque: DVec3,
    /// The normal-dashpot part of `force`, `−Σ η_n (v·n) n`.
    dashpot: DVec3,
    /// Gravity + the normal law's conservative force (the energy account's split).
    conservative: DVec3,
    /// `Σ n (G(δ₁) − G(δ₀))` over the contacts from the previous state (zero without).
    impulse: DVec3,
    /// Contacts written to the caller's (η_n, b_r, n) scratch, to rebuild the dashpots at
    /// the end velocities.
    len: usize,
    /// Some contact's rolling dashpot acts (below its cap).
    rolling_damped: bool,
}

/// (η_n, b_r, n) per active contact of the last evaluation (normal dashpot, rolling dashpot
/// `b_r = γ_r r_eff²` of the torque); one buffer per [`advance`], so an evaluation does not
/// clear 12 slots it does not use (profile: 3 % of the instructions).
type Dashpots = [(f64, f64, DVec3); MAX_CONTACTS];

/// Per active contact (in slot order), at the state's position: the centre distance r and
/// the dashpot potential G(δ) ([`ContactLaw::damping_potential`]). Written by every force
/// evaluation, so the next sub-step's drift, dashpot impulse, event search and grading read
/// them instead of recomputing a root each (a contact whose sphere is not among the
/// candidates has r = ∞, G = 0).
type Geometry = [(f64, f64); MAX_CONTACTS];

/// Force and torque at position `x` with velocities `v`, `w` for the active contacts
/// (histories advanced by `h`); gravity included; each contact's r and G written to
/// `geometry`. With `from = Some(geometry₀)` (the previous state's, same contact slots) also
/// the exact dashpot impulse of the overlap path from there to x. A contact whose sphere is
/// no longer among the candidates is left without force (cannot happen while the query is
/// valid).
#[inline]
#[allow(clippy::too_many_arguments)]
fn evaluate<L: ContactLaw>(
    law: &L,
    from: Option<&Geometry>,
    x: DVec3,
    v: DVec3,
    w: DVec3,
    h: f64,
    contacts: &mut ActiveContacts<L::History>,
    geometry: &mut Geometry,
    cands: &Candidates,
    p: &StepParams,
    dashpots: &mut Dashpots,
) -> Evaluation {
    let reach = p.fine_radius + p.sphere_radius;
    let floor = overlap_floor(law);
    let mut e = Evaluation {
        force: p.fine_mass * p.gravity,
        torque: DVec3::ZERO,
        dashpot: DVec3::ZERO,
        conservative: p.fine_mass * p.gravity,
        impulse: DVec3::ZERO,
        len: 0,
        rolling_damped: false,
    };
    for k in 0..contacts.len() {
        let Some(centre) = cands.centre(contacts.ids()[k]) else {
            geometry[k] = (f64::INFINITY, 0.0);
            continue;
        };
        let separation = x - centre;
        let r = separation.length();
        let n = separation / r;
        // Between located events δ stays above the separation overlap; the clamp only keeps
        // the one-sided law (F(0⁺) = −F_c for DMT) at the event itself.
        let overlap = (reach - r).max(floor);
        let kinematics = Kinematics {
            overlap,
            n_full: n,
            n_half: n,
            velocity: v,
            angular_velocity: w,
            dt: h,
        };
        let out = law.compute(&kinematics, contacts.history_mut(k));
        e.force += out.force;
        e.torque += out.torque;
        let eta = out.normal_damping;
        // F_n holds the dashpot −η_n v·n (frozen.rs): the rest is the law's U'(δ).
        e.conservative += (out.normal_force + eta * v.dot(n)) * n;
        if eta != 0.0 {
            e.dashpot -= eta * v.dot(n) * n;
        }
        let potential = law.damping_potential(reach - r);
        geometry[k] = (r, potential);
        if let Some(g0) = from {
            e.impulse += (potential - g0[k].1) * n;
        }
        dashpots[e.len] = (eta, out.rolling_damping, n);
        e.rolling_damped |= out.rolling_damping > 0.0;
        e.len += 1;
    }
    e
}

/// Smallest overlap at which the law is evaluated: just above 0 for Hertz/DMT (the force
/// inside the contact, F(0⁺)), the separation overlap −δ_c for JKR.
#[inline]
fn overlap_floor<L: ContactLaw>(law: &L) -> f64 {
    let sep = -law.reach();
    if sep < 0.0 { sep } else { f64::MIN_POSITIVE }
}

/// The first τ ∈ [0, span] at which the parabola `d + v τ + ½ a τ²` (d = x − c) enters the
/// sphere of radius `reach`; `None` if it stays outside. The returned τ is on the inside
/// (δ ≥ 0) within round-off.
fn first_touch(d: DVec3, v: DVec3, a: DVec3, span: f64, reach: f64) -> Option<f64> {
    let reach2 = reach * reach;
    let f = |t: f64| (d + v * t + 0.5 * a * (t * t)).length_squared() - reach2;
    if f(0.0) <= 0.0 {
        return Some(0.0);
    }
    let end = d + v * span + 0.5 * a * (span * span);
    let chord = end - d;
    let c2 = chord.length_squared();
    let s = if c2 > 0.0 {
        (-d.dot(chord) / c2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let closest = (d + s * chord).length();
    // The parabola stays within ⅛ |a| span² of its chord.
    let sag = 0.125 * a.length() * span * span;
    if closest - sag > reach {
        return None;
    }
    // A point inside: the chord's closest point, else the first of 64 samples (grazing
    // passes within the sag of the surface).
    let mut hi = None;
    if f(s * span) <= 0.0 {
        hi = Some(s * span);
    }
    if hi.is_none() {
        hi = (1..=64)
            .map(|k| span * k as f64 / 64.0)
            .find(|&t| f(t) <= 0.0);
    }
    let mut hi = hi?;
    // Earlier samples outside: the first root lies after the last of them.
    let mut lo = 0.0;
    for k in 1..64 {
        let t = hi * k as f64 / 64.0;
        if f(t) <= 0.0 {
            hi = t;
            break;
        }
        lo = t;
    }
    // Bisection to the last bit (f is monotone on [lo, hi] except for grazing passes).
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The first θ ∈ (0, 1] at which the cubic Hermite interpolant of δ over a sub-step reaches
/// `target` (δ₀ on the far side of it, δ₁ on the near side): δ(θ) from the end values
/// and the end rates `r₀ = h δ̇₀`, `r₁ = h δ̇₁`.
fn hermite_crossing(d0: f64, d1: f64, r0: f64, r1: f64, target: f64) -> f64 {
    let cubic = |t: f64| {
        let t2 = t * t;
        let t3 = t2 * t;
        (2.0 * t3 - 3.0 * t2 + 1.0) * d0
            + (t3 - 2.0 * t2 + t) * r0
            + (-2.0 * t3 + 3.0 * t2) * d1
            + (t3 - t2) * r1
            - target
    };
    let s0 = cubic(0.0).signum();
    // First sign change on a grid, then bisection.
    let mut lo = 0.0;
    let mut hi = 1.0;
    for k in 1..=16 {
        let t = k as f64 / 16.0;
        if cubic(t).signum() != s0 {
            hi = t;
            break;
        }
        lo = t;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if cubic(mid).signum() == s0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi.clamp(1e-6, 1.0)
}

/// State of the fine during one Δt.
#[derive(Clone, Copy)]
struct State<H: Copy> {
    fine: FineState,
    contacts: ActiveContacts<H>,
    geometry: Geometry,
}

/// The adaptive step's working memory, kept by the caller across the steps of one fine:
/// building the state, the trial buffer and the candidate list afresh in every step moved
/// ≈ 4 kB per step (memmove and memset were ≈ 7 % of a percolation run), and the candidate
/// list is kept from step to step while the fine stays within half the margin of its query.
pub struct Scratch<H: Copy> {
    states: [State<H>; 2],
    cands: Candidates,
    dashpots: Dashpots,
}

impl<H: Copy + Default> Scratch<H> {
    pub fn new() -> Self {
        let state = State {
            fine: FineState::default(),
            contacts: ActiveContacts::new(),
            geometry: [(0.0, 0.0); MAX_CONTACTS],
        };
        Scratch {
            states: [state, state],
            cands: Candidates::empty(),
            dashpots: [(0.0, 0.0, DVec3::ZERO); MAX_CONTACTS],
        }
    }
}

impl<H: Copy + Default> Default for Scratch<H> {
    fn default() -> Self {
        Self::new()
    }
}

/// One kick–drift–kick sub-step of length h. The conservative and tangential forces are
/// velocity Verlet's; the normal dashpot contributes its exact impulse along the overlap path
/// (`I = Σ n ∫ η_n dδ`), all of it in the velocity over the sub-step, and half of the
/// drift's own impulse in the drift: `x₁ = x₀ + h (v₀ + h/(2m) C₀) + h I(x₀→x₁)/(2m)`
/// (implicit in x₁, one Newton iteration). In the Liénard momentum `p = m v − Σ n ∫ η_n dδ`
/// the sub-step is kick(h/2) ∘ trapezoidal drift ∘ kick(h/2), a symmetric method: its e_eff
/// error ≈ A (h/τ)² has an A 3–13× smaller than the explicit drift's (half a step of the
/// dashpot at the start, revision ≤ 1), and the low-restitution contacts that outlast the
/// impact phase no longer lose accuracy in the error-controlled steps (docs/physics.md §7.3
/// item 5).
///
/// Written into `out` (the reused trial buffer; only the live contact slots are copied).
#[inline]
#[allow(clippy::too_many_arguments)]
fn substep<L: ContactLaw, const WORK: bool>(
    law: &L,
    s: &State<L::History>,
    out: &mut State<L::History>,
    h: f64,
    cands: &Candidates,
    p: &StepParams,
    dashpots: &mut Dashpots,
) {
    out.fine = s.fine;
    out.contacts.copy_live_from(&s.contacts);
    let c = 0.5 * h / p.fine_mass;
    let x0 = s.fine.position;
    // Half a kick of every force but the normal dashpot.
    let kick = s.fine.velocity + c * (s.fine.force - s.fine.dashpot);
    let mut v_half = kick + c * s.fine.dashpot;
    if L::DAMPED {
        let reach = p.fine_radius + p.sphere_radius;
        // Newton on R(v) = kick + I(x₀ + h v)/(2m) − v from the explicit drift (an O(h²)
        // guess), I = Σ n (G(δ₁) − G(δ₀)), Jacobian I + Σ (h η_n/2m) n nᵀ (the rotation of
        // n, Φ/r, left out). Each iteration multiplies the guess's error by O(h): after
        // DRIFT_ITERATIONS = 1 the drift is the symmetric one to O(h⁴) locally, an O(h³)
        // term beside the h² error the impact step is sized by (a second iteration moved
        // e_eff by < 1e-8 and cost 18 % of the run).
        let a = 0.5 * h / p.fine_mass;
        let ids = s.contacts.ids();
        for _ in 0..DRIFT_ITERATIONS {
            let x1 = x0 + h * v_half;
            let mut residual = kick - v_half;
            if let [id] = *ids {
                // One contact: (I + b n nᵀ)⁻¹ r = r − b/(1 + b) (n·r) n.
                let Some(centre) = cands.centre(id) else {
                    break;
                };
                let d1 = x1 - centre;
                let r1 = d1.length();
                let n1 = d1 / r1;
                let (g1, eta1) = law.damping_potential_and_coefficient(reach - r1);
                residual += (a / h) * (g1 - s.geometry[0].1) * n1;
                let b = a * eta1;
                v_half += residual - (b / (1.0 + b)) * residual.dot(n1) * n1;
                continue;
            }
            let mut jacobian = DMat3::IDENTITY;
            for (k, &id) in ids.iter().enumerate() {
                let Some(centre) = cands.centre(id) else {
                    continue;
                };
                let d1 = x1 - centre;
                let r1 = d1.length();
                let n1 = d1 / r1;
                let (g1, eta1) = law.damping_potential_and_coefficient(reach - r1);
                residual += (a / h) * (g1 - s.geometry[k].1) * n1;
                let b = a * eta1;
                jacobian += DMat3::from_cols(n1 * n1.x, n1 * n1.y, n1 * n1.z) * b;
            }
            v_half += jacobian.inverse() * residual;
        }
    }
    let w_half = s.fine.angular_velocity + 0.5 * h / p.fine_inertia * s.fine.torque;
    let x1 = x0 + h * v_half;
    let e = evaluate(
        law,
        Some(&s.geometry),
        x1,
        v_half,
        w_half,
        h,
        &mut out.contacts,
        &mut out.geometry,
        cands,
        p,
        dashpots,
    );
    let conservative = e.force - e.dashpot;
    let v1 = kick + c * conservative + e.impulse / p.fine_mass;
    let mut dashpot = DVec3::ZERO;
    for &(eta, _, n) in &dashpots[..e.len] {
        dashpot -= eta * v1.dot(n) * n;
    }
    // The rolling dashpot −b_r (ω − (ω·n) n) of the torque, implicit in the end spin as the
    // normal one is in v₁: the explicit end kick (the torque at ω_half) would make the
    // spin first order (docs/physics.md §7.3 item 2). Solve (I + c Σ b_r P⊥) ω₁ = ω_half +
    // c (τ + Σ b_r P⊥ ω_half), c = h/(2 I_f), P⊥ = I − n nᵀ; the end torque is then the
    // torque at ω₁.
    let c_w = 0.5 * h / p.fine_inertia;
    let mut torque = e.torque;
    let angular_velocity = if e.rolling_damped {
        let mut rhs = w_half + c_w * e.torque;
        for &(_, b, n) in &dashpots[..e.len] {
            rhs += c_w * b * (w_half - w_half.dot(n) * n);
        }
        let w1 = if let [(_, b, n)] = dashpots[..e.len] {
            // One contact: (I + β P⊥)⁻¹ r = (r·n) n + P⊥ r/(1 + β).
            let along = rhs.dot(n) * n;
            along + (rhs - along) / (1.0 + c_w * b)
        } else {
            let mut matrix = DMat3::IDENTITY;
            for &(_, b, n) in &dashpots[..e.len] {
                let projector = DMat3::IDENTITY - DMat3::from_cols(n * n.x, n * n.y, n * n.z);
                matrix += projector * (c_w * b);
            }
            matrix.inverse() * rhs
        };
        for &(_, b, n) in &dashpots[..e.len] {
            let dw = w_half - w1;
            torque += b * (dw - dw.dot(n) * n);
        }
        w1
    } else {
        w_half + c_w * e.torque
    };
    out.fine.position = x1;
    out.fine.velocity = v1;
    out.fine.force = conservative + dashpot;
    out.fine.dashpot = dashpot;
    out.fine.conservative_force = e.conservative;
    out.fine.angular_velocity = angular_velocity;
    out.fine.torque = torque;
    if WORK {
        out.fine.add_nonconservative_work(
            h,
            s.fine.velocity,
            s.fine.angular_velocity,
            s.fine.conservative_force,
            p.fine_mass,
            p.fine_inertia,
        );
    }
}

/// Re-evaluate the force at the current state after the contact set changed (no history
/// increment, velocities as they are).
fn refresh<L: ContactLaw>(
    law: &L,
    s: &mut State<L::History>,
    cands: &Candidates,
    p: &StepParams,
    dashpots: &mut Dashpots,
) {
    let e = evaluate(
        law,
        None,
        s.fine.position,
        s.fine.velocity,
        s.fine.angular_velocity,
        0.0,
        &mut s.contacts,
        &mut s.geometry,
        cands,
        p,
        dashpots,
    );
    s.fine.force = e.force;
    s.fine.torque = e.torque;
    s.fine.dashpot = e.dashpot;
    s.fine.conservative_force = e.conservative;
}

/// Sub-steps per contact time of an impact at `tolerance` with the uniform rule
/// ([`ImpactSteps::for_tolerance`]).
pub fn impact_substeps(tolerance: f64) -> f64 {
    ImpactSteps::for_tolerance(tolerance).uniform
}
/// Longest fixed-step phase of an impact, in contact time scales τ. The phase ends earlier,
/// when the contact ends (a rebound) or when the separating contact turns to approach again
/// (the fine is captured: the normal motion cannot escape any more, §3); the error control
/// takes over from there (a captured or sliding fine). Why not a fixed span: just above
/// the sticking threshold the fine crawls out against the full pull-off for far longer
/// than a Hertz contact time (1.5–1.8 τ at 1.01 v_cr), and error-controlled steps there,
/// whose schedule differs from the calibrated one, misjudged sticking.
const IMPACT_SPAN: f64 = 8.0;
/// Largest sub-step, in Δt (resting contacts).
const MAX_SUBSTEP_DT: f64 = 8.0;

/// Travel over which the impact step is graded near a contact end, in impact steps.
const GRADE_STEPS: f64 = 8.0;
/// Smallest graded step, in impact steps.
const GRADE_FLOOR: f64 = 1e-3;

/// The sub-step `h` (at most the impact step `h_i`) near the ends of a contact:
/// `min(h, h_i √(d_mid / (K |v| h_i)))`, floored at [`GRADE_FLOOR`] `h_i`, with K =
/// [`GRADE_STEPS`] and `d_mid` the distance of the overlap from its separation value
/// (δ − δ_sep of the contact closest to its end, [`ending_contact`]) predicted at the sub-step's
/// midpoint from its rate.
///
/// Why: the Hertz force δ^{3/2} (and the JKR curve at pull-off) is not smooth where the
/// contact ends, and a fixed step cut at the located end changes the scheme's modified
/// energy by (θ² − 1) h² H₂ there; systematic, it adds up to a drift over many bounces
/// (−3.7e-5 over 20 elastic bounces at tolerance 1e-4). Steps that shrink as √d towards
/// the end leave almost nothing to cut, and choosing them from the midpoint makes the
/// schedule the same on the way in and out, so the changes of h² cancel between
/// compression and rebound (−4e-7 over the same 20 bounces, +16 % sub-steps).
fn graded_step(hi: f64, (distance, rate): (f64, f64), h: f64) -> f64 {
    let scale = GRADE_STEPS * rate.abs() * hi;
    // Far from the end for the whole sub-step (or no contact): the impact step as it is.
    let near = distance + 0.5 * h * rate.min(0.0) < scale;
    if !near {
        return h;
    }
    let mut hg = h;
    for _ in 0..3 {
        let mid = (distance + 0.5 * hg * rate).max(0.0);
        hg = h.min(hi * (mid / scale).sqrt().clamp(GRADE_FLOOR, 1.0));
    }
    hg
}

/// Over the active contacts: (δ − δ_sep, dδ/dt) of the one closest to its end (∞ without
/// one), for [`graded_step`].
fn ending_contact<L: ContactLaw>(
    s: &State<L::History>,
    cands: &Candidates,
    reach: f64,
    sep: f64,
) -> (f64, f64) {
    let mut closest = (f64::INFINITY, 0.0);
    for (k, &id) in s.contacts.ids().iter().enumerate() {
        let r = s.geometry[k].0;
        if r.is_finite()
            && reach - r - sep < closest.0
            && let Some(c) = cands.centre(id)
        {
            closest = (
                reach - r - sep,
                -s.fine.velocity.dot((s.fine.position - c) / r),
            );
        }
    }
    closest
}

/// The largest overlap of the active contacts (−∞ without one), from the distances of the
/// state's [`Geometry`] (a contact without its sphere among the candidates has r = ∞ there
/// and does not count).
#[inline]
fn deepest_overlap<L: ContactLaw>(s: &State<L::History>, reach: f64) -> f64 {
    s.geometry[..s.contacts.len()]
        .iter()
        .filter(|(r, _)| r.is_finite())
        .fold(f64::NEG_INFINITY, |deepest, &(r, _)| deepest.max(reach - r))
}

/// [`Geometry`] of the state's contacts at its position (the step's start, or a new
/// candidate list), as a force evaluation would write it.
fn measure_geometry<L: ContactLaw>(
    law: &L,
    s: &mut State<L::History>,
    cands: &Candidates,
    reach: f64,
) {
    for (k, &id) in s.contacts.ids().iter().enumerate() {
        s.geometry[k] = match cands.centre(id) {
            Some(c) => {
                let r = (s.fine.position - c).length();
                (r, law.damping_potential(reach - r))
            }
            None => (f64::INFINITY, 0.0),
        };
    }
}

/// Start the fixed-step phase of an impact with the contact just made with sphere `c`.
fn start_impact<L: ContactLaw>(law: &L, s: &mut State<L::History>, c: DVec3, p: &StepParams) {
    let n = (s.fine.position - c).normalize();
    let v_n = (-s.fine.velocity.dot(n)).max(0.0);
    let tau = law.contact_time(v_n, p.fine_mass);
    let h = tau / p.impact_steps.at(v_n);
    s.fine.impact_step = if s.fine.impact_left > 0.0 {
        s.fine.impact_step.min(h)
    } else {
        h
    };
    s.fine.impact_left = s.fine.impact_left.max(IMPACT_SPAN * tau);
    s.fine.rebounding = false;
    s.fine.substep = s.fine.impact_step;
}

/// Advance one fine by `params.dt` with the adaptive scheme. `query(x, visit)` must call
/// `visit(id, centre)` for every sphere within `R_f + R_s + law.reach() + margin` of `x`
/// (`margin` = `f64::INFINITY` when the list never changes, e.g. one target sphere).
/// `tolerance`: error of e_eff (and relative energy error) of one impact.
///
/// In free flight the fine lands exactly on the step grid; in contact it takes whole
/// sub-steps and may end up to one sub-step ahead of the grid (`fine.lead`), which the next
/// steps consume. A step that starts a whole Δt or more ahead does nothing.
pub fn advance<L: ContactLaw>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    query: impl FnMut(DVec3, &mut dyn FnMut(u32, DVec3)),
    margin: f64,
    params: &StepParams,
    tolerance: f64,
) -> StepEvents {
    let mut scratch = Scratch::new();
    advance_with::<L, true>(
        law,
        fine,
        contacts,
        &mut scratch,
        query,
        margin,
        params,
        tolerance,
    )
}

/// [`advance`], with `WORK = false` leaving [`FineState::nonconservative_work`] untouched:
/// the energy account's accumulator is compiled out of runs that do not `measure energy`
/// (the trajectory is the same bit for bit; the accumulator is never fed back). `scratch`:
/// working memory, best kept across the steps of a fine (its contents carry nothing over).
///
/// One function on purpose: it is the default integrator's inner loop (impact sub-steps,
/// error control, event location), kept whole so that its state stays local across those
/// phases instead of passing through calls in the hottest loop; its parts are marked by
/// comments instead.
#[allow(clippy::too_many_arguments)]
pub fn advance_with<L: ContactLaw, const WORK: bool>(
    law: &L,
    fine: &mut FineState,
    contacts: &mut ActiveContacts<L::History>,
    scratch: &mut Scratch<L::History>,
    mut query: impl FnMut(DVec3, &mut dyn FnMut(u32, DVec3)),
    margin: f64,
    params: &StepParams,
    tolerance: f64,
) -> StepEvents {
    let p = params;
    let reach = p.fine_radius + p.sphere_radius;
    let sep = -law.reach();
    let eps_event = EVENT_TOLERANCE_RF * p.fine_radius;
    // |d|² above this ⇒ |d| > reach after rounding ⇒ δ < 0 (the 1e-12 covers the rounding of
    // the square and of the root many times over).
    let onset_guard = reach * reach * (1.0 + 1e-12);
    // Local position error per controlled sub-step (outside impacts), in d_f: 1e-3 ×
    // tolerance keeps a sliding or resting contact's energy error far below an impact's.
    let eps_x = 1e-4 * tolerance * 2.0 * p.fine_radius;
    let mut events = StepEvents {
        contacts_before: contacts.len(),
        contacts_after: contacts.len(),
        max_overlap: f64::NEG_INFINITY,
        ..Default::default()
    };
    let mut remaining = p.dt - fine.lead;
    if remaining <= 0.0 {
        fine.lead = -remaining;
        events.below_caps = fine.below_caps && p.cap_margin.is_some() && !contacts.is_empty();
        return events;
    }
    // The state and the trial sub-step's buffer; accepting a sub-step swaps the two.
    let Scratch {
        states: [current, spare],
        cands,
        dashpots,
    } = scratch;
    current.fine = *fine;
    current.contacts.copy_live_from(contacts);
    let (mut s, mut trial) = (current, spare);
    let valid = 0.5 * margin;
    // The list of the previous step while it is valid (the fine moves ≪ margin in a step).
    if !cands.filled || (s.fine.position - cands.at).length() > valid {
        cands.refill(s.fine.position, &mut query);
    }
    measure_geometry(law, s, cands, reach);
    let h_max = MAX_SUBSTEP_DT * p.dt;
    // (δ − δ_sep, dδ/dt) of the contact closest to its end, for [`graded_step`].
    let mut ending: Option<(f64, f64)> = None;
    let mut h = if s.fine.substep > 0.0 {
        s.fine.substep
    } else {
        p.dt
    };
    while remaining > 0.0 {
        if events.substeps >= MAX_SUBSTEPS || !s.fine.position.is_finite() {
            events.failed = true;
            break;
        }
        if (s.fine.position - cands.at).length() > valid {
            cands.refill(s.fine.position, &mut query);
            measure_geometry(law, s, cands, reach);
        }
        events.overflow |= cands.overflow;
        if s.contacts.is_empty() {
            // Free flight on the exact parabola, to the first touch or to the end of the span
            // over which the candidate list is valid.
            let (x, v, g) = (s.fine.position, s.fine.velocity, p.gravity);
            let mut span = remaining;
            if margin.is_finite() {
                // Time to travel `room` from x, |v| τ + ½ |g| τ² = room.
                let speed = v.length();
                let reach_in = |room: f64| {
                    2.0 * room / (speed + (speed * speed + 2.0 * g.length() * room).sqrt())
                };
                let mut safe = reach_in((valid - (x - cands.at).length()).max(0.0));
                // A list kept from an earlier step that would cut this flight: query afresh
                // here, as a new step would, so that a flight is one segment per step.
                if safe < span && cands.at != x {
                    cands.refill(x, &mut query);
                    events.overflow |= cands.overflow;
                    safe = reach_in(valid);
                }
                if safe < span {
                    span = safe.max(1e-6 * remaining);
                }
            }
            let mut touch: Option<(f64, usize)> = None;
            for k in 0..cands.len {
                let d = x - cands.centres[k];
                if let Some(t) = first_touch(d, v, g, span, reach)
                    && touch.is_none_or(|(best, _)| t < best)
                {
                    touch = Some((t, k));
                }
            }
            let tau = touch.map_or(span, |(t, _)| t);
            s.fine.position = x + v * tau + 0.5 * g * (tau * tau);
            s.fine.velocity = v + g * tau;
            s.fine.force = p.fine_mass * g;
            s.fine.conservative_force = s.fine.force;
            s.fine.torque = DVec3::ZERO;
            s.fine.dashpot = DVec3::ZERO;
            s.fine.impact_left = 0.0;
            remaining = if touch.is_none() && span >= remaining {
                0.0
            } else {
                remaining - tau
            };
            events.substeps += 1;
            if let Some((_, k)) = touch {
                if s.contacts.push(cands.ids[k]).is_none() {
                    events.overflow = true;
                    break;
                }
                if events.new_contacts == 0 {
                    events.first_sphere = cands.ids[k];
                }
                events.new_contacts += 1;
                refresh(law, s, cands, p, dashpots);
                start_impact(law, s, cands.centres[k], p);
                h = s.fine.substep;
            }
            continue;
        }

        // A contact sub-step: the impact's fixed step, or the error control's; then
        // shortened to the first event inside it.
        let impact = s.fine.impact_left > 0.0;
        let mut hs = if impact {
            h.min(s.fine.impact_step)
        } else {
            h.min(h_max)
        };
        if impact && p.impact_steps.graded {
            let end = *ending.get_or_insert_with(|| ending_contact::<L>(s, cands, reach, sep));
            hs = graded_step(s.fine.impact_step, end, hs);
        }
        if margin.is_finite() {
            hs = hs.min(0.25 * valid / s.fine.velocity.length().max(f64::MIN_POSITIVE));
        }
        let event: Option<(usize, bool)>;
        let mut iterations = 0;
        let mut err;
        loop {
            substep::<L, WORK>(law, s, trial, hs, cands, p, dashpots);
            events.substeps += 1;
            // Local error: the h³ ȧ/6 term of the position, ȧ ≈ (a₁ − a₀)/h.
            err = hs * hs * (trial.fine.force - s.fine.force).length() / (6.0 * p.fine_mass);
            if !impact && err > eps_x && hs > 1e-9 * p.dt && iterations == 0 {
                hs *= (0.9 * (eps_x / err).cbrt()).clamp(0.1, 0.9);
                h = hs;
                continue;
            }
            // Events: the earliest crossing among the active contacts (separation, aimed
            // just past the separation overlap) and the other candidates (onset, aimed just
            // inside), so that a contact ends strictly outside and starts strictly inside.
            let mut theta = 1.0;
            let mut earliest: Option<(usize, bool)> = None;
            let mut located: Option<(usize, bool)> = None;
            for k in 0..cands.len {
                let c = cands.centres[k];
                let slot = s.contacts.position(cands.ids[k]);
                let active = slot.is_some();
                // An onset needs the end inside (δ₁ > 0): a candidate whose end is outside by
                // more than round-off is skipped before its square roots (same outcome).
                if !active && (trial.fine.position - c).length_squared() > onset_guard {
                    continue;
                }
                let (d0v, d1v) = (s.fine.position - c, trial.fine.position - c);
                // An active contact's distances are the evaluations' (same contact slots).
                let (r0, r1) = match slot {
                    Some(j) => (s.geometry[j].0, trial.geometry[j].0),
                    None => (d0v.length(), d1v.length()),
                };
                let (d0, d1) = (reach - r0, reach - r1);
                let (crossed, inside_window, target) = if active {
                    (d1 <= sep, d1 >= sep - eps_event, sep - 0.5 * eps_event)
                } else {
                    (d1 > 0.0, d1 <= eps_event, 0.5 * eps_event)
                };
                if !crossed {
                    continue;
                }
                if inside_window {
                    located.get_or_insert((k, active));
                    continue;
                }
                let rate0 = -s.fine.velocity.dot(d0v / r0) * hs;
                let rate1 = -trial.fine.velocity.dot(d1v / r1) * hs;
                let t = hermite_crossing(d0, d1, rate0, rate1, target);
                if earliest.is_none() || t < theta {
                    theta = t;
                    earliest = Some((k, active));
                }
            }
            match earliest {
                Some(e) if iterations >= EVENT_ITERATIONS => {
                    // Not converged: take the crossing as it is (its overlap error is
                    // below one sub-step's travel).
                    event = Some(e);
                    break;
                }
                Some(_) => {
                    iterations += 1;
                    hs *= theta;
                }
                None => {
                    event = located;
                    break;
                }
            }
        }
        // Accept; the error control's proposal for the next sub-step.
        if !impact {
            // The growth is capped at GROWTH, which 0.9 ∛r exceeds for every r ≥ GROWTH_CAPPED:
            // the root is taken only below (the same value, without a software cube root
            // in most resting sub-steps).
            let proposal = if err > 0.0 && eps_x < GROWTH_CAPPED * err {
                hs * (0.9 * (eps_x / err).cbrt()).min(GROWTH)
            } else {
                hs * GROWTH
            };
            h = if hs < h { h.max(proposal) } else { proposal };
        } else {
            h = s.fine.impact_step;
        }
        std::mem::swap(&mut s, &mut trial);
        remaining -= hs;
        s.fine.impact_left -= hs;
        // The largest overlap, and the contact closest to its end for the next sub-step's
        // grading (recomputed after an event changes the contact set).
        // The contact closest to its end only inside an impact: outside one the next
        // sub-step is not graded (an impact starts only at an event, which clears `ending`).
        let closest = if impact {
            ending_contact::<L>(s, cands, reach, sep)
        } else {
            (f64::INFINITY, 0.0)
        };
        events.max_overlap = events.max_overlap.max(deepest_overlap::<L>(s, reach));
        if impact {
            // Captured: the separating contact approaches again (IMPACT_SPAN).
            if closest.1 < 0.0 {
                s.fine.rebounding = true;
            } else if s.fine.rebounding && closest.1 > 0.0 {
                s.fine.impact_left = 0.0;
            }
        }
        ending = if event.is_some() || !impact {
            None
        } else {
            Some(closest)
        };
        match event {
            Some((k, true)) => {
                let id = cands.ids[k];
                let mut keep = 0u32;
                for (j, &i) in s.contacts.ids().iter().enumerate() {
                    if i != id {
                        keep |= 1 << j;
                    }
                }
                s.contacts.retain_mask(keep);
                refresh(law, s, cands, p, dashpots);
                if s.contacts.is_empty() {
                    s.fine.impact_left = 0.0;
                    // Back on the exact parabola: free flight from the separation point
                    // forwards; if the sub-step went past the grid, the fine stays ahead.
                }
            }
            Some((k, false)) => {
                if s.contacts.push(cands.ids[k]).is_none() {
                    events.overflow = true;
                    break;
                }
                if events.new_contacts == 0 {
                    events.first_sphere = cands.ids[k];
                }
                events.new_contacts += 1;
                refresh(law, s, cands, p, dashpots);
                start_impact(law, s, cands.centres[k], p);
                h = s.fine.substep;
            }
            None => {}
        }
    }
    s.fine.substep = h;
    s.fine.lead = (-remaining).max(0.0);
    if let Some(margin) = p.cap_margin
        && !s.contacts.is_empty()
    {
        let mut all = true;
        let floor = overlap_floor(law);
        for (id, history) in s.contacts.iter() {
            let Some(c) = cands.centre(id) else { continue };
            let separation = s.fine.position - c;
            let r = separation.length();
            let n = separation / r;
            let k = Kinematics {
                overlap: (reach - r).max(floor),
                n_full: n,
                n_half: n,
                velocity: s.fine.velocity,
                angular_velocity: s.fine.angular_velocity,
                dt: 0.0,
            };
            all &= law.below_caps(&k, history, margin);
        }
        events.below_caps = all;
    }
    s.fine.below_caps = events.below_caps;
    *fine = s.fine;
    contacts.copy_live_from(&s.contacts);
    events.contacts_after = contacts.len();
    events
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_touch_of_a_straight_line_is_the_sphere_entry() {
        // Along −z from z = 2 onto a unit sphere: touch at τ = 1 (speed 1).
        let t = first_touch(
            DVec3::new(0.0, 0.0, 2.0),
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::ZERO,
            5.0,
            1.0,
        )
        .unwrap();
        assert!((t - 1.0).abs() < 1e-14, "{t}");
        // A miss by 1e-3 of the radius.
        assert!(
            first_touch(
                DVec3::new(1.001, 0.0, 2.0),
                DVec3::new(0.0, 0.0, -1.0),
                DVec3::ZERO,
                5.0,
                1.0
            )
            .is_none()
        );
    }

    #[test]
    fn a_crossing_inside_one_long_span_is_found() {
        // Speed 100 through a unit sphere in a span of 1: would tunnel with one step.
        let t = first_touch(
            DVec3::new(0.0, 0.0, 50.0),
            DVec3::new(0.0, 0.0, -100.0),
            DVec3::new(0.0, 0.0, -9.8),
            1.0,
            1.0,
        )
        .unwrap();
        let z = 50.0 - 100.0 * t - 4.9 * t * t;
        assert!((z - 1.0).abs() < 1e-12, "{z}");
    }

    #[test]
    fn hermite_crossing_of_a_linear_overlap() {
        // δ from 1 to −1 linearly: crossing 0 at θ = ½.
        let t = hermite_crossing(1.0, -1.0, -2.0, -2.0, 0.0);
        assert!((t - 0.5).abs() < 1e-12, "{t}");
    }
}
