//! Accuracy of the single-fine kernel ([`crate::engine::integrator::step`]) against exact
//! references, at a given Δt and velocity-Verlet ordering (docs/physics.md §7):
//!
//! - [`impact_restitution`]: e_eff of a head-on impact on one fixed sphere, without gravity,
//!   against the 1-D normal-collision equation with the fine's mass
//!   ([`NormalCollision::with_mass`], §3, §12, §14.2), averaged over start phases;
//! - [`elastic_energy_drift`]: relative change of `½ m v² + m g z` over repeated elastic
//!   bounces (Hertz, no damping, no friction), which is exactly conserved by the physics.

use crate::engine::calibrate;
use crate::engine::fine::{ActiveContacts, FineState};
use crate::engine::integrator::{ImpactSteps, StepParams, initial_forces, step};
use crate::physics::collision::NormalCollision;
use crate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use crate::physics::params::PairConstants;
use crate::scene::{ContactSpec, Integrator, NormalSpec, Scene};
use glam::DVec3;

/// Impact speeds of the head-on probe, in v_g: the range of impact speeds in the bed
/// (fines fall at most a few d_l between collisions, v ≲ v_g).
pub const IMPACT_SPEEDS_VG: [f64; 3] = [0.2, 0.5, 1.0];

/// Start phases: the fraction of a step between the last free position and first touch.
/// The step grid cuts the contact at a random phase in a real run; averaging over evenly
/// spaced phases measures the error a run sees on average.
pub const START_PHASES: [f64; 8] = [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875];

/// Contact duration (in t_c) after which a head-on impact counts as stuck: an adhesive
/// contact oscillates and settles; a rebound at the probed speeds lasts ≈ 1–2 t_c.
const STUCK_AFTER_TC: f64 = 200.0;

/// Bounces of the elastic-energy probe.
pub const ELASTIC_BOUNCES: u32 = 20;

/// e_eff of the kernel against the reference at one impact speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactRow {
    /// Impact speed, m/s.
    pub v0: f64,
    /// e_eff of [`NormalCollision::with_mass`]`(scene, m_f)` (0 when it sticks).
    pub e_reference: f64,
    /// Kernel e_eff averaged over [`START_PHASES`].
    pub e_kernel_mean: f64,
    /// Largest `|e_kernel − e_reference|` over the phases.
    pub worst_phase_error: f64,
}

/// The head-on probe at one setting.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactError {
    pub rows: Vec<ImpactRow>,
    /// `max over speeds |⟨e_kernel⟩_phases − e_reference|`.
    pub mean_phase_error: f64,
    /// `max over speeds and phases |e_kernel − e_reference|`.
    pub worst_phase_error: f64,
}

/// Kernel e_eff of a head-on impact at `v0` (m/s) on one fixed sphere, without gravity
/// (the 1-D reference has none; g t_c/v0 would be a 2 % bias at 0.2 v_g), starting `phase`
/// of a step before touch. 0 when the fine is still in contact after [`STUCK_AFTER_TC`].
pub fn impact_restitution(
    scene: &Scene,
    dt: f64,
    integrator: Integrator,
    v0: f64,
    phase: f64,
) -> f64 {
    HeadOnProbe::without_gravity(scene, dt, integrator)
        .run(v0, phase)
        .e_eff
}

/// [`impact_restitution`] over [`IMPACT_SPEEDS_VG`] × [`START_PHASES`] against the reference.
pub fn impact_error(scene: &Scene, dt: f64, integrator: Integrator) -> ImpactError {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let reference = NormalCollision::with_mass(scene, c.fine_mass);
    let probe = HeadOnProbe::without_gravity(scene, dt, integrator);
    let rows: Vec<ImpactRow> = IMPACT_SPEEDS_VG
        .iter()
        .map(|&v| {
            let v0 = v * scene.scales.v_g;
            let e_reference = reference.solve(v0).e_eff;
            let e: Vec<f64> = START_PHASES
                .iter()
                .map(|&phase| probe.run(v0, phase).e_eff)
                .collect();
            ImpactRow {
                v0,
                e_reference,
                e_kernel_mean: e.iter().sum::<f64>() / e.len() as f64,
                worst_phase_error: e
                    .iter()
                    .map(|x| (x - e_reference).abs())
                    .fold(0.0, f64::max),
            }
        })
        .collect();
    ImpactError {
        mean_phase_error: rows
            .iter()
            .map(|r| (r.e_kernel_mean - r.e_reference).abs())
            .fold(0.0, f64::max),
        worst_phase_error: rows.iter().map(|r| r.worst_phase_error).fold(0.0, f64::max),
        rows,
    }
}

/// Constants of a kernel run against the single sphere at the origin, gravity `g`, with
/// the adaptive impact steps `impact_steps` ([`calibrate::impact_steps`]).
fn step_params(
    scene: &Scene,
    dt: f64,
    integrator: Integrator,
    g: f64,
    impact_steps: ImpactSteps,
) -> StepParams {
    StepParams {
        gravity: DVec3::new(0.0, 0.0, -g),
        cap_margin: None,
        impact_steps,
        ..StepParams::for_scene(scene, dt, integrator)
    }
}

/// Head-on drops of one fine onto one fixed sphere at one Δt and integrator
/// ([`calibrate::head_on_impact`]), with the adaptive impact steps measured once for the
/// scene's law as the pair and percolation engines do ([`calibrate::impact_steps`]).
pub struct HeadOnProbe<'a> {
    scene: &'a Scene,
    dt: f64,
    integrator: Integrator,
    g: f64,
    impact_steps: ImpactSteps,
}

impl<'a> HeadOnProbe<'a> {
    /// Drops under the scene's gravity, pressing the fine into the contact.
    pub fn new(scene: &'a Scene, dt: f64, integrator: Integrator) -> Self {
        Self::with_gravity(scene, dt, integrator, scene.scales.g)
    }

    /// Drops at constant speed until touch and without gravity in contact.
    pub fn without_gravity(scene: &'a Scene, dt: f64, integrator: Integrator) -> Self {
        Self::with_gravity(scene, dt, integrator, 0.0)
    }

    fn with_gravity(scene: &'a Scene, dt: f64, integrator: Integrator, g: f64) -> Self {
        HeadOnProbe {
            g,
            ..Self::with_table(scene, dt, integrator, impact_steps(scene, dt, integrator))
        }
    }

    /// Drops under the scene's gravity with a table measured before
    /// ([`impact_steps`]): the scheme benchmark times the drops without the calibration,
    /// a once-per-run cost.
    pub fn with_table(
        scene: &'a Scene,
        dt: f64,
        integrator: Integrator,
        impact_steps: ImpactSteps,
    ) -> Self {
        HeadOnProbe {
            scene,
            dt,
            integrator,
            g: scene.scales.g,
            impact_steps,
        }
    }

    /// One drop touching at `v0` (m/s) a fraction `phase` of a step after a step boundary;
    /// e_eff 0 if the fine is still in contact after [`STUCK_AFTER_TC`].
    pub fn run(&self, v0: f64, phase: f64) -> ContactRun {
        visit_contact_law(
            self.scene,
            HeadOn {
                params: step_params(
                    self.scene,
                    self.dt,
                    self.integrator,
                    self.g,
                    self.impact_steps,
                ),
                max_time: STUCK_AFTER_TC * self.scene.scales.t_c,
                v0,
                phase,
            },
        )
    }
}

/// The adaptive impact steps of the scene's law at `dt` ([`calibrate::impact_steps`];
/// uniform for the other integrators).
pub fn impact_steps(scene: &Scene, dt: f64, integrator: Integrator) -> ImpactSteps {
    visit_contact_law(
        scene,
        Calibrate {
            scene,
            dt,
            integrator,
        },
    )
}

struct Calibrate<'a> {
    scene: &'a Scene,
    dt: f64,
    integrator: Integrator,
}

impl ContactVisitor for Calibrate<'_> {
    type Output = ImpactSteps;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> ImpactSteps {
        let params = StepParams::for_scene(self.scene, self.dt, self.integrator);
        calibrate::impact_steps(&law, self.scene, &params)
    }
}

struct HeadOn {
    params: StepParams,
    max_time: f64,
    v0: f64,
    phase: f64,
}

impl ContactVisitor for HeadOn {
    type Output = ContactRun;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> ContactRun {
        let run = calibrate::head_on_impact(&law, &self.params, self.v0, self.phase, self.max_time);
        ContactRun {
            e_eff: run.e_eff,
            force_evaluations: run.substeps,
        }
    }
}

/// Relative change of the mechanical energy `½ m v² + m g z` of a fine bouncing
/// elastically and head-on on one fixed sphere (the scene's particles with Hertz, no
/// damping, no tangential/rolling/twisting model), dropped from d_l/2 above touch (impact
/// at v_g), measured after [`ELASTIC_BOUNCES`] separations. Velocity Verlet is exact in
/// free flight under constant g, so all of the change comes from the contacts.
pub fn elastic_energy_drift(scene: &Scene, dt: f64, integrator: Integrator) -> f64 {
    elastic_bounces(scene, dt, integrator).e_eff
}

/// [`elastic_energy_drift`] (in the `e_eff` field: the relative energy change) and the force
/// evaluations of the steps in contact over the [`ELASTIC_BOUNCES`] bounces.
pub fn elastic_bounces(scene: &Scene, dt: f64, integrator: Integrator) -> ContactRun {
    let mut elastic = scene.clone();
    elastic.contact = ContactSpec {
        normal: NormalSpec::Hertz,
        damping: None,
        tangential: None,
        rolling: None,
        twisting: None,
    };
    visit_contact_law(
        &elastic,
        Bounce {
            scene: &elastic,
            dt,
            integrator,
        },
    )
}

struct Bounce<'a> {
    scene: &'a Scene,
    dt: f64,
    integrator: Integrator,
}

impl ContactVisitor for Bounce<'_> {
    type Output = ContactRun;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> ContactRun {
        let g = self.scene.scales.g;
        let p = step_params(
            self.scene,
            self.dt,
            self.integrator,
            g,
            ImpactSteps::uniform(0.0),
        );
        let p = StepParams {
            impact_steps: calibrate::impact_steps(&law, self.scene, &p),
            ..p
        };
        let reach = p.fine_radius + p.sphere_radius;
        let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
        let drop = 0.5 * self.scene.scales.d_l;
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach + drop));
        let mut contacts = ActiveContacts::<L::History>::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let energy = |f: &FineState| {
            p.fine_mass * (0.5 * f.velocity.length_squared() + g * (f.position.z - reach))
        };
        let e0 = energy(&fine);
        // A bounce lasts 2 v_g/g = 2 t_g; allow twice that before giving up.
        let max_steps = (4.0 * f64::from(ELASTIC_BOUNCES) * self.scene.scales.t_g / self.dt).ceil()
            as u64
            + 1000;
        let mut bounces = 0;
        let mut force_evaluations = 0;
        for _ in 0..max_steps {
            let events = step(&law, &mut fine, &mut contacts, target, &p);
            if events.contacts_before > 0 || events.contacts_after > 0 || events.new_contacts > 0 {
                force_evaluations += u64::from(events.substeps);
            }
            // A whole contact inside one adaptive step starts and ends in it.
            let ended = (events.contacts_before > 0 || events.new_contacts > 0)
                && events.contacts_after == 0;
            if ended {
                bounces += 1;
                if bounces == ELASTIC_BOUNCES {
                    return ContactRun {
                        e_eff: (energy(&fine) - e0) / e0,
                        force_evaluations,
                    };
                }
            }
        }
        ContactRun {
            e_eff: f64::NAN,
            force_evaluations,
        }
    }
}

/// Contact-onset phases of the gravity-consistent head-on probe: 16 evenly
/// spaced fractions of a step between the last step start before touch and the touch.
pub const HEAD_ON_PHASES: usize = 16;

/// The gravity-consistent reference of a head-on drop onto the top of a fixed sphere: the
/// 1-D normal-collision equation with the fine's mass and its weight pressing it into the
/// contact, `m_f δ̈ = −F_ne − C δ^{1/4} δ̇ + m_f g` (for DMT, the 1-D equation at Bo + 1).
pub fn head_on_reference(scene: &Scene) -> NormalCollision {
    let c = PairConstants::new(&scene.large, &scene.fine);
    NormalCollision::with_mass(scene, c.fine_mass).with_external_force(c.fine_mass * scene.scales.g)
}

/// e_eff of one head-on drop on the pair kernel with gravity: the fine falls onto the top
/// of one fixed sphere and touches it at speed `v0` (m/s) a fraction `phase` of a step after
/// a step boundary. e_eff is the speed at separation (δ = 0 on the way out, −δ_c for JKR,
/// recovered from the exact free-flight energy after the step that ended the contact) over
/// v0, as in the reference; 0 when the
/// fine is still in contact after [`STUCK_AFTER_TC`].
pub fn head_on_restitution(
    scene: &Scene,
    dt: f64,
    integrator: Integrator,
    v0: f64,
    phase: f64,
) -> f64 {
    HeadOnProbe::new(scene, dt, integrator).run(v0, phase).e_eff
}

/// One head-on drop ([`head_on_restitution`]) with its cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRun {
    /// e_eff (0 when stuck).
    pub e_eff: f64,
    /// Force evaluations (and free-flight segments) of the steps that saw the contact:
    /// one per step for the fixed-step schemes, the sub-steps for the adaptive one.
    pub force_evaluations: u64,
}

/// One head-on setting against its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadOnRow {
    pub v0: f64,
    /// e_eff of [`head_on_reference`] (0 when it sticks).
    pub e_reference: f64,
    /// Kernel e_eff averaged over the [`HEAD_ON_PHASES`] onset phases.
    pub e_mean: f64,
    /// `⟨e_kernel⟩ − e_reference` (signed).
    pub mean_error: f64,
    /// Largest `|e_kernel − e_reference|` over the phases.
    pub worst_error: f64,
    /// Spread `max − min` of e_kernel over the phases (the single-impact scatter).
    pub scatter: f64,
}

/// [`head_on_restitution`] over [`HEAD_ON_PHASES`] onset phases against [`head_on_reference`].
pub fn head_on_error(scene: &Scene, dt: f64, integrator: Integrator, v0: f64) -> HeadOnRow {
    let e_reference = head_on_reference(scene).solve(v0).e_eff;
    let probe = HeadOnProbe::new(scene, dt, integrator);
    let e: Vec<f64> = (0..HEAD_ON_PHASES)
        .map(|k| probe.run(v0, k as f64 / HEAD_ON_PHASES as f64).e_eff)
        .collect();
    let e_mean = e.iter().sum::<f64>() / e.len() as f64;
    let max = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = e.iter().copied().fold(f64::INFINITY, f64::min);
    HeadOnRow {
        v0,
        e_reference,
        e_mean,
        mean_error: e_mean - e_reference,
        worst_error: e
            .iter()
            .map(|x| (x - e_reference).abs())
            .fold(0.0, f64::max),
        scatter: max - min,
    }
}
