//! The constants of one time step and what it reports: plain data shared by the fixed-step
//! schemes ([`super::integrator`]) and the adaptive one ([`super::adaptive`]), so that
//! neither imports the other for it.

use crate::scene::Integrator;
use glam::DVec3;

/// Constants of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepParams {
    /// Δt, s.
    pub dt: f64,
    /// Gravitational acceleration vector (0, 0, −g), m/s².
    pub gravity: DVec3,
    /// m_f, kg.
    pub fine_mass: f64,
    /// I_f = 0.4 m_f R_f², kg m².
    pub fine_inertia: f64,
    /// R_f, m.
    pub fine_radius: f64,
    /// Radius of the fixed spheres, m.
    pub sphere_radius: f64,
    /// §7.2 (default) or §7.1.
    pub integrator: Integrator,
    /// When `Some(margin)`, the step also reports whether every contact's springs are below
    /// their caps by that relative margin (the at-rest test of §14.5); costs one more slot
    /// evaluation per contact, so ask only when needed.
    pub cap_margin: Option<f64>,
    /// Sub-steps per contact time of an adaptive impact, by impact speed
    /// ([`ImpactSteps`]; uniform until [`super::calibrate::impact_steps`] measures them for
    /// the scene's law).
    pub impact_steps: ImpactSteps,
}

/// A of [`ImpactSteps::for_tolerance`]: over the 144-case grid (tests/it/accuracy.rs) A is
/// 0.04–1.2, near the sticking threshold up to ≈ 5 at 1.01 v_cr (examples/near_threshold).
pub const UNIFORM_ERROR_COEFFICIENT: f64 = 3.0;

/// Most speeds an [`ImpactSteps`] table holds.
pub const IMPACT_NODES: usize = 16;

/// Sub-steps per contact time of an adaptive impact as a function of the normal impact
/// speed: plain data, made once per run by [`super::calibrate::impact_steps`].
/// Between two measured speeds the larger count of the two holds; below the first and above
/// the last, the first's and the last's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactSteps {
    /// (normal impact speed m/s, sub-steps per contact time), speeds increasing; the first
    /// `len` are used. `len = 0`: `uniform` at every speed.
    pub nodes: [(f64, f64); IMPACT_NODES],
    pub len: usize,
    pub uniform: f64,
    /// Grade the step near the contact's ends (`adaptive::graded_step`): for the uniform
    /// rule, whose undamped laws need it against the 100-bounce drift; a measured table
    /// already holds the cut at the contact end in its A(v).
    pub graded: bool,
}

impl ImpactSteps {
    /// The same count at every speed.
    pub fn uniform(steps: f64) -> Self {
        ImpactSteps {
            nodes: [(0.0, 0.0); IMPACT_NODES],
            len: 0,
            uniform: steps,
            graded: true,
        }
    }

    /// The uniform count at `tolerance` (error of e_eff of one impact): the scheme's error is
    /// second order, ≈ A (h/τ)², and A = [`UNIFORM_ERROR_COEFFICIENT`] bounds every law and
    /// speed of the test grid with a margin, so h = τ √(tol/A). Undamped laws keep it (their
    /// 100-bounce energy drift needs it); damped laws get a measured table instead.
    pub fn for_tolerance(tolerance: f64) -> Self {
        Self::uniform(
            (UNIFORM_ERROR_COEFFICIENT / tolerance)
                .sqrt()
                .ceil()
                .max(8.0),
        )
    }

    /// Sub-steps per contact time for an impact at normal speed `speed`.
    #[inline]
    pub fn at(&self, speed: f64) -> f64 {
        let nodes = &self.nodes[..self.len];
        match nodes.iter().position(|&(v, _)| v >= speed) {
            None => nodes.last().map_or(self.uniform, |&(_, n)| n),
            Some(0) => nodes[0].1,
            Some(k) => nodes[k - 1].1.max(nodes[k].1),
        }
    }
}

impl StepParams {
    /// The step of a fine of `scene` against its fixed large spheres: masses and radii from
    /// the scene's particles, gravity (0, 0, −g), the at-rest cap margin of §14.5.
    pub fn for_scene(scene: &crate::scene::Scene, dt: f64, integrator: Integrator) -> Self {
        let c = crate::physics::params::PairConstants::new(&scene.large, &scene.fine);
        StepParams {
            dt,
            gravity: DVec3::new(0.0, 0.0, -scene.scales.g),
            fine_mass: c.fine_mass,
            fine_inertia: c.fine_inertia,
            fine_radius: c.fine_radius,
            sphere_radius: c.large_radius,
            integrator,
            cap_margin: Some(super::rest::REST_CAP_MARGIN),
            impact_steps: match integrator {
                Integrator::Adaptive { tolerance } => ImpactSteps::for_tolerance(tolerance),
                _ => ImpactSteps::uniform(0.0),
            },
        }
    }
}

/// What happened during a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepEvents {
    /// Active contacts at the start of the step.
    pub contacts_before: usize,
    /// Active contacts at the end.
    pub contacts_after: usize,
    /// Contacts formed during the step.
    pub new_contacts: usize,
    /// Largest overlap among the active contacts (−∞ without contact), m.
    pub max_overlap: f64,
    /// Every contact below its caps (only when `cap_margin` is set; false without contacts).
    pub below_caps: bool,
    /// Some contact could not be stored ([`super::fine::MAX_CONTACTS`] reached): its force was dropped.
    pub overflow: bool,
    /// Force evaluations and free-flight segments of the step (1 for the fixed-step schemes).
    pub substeps: u32,
    /// The adaptive step size collapsed (or the state became non-finite) inside the step.
    pub failed: bool,
    /// Sphere of the first contact made during the step (adaptive; meaningful only when
    /// `new_contacts > 0`).
    pub first_sphere: u32,
}
