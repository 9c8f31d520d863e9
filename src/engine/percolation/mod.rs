//! The percolation experiment (docs/physics.md §10, §11, §14.5–§14.7; issues #4, #5): independent
//! fines released at rest above a static bed, falling under gravity and touching bed spheres
//! only, across the periodic x/y boundaries.
//!
//! Each fine is simulated on its own (fines never interact), in parallel over fines, with
//! its randomness drawn from the scene seed and its index only, so results do not depend on
//! the thread count. Time is `step index × Δt` on one global step grid.
//!
//! Speed:
//! - Candidate spheres come from the precomputed [`BedGrid`]; the bed is never integrated.
//! - **Exact free flight**: a fine without contact jumps over the longest whole number of
//!   steps `k` during which it provably cannot touch a sphere: its displacement over
//!   `τ ≤ kΔt` is at most `|v| τ + ½ g τ²`, kept below [`BedGrid::clearance`]. The jump
//!   `x += v τ + ½ g τ²`, `v += g τ` equals `k` velocity-Verlet steps in exact arithmetic
//!   (constant force). Samples and exits inside a jump are evaluated on the parabola.
//! - **Retirement**: trapped (§14.5) and exited fines cost nothing afterwards.
//! - Measurements observe the run through [`Hooks`](super::hooks::Hooks): the
//!   engine records only each fine's outcome; a scene without a measurement pays nothing.
//!
//! Files: [`simulate`] (one fine's loop), [`flight`] (free-flight jumps), [`release`]
//! (release points), [`error`] (why a run stops, with the cause named).

mod context;
pub(crate) mod error;
pub mod flight;
pub mod motion;
pub mod release;
mod simulate;

pub use super::fine::FinalState;
pub use error::EngineError;
pub use release::release_position;

use super::calibrate;
use super::grid::BedGrid;
use super::hooks::Hooks;
use super::integrator::StepParams;
use super::rest::REST_RADIUS_DF;
use crate::bed::Bed;
use crate::bed::trajectory::Trajectory;
use crate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use crate::scene::{Experiment, Scene};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Overlap at which a run stops, in d_f. A resolved contact of a fine hitting at v_g
/// overlaps ≈ 1 % of d_f at E = 10 MPa (§8), and δ ∝ E^(-2/5) v^(4/5): the study's softest
/// material (E = 1 MPa, `stiffness.scn`) reaches ≈ 5.1 % d_f at the fastest of 10⁴ fines,
/// a physical overlap the run must accept (the report warns past 1 %, §8). At 10 % the
/// contact radius a = √(r_eff δ) is half of r_eff, where Hertz's small-contact theory no
/// longer holds (Johnson, Contact Mechanics, §4.2: a ≪ R), so the run stops there; the
/// cause (a too-soft material, or a step that gained energy) is diagnosed in `error.rs`.
pub const BLOW_UP_OVERLAP_DF: f64 = crate::physics::params::MAX_HERTZ_OVERLAP_DF;

pub use crate::physics::params::GRID_MARGIN_DL;

/// Engine switches that change speed, not physics (each has a test showing it changes no
/// result beyond round-off).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EngineSettings {
    /// Jump over contact-free stretches in one exact parabola (default `true`).
    pub exact_free_flight: bool,
    /// Stop integrating trapped fines (default `true`); `false` integrates every fine to
    /// `until` and classifies it there.
    pub retire: bool,
    /// Interval of the v_hor samples in steps, on the global grid `n % interval == 0`
    /// (default 100, §14.7).
    pub sample_interval_steps: u64,
}

impl Default for EngineSettings {
    fn default() -> Self {
        EngineSettings {
            exact_free_flight: true,
            retire: true,
            sample_interval_steps: 100,
        }
    }
}

/// The engine's constants that shape its tables, with their values: the percolation stage
/// hashes them (and the [`EngineSettings`]) into its key, so that changing one recomputes
/// the runs it moves without anyone having to remember a version bump.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EngineConstants {
    pub blow_up_overlap_df: f64,
    pub grid_margin_dl: f64,
    pub rest_cap_margin: f64,
    pub rest_radius_df: f64,
    /// The at-rest window, in t_g (§14.5).
    pub rest_window_tg: f64,
}

/// The at-rest window T_w, in t_g (§14.5).
pub const REST_WINDOW_TG: f64 = 1.0;

impl EngineConstants {
    pub const CURRENT: EngineConstants = EngineConstants {
        blow_up_overlap_df: BLOW_UP_OVERLAP_DF,
        grid_margin_dl: GRID_MARGIN_DL,
        rest_cap_margin: crate::engine::rest::REST_CAP_MARGIN,
        rest_radius_df: crate::engine::rest::REST_RADIUS_DF,
        rest_window_tg: REST_WINDOW_TG,
    };
}

/// The outcome of one fine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FineRecord {
    pub fine: u32,
    /// Final centre, m: x, y wrapped into `[0, L)`, z in the bed's frame.
    pub position: DVec3,
    pub state: FinalState,
    /// Time of trapping (start of the final rest), exit, or `until`, s.
    pub t_end: f64,
    /// Free → contact transitions (§11.3, all heights).
    pub collisions: u32,
    /// Bed contacts at `t_end`.
    pub contacts_at_end: u32,
    /// Release height (bed frame), m.
    pub z_release: f64,
}

/// The bed of a scene's `bed` block: grown from `seed` (docs/physics.md §9) or loaded from its
/// file (checked against the hash the checker recorded). The bed stage and the LAMMPS export
/// both build it here, so that they hold the same spheres.
pub fn build_bed(
    spec: &crate::scene::BedSpec,
    diameter: f64,
    seed: u64,
) -> Result<Bed, crate::bed::BedError> {
    match spec {
        crate::scene::BedSpec::Generate {
            box_size,
            solid_fraction,
        } => crate::bed::generate(*box_size, *solid_fraction, diameter, seed),
        crate::scene::BedSpec::File {
            path,
            box_size,
            content_hash,
        } => crate::bed::load_expecting(path, *box_size, Some(diameter), content_hash),
    }
}

/// Work counters of a run (all but `wall_seconds` are deterministic).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EngineStats {
    /// Fines simulated.
    pub fines: u64,
    /// Velocity-Verlet steps taken (with a contact search and force evaluation).
    pub contact_steps: u64,
    /// Exact free-flight jumps.
    pub free_flight_jumps: u64,
    /// Steps covered by those jumps without being integrated.
    pub steps_skipped: u64,
    /// Steps not taken because the fine was retired (trapped or exited) before `until`.
    pub steps_retired: u64,
    /// Steps of the run per fine, `⌈until/Δt⌉`.
    pub steps_per_fine: u64,
    /// Largest fine–sphere overlap met at any step of any fine, m (0 without contact;
    /// the paper bounds it by 1 % of d_f).
    pub max_overlap: f64,
    /// Wall-clock time of the run, s (not part of determinism).
    pub wall_seconds: f64,
}

impl EngineStats {
    pub(crate) fn add(&mut self, other: &EngineStats) {
        self.fines += other.fines;
        self.contact_steps += other.contact_steps;
        self.free_flight_jumps += other.free_flight_jumps;
        self.steps_skipped += other.steps_skipped;
        self.steps_retired += other.steps_retired;
        self.max_overlap = self.max_overlap.max(other.max_overlap);
    }
}

/// What a run produces: each fine's outcome and observer, in fine order, and the counters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EngineRun<F> {
    pub fines: Vec<FineRecord>,
    /// The observer of each fine (same order as `fines`), for the caller to merge.
    pub observers: Vec<F>,
    pub stats: EngineStats,
}

/// Run the scene's percolation experiment on `bed`, observed by `hooks` (`&()` observes
/// nothing). `progress` is called with the number of fines finished so far (from any
/// thread).
pub fn run_percolation<H: Hooks>(
    scene: &Scene,
    bed: &Bed,
    hooks: &H,
    settings: &EngineSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<EngineRun<H::Fine>, EngineError> {
    run_percolation_among(scene, bed, None, hooks, settings, progress)
}

/// [`run_percolation`] in a bed whose spheres move along `trajectory` (frame 0 is `bed`,
/// at the fines' release; docs/physics.md §16.4). A trajectory in which nothing moves runs
/// as the static bed, bit for bit. Fines advance together through one frame interval at a
/// time, each interval with its own candidate grid widened by the spheres' stray.
pub fn run_percolation_among<H: Hooks>(
    scene: &Scene,
    bed: &Bed,
    trajectory: Option<&Trajectory>,
    hooks: &H,
    settings: &EngineSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<EngineRun<H::Fine>, EngineError> {
    let trajectory = trajectory.filter(|t| !t.is_static());
    let Experiment::Percolation {
        count,
        release,
        until,
        dt,
        integrator,
    } = scene.experiment
    else {
        return Err(EngineError::NotPercolation(scene.experiment.keyword()));
    };
    let positive = |what, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(EngineError::Invalid { what, value })
        }
    };
    positive("dt > 0", dt)?;
    positive("until > 0", until)?;
    positive("a bed with spheres", bed.len() as f64)?;
    if settings.sample_interval_steps == 0 {
        return Err(EngineError::Invalid {
            what: "sample_interval_steps ≥ 1",
            value: 0.0,
        });
    }
    let start = std::time::Instant::now();
    let params = StepParams::for_scene(scene, dt, integrator);
    let steps_per_fine = (until / dt).ceil() as u64;
    let highest_centre = bed
        .centres
        .iter()
        .map(|c| c.z)
        .fold(f64::NEG_INFINITY, f64::max);
    if let Some(t) = trajectory {
        if matches!(integrator, crate::scene::Integrator::Adaptive { .. }) {
            return Err(EngineError::Invalid {
                what: "a fixed-step integrator among moving spheres (`integrator = synchronized`)",
                value: f64::NAN,
            });
        }
        if t.diameters.len() != bed.len() || t.check().is_err() {
            return Err(EngineError::Invalid {
                what: "a trajectory of the bed's spheres (as many, every frame whole)",
                value: t.diameters.len() as f64,
            });
        }
        if until > t.duration() * (1.0 + 1e-12) {
            return Err(EngineError::Invalid {
                what: "until within the moving bed's frames (s)",
                value: until,
            });
        }
    }
    let setup = Setup {
        scene,
        bed,
        trajectory,
        hooks,
        settings,
        progress,
        params,
        steps_per_fine,
        count,
        release,
        z_release: highest_centre + release,
        until,
    };
    let mut run = visit_contact_law(scene, setup)?;
    run.stats.steps_per_fine = steps_per_fine;
    run.stats.wall_seconds = start.elapsed().as_secs_f64();
    Ok(run)
}

/// One fine's outcome, counters and observer.
type FineOutput<F> = (FineRecord, EngineStats, F);

/// Everything the run needs before the law is known.
struct Setup<'a, H> {
    scene: &'a Scene,
    bed: &'a Bed,
    trajectory: Option<&'a Trajectory>,
    hooks: &'a H,
    settings: &'a EngineSettings,
    progress: &'a (dyn Fn(u64) + Sync),
    params: StepParams,
    steps_per_fine: u64,
    count: usize,
    /// `release`: height of the release plane above the highest bed centre, m.
    release: f64,
    z_release: f64,
    until: f64,
}

impl<H: Hooks> ContactVisitor for Setup<'_, H> {
    type Output = Result<EngineRun<H::Fine>, EngineError>;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Self::Output {
        let scales = &self.scene.scales;
        let margin = (GRID_MARGIN_DL * scales.d_l).max(2.0 * law.reach());
        let grid = BedGrid::new(self.bed, self.params.fine_radius, margin);
        let [lx, ly, _] = self.bed.box_size;
        let ctx = context::Context {
            law: &law,
            grid: &grid,
            params: StepParams {
                impact_steps: calibrate::impact_steps(&law, self.scene, &self.params),
                ..self.params
            },
            settings: self.settings,
            seed: self.scene.seed,
            box_xy: [lx, ly],
            z_release: self.z_release,
            release_velocity: self.trajectory.map_or(DVec3::ZERO, |t| t.mean_velocity(0)),
            top: self.bed.top(),
            bottom: self.bed.bottom(),
            steps: self.steps_per_fine,
            until: self.until,
            window_steps: (REST_WINDOW_TG * scales.t_g / self.params.dt).ceil() as u64,
            forcing: motion::Forcing::new(&self.scene.motion, self.params.gravity, self.params.dt),
            retire: self.settings.retire
                && self.scene.motion.is_static()
                && self.trajectory.is_none(),
            rest_radius: REST_RADIUS_DF * scales.d_f,
            blow_up_overlap: BLOW_UP_OVERLAP_DF * scales.d_f,
            abort: AtomicBool::new(false),
        };
        // Fines released touching a sphere: a clear error before any step (docs/physics.md
        // §14.5 releases fines at rest in free space; a start inside a sphere would be
        // ejected by a huge repulsion and read as a numerical blow-up).
        if let Some(e) = (0..self.count as u32)
            .find_map(|fine| error::release_overlap(&ctx, self.scene, fine, self.release))
        {
            return Err(e);
        }
        let outputs: Vec<Result<FineOutput<H::Fine>, EngineError>> =
            if let Some(trajectory) = self.trajectory {
                let grids = MovingGrids {
                    trajectory,
                    fine_radius: self.params.fine_radius,
                    margin,
                };
                moving_runs(
                    &ctx,
                    self.scene,
                    self.hooks,
                    self.count,
                    &grids,
                    self.progress,
                )
            } else {
                let finished = AtomicU64::new(0);
                (0..self.count as u32)
                    .into_par_iter()
                    .map(|fine| {
                        let out =
                            simulate::simulate_fine(&ctx, self.scene, self.hooks.fine(fine), fine);
                        if out.is_err() {
                            // A blow-up stops the run: the other fines stop at their next check.
                            ctx.abort.store(true, Ordering::Relaxed);
                        }
                        (self.progress)(finished.fetch_add(1, Ordering::Relaxed) + 1);
                        out
                    })
                    .collect()
            };
        if ctx.abort.load(Ordering::Relaxed) {
            // The first failure in fine order, skipping the fines that were merely stopped.
            let first = outputs
                .into_iter()
                .filter_map(Result::err)
                .find(|e| !matches!(e, EngineError::Aborted));
            return Err(first.expect("an abort follows a failure"));
        }
        let mut run = EngineRun {
            fines: Vec::with_capacity(self.count),
            observers: Vec::with_capacity(self.count),
            stats: EngineStats::default(),
        };
        for out in outputs {
            let (record, stats, observer) = out?;
            run.fines.push(record);
            run.observers.push(observer);
            run.stats.add(&stats);
        }
        Ok(run)
    }
}

/// A fine in a moving bed between intervals, with the failure that stopped it.
type FineSlot<L, F> = (simulate::FineRun<L, F>, Option<EngineError>);

/// How the candidate grid of each frame interval of a moving bed is built.
struct MovingGrids<'a> {
    trajectory: &'a Trajectory,
    fine_radius: f64,
    /// The static grid's margin; each interval adds its spheres' stray.
    margin: f64,
}

/// Every fine through the frame intervals of a moving bed, all fines through one interval
/// before the next (one grid alive at a time); each fine's steps are its own, so the result
/// does not depend on the thread count.
fn moving_runs<L: ContactLaw, H: Hooks>(
    ctx: &context::Context<'_, L>,
    scene: &Scene,
    hooks: &H,
    count: usize,
    grids: &MovingGrids<'_>,
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<Result<FineOutput<H::Fine>, EngineError>> {
    use simulate::{FineRun, Interval, Spheres};
    let trajectory = grids.trajectory;
    let dt = ctx.params.dt;
    let h = trajectory.interval;
    let mut runs: Vec<FineSlot<L, H::Fine>> = (0..count as u32)
        .into_par_iter()
        .map(|fine| (FineRun::start(ctx, hooks.fine(fine), fine), None))
        .collect();
    let intervals = trajectory.frames.len() - 1;
    let mut last_grid: Option<BedGrid> = None;
    for k in 0..intervals {
        let first = (k as f64 * h / dt).floor() as u64;
        if first >= ctx.steps {
            break;
        }
        // Step n evaluates forces at (n + 1) Δt: the interval holds the steps whose end
        // lies in it; the last one also the (at most one) step past the last frame.
        let stop = if k + 1 == intervals {
            ctx.steps
        } else {
            ((k + 1) as f64 * h / dt).floor() as u64
        };
        let stray = trajectory.stray(k);
        let grid = BedGrid::new(
            &trajectory.bed_at(k),
            grids.fine_radius,
            grids.margin + stray,
        );
        let spheres = Spheres {
            grid: &grid,
            moving: Some(Interval {
                trajectory,
                k,
                t0: k as f64 * h,
                stray,
            }),
        };
        runs.par_iter_mut().for_each(|(run, failure)| {
            if failure.is_none()
                && let Err(e) = run.advance(ctx, scene, spheres, stop)
            {
                ctx.abort.store(true, Ordering::Relaxed);
                *failure = Some(e);
            }
        });
        progress(runs.iter().filter(|(r, _)| r.done()).count() as u64);
        last_grid = Some(grid);
        if ctx.abort.load(Ordering::Relaxed) {
            break;
        }
    }
    let grid = last_grid.as_ref().unwrap_or(ctx.grid);
    let outputs = runs
        .into_iter()
        .map(|(run, failure)| match failure {
            Some(e) => Err(e),
            None => Ok(run.finish(ctx, grid)),
        })
        .collect();
    progress(count as u64);
    outputs
}
