//! `measure transport { interval }`: how fines move through a bed that can release them
//! (docs/physics.md §16.3): the mean percolation velocity, the vertical and horizontal
//! diffusivities, and the trap (residence) episodes with their trap and release rates.
//!
//! The engine samples every fine's centre (bed frame, x and y unwrapped) on the global grid
//! `n % interval == 0`, evaluated on the exact parabola inside free-flight jumps, with
//! whether the at-rest criterion of §14.5 holds; and it records each rest episode: its
//! start (the start of the at-rest window) and its end (the step the criterion fails, a
//! release) or none (still at rest when the run ends: censored). On a static bed a rest
//! never ends, so every episode is censored and the release rate is zero.
//!
//! Statistics use the bed's interior only, between z0 (the `trap_depth` level, default
//! −2 d_l) and one d_l above the bed bottom, away from the free surface and the exit.

use super::{MeasureOutput, Observed, Scalar, StageReads};
use crate::engine::fine::FineState;
use crate::engine::hooks::{FineHooks, Flight, Frame, Step};
use crate::engine::percolation::flight::parabola;
use crate::engine::percolation::{EngineSettings, FinalState, FineRecord};
use crate::scene::{Measure, Scene};
use crate::spec::{Kind, MeasureRow, Range, with_default};
use crate::tables::Table;
use crate::units::TIME;
use glam::DVec3;

/// Table and column names, shared by the stages that write them and the report that reads
/// them.
pub mod schema {
    /// The engine's position samples (stage-internal).
    pub const RAW_SAMPLES: &str = "raw_transport_samples";
    /// The engine's rest episodes (stage-internal), which the measurement publishes.
    pub const RAW_EPISODES: &str = "raw_trap_episodes";
    /// One row per rest episode: `trap_episodes.parquet`.
    pub const EPISODES: &str = "trap_episodes";
    /// One row per lag: `transport_msd.parquet`.
    pub const MSD: &str = "transport_msd";
    pub const FINE: &str = "fine";
    /// Sample time, t_g.
    pub const T_TG: &str = "t_tg";
    /// Centre in d_l: x, y unwrapped (periodic images followed), z from the bed top.
    pub const X_DL: &str = "x_dl";
    pub const Y_DL: &str = "y_dl";
    pub const Z_DL: &str = "z_dl";
    pub const RESTING: &str = "resting";
    /// Start of the rest (start of its at-rest window), in t_g.
    pub const T_TRAP_TG: &str = "t_trap_tg";
    /// Length of the rest, t_g (up to `until` when censored).
    pub const DURATION_TG: &str = "duration_tg";
    /// The rest ended before `until` (a release); `false`: censored.
    pub const RELEASED: &str = "released";
    /// Lag, t_g.
    pub const LAG_TG: &str = "lag_tg";
    /// Sample pairs at this lag.
    pub const PAIRS: &str = "pairs";
    /// Mean vertical displacement, d_l.
    pub const MEAN_DZ_DL: &str = "mean_dz_dl";
    /// Variance of the vertical displacement, d_l².
    pub const VAR_Z_DL2: &str = "var_z_dl2";
    /// Mean squared horizontal displacement, d_l².
    pub const MSD_XY_DL2: &str = "msd_xy_dl2";
    /// Var_z/(2 lag) and MSD_xy/(4 lag), d_l²/t_g.
    pub const D_Z: &str = "d_z";
    pub const D_XY: &str = "d_xy";

    /// Summary: mean percolation velocity (downward positive), v_g, and its SE.
    pub const V_PERC_VG: &str = "transport_v_perc_vg";
    pub const V_PERC_SE_VG: &str = "transport_v_perc_se_vg";
    /// Summary: vertical and horizontal diffusivities at the longest resolved lag,
    /// d_l²/t_g, their SEs and that lag (t_g).
    pub const D_Z_SUMMARY: &str = "transport_d_z";
    pub const D_Z_SE: &str = "transport_d_z_se";
    pub const D_XY_SUMMARY: &str = "transport_d_xy";
    pub const D_XY_SE: &str = "transport_d_xy_se";
    pub const D_LAG_TG: &str = "transport_d_lag_tg";
    /// Summary: share of the interior samples at rest.
    pub const TRAPPED_FRACTION: &str = "transport_trapped_fraction";
    /// Summary: rest episodes begun in the interior, and how many ended in a release.
    pub const EPISODE_COUNT: &str = "transport_trap_episodes";
    pub const RELEASE_COUNT: &str = "transport_releases";
    /// Summary: trap rate per t_g of mobile interior time; release rate per t_g of rest
    /// (the exponential MLE with censored rests), t_g⁻¹.
    pub const TRAP_RATE_TG: &str = "transport_trap_rate_tg";
    pub const RELEASE_RATE_TG: &str = "transport_release_rate_tg";
    /// Summary: `mobile` (fines hardly rest), `permanent` (no rest ended: λ keeps its
    /// meaning) or `dynamic` (traps release: a balance of trapping and release).
    pub const REGIME: &str = "transport_regime";
}

/// Sampling intervals, up to ~4 months.
const INTERVAL: Range = Range::above(0.0, 1e7);
/// Diffusivities need at least this many sample pairs at their lag.
const MIN_PAIRS: u64 = 200;
/// ... and pairs from at least this many fines (the SE is a between-fine one).
const MIN_FINES: usize = 10;

/// The measurement (its [`Observed`] implementation).
pub struct Transport;

/// What the engine records: the sampling interval in steps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Request {
    pub interval: u64,
}

/// A sample of one fine's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub n: u64,
    /// Centre, bed frame, x and y unwrapped, m.
    pub position: DVec3,
    pub resting: bool,
}

/// A rest episode: from step `start` to `end` (`None`: still at rest at the end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    pub start: u64,
    pub end: Option<u64>,
    pub position: DVec3,
}

/// One fine's samples and rest episodes.
#[derive(Clone, Debug, PartialEq)]
pub struct TransportRecorder {
    interval: u64,
    pub samples: Vec<Sample>,
    pub episodes: Vec<Episode>,
    resting: bool,
}

impl FineHooks for TransportRecorder {
    fn on_release(&mut self, _frame: &Frame, fine: &FineState) {
        self.samples.push(Sample {
            n: 0,
            position: fine.position,
            resting: false,
        });
    }
    /// Samples inside a jump lie on its parabola (constant frame gravity within a jump);
    /// none at the exit step itself.
    fn on_flight(&mut self, frame: &Frame, f: &Flight, _fine: &FineState) {
        let last = f.from + f.k - u64::from(f.exits);
        let mut s = (f.from / self.interval + 1) * self.interval;
        while s <= last {
            let tau = (s - f.from) as f64 * frame.dt;
            self.samples.push(Sample {
                n: s,
                position: parabola(f.x, f.v, frame.gravity, tau),
                resting: false,
            });
            s += self.interval;
        }
    }
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        if step.resting && !self.resting {
            self.rest_found(step.n.saturating_sub(frame.window_steps), fine.position);
        } else if !step.resting && self.resting {
            self.episodes.last_mut().expect("an open rest").end = Some(step.n);
        }
        self.resting = step.resting;
        if step.n.is_multiple_of(self.interval) {
            self.samples.push(Sample {
                n: step.n,
                position: fine.position,
                resting: step.resting,
            });
        }
    }
    /// A static bed retires a fine on the step its rest is found, without `on_step`; it
    /// stays where it rests until `until`, and is sampled there as a fine that was not
    /// retired would be.
    fn on_end(&mut self, frame: &Frame, n: u64, ending: FinalState, fine: &FineState, _: usize) {
        if ending == FinalState::Trapped && !self.resting {
            self.rest_found(n.saturating_sub(frame.window_steps), fine.position);
            let mut s = (n / self.interval + 1) * self.interval;
            while s <= frame.steps {
                self.samples.push(Sample {
                    n: s,
                    position: fine.position,
                    resting: true,
                });
                s += self.interval;
            }
        }
    }
}

impl TransportRecorder {
    /// A rest is found that began at step `start` (the start of its at-rest window): the
    /// samples since then were at rest too.
    fn rest_found(&mut self, start: u64, position: DVec3) {
        self.episodes.push(Episode {
            start,
            end: None,
            position,
        });
        for s in self.samples.iter_mut().rev().take_while(|s| s.n >= start) {
            s.resting = true;
        }
    }
}

impl Observed for Transport {
    const ROW: MeasureRow = MeasureRow {
        name: "transport",
        experiment: "percolation",
        params: &[with_default(
            "interval",
            Kind::Quantity(TIME),
            "1 t_g",
            INTERVAL,
            "time between position samples (rounded to whole steps)",
        )],
        doc: "percolation velocity, diffusivities, trap and release rates (§16.3)",
    };
    type Request = Request;
    type Fine = TransportRecorder;

    fn request(scene: &Scene, _settings: &EngineSettings) -> Option<Request> {
        // Declared (found) and time-stepped: one sample every `interval`, in whole steps.
        let m = scene.measures.iter().find(|m| m.is(Self::ROW.name))?;
        let dt = scene.experiment.dt()?;
        Some(Request {
            interval: ((m.number("interval") / dt).round() as u64).max(1),
        })
    }

    fn recorder(request: &Request, _index: u32) -> TransportRecorder {
        TransportRecorder {
            interval: request.interval,
            samples: Vec::new(),
            episodes: Vec::new(),
            resting: false,
        }
    }

    fn raw_tables(
        _request: &Request,
        scene: &Scene,
        top: f64,
        fines: &[FineRecord],
        recorders: Vec<TransportRecorder>,
    ) -> Vec<(String, Table)> {
        use schema as c;
        let d_l = scene.scales.d_l;
        let dt = scene.experiment.dt().unwrap_or(0.0);
        let (mut fine, mut t, mut x, mut y, mut z, mut rest) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        let (mut e_fine, mut e_t, mut e_dur, mut e_rel, mut e_x, mut e_y, mut e_z) =
            (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
        let until = scene.experiment.until().unwrap_or(0.0);
        for (record, r) in fines.iter().zip(&recorders) {
            for s in &r.samples {
                fine.push(record.fine as u64);
                t.push(s.n as f64 * dt / scene.scales.t_g);
                x.push(s.position.x / d_l);
                y.push(s.position.y / d_l);
                z.push((s.position.z - top) / d_l);
                rest.push(s.resting);
            }
            for e in &r.episodes {
                let start = e.start as f64 * dt;
                let end = e.end.map_or(until, |n| n as f64 * dt);
                e_fine.push(record.fine as u64);
                e_t.push(start);
                e_dur.push(end - start);
                e_rel.push(e.end.is_some());
                e_x.push(e.position.x / d_l);
                e_y.push(e.position.y / d_l);
                e_z.push((e.position.z - top) / d_l);
            }
        }
        let samples = Table::new()
            .u64(c::FINE, fine)
            .f64(c::T_TG, t)
            .f64(c::X_DL, x)
            .f64(c::Y_DL, y)
            .f64(c::Z_DL, z)
            .bool(c::RESTING, rest);
        let t_g = scene.scales.t_g;
        let episodes = Table::new()
            .u64(c::FINE, e_fine)
            .f64(c::T_TRAP_TG, e_t.iter().map(|t| t / t_g).collect())
            .f64(c::DURATION_TG, e_dur.iter().map(|t| t / t_g).collect())
            .bool(c::RELEASED, e_rel)
            .f64(c::X_DL, e_x)
            .f64(c::Y_DL, e_y)
            .f64(c::Z_DL, e_z);
        vec![
            (c::RAW_SAMPLES.into(), samples),
            (c::RAW_EPISODES.into(), episodes),
        ]
    }

    fn raw_bytes(_request: &Request, fines: f64, height_dl: f64) -> (f64, f64) {
        // About one sample per t_g per fine while it moves through the bed (≈ 2 t_g per d_l
        // at the static study's speeds), 41 bytes each.
        (0.0, fines * 2.0 * height_dl.max(1.0) * 41.0)
    }

    const SUMMARY: &'static [&'static str] = &[
        schema::V_PERC_VG,
        schema::V_PERC_SE_VG,
        schema::D_Z_SUMMARY,
        schema::D_Z_SE,
        schema::D_XY_SUMMARY,
        schema::D_XY_SE,
        schema::D_LAG_TG,
        schema::TRAPPED_FRACTION,
        schema::EPISODE_COUNT,
        schema::RELEASE_COUNT,
        schema::TRAP_RATE_TG,
        schema::RELEASE_RATE_TG,
        schema::REGIME,
    ];

    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        use schema as c;
        let samples = reads.run_table(c::RAW_SAMPLES)?;
        let fine = samples
            .column_u64(c::FINE)
            .ok_or_else(|| format!("column `{}` missing", c::FINE))?;
        let t = super::f64s(samples, c::T_TG)?;
        let (x, y, z) = (
            super::f64s(samples, c::X_DL)?,
            super::f64s(samples, c::Y_DL)?,
            super::f64s(samples, c::Z_DL)?,
        );
        let resting = samples
            .column_bool(c::RESTING)
            .ok_or_else(|| format!("column `{}` missing", c::RESTING))?;
        let region = Region {
            top: reads.z0_dl,
            bottom: reads.z_bottom_dl()? + 1.0,
        };
        // Consecutive samples of a fine are one interval apart (every sample is on the
        // global grid and none is skipped while the fine runs).
        let interval_tg = (1..t.len())
            .filter(|&i| fine[i] == fine[i - 1])
            .map(|i| t[i] - t[i - 1])
            .fold(f64::INFINITY, f64::min);
        let series = Series::split(fine, t, [x, y, z], resting, &region);
        let velocity = series.velocity(interval_tg);
        let lags = series.lags(interval_tg);
        let chosen = lags
            .iter()
            .rev()
            .find(|l| l.pairs >= MIN_PAIRS && l.fines >= MIN_FINES);
        let episodes = reads.run_table(c::RAW_EPISODES)?;
        let rates = Rates::of(episodes, &region, &series, interval_tg)?;
        let msd = Table::new()
            .f64(c::LAG_TG, lags.iter().map(|l| l.lag_tg).collect())
            .u64(c::PAIRS, lags.iter().map(|l| l.pairs).collect())
            .f64(c::MEAN_DZ_DL, lags.iter().map(|l| l.mean_dz).collect())
            .f64(c::VAR_Z_DL2, lags.iter().map(|l| l.var_z).collect())
            .f64(c::MSD_XY_DL2, lags.iter().map(|l| l.msd_xy).collect())
            .f64(c::D_Z, lags.iter().map(|l| l.d_z.0).collect())
            .f64(c::D_XY, lags.iter().map(|l| l.d_xy.0).collect());
        let number = Scalar::Number;
        let pick = |f: &dyn Fn(&Lag) -> f64| chosen.map_or(f64::NAN, f);
        Ok(MeasureOutput {
            tables: vec![
                (c::EPISODES.into(), rates.published.clone()),
                (c::MSD.into(), msd),
            ],
            scalars: vec![
                (c::V_PERC_VG.into(), number(velocity.0)),
                (c::V_PERC_SE_VG.into(), number(velocity.1)),
                (c::D_Z_SUMMARY.into(), number(pick(&|l| l.d_z.0))),
                (c::D_Z_SE.into(), number(pick(&|l| l.d_z.1))),
                (c::D_XY_SUMMARY.into(), number(pick(&|l| l.d_xy.0))),
                (c::D_XY_SE.into(), number(pick(&|l| l.d_xy.1))),
                (c::D_LAG_TG.into(), number(pick(&|l| l.lag_tg))),
                (c::TRAPPED_FRACTION.into(), number(series.trapped_fraction())),
                (c::EPISODE_COUNT.into(), Scalar::Count(rates.episodes)),
                (c::RELEASE_COUNT.into(), Scalar::Count(rates.releases)),
                (c::TRAP_RATE_TG.into(), number(rates.trap_rate)),
                (c::RELEASE_RATE_TG.into(), number(rates.release_rate)),
                (
                    c::REGIME.into(),
                    Scalar::Text(regime(series.trapped_fraction(), rates.releases).into()),
                ),
            ],
        })
    }

    fn check(measure: &Measure, scene: &Scene) -> Option<(&'static str, String)> {
        let dt = scene.experiment.dt()?;
        let interval = measure.number("interval");
        (interval < dt).then(|| {
            (
                "interval",
                format!(
                    "`interval` = {interval:.4e} s is shorter than the step dt = {dt:.4e} s: \
                     samples are taken on whole steps; use interval ≥ dt (e.g. `1 t_g`)"
                ),
            )
        })
    }
}

/// Below this share of interior time at rest, fines hardly rest at all: `mobile`.
pub const MOBILE_TRAPPED_FRACTION: f64 = 0.05;

/// The point's regime (docs/physics.md §16.2): `mobile` (fines rest less than
/// [`MOBILE_TRAPPED_FRACTION`] of their interior time), else `permanent` (no rest ended
/// before `until`: λ means what it means in the static study), else `dynamic` (rests end:
/// trapping and release balance).
pub fn regime(trapped_fraction: f64, releases: u64) -> &'static str {
    // NaN (no interior sample at all) is mobile too.
    if trapped_fraction.is_nan() || trapped_fraction < MOBILE_TRAPPED_FRACTION {
        "mobile"
    } else if releases == 0 {
        "permanent"
    } else {
        "dynamic"
    }
}

/// The interior of the bed, z in d_l from the bed top.
struct Region {
    top: f64,
    bottom: f64,
}

impl Region {
    fn holds(&self, z: f64) -> bool {
        z < self.top && z > self.bottom
    }
}

/// Consecutive interior samples of one fine: centre (x, y, z in d_l) and at rest.
type Run = Vec<([f64; 3], bool)>;

/// The interior samples as runs of consecutive samples of one fine (a run breaks where the
/// fine leaves the interior).
struct Series {
    /// Per run: the fine and its samples (x, y, z in d_l, resting).
    runs: Vec<(u64, Run)>,
}

impl Series {
    fn split(
        fine: &[u64],
        t: &[f64],
        xyz: [&[f64]; 3],
        resting: &[bool],
        region: &Region,
    ) -> Series {
        let mut runs: Vec<(u64, Run)> = Vec::new();
        let mut open = false;
        for i in 0..fine.len() {
            let inside = region.holds(xyz[2][i]);
            let continues = i > 0 && fine[i] == fine[i - 1] && t[i] > t[i - 1];
            if !inside {
                open = false;
                continue;
            }
            if !(open && continues) {
                runs.push((fine[i], Vec::new()));
            }
            open = true;
            let run = &mut runs.last_mut().expect("a run was opened").1;
            run.push(([xyz[0][i], xyz[1][i], xyz[2][i]], resting[i]));
        }
        Series { runs }
    }

    /// Mean percolation velocity ΣΔz/ΣΔt over interior sample pairs, downward positive, in
    /// v_g (= d_l/t_g), and its SE from the spread between fines (delta method of a ratio
    /// estimator with fines as clusters).
    fn velocity(&self, interval_tg: f64) -> (f64, f64) {
        let mut per_fine: Vec<(u64, f64, f64)> = Vec::new();
        for (fine, run) in &self.runs {
            let dz = run.last().unwrap().0[2] - run[0].0[2];
            let dt = (run.len() - 1) as f64 * interval_tg;
            match per_fine.last_mut() {
                Some(last) if last.0 == *fine => {
                    last.1 += dz;
                    last.2 += dt;
                }
                _ => per_fine.push((*fine, dz, dt)),
            }
        }
        let pairs: Vec<(f64, f64)> = per_fine
            .iter()
            .filter(|f| f.2 > 0.0)
            .map(|f| (-f.1, f.2))
            .collect();
        ratio_with_se(&pairs)
    }

    /// Displacement statistics at lags of 1, 2, 4, … samples.
    fn lags(&self, interval_tg: f64) -> Vec<Lag> {
        let longest = self.runs.iter().map(|r| r.1.len()).max().unwrap_or(0);
        let mut out = Vec::new();
        let mut l = 1usize;
        while l < longest {
            let lag_tg = l as f64 * interval_tg;
            // Per fine: pairs, Σdz, Σdz², Σ(dx² + dy²).
            let mut per_fine: Vec<(u64, [f64; 4])> = Vec::new();
            for (fine, run) in &self.runs {
                if run.len() <= l {
                    continue;
                }
                let mut acc = [0.0; 4];
                for j in 0..run.len() - l {
                    let (a, b) = (run[j].0, run[j + l].0);
                    let (dx, dy, dz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
                    acc[0] += 1.0;
                    acc[1] += dz;
                    acc[2] += dz * dz;
                    acc[3] += dx * dx + dy * dy;
                }
                match per_fine.last_mut() {
                    Some(last) if last.0 == *fine => {
                        for (sum, a) in last.1.iter_mut().zip(acc) {
                            *sum += a;
                        }
                    }
                    _ => per_fine.push((*fine, acc)),
                }
            }
            let n: f64 = per_fine.iter().map(|f| f.1[0]).sum();
            let mean_dz = per_fine.iter().map(|f| f.1[1]).sum::<f64>() / n;
            // Var_z per fine: Σ(dz − m)² = Σdz² − 2mΣdz + m² n_i.
            let var_terms: Vec<(f64, f64)> = per_fine
                .iter()
                .map(|f| {
                    let s = f.1[2] - 2.0 * mean_dz * f.1[1] + mean_dz * mean_dz * f.1[0];
                    (s, f.1[0] * 2.0 * lag_tg)
                })
                .collect();
            let xy_terms: Vec<(f64, f64)> = per_fine
                .iter()
                .map(|f| (f.1[3], f.1[0] * 4.0 * lag_tg))
                .collect();
            let d_z = ratio_with_se(&var_terms);
            let d_xy = ratio_with_se(&xy_terms);
            out.push(Lag {
                lag_tg,
                pairs: n as u64,
                fines: per_fine.len(),
                mean_dz,
                var_z: d_z.0 * 2.0 * lag_tg,
                msd_xy: d_xy.0 * 4.0 * lag_tg,
                d_z,
                d_xy,
            });
            l *= 2;
        }
        out
    }

    /// Share of interior samples at rest.
    fn trapped_fraction(&self) -> f64 {
        let (mut resting, mut all) = (0usize, 0usize);
        for (_, run) in &self.runs {
            all += run.len();
            resting += run.iter().filter(|s| s.1).count();
        }
        resting as f64 / all as f64
    }

    /// Interior time spent mobile, t_g (samples not at rest × interval).
    fn mobile_time_tg(&self, interval_tg: f64) -> f64 {
        let mobile: usize = self
            .runs
            .iter()
            .map(|(_, run)| run.iter().filter(|s| !s.1).count())
            .sum();
        mobile as f64 * interval_tg
    }
}

/// Displacement statistics at one lag.
struct Lag {
    lag_tg: f64,
    pairs: u64,
    fines: usize,
    mean_dz: f64,
    var_z: f64,
    msd_xy: f64,
    /// (value, SE), d_l²/t_g.
    d_z: (f64, f64),
    d_xy: (f64, f64),
}

/// Σa/Σb and its SE, with each (a_i, b_i) one independent cluster (a fine):
/// SE² = n/(n−1) Σ(a_i − r b_i)² / (Σb)² (the delta method of a ratio estimator).
fn ratio_with_se(pairs: &[(f64, f64)]) -> (f64, f64) {
    let (sa, sb): (f64, f64) = pairs
        .iter()
        .fold((0.0, 0.0), |acc, p| (acc.0 + p.0, acc.1 + p.1));
    if pairs.is_empty() || sb <= 0.0 {
        return (f64::NAN, f64::NAN);
    }
    let r = sa / sb;
    let n = pairs.len() as f64;
    if pairs.len() < 2 {
        return (r, f64::NAN);
    }
    let ss: f64 = pairs.iter().map(|p| (p.0 - r * p.1).powi(2)).sum();
    (r, (n / (n - 1.0) * ss).sqrt() / sb)
}

/// The rest episodes begun in the interior, and the rates they give.
struct Rates {
    published: Table,
    episodes: u64,
    releases: u64,
    trap_rate: f64,
    release_rate: f64,
}

impl Rates {
    fn of(raw: &Table, region: &Region, series: &Series, interval_tg: f64) -> Result<Rates, String> {
        use schema as c;
        let z = super::f64s(raw, c::Z_DL)?;
        let keep: Vec<bool> = z.iter().map(|&z| region.holds(z)).collect();
        let published = raw.filter(&keep);
        let released = published
            .column_bool(c::RELEASED)
            .ok_or_else(|| format!("column `{}` missing", c::RELEASED))?;
        let duration = super::f64s(&published, c::DURATION_TG)?;
        let episodes = released.len() as u64;
        let releases = released.iter().filter(|r| **r).count() as u64;
        let rest_time: f64 = duration.iter().sum();
        Ok(Rates {
            episodes,
            releases,
            trap_rate: episodes as f64 / series.mobile_time_tg(interval_tg),
            release_rate: releases as f64 / rest_time,
            published,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ratio estimator's SE matches the textbook value for equal cluster sizes: the SE
    /// of the mean of a_i/b.
    #[test]
    fn ratio_se_is_the_se_of_the_mean_for_equal_clusters() {
        let pairs: Vec<(f64, f64)> = [1.0, 2.0, 3.0, 4.0].iter().map(|a| (*a, 1.0)).collect();
        let (r, se) = ratio_with_se(&pairs);
        assert_eq!(r, 2.5);
        // sample SD of 1..4 is √(5/3); SE = SD/√4.
        assert!((se - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
    }

    /// A random walk with known step variance: D_z from the lags recovers it.
    #[test]
    fn lags_recover_a_random_walks_diffusivity() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut runs = Vec::new();
        for fine in 0..200u64 {
            let (mut z, mut run) = (-5.0, Vec::new());
            for _ in 0..200 {
                run.push(([0.0, 0.0, z], false));
                // ±0.1 steps: variance 0.01 per sample of 1 t_g → D = 0.005 d_l²/t_g,
                // drift −0.01 d_l per t_g.
                z += if rng.random::<bool>() { 0.1 } else { -0.1 } - 0.01;
            }
            runs.push((fine, run));
        }
        let s = Series { runs };
        let (v, se) = s.velocity(1.0);
        assert!((v - 0.01).abs() < 4.0 * se, "v {v} ± {se}");
        for l in s.lags(1.0).iter().filter(|l| l.lag_tg <= 32.0) {
            assert!((l.d_z.0 - 0.005).abs() < 4.0 * l.d_z.1, "lag {}: {:?}", l.lag_tg, l.d_z);
        }
    }
}
