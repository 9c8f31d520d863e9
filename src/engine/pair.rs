//! The two-particle experiment (docs/physics.md §10, §14.5, §14.6): one fine released from rest
//! above one fixed large sphere, `offset` off its vertical axis and `drop` above the point
//! of first touch; gravity along −z. Coordinates are relative to the sphere's centre.

use super::fine::{ActiveContacts, FineState};
use super::integrator::{StepParams, initial_forces, step};
use super::percolation::{BLOW_UP_OVERLAP_DF, EngineError, error::blow_up};
use super::rest::REST_RADIUS_DF;
use crate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use crate::physics::params::PairConstants;
use crate::physics::stability::{MAX_DT_CONTACT_TIMES, contact_time_scale};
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
    /// Duration of the last contact (up to the end if still in contact), s. A run returns
    /// only after a resolved contact, so it always exists.
    pub contact_time_s: f64,
    /// Angle between the contact normal at first touch and at the end (or at the final
    /// separation), degrees.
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
    #[error("{0}")]
    Misses(#[from] crate::physics::pair_start::Misses),
    /// The percolation engine's stop (non-finite state, overlap past the Hertz bound, a
    /// collapsed adaptive step), with the same diagnosis of its cause.
    #[error("{0}")]
    BlowUp(Box<EngineError>),
    #[error(
        "the fine touched the target and left it within one step (t = {t:.6e} s): a contact \
         shorter than dt = {dt:.4e} s ({dt_tc:.3} t_c) cannot be timed or classified, since \
         the outcome, contact time and slide angle are sampled every dt; use \
         dt ≤ {safe:.3e} s = {MAX_DT_CONTACT_TIMES} × the contact time (e.g. `dt = 0.1 t_c`)"
    )]
    ContactWithinStep {
        t: f64,
        dt: f64,
        dt_tc: f64,
        safe: f64,
    },
    #[error(
        "the fine passed through the target between t = {from:.6e} s and {to:.6e} s without a \
         contact (its path came {closest:.3e} m from the centre, inside R_l + R_f = \
         {reach:.3e} m): dt = {dt:.4e} s ({dt_tc:.3} t_c) is too large for the impact; use \
         dt ≤ {safe:.3e} s = {MAX_DT_CONTACT_TIMES} × the contact time (e.g. `dt = 0.1 t_c`)"
    )]
    Tunnelled {
        from: f64,
        to: f64,
        closest: f64,
        reach: f64,
        dt: f64,
        dt_tc: f64,
        safe: f64,
    },
    #[error(
        "the fine never touched the target within until = {until:.4e} s ({until_tg:.3} t_g), \
         so the run has no outcome; its free fall onto the target takes {fall:.4e} s: raise \
         `until` well above it (e.g. `until = 40 t_g`)"
    )]
    NeverTouched {
        until: f64,
        until_tg: f64,
        fall: f64,
    },
}

/// Initial centre ([`crate::physics::pair_start::start`]).
pub fn initial_position(scene: &Scene, drop: f64, offset: f64) -> Result<DVec3, PairError> {
    Ok(crate::physics::pair_start::start(scene, drop, offset)?)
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
    visit_contact_law(
        scene,
        PairRun {
            scene,
            start,
            until,
            dt,
            integrator,
            drop,
        },
    )
}

struct PairRun<'a> {
    scene: &'a Scene,
    start: DVec3,
    until: f64,
    dt: f64,
    integrator: Integrator,
    /// Fall height above the point of first touch, m.
    drop: f64,
}

impl ContactVisitor for PairRun<'_> {
    type Output = Result<PairResult, PairError>;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Self::Output {
        let result = simulate(
            &law,
            self.scene,
            self.start,
            self.until,
            self.dt,
            self.integrator,
        )?;
        if !result.touched {
            let g = self.scene.scales.g;
            return Err(PairError::NeverTouched {
                until: self.until,
                until_tg: self.until / self.scene.scales.t_g,
                fall: (2.0 * self.drop / g).sqrt(),
            });
        }
        Ok(result.pair)
    }
}

/// Closest distance from `centre` to the segment `a`–`b`.
fn segment_distance(a: DVec3, b: DVec3, centre: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let s = if len2 > 0.0 {
        ((centre - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + s * ab - centre).length()
}

/// A run's result, and whether the fine ever touched the target (else no outcome exists).
struct Simulated {
    pair: PairResult,
    touched: bool,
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
) -> Result<Simulated, PairError> {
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
    // Released touching (no fall): the contact starts at t = 0.
    let mut first_normal = (!contacts.is_empty()).then(|| fine.position.normalize());
    let mut contact_start = 0.0;
    let mut last_contact = f64::NAN; // duration of the last finished contact
    let mut separation_normal = DVec3::ZERO;
    let (mut anchor, mut anchor_time) = (fine.position, 0.0);
    let mut at_rest = false;
    let mut settled = false;
    let mut steps = 0usize;
    let mut t = 0.0;
    let total_steps = (until / dt).ceil() as usize;
    // The percolation engine's guards, with its bound and its diagnosis of the cause.
    let blow_up_overlap = BLOW_UP_OVERLAP_DF * scene.scales.d_f;
    let z_release = start.z;
    let stop = |t: f64, cause: String, fine: &FineState| {
        let spheres = |_: DVec3, visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
        PairError::BlowUp(Box::new(blow_up(
            scene, spheres, 0, t, cause, fine, z_release,
        )))
    };
    let safe = MAX_DT_CONTACT_TIMES * contact_time_scale(scene);
    while steps < total_steps {
        let before = fine.position;
        let events = step(law, &mut fine, &mut contacts, target, &params);
        steps += 1;
        t = steps as f64 * dt;
        if events.failed {
            return Err(stop(
                t,
                "the adaptive step size collapsed inside a contact".into(),
                &fine,
            ));
        }
        if !(fine.position.is_finite() && fine.velocity.is_finite()) {
            return Err(stop(
                t,
                "its position or velocity is not finite".into(),
                &fine,
            ));
        }
        if events.max_overlap > blow_up_overlap {
            return Err(stop(
                t,
                format!(
                    "overlap {:.3e} m = {:.3} d_f exceeds {BLOW_UP_OVERLAP_DF} d_f",
                    events.max_overlap,
                    events.max_overlap / scene.scales.d_f
                ),
                &fine,
            ));
        }
        let touching = events.contacts_after > 0;
        if events.contacts_before == 0 && !touching {
            if events.new_contacts > 0 {
                return Err(PairError::ContactWithinStep {
                    t,
                    dt,
                    dt_tc: dt / scene.scales.t_c,
                    safe,
                });
            }
            let closest = segment_distance(before, fine.position, DVec3::ZERO);
            if closest < reach {
                return Err(PairError::Tunnelled {
                    from: t - dt,
                    to: t,
                    closest,
                    reach,
                    dt,
                    dt_tc: dt / scene.scales.t_c,
                    safe,
                });
            }
        }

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
    Ok(Simulated {
        pair: PairResult {
            trajectory,
            outcome,
            settled,
            contact_time_s,
            slide_angle_deg,
            rest_angle_deg,
            end_time_s: t,
            steps,
        },
        touched: first_normal.is_some(),
    })
}
