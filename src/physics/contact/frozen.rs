//! The frozen contact law: one sub-model per slot, composed at compile time, and the one
//! dispatch point that turns a scene's [`ContactSpec`](crate::scene::ContactSpec) into it.

use super::damping::{
    DampingModel, NoDamping, Restitution, restitution::restitution_damping_coefficient,
};
use super::normal::{AnyNormal, NormalModel};
use super::rolling::{self, NoRolling, RollingModel, RollingVisitor};
use super::slot::SlotInput;
use super::tangential::{Mindlin, NoTangential, TangentialModel};
use super::twisting::{Marshall, NoTwisting, TwistingModel};
use super::{ContactLaw, ContactOutput, ContactVisitor, Kinematics};
use crate::physics::params::PairConstants;
use crate::scene::{DampingSpec, Scene, TangentialSpec, TwistingSpec};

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
    fn damping_impulse(&self, overlap0: f64, overlap1: f64) -> f64 {
        self.damping.impulse(overlap0, overlap1)
    }

    /// `F = F_n n_half + F_t`, `τ = −(R_f − δ/2) n × F_t + r_eff n × F_r + τ_tw n`
    /// (§0, §5, §6; torques built with n_half, §7.2.6).
    #[inline]
    fn compute(&self, k: &Kinematics, history: &mut Self::History) -> ContactOutput {
        let (input, elastic, damping_force) = self.slot_input(k);
        let n = k.n_half;
        let normal_force = elastic + damping_force;
        let f_t = self.tangential.force(&input, &mut history.tangential);
        let f_r = self.rolling.pseudo_force(&input, &mut history.rolling);
        let tau_tw = self.twisting.torque(&input, &mut history.twisting);
        let lever = self.fine_radius - 0.5 * k.overlap;
        ContactOutput {
            force: normal_force * n + f_t,
            torque: -lever * n.cross(f_t) + self.effective_radius * n.cross(f_r) + tau_tw * n,
            normal_force,
            normal_damping: input.normal_damping,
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
/// Frozen-bed convention: the damping coefficient C uses the fine's mass m_f (§14.2).
/// A twisting model without a tangential one is dropped: its cap μ_tw F_n0 = (2/3) a μ F_n0
/// is zero without friction, so its torque is identically zero.
pub fn visit_contact_law<V: ContactVisitor>(scene: &Scene, visitor: V) -> V::Output {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let parts = Parts { scene, c };
    match AnyNormal::new(&scene.contact.normal, &c) {
        AnyNormal::Hertz(n) => parts.damping(n, visitor),
        AnyNormal::Dmt(n) => parts.damping(n, visitor),
        AnyNormal::Jkr(n) => parts.damping(n, visitor),
    }
}

/// The slot-by-slot matches of [`visit_contact_law`], one slot per method.
struct Parts<'a> {
    scene: &'a Scene,
    c: PairConstants,
}

impl Parts<'_> {
    fn damping<N: NormalModel, V: ContactVisitor>(&self, n: N, v: V) -> V::Output {
        match self.scene.contact.damping {
            None => self.tangential(n, NoDamping, v),
            Some(DampingSpec::Restitution { restitution }) => {
                let coefficient = restitution_damping_coefficient(
                    restitution,
                    self.c.effective_modulus,
                    self.c.effective_radius,
                    self.c.fine_mass,
                );
                self.tangential(n, Restitution { coefficient }, v)
            }
        }
    }

    fn tangential<N: NormalModel, D: DampingModel, V: ContactVisitor>(
        &self,
        n: N,
        d: D,
        v: V,
    ) -> V::Output {
        match self.scene.contact.tangential {
            None => self.rolling(n, d, NoTangential, v),
            Some(TangentialSpec::Mindlin { friction, damping }) => {
                let t = Mindlin {
                    stiffness: 8.0 * self.c.effective_shear_modulus,
                    friction,
                    damping_ratio: damping,
                };
                self.rolling(n, d, t, v)
            }
        }
    }

    fn rolling<N: NormalModel, D: DampingModel, T: TwistingSlot, V: ContactVisitor>(
        &self,
        n: N,
        d: D,
        t: T,
        v: V,
    ) -> V::Output {
        match &self.scene.contact.rolling {
            None => t.twisting(self, n, d, NoRolling, v),
            Some(spec) => rolling::freeze(
                spec,
                &self.c,
                Twisting {
                    parts: self,
                    n,
                    d,
                    t,
                    v,
                },
            ),
        }
    }

    fn finish<N, D, T, R, W, V>(&self, n: N, d: D, t: T, r: R, w: W, v: V) -> V::Output
    where
        N: NormalModel,
        D: DampingModel,
        T: TangentialModel,
        R: RollingModel,
        W: TwistingModel,
        V: ContactVisitor,
    {
        v.visit(FrozenLaw {
            normal: n,
            damping: d,
            tangential: t,
            rolling: r,
            twisting: w,
            fine_radius: self.c.fine_radius,
            effective_radius: self.c.effective_radius,
        })
    }
}

/// The slots after rolling, waiting for the frozen rolling model.
struct Twisting<'a, 'b, N, D, T, V> {
    parts: &'a Parts<'b>,
    n: N,
    d: D,
    t: T,
    v: V,
}

impl<N: NormalModel, D: DampingModel, T: TwistingSlot, V: ContactVisitor> RollingVisitor
    for Twisting<'_, '_, N, D, T, V>
{
    type Output = V::Output;
    fn visit<R: RollingModel>(self, r: R) -> V::Output {
        self.t.twisting(self.parts, self.n, self.d, r, self.v)
    }
}

/// The twisting slot's match, per tangential model (no twisting without friction), so that
/// impossible combinations are never instantiated.
trait TwistingSlot: TangentialModel {
    fn twisting<N: NormalModel, D: DampingModel, R: RollingModel, V: ContactVisitor>(
        self,
        parts: &Parts<'_>,
        n: N,
        d: D,
        r: R,
        v: V,
    ) -> V::Output;
}

impl TwistingSlot for NoTangential {
    fn twisting<N: NormalModel, D: DampingModel, R: RollingModel, V: ContactVisitor>(
        self,
        parts: &Parts<'_>,
        n: N,
        d: D,
        r: R,
        v: V,
    ) -> V::Output {
        parts.finish(n, d, self, r, NoTwisting, v)
    }
}

impl TwistingSlot for Mindlin {
    fn twisting<N: NormalModel, D: DampingModel, R: RollingModel, V: ContactVisitor>(
        self,
        parts: &Parts<'_>,
        n: N,
        d: D,
        r: R,
        v: V,
    ) -> V::Output {
        match parts.scene.contact.twisting {
            None => parts.finish(n, d, self, r, NoTwisting, v),
            Some(TwistingSpec::Marshall { lammps_stiffness }) => {
                let w = Marshall {
                    shear_modulus: parts.c.effective_shear_modulus,
                    lammps_stiffness,
                };
                parts.finish(n, d, self, r, w, v)
            }
        }
    }
}
