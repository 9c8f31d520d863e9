//! The two-particle experiment (docs/physics.md §10, §14.5, §14.6): one fine released from rest
//! above one fixed large sphere, `offset` off its vertical axis and `drop` above the point
//! of first touch; gravity along −z. Coordinates are relative to the sphere's centre.

use super::fine::{ActiveContacts, FineState};
use super::integrator::{StepParams, initial_forces, step};
use super::rest::REST_RADIUS_DF;
use crate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use crate::physics::params::PairConstants;
use crate::scene::{Experiment, Integrator, Scene};
use glam::DVec3;

/// A contact of at least this many t_c that ends in separation is a slide (§14.6).
pub const SLIDE_CONTACT_TC: f64 = 5.0;
/// Swept angle separating `stick` from `slide_trap` (§14.6), degrees.
pub const STICK_ANGLE_DEG: f64 = 30.0;
/// Sampling interval of the trajectory in steps: in contact, and in free flight.
const SAMPLE_CONTACT: usize = 10;
const SAMPLE_FLIGHT: usize = 50;

/// One sampled state of the fine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryRow {
    pub t_s: f64,
    /// Centre relative to the target's centre, m.
    pub position: [f64; 3],
    /// m/s.
    pub velocity: [f64; 3],
    /// rad/s.
    pub angular_velocity: [f64; 3],
    /// δ = R_l + R_f − |x|, m (negative when apart).
    pub overlap_m: f64,
    pub in_contact: bool,
}

/// The four behaviours of §14.6.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairOutcome {
    Rebound,
    Stick,
    SlideTrap,
    SlideDetach,
}

impl PairOutcome {
    pub fn as_str(self) -> &'static str {
        match self {
            PairOutcome::Rebound => "rebound",
            PairOutcome::Stick => "stick",
            PairOutcome::SlideTrap => "slide_trap",
            PairOutcome::SlideDetach => "slide_detach",
        }
    }
}

/// Result of a pair run: plain data.
#[derive(Clone, Debug, PartialEq)]
pub struct PairResult {
    pub trajectory: Vec<TrajectoryRow>,
    pub outcome: PairOutcome,
    /// True if the outcome settled before `until` (at rest, or separated, below the sphere's
    /// centre and falling); false if `until` cut the run.
    pub settled: bool,
    /// Duration of the last contact (up to the end if still in contact), s; NaN if none.
    pub contact_time_s: f64,
    /// Angle between the contact normal at first touch and at the end (or at the final
    /// separation), degrees; NaN if it never touched.
    pub slide_angle_deg: f64,
    /// Polar angle of the rest position (0 at the top), degrees, when at rest.
    pub rest_angle_deg: Option<f64>,
    /// Simulated time, s.
    pub end_time_s: f64,
    pub steps: usize,
}

/// Failure of a pair run.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PairError {
    #[error("the scene's experiment is `{0}`, not `pair`")]
    NotPair(&'static str),
    #[error("offset {offset} m is not below R_l + R_f = {reach} m: the fine would miss the target")]
    Misses { offset: f64, reach: f64 },
}

/// Initial centre: `(offset, 0, z_touch + drop)`, `z_touch = √((R_l+R_f)² − offset²)`.
pub fn initial_position(scene: &Scene, drop: f64, offset: f64) -> Result<DVec3, PairError> {
    let reach = scene.large.radius() + scene.fine.radius();
    if offset.abs() >= reach {
        return Err(PairError::Misses { offset, reach });
    }
    Ok(DVec3::new(
        offset,
        0.0,
        (reach * reach - offset * offset).sqrt() + drop,
    ))
}

/// Run the scene's `pair` experiment.
pub fn run_pair(scene: &Scene) -> Result<PairResult, PairError> {
    let Experiment::Pair {
        drop,
        offset,
        until,
        dt,
        integrator,
    } = scene.experiment
    else {
        return Err(PairError::NotPair(scene.experiment.keyword()));
    };
    let start = initial_position(scene, drop, offset)?;
    Ok(visit_contact_law(
        scene,
        PairRun {
            scene,
            start,
            until,
            dt,
            integrator,
        },
    ))
}

struct PairRun<'a> {
    scene: &'a Scene,
    start: DVec3,
    until: f64,
    dt: f64,
    integrator: Integrator,
}

impl ContactVisitor for PairRun<'_> {
    type Output = PairResult;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> PairResult {
        simulate(
            &law,
            self.scene,
            self.start,
            self.until,
            self.dt,
            self.integrator,
        )
    }
}

fn row(t: f64, fine: &FineState, reach: f64, in_contact: bool) -> TrajectoryRow {
    TrajectoryRow {
        t_s: t,
        position: fine.position.to_array(),
        velocity: fine.velocity.to_array(),
        angular_velocity: fine.angular_velocity.to_array(),
        overlap_m: reach - fine.position.length(),
        in_contact,
    }
}

fn simulate<L: ContactLaw>(
    law: &L,
    scene: &Scene,
    start: DVec3,
    until: f64,
    dt: f64,
    integrator: Integrator,
) -> PairResult {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let mut params = StepParams::for_scene(scene, dt, integrator);
    params.impact_steps = super::calibrate::impact_steps(law, scene, &params);
    let reach = c.fine_radius + c.large_radius;
    let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
    let mut fine = FineState::at_rest(start);
    let mut contacts = ActiveContacts::<L::History>::new();
    initial_forces(law, &mut fine, &mut contacts, target, &params);

    let rest_radius = REST_RADIUS_DF * scene.scales.d_f;
    let window = scene.scales.t_g;
    let mut trajectory = vec![row(0.0, &fine, reach, !contacts.is_empty())];
    let mut first_normal: Option<DVec3> = None;
    let mut contact_start = f64::NAN;
    let mut last_contact = f64::NAN; // duration of the last finished contact
    let mut separation_normal = DVec3::ZERO;
    let (mut anchor, mut anchor_time) = (fine.position, 0.0);
    let mut at_rest = false;
    let mut settled = false;
    let mut steps = 0usize;
    let mut t = 0.0;
    let total_steps = (until / dt).ceil() as usize;
    while steps < total_steps {
        let events = step(law, &mut fine, &mut contacts, target, &params);
        steps += 1;
        t = steps as f64 * dt;
        let touching = events.contacts_after > 0;
        let changed = (events.contacts_before > 0) != touching;
        if touching && events.contacts_before == 0 {
            contact_start = t;
            first_normal.get_or_insert(fine.position.normalize());
        }
        if !touching && events.contacts_before > 0 {
            last_contact = t - contact_start;
            separation_normal = fine.position.normalize();
        }
        // At rest (§14.5): in contact, springs below their caps, and within the anchor ball
        // for a whole window (the anchor resets when the centre leaves the ball or the
        // contact is lost).
        if !touching || (fine.position - anchor).length() > rest_radius {
            anchor = fine.position;
            anchor_time = t;
        }
        let sample_every = if touching {
            SAMPLE_CONTACT
        } else {
            SAMPLE_FLIGHT
        };
        if changed || steps.is_multiple_of(sample_every) {
            trajectory.push(row(t, &fine, reach, touching));
        }
        if touching && events.below_caps && t - anchor_time >= window {
            at_rest = true;
            settled = true;
            break;
        }
        if !touching && first_normal.is_some() && fine.position.z < 0.0 && fine.velocity.z < 0.0 {
            settled = true;
            break;
        }
    }
    if trajectory.last().map(|r| r.t_s) != Some(t) {
        trajectory.push(row(t, &fine, reach, !contacts.is_empty()));
    }
    let in_contact = !contacts.is_empty();
    let end_normal = if in_contact {
        fine.position.normalize()
    } else {
        separation_normal
    };
    let slide_angle_deg = first_normal
        .map(|n0| n0.angle_between(end_normal).to_degrees())
        .unwrap_or(f64::NAN);
    let contact_time_s = if in_contact {
        t - contact_start
    } else {
        last_contact
    };
    let outcome = if in_contact {
        if slide_angle_deg < STICK_ANGLE_DEG {
            PairOutcome::Stick
        } else {
            PairOutcome::SlideTrap
        }
    } else if contact_time_s >= SLIDE_CONTACT_TC * scene.scales.t_c {
        PairOutcome::SlideDetach
    } else {
        PairOutcome::Rebound
    };
    let rest_angle_deg = at_rest.then(|| {
        fine.position
            .normalize()
            .dot(DVec3::Z)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    });
    PairResult {
        trajectory,
        outcome,
        settled,
        contact_time_s,
        slide_angle_deg,
        rest_angle_deg,
        end_time_s: t,
        steps,
    }
}
