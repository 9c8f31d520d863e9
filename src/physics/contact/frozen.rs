//! The frozen contact law: one sub-model per slot, composed at compile time, and the one
//! dispatch point that turns a scene's [`ContactSpec`](crate::scene::ContactSpec) into it.

use super::damping::{self, DampingModel, DampingVisitor};
use super::normal::{self, NormalModel, NormalVisitor};
use super::rolling::{self, RollingModel, RollingVisitor};
use super::slot::SlotInput;
use super::tangential::{self, NoTangential, TangentialModel, TangentialVisitor};
use super::twisting::{self, NoTwisting, TwistingModel, TwistingVisitor};
use super::{ContactLaw, ContactOutput, ContactVisitor, Kinematics};
use crate::physics::params::PairConstants;
use crate::scene::{ContactSpec, Scene};

/// Per-contact history: one typed part per history-carrying slot; `()` for absent ones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactHistory<T, R, W> {
    /// Tangential spring ξ (Mindlin).
    pub tangential: T,
    /// Rolling spring ξ_r (SDS).
    pub rolling: R,
    /// Twisting angle ξ_tw (Marshall).
    pub twisting: W,
}

/// A fine–(fixed) sphere contact law with each slot fixed at compile time.
#[derive(Clone, Copy, Debug)]
pub struct FrozenLaw<N, D, T, R, W> {
    pub normal: N,
    pub damping: D,
    pub tangential: T,
    pub rolling: R,
    pub twisting: W,
    /// R_f, m (lever arm and slip velocity).
    pub fine_radius: f64,
    /// r_eff, m (rolling velocity and torque).
    pub effective_radius: f64,
}

impl<N, D, T, R, W> FrozenLaw<N, D, T, R, W>
where
    N: NormalModel,
    D: DampingModel,
    T: TangentialModel,
    R: RollingModel,
    W: TwistingModel,
{
    /// The slot inputs and the normal force parts at this step (no history change).
    #[inline]
    fn slot_input(&self, k: &Kinematics) -> (SlotInput, f64, f64) {
        let n = k.n_half;
        let elastic = self.normal.elastic_force(k.overlap);
        let eta_n = self.damping.coefficient(k.overlap);
        let v_n = k.velocity.dot(n);
        let damping_force = -eta_n * v_n;
        let v_t = k.velocity - v_n * n;
        let input = SlotInput {
            dt: k.dt,
            n_half: n,
            n_full: k.n_full,
            contact_radius: self.normal.contact_radius(k.overlap),
            cap_force: self.normal.cap_force(elastic, damping_force),
            normal_damping: eta_n,
            slip: v_t - (self.fine_radius * k.angular_velocity).cross(n),
            rolling_velocity: self.effective_radius * k.angular_velocity.cross(n),
            twist_rate: k.angular_velocity.dot(n),
            friction: self.tangential.friction(),
            tangential_damping: self.tangential.damping_ratio() * eta_n,
        };
        (input, elastic, damping_force)
    }
}

impl<N, D, T, R, W> ContactLaw for FrozenLaw<N, D, T, R, W>
where
    N: NormalModel,
    D: DampingModel,
    T: TangentialModel,
    R: RollingModel,
    W: TwistingModel,
{
    type History = ContactHistory<T::History, R::History, W::History>;
    const DAMPED: bool = D::DAMPED;

    #[inline]
    fn touching(&self, overlap: f64, existing: bool) -> bool {
        self.normal.touching(overlap, existing)
    }

    #[inline]
    fn reach(&self) -> f64 {
        -self.normal.separation_overlap()
    }

    fn contact_time(&self, speed: f64, mass: f64) -> f64 {
        self.normal.contact_time(speed, mass)
    }

    #[inline]
    fn damping_potential(&self, overlap: f64) -> f64 {
        self.damping.potential(overlap)
    }

    #[inline]
    fn damping_potential_and_coefficient(&self, overlap: f64) -> (f64, f64) {
        self.damping.potential_and_coefficient(overlap)
    }

    #[inline]
    fn damping_coefficient(&self, overlap: f64) -> f64 {
        self.damping.coefficient(overlap)
    }

    /// `F = F_n n_half + F_t`, `τ = −(R_f − δ/2) n × F_t + r_eff n × F_r + τ_tw n`
    /// (§0, §5, §6; torques built with n_half, §7.2.6).
    #[inline]
    fn compute(&self, k: &Kinematics, history: &mut Self::History) -> ContactOutput {
        let (input, elastic, damping_force) = self.slot_input(k);
        let n = k.n_half;
        let normal_force = elastic + damping_force;
        let f_t = self.tangential.force(&input, &mut history.tangential);
        let (f_r, gamma_r) = self
            .rolling
            .pseudo_force_and_damping(&input, &mut history.rolling);
        let tau_tw = self.twisting.torque(&input, &mut history.twisting);
        let lever = self.fine_radius - 0.5 * k.overlap;
        ContactOutput {
            force: normal_force * n + f_t,
            torque: -lever * n.cross(f_t) + self.effective_radius * n.cross(f_r) + tau_tw * n,
            normal_force,
            normal_damping: input.normal_damping,
            rolling_damping: gamma_r * self.effective_radius * self.effective_radius,
        }
    }

    #[inline]
    /// The sliding and rolling springs only. The twisting spring is left out on purpose:
    /// twist about the contact normal moves neither the centre nor the contact point
    /// (ω ∥ n gives no slip and no rolling velocity, docs/physics.md §6), so a twisting spring at
    /// its cap cannot make a fine creep — and without tangential damping (the default,
    /// §14.4) the undamped twist oscillation peaks exactly at its cap every half period,
    /// which would keep ~10 % of resting fines from ever counting as trapped (§11.1 warns
    /// against using rotation in the rest test for the same reason).
    fn below_caps(&self, k: &Kinematics, history: &Self::History, margin: f64) -> bool {
        let (input, _, _) = self.slot_input(k);
        self.tangential
            .below_cap(&input, &history.tangential, margin)
            && self.rolling.below_cap(&input, &history.rolling, margin)
    }
}

/// Hand the scene's contact law, frozen, to `visitor` (the one generic dispatch point).
/// Each slot's generated `freeze` matches its spec once and passes the concrete model on to
/// the next slot, in the order normal, damping, tangential, rolling, twisting; so a slot
/// with a new model needs no code here.
pub fn visit_contact_law<V: ContactVisitor>(scene: &Scene, visitor: V) -> V::Output {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let chain = Chain {
        contact: &scene.contact,
        c: &c,
        parts: (),
        twisting: (),
        visitor,
    };
    normal::freeze(&scene.contact.normal, &c, chain)
}

/// The slots frozen so far (`parts`), the spec of the others and the final visitor; each
/// slot's visitor impl below freezes the next slot. `twisting` is the [`TwistingRule`],
/// fixed with the tangential slot.
struct Chain<'a, P, W, V> {
    contact: &'a ContactSpec,
    c: &'a PairConstants,
    parts: P,
    twisting: W,
    visitor: V,
}

impl<'a, P, W, V> Chain<'a, P, W, V> {
    /// The chain with `parts` frozen and the twisting rule `twisting`.
    fn with<Q, X>(self, parts: Q, twisting: X) -> Chain<'a, Q, X, V> {
        Chain {
            contact: self.contact,
            c: self.c,
            parts,
            twisting,
            visitor: self.visitor,
        }
    }

    /// The chain with `parts` frozen.
    fn then<Q>(self, parts: Q) -> Chain<'a, Q, W, V> {
        Chain {
            contact: self.contact,
            c: self.c,
            parts,
            twisting: self.twisting,
            visitor: self.visitor,
        }
    }
}

impl<V: ContactVisitor> NormalVisitor for Chain<'_, (), (), V> {
    type Output = V::Output;
    fn visit<N: NormalModel>(self, n: N) -> V::Output {
        let (contact, c) = (self.contact, self.c);
        // A dashpot that dissipates nothing (restitution 1, e_eff = 1 at every speed) is
        // frozen as no dashpot: the scene models only what it needs, and the adaptive
        // integrator sees `DAMPED = false` (no implicit drift, no impact-step calibration).
        let damping = contact
            .damping
            .as_ref()
            .filter(|d| d.hertz_restitution() != Some(1.0));
        let constants = damping::DampingConstants {
            pair: *c,
            pull_off_force: n.pull_off_force(),
        };
        damping::freeze_optional(damping, &constants, self.then((n,)))
    }
}

impl<N: NormalModel, V: ContactVisitor> DampingVisitor for Chain<'_, (N,), (), V> {
    type Output = V::Output;
    fn visit<D: DampingModel>(self, d: D) -> V::Output {
        let (contact, c, (n,)) = (self.contact, self.c, self.parts);
        match &contact.tangential {
            None => TangentialVisitor::visit(self.with((n, d), Frictionless), NoTangential),
            Some(spec) => tangential::freeze(spec, c, self.with((n, d), WithFriction)),
        }
    }
}

impl<N, D, W, V> TangentialVisitor for Chain<'_, (N, D), W, V>
where
    N: NormalModel,
    D: DampingModel,
    W: TwistingRule,
    V: ContactVisitor,
{
    type Output = V::Output;
    fn visit<T: TangentialModel>(self, t: T) -> V::Output {
        let (contact, c, (n, d)) = (self.contact, self.c, self.parts);
        rolling::freeze_optional(contact.rolling.as_ref(), c, self.then((n, d, t)))
    }
}

impl<N, D, T, W, V> RollingVisitor for Chain<'_, (N, D, T), W, V>
where
    N: NormalModel,
    D: DampingModel,
    T: TangentialModel,
    W: TwistingRule,
    V: ContactVisitor,
{
    type Output = V::Output;
    fn visit<R: RollingModel>(self, r: R) -> V::Output {
        let (n, d, t) = self.parts;
        W::twisting(self.then((n, d, t, r)))
    }
}

impl<N, D, T, R, W, V> TwistingVisitor for Chain<'_, (N, D, T, R), W, V>
where
    N: NormalModel,
    D: DampingModel,
    T: TangentialModel,
    R: RollingModel,
    V: ContactVisitor,
{
    type Output = V::Output;
    fn visit<M: TwistingModel>(self, w: M) -> V::Output {
        let (normal, damping, tangential, rolling) = self.parts;
        self.visitor.visit(FrozenLaw {
            normal,
            damping,
            tangential,
            rolling,
            twisting: w,
            fine_radius: self.c.fine_radius,
            effective_radius: self.c.effective_radius,
        })
    }
}

/// Whether the twisting slot is frozen from the spec. A twisting model without a tangential
/// one is dropped: its cap μ_tw F_n0 = (2/3) a μ F_n0 is zero without friction (§6), so its
/// torque is identically zero; as a type, so that those combinations are never instantiated.
trait TwistingRule: Sized {
    fn twisting<N, D, T, R, V>(chain: Chain<'_, (N, D, T, R), Self, V>) -> V::Output
    where
        N: NormalModel,
        D: DampingModel,
        T: TangentialModel,
        R: RollingModel,
        V: ContactVisitor;
}

/// A tangential model is declared: the twisting slot as declared.
struct WithFriction;

/// Frictionless: no twisting.
struct Frictionless;

impl TwistingRule for WithFriction {
    fn twisting<N, D, T, R, V>(chain: Chain<'_, (N, D, T, R), Self, V>) -> V::Output
    where
        N: NormalModel,
        D: DampingModel,
        T: TangentialModel,
        R: RollingModel,
        V: ContactVisitor,
    {
        let (contact, c) = (chain.contact, chain.c);
        twisting::freeze_optional(contact.twisting.as_ref(), c, chain)
    }
}

impl TwistingRule for Frictionless {
    fn twisting<N, D, T, R, V>(chain: Chain<'_, (N, D, T, R), Self, V>) -> V::Output
    where
        N: NormalModel,
        D: DampingModel,
        T: TangentialModel,
        R: RollingModel,
        V: ContactVisitor,
    {
        TwistingVisitor::visit(chain, NoTwisting)
    }
}
