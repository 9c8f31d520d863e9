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
