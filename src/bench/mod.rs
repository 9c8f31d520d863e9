//! `percolate bench`: speed against error on paired settings.
//!
//! One scene (the built-in benchmark scene, or the first sweep point of a percolation
//! scenario), one bed, and the same release positions for every setting (the engine draws
//! them from the seed and the fine index), so differences between settings are not noise
//! of the release. For each [`Setting`] (the study's scheme at Δt ∈ {0.4 … 0.025} t_c, free
//! flight on/off, synchronized against standard velocity Verlet, §7, and the default
//! adaptive integrator at the tolerances of [`TOLERANCE_LADDER`]):
//!
//! 1. the percolation run: CPU and wall time, steps, d_l/λ (censored MLE, §11.2) and trapped
//!    share, compared with the most accurate setting (the tightest tolerance) with standard
//!    errors paired fine by fine;
//! 2. the kernel alone ([`kernel`]): e_eff of head-on impacts against the 1-D reference, and
//!    the energy drift of an elastic bounce.
//!
//! Then how wall time grows with the number of fines and with the bed height, as ratios
//! against a baseline measured in the same run; the three integrators side by side on the
//! hard cases of the integrators ([`schemes`], with the Pareto figure of [`pareto`]); and, on
//! request, the paper point with both schemes ([`paper_point`]). Outputs ([`report`]):
//! `bench.parquet`, `scaling.parquet`, `schemes.parquet`/`.csv`, `report.md` and the figures.

pub mod kernel;
pub mod paper_point;
pub mod pareto;
pub mod report;
pub mod schemes;

use crate::bed::{self, Bed};
use crate::engine::percolation::{EngineSettings, EngineStats, FinalState, run_percolation};
use crate::measure::trap_depth;
use crate::scene::{BedSpec, Experiment, Integrator, Scene};
use kernel::ImpactError;
use std::path::Path;
use std::time::Instant;

/// Δt of the time-step ladder, in t_c (the finest is the reference of the percolation errors).
pub const DT_LADDER_TC: [f64; 5] = [0.4, 0.2, 0.1, 0.05, 0.025];

/// Δt of the default setting and of the free-flight and integrator comparisons, in t_c.
pub const DEFAULT_DT_TC: f64 = 0.1;

/// Tolerances of the adaptive integrator's ladder (percolate's default is the middle one,
/// [`Integrator::DEFAULT_TOLERANCE`]); its outer step is [`DEFAULT_DT_TC`].
pub const TOLERANCE_LADDER: [f64; 3] = [1e-3, 1e-4, 1e-5];

/// Groups of fines of the paired jackknife ([`paired_errors`]): fine k is in group k mod G
/// (fewer in a run of fewer than 2 G fines).
pub const JACKKNIFE_GROUPS: usize = 20;

/// A setting is "within the statistical error of the finest" when its difference from the
/// finest is at most this many of the finest's own standard errors (≈ 95 % for one
/// normal variable; paired differences are correlated, so no combined SE is claimed).
pub const SIGMA_FACTOR: f64 = 2.0;

/// Largest acceptable e_eff error (absolute) of a recommended setting: e_eff to two
/// decimals, which is how the e_eff(v0) curves are read.
/// Largest acceptable phase-averaged e_eff error of head-on impacts: the contact-resolution
/// bound docs/physics.md §13 sets for the 3-D kernel at the paper's step (|Δe_eff| ≤ 2e-3).
pub const E_EFF_TOLERANCE: f64 = 2e-3;

/// The built-in benchmark scene: quickstart (Bo = 8, μ = 0.1, e_n = 0.8, E = 10 MPa,
/// `until = 500 t_g`) at the paper's size (bed and count), so that the statistical errors
/// are small enough to see the time-step error; about a minute on two cores.
pub const DEFAULT_BED_DL: [f64; 3] = [16.0, 16.0, 32.0];
/// Fines of the built-in benchmark scene.
pub const DEFAULT_COUNT: usize = 10_000;

/// One engine configuration.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Setting {
    /// Short name, e.g. `dt=0.1 t_c` or `dt=0.1 t_c, no free flight`.
    pub label: String,
    /// Δt / t_c.
    pub dt_tc: f64,
    /// [`EngineSettings::exact_free_flight`].
    pub exact_free_flight: bool,
    /// Velocity-Verlet ordering (§7.1 standard, §7.2 synchronized).
    pub integrator: Integrator,
}

impl Setting {
    fn new(dt_tc: f64, exact_free_flight: bool, integrator: Integrator) -> Self {
        let mut label = format!("dt={dt_tc} t_c");
        if !exact_free_flight {
            label.push_str(", no free flight");
        }
        if integrator == Integrator::Standard {
            label.push_str(", standard Verlet");
        }
        if let Integrator::Adaptive { tolerance } = integrator {
            label = format!("adaptive({tolerance:e})");
            if tolerance == Integrator::DEFAULT_TOLERANCE {
                label.push_str(", the default");
            }
        }
        Setting {
            label,
            dt_tc,
            exact_free_flight,
            integrator,
        }
    }

    /// True for the defaults (exact free flight, synchronized Verlet) at `dt_tc`.
    pub fn is_default_at(&self, dt_tc: f64) -> bool {
        self.dt_tc == dt_tc && self.exact_free_flight && self.integrator == Integrator::Synchronized
    }
}

/// The settings of the bench, in order: the Δt ladder of the study's scheme, free flight
/// off and standard Verlet at [`DEFAULT_DT_TC`], then the adaptive integrator's
/// [`TOLERANCE_LADDER`].
pub fn settings() -> Vec<Setting> {
    let mut all: Vec<Setting> = DT_LADDER_TC
        .iter()
        .map(|&dt| Setting::new(dt, true, Integrator::Synchronized))
        .collect();
    all.push(Setting::new(DEFAULT_DT_TC, false, Integrator::Synchronized));
    all.push(Setting::new(DEFAULT_DT_TC, true, Integrator::Standard));
    for tolerance in TOLERANCE_LADDER {
        all.push(Setting::new(
            DEFAULT_DT_TC,
            true,
            Integrator::Adaptive { tolerance },
        ));
    }
    all
}

/// Trap statistics of one run (lengths in d_l).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TrapNumbers {
    pub fines: usize,
    pub trapped: usize,
    pub exited: usize,
    pub free: usize,
    /// trapped / fines.
    pub trapped_share: f64,
    /// Binomial `√(p(1−p)/n)`.
    pub trapped_share_se: f64,
    /// 1/λ in 1/d_l, censored MLE `n/S` (§11.2).
    pub dl_over_lambda: f64,
    /// `√n/S`.
    pub dl_over_lambda_se: f64,
}

/// A percolation run of one setting.
#[derive(Clone, Debug, PartialEq)]
pub struct RunNumbers {
    pub stats: EngineStats,
    pub trap: TrapNumbers,
    /// CPU time of the run (user + system, all threads), s.
    pub cpu_seconds: f64,
    /// Every fine's outcome, for the paired errors.
    pub fines: Vec<crate::engine::percolation::FineRecord>,
}

/// Everything measured for one setting.
#[derive(Clone, Debug, PartialEq)]
pub struct SettingResult {
    pub setting: Setting,
    /// The run, or the engine's error (e.g. a blow-up at a too large Δt).
    pub run: Result<RunNumbers, String>,
    pub impact: ImpactError,
    /// Relative energy change over [`kernel::ELASTIC_BOUNCES`] elastic bounces.
    pub energy_drift: f64,
    /// Standard errors of its differences from the finest, paired fine by fine.
    pub paired: PairedErrors,
}

/// One measurement of how wall time grows.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ScalingRow {
    /// `fines` or `bed height`.
    pub varied: String,
    pub fines: usize,
    pub bed_spheres: usize,
    pub bed_height_dl: f64,
    pub wall_s: f64,
    /// Wall time over the baseline's (same run of the bench).
    pub wall_ratio: f64,
    /// The varied quantity over the baseline's (fines, or bed height).
    pub size_ratio: f64,
}

/// The whole bench.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchResult {
    /// Scenario name and where it came from.
    pub name: String,
    pub source: String,
    pub scene: Scene,
    pub threads: usize,
    pub bed_spheres: usize,
    pub bed_height_dl: f64,
    /// Wall time to build (or load) the bed, s.
    pub bed_seconds: f64,
    pub results: Vec<SettingResult>,
    /// Index of the reference of the percolation errors: the most accurate setting, the
    /// adaptive integrator at the tightest tolerance of [`TOLERANCE_LADDER`].
    pub finest: usize,
    /// Index of the baseline of the scaling rows (the default at [`DEFAULT_DT_TC`]).
    pub baseline: usize,
    pub scaling: Vec<ScalingRow>,
    /// Index of the recommended setting of the study's scheme.
    pub recommended: Option<usize>,
    /// Index of the recommended tolerance of the adaptive integrator.
    pub recommended_tolerance: Option<usize>,
}

/// Differences of a setting from the finest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    pub dl_over_lambda: f64,
    pub trapped_share: f64,
}

impl BenchResult {
    /// Percolation differences of setting `i` from the finest (NaN for a failed run).
    pub fn errors(&self, i: usize) -> Errors {
        match (&self.results[i].run, &self.results[self.finest].run) {
            (Ok(a), Ok(f)) => Errors {
                dl_over_lambda: a.trap.dl_over_lambda - f.trap.dl_over_lambda,
                trapped_share: a.trap.trapped_share - f.trap.trapped_share,
            },
            _ => Errors {
                dl_over_lambda: f64::NAN,
                trapped_share: f64::NAN,
            },
        }
    }
}

/// The built-in benchmark scene (see [`DEFAULT_BED_DL`], [`DEFAULT_COUNT`]).
pub fn default_scene() -> Scene {
    let scenario = crate::dsl::load_source(
        Path::new("<embedded>/quickstart.scn"),
        crate::dsl::QUICKSTART,
        &[],
    )
    .expect("the embedded quickstart scenario checks");
    let mut scene = scenario.points.into_iter().next().expect("one point");
    let d_l = scene.scales.d_l;
    if let Some(BedSpec::Generate { box_size, .. }) = &mut scene.bed {
        *box_size = DEFAULT_BED_DL.map(|l| l * d_l);
    }
    if let Experiment::Percolation { count, .. } = &mut scene.experiment {
        *count = DEFAULT_COUNT;
    }
    scene
}

/// The scene's bed, generated or loaded as the pipeline's bed stage does.
pub fn build_bed(scene: &Scene) -> Result<Bed, String> {
    match &scene.bed {
        Some(BedSpec::Generate {
            box_size,
            solid_fraction,
        }) => bed::generate(*box_size, *solid_fraction, scene.large.diameter, scene.seed),
        Some(BedSpec::File { path, box_size, .. }) => {
            bed::load(path, *box_size, Some(scene.large.diameter))
        }
        None => return Err("the percolation experiment needs a `bed { … }` block".into()),
    }
    .map_err(|e| e.to_string())
}

/// The upper half of `bed` (centres above mid-height): the same surface, half the depth.
pub fn upper_half(bed: &Bed) -> Bed {
    let mid = 0.5 * (bed.top() + bed.bottom());
    let keep: Vec<usize> = (0..bed.len())
        .filter(|&i| bed.centres[i].z >= mid)
        .collect();
    Bed {
        centres: keep.iter().map(|&i| bed.centres[i]).collect(),
        diameters: keep.iter().map(|&i| bed.diameters[i]).collect(),
        box_size: [bed.box_size[0], bed.box_size[1], 0.5 * bed.box_size[2]],
    }
}

/// `scene` with Δt = `dt_tc` t_c, the given ordering, and `count` fines.
fn configured(scene: &Scene, dt_tc: f64, ordering: Integrator, fines: Option<usize>) -> Scene {
    let mut s = scene.clone();
    let t_c = s.scales.t_c;
    if let Experiment::Percolation {
        dt,
        integrator,
        count,
        ..
    } = &mut s.experiment
    {
        *dt = dt_tc * t_c;
        *integrator = ordering;
        if let Some(n) = fines {
            *count = n;
        }
    }
    s
}

/// z0 of the scene's `trap_depth` (default −2 d_l, docs/physics.md §0), m.
pub(crate) fn trap_depth_z0(scene: &Scene) -> f64 {
    scene.z0()
}

/// Run the percolation engine once and reduce it to the trap statistics.
fn percolate(scene: &Scene, bed: &Bed, exact_free_flight: bool) -> Result<RunNumbers, String> {
    let settings = EngineSettings {
        exact_free_flight,
        ..EngineSettings::default()
    };
    let cpu = crate::cpu::process_seconds();
    let run = run_percolation(scene, bed, &(), &settings, &|_| {}).map_err(|e| e.to_string())?;
    let cpu_seconds = crate::cpu::process_seconds() - cpu;
    Ok(RunNumbers {
        trap: trap_numbers(scene, bed, &run.fines),
        stats: run.stats,
        cpu_seconds,
        fines: run.fines,
    })
}

/// Trap statistics of the fines of a run (positions in the bed's frame, §11.2).
pub(crate) fn trap_numbers(
    scene: &Scene,
    bed: &Bed,
    fines: &[crate::engine::percolation::FineRecord],
) -> TrapNumbers {
    let d_l = scene.scales.d_l;
    let top = bed.top();
    let z_dl: Vec<f64> = fines.iter().map(|f| (f.position.z - top) / d_l).collect();
    let state: Vec<String> = fines.iter().map(|f| f.state.as_str().into()).collect();
    let t = trap_depth::estimate(
        &z_dl,
        &state,
        trap_depth_z0(scene) / d_l,
        (bed.bottom() - top) / d_l,
        1,
    );
    let n = fines.len();
    let count = |s: FinalState| fines.iter().filter(|f| f.state == s).count();
    let trapped = count(FinalState::Trapped);
    let p = trapped as f64 / n.max(1) as f64;
    TrapNumbers {
        fines: n,
        trapped,
        exited: count(FinalState::Exited),
        free: count(FinalState::Free),
        trapped_share: p,
        trapped_share_se: (p * (1.0 - p) / n.max(1) as f64).sqrt(),
        dl_over_lambda: t.inv_lambda,
        dl_over_lambda_se: t.inv_lambda_err,
    }
}

/// Measure every setting and the scaling on `bed` (built in `bed_seconds`). `progress`
/// receives one line per finished piece of work.
pub fn measure(
    scene: &Scene,
    bed: &Bed,
    bed_seconds: f64,
    progress: &dyn Fn(&str),
) -> Result<BenchResult, String> {
    let Experiment::Percolation { count, .. } = scene.experiment else {
        return Err(format!(
            "`percolate bench` needs a percolation scenario, this one runs `{}`",
            scene.experiment.keyword()
        ));
    };
    let all = settings();
    // The reference of the percolation errors: the most accurate setting, the adaptive
    // integrator at its tightest tolerance (its head-on e_eff error is orders of magnitude
    // below the finest fixed step's, whose error is first order in Δt).
    let tightest = TOLERANCE_LADDER[TOLERANCE_LADDER.len() - 1];
    let finest = all
        .iter()
        .position(|s| {
            s.integrator
                == Integrator::Adaptive {
                    tolerance: tightest,
                }
        })
        .unwrap();
    let baseline = all
        .iter()
        .position(|s| s.is_default_at(DEFAULT_DT_TC))
        .unwrap();
    let jobs = all.len() + 3;
    let mut results = Vec::new();
    for (i, setting) in all.into_iter().enumerate() {
        let s = configured(scene, setting.dt_tc, setting.integrator, None);
        let run = percolate(&s, bed, setting.exact_free_flight);
        let dt = setting.dt_tc * scene.scales.t_c;
        let impact = kernel::impact_error(scene, dt, setting.integrator);
        let energy_drift = kernel::elastic_energy_drift(scene, dt, setting.integrator);
        match &run {
            Ok(r) => progress(&format!(
                "[{}/{jobs}] {}: {:.2} s, {} steps, d_l/λ = {:.4} ± {:.4}, trapped {:.3}, e_eff error {:.2e}",
                i + 1,
                setting.label,
                r.stats.wall_seconds,
                r.stats.contact_steps + r.stats.steps_skipped,
                r.trap.dl_over_lambda,
                r.trap.dl_over_lambda_se,
                r.trap.trapped_share,
                impact.mean_phase_error,
            )),
            Err(e) => progress(&format!(
                "[{}/{jobs}] {}: failed: {e}",
                i + 1,
                setting.label
            )),
        }
        results.push(SettingResult {
            setting,
            run,
            impact,
            energy_drift,
            paired: PairedErrors::NAN,
        });
    }
    for i in 0..results.len() {
        if let (Ok(a), Ok(f), true) = (&results[i].run, &results[finest].run, i != finest) {
            results[i].paired = paired_errors(scene, bed, a, f);
        }
    }
    let base_wall = match &results[baseline].run {
        Ok(r) => r.stats.wall_seconds,
        Err(e) => return Err(format!("the baseline setting failed: {e}")),
    };
    let height_dl = bed.height() / scene.scales.d_l;
    let row = |varied: &str, fines: usize, b: &Bed, wall_s: f64, size_ratio: f64| ScalingRow {
        varied: varied.into(),
        fines,
        bed_spheres: b.len(),
        bed_height_dl: b.height() / scene.scales.d_l,
        wall_s,
        wall_ratio: wall_s / base_wall,
        size_ratio,
    };
    let mut scaling = vec![row("baseline", count, bed, base_wall, 1.0)];
    let mut job = results.len();
    for divisor in [4, 2] {
        let fines = (count / divisor).max(1);
        let s = configured(scene, DEFAULT_DT_TC, Integrator::Synchronized, Some(fines));
        let r = percolate(&s, bed, true)?;
        job += 1;
        progress(&format!(
            "[{job}/{jobs}] {fines} fines: {:.2} s",
            r.stats.wall_seconds
        ));
        scaling.push(row(
            "fines",
            fines,
            bed,
            r.stats.wall_seconds,
            fines as f64 / count as f64,
        ));
    }
    let half = upper_half(bed);
    let s = configured(scene, DEFAULT_DT_TC, Integrator::Synchronized, None);
    let r = percolate(&s, &half, true)?;
    job += 1;
    progress(&format!(
        "[{job}/{jobs}] half bed ({} spheres): {:.2} s",
        half.len(),
        r.stats.wall_seconds
    ));
    scaling.push(row(
        "bed height",
        count,
        &half,
        r.stats.wall_seconds,
        half.height() / bed.height(),
    ));

    let mut result = BenchResult {
        name: String::new(),
        source: String::new(),
        scene: scene.clone(),
        threads: rayon::current_num_threads(),
        bed_spheres: bed.len(),
        bed_height_dl: height_dl,
        bed_seconds,
        results,
        finest,
        baseline,
        scaling,
        recommended: None,
        recommended_tolerance: None,
    };
    result.recommended = recommend(&result);
    result.recommended_tolerance = recommend_tolerance(&result);
    Ok(result)
}

/// The paired standard errors of run `a`'s differences from the finest run `f`: every
/// setting integrates the same fines from the same release, so the difference is estimated
/// fine by fine, by a grouped jackknife over [`JACKKNIFE_GROUPS`] groups of fines (each
/// estimate recomputed without one group in both runs). Unlike √(SE² + SE_finest²) it keeps
/// whatever correlation the paired trajectories retain.
fn paired_errors(scene: &Scene, bed: &Bed, a: &RunNumbers, f: &RunNumbers) -> PairedErrors {
    // Fewer groups for a small run, so that each still holds two fines.
    let groups = JACKKNIFE_GROUPS.min(a.fines.len() / 2);
    if a.fines.len() != f.fines.len() || groups < 2 {
        return PairedErrors::NAN;
    }
    let without = |run: &RunNumbers, g: usize| -> TrapNumbers {
        let kept: Vec<_> = run
            .fines
            .iter()
            .filter(|r| r.fine as usize % groups != g)
            .copied()
            .collect();
        trap_numbers(scene, bed, &kept)
    };
    let (mut dl, mut share) = (Vec::new(), Vec::new());
    for g in 0..groups {
        let (x, y) = (without(a, g), without(f, g));
        dl.push(x.dl_over_lambda - y.dl_over_lambda);
        share.push(x.trapped_share - y.trapped_share);
    }
    let jackknife = |v: &[f64]| {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        ((n - 1.0) / n * v.iter().map(|x| (x - mean).powi(2)).sum::<f64>()).sqrt()
    };
    PairedErrors {
        dl_over_lambda_se: jackknife(&dl),
        trapped_share_se: jackknife(&share),
    }
}

/// Paired standard errors of a setting's differences from the finest ([`paired_errors`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairedErrors {
    pub dl_over_lambda_se: f64,
    pub trapped_share_se: f64,
}

impl PairedErrors {
    /// A failed run's (or the finest's own, which has no difference).
    pub const NAN: PairedErrors = PairedErrors {
        dl_over_lambda_se: f64::NAN,
        trapped_share_se: f64::NAN,
    };
}

/// The cheapest [`acceptable`] tolerance of the adaptive integrator, by contact steps (as
/// [`recommend`] for the study's scheme): the setting a run with the default integrator
/// should use on this scene.
pub fn recommend_tolerance(result: &BenchResult) -> Option<usize> {
    cheapest_acceptable(result, |s| {
        matches!(s.integrator, Integrator::Adaptive { .. })
    })
}

/// The [`acceptable`] setting of those `on_ladder` admits with the fewest contact steps plus
/// free-flight jumps (see [`recommend`] for why steps, not time).
fn cheapest_acceptable(
    result: &BenchResult,
    on_ladder: impl Fn(&Setting) -> bool,
) -> Option<usize> {
    (0..result.results.len())
        .filter(|&i| on_ladder(&result.results[i].setting))
        .filter(|&i| acceptable(result, i))
        .min_by_key(|&i| match &result.results[i].run {
            Ok(r) => r.stats.contact_steps + r.stats.free_flight_jumps,
            Err(_) => u64::MAX,
        })
}

/// True when setting `i` differs from the finest in d_l/λ and trapped share by at most
/// [`SIGMA_FACTOR`] standard errors of the difference, and its e_eff error is at most
/// [`E_EFF_TOLERANCE`]. The difference's SE is taken as `√(SE_i² + SE_finest²)`: paired runs
/// decorrelate after a few collisions, and any remaining positive correlation only makes
/// the true SE smaller, so this is the conservative "within statistical error".
pub fn acceptable(result: &BenchResult, i: usize) -> bool {
    let (Ok(r), Ok(f)) = (&result.results[i].run, &result.results[result.finest].run) else {
        return false;
    };
    let e = result.errors(i);
    let combined = |a: f64, b: f64| (a * a + b * b).sqrt();
    // `!(x > y)` would accept NaN; compare so that NaN fails.
    e.dl_over_lambda.abs()
        <= SIGMA_FACTOR * combined(r.trap.dl_over_lambda_se, f.trap.dl_over_lambda_se)
        && e.trapped_share.abs()
            <= SIGMA_FACTOR * combined(r.trap.trapped_share_se, f.trap.trapped_share_se)
        && result.results[i].impact.mean_phase_error <= E_EFF_TOLERANCE
}

/// The cheapest [`acceptable`] time step, by contact steps: they dominate the wall time
/// (free-flight jumps cost one step each) and, unlike the wall clock on a shared machine,
/// are deterministic, so the recommendation does not flip between runs of the bench.
/// Only the time-step ladder competes (exact free flight, synchronized Verlet): the
/// free-flight and integrator variants are comparisons at one step, and their contact-step
/// counts differ from the default's only by the chaotic spread of the trajectories.
pub fn recommend(result: &BenchResult) -> Option<usize> {
    cheapest_acceptable(result, |s| {
        s.exact_free_flight && s.integrator == Integrator::Synchronized
    })
}

/// What `percolate bench` runs besides the scheme table.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Options {
    /// Only the scheme table of the hard cases (seconds; no percolation runs).
    pub schemes_only: bool,
    /// Also the paper point with both schemes ([`paper_point`], a minute or so).
    pub percolation: bool,
}

/// Run the benchmark of `file` (None: the built-in benchmark scene) and write
/// `out_dir/report.md` and `out_dir/bench.parquet`. Returns the process exit code.
pub fn run(file: Option<&Path>, out_dir: &Path, quiet: bool) -> i32 {
    run_with(file, out_dir, quiet, Options::default())
}

/// [`run`] with [`Options`].
pub fn run_with(file: Option<&Path>, out_dir: &Path, quiet: bool, options: Options) -> i32 {
    let start = Instant::now();
    let progress = |line: &str| {
        if !quiet {
            eprintln!("bench: {line}");
        }
    };
    let (scene, name, source) = match file {
        Some(path) => match crate::dsl::load_file(path, &[]) {
            Ok(scenario) => {
                let name = scenario.name.clone();
                match scenario.points.into_iter().next() {
                    Some(scene) => (scene, name, path.display().to_string()),
                    None => {
                        eprintln!("error: {} has no sweep point", path.display());
                        return 2;
                    }
                }
            }
            Err(d) => {
                eprint!("{}", d.render());
                return 2;
            }
        },
        None => (
            default_scene(),
            "bench (quickstart)".to_string(),
            format!(
                "built-in: quickstart with a {}×{}×{} d_l bed and {} fines",
                DEFAULT_BED_DL[0], DEFAULT_BED_DL[1], DEFAULT_BED_DL[2], DEFAULT_COUNT
            ),
        ),
    };
    if !matches!(scene.experiment, Experiment::Percolation { .. }) {
        eprintln!(
            "error: `percolate bench` needs a percolation scenario; {source} runs `{}`",
            scene.experiment.keyword()
        );
        return 2;
    }
    let fail = |e: String| {
        eprintln!("error: {e}");
        1
    };
    // The folder is published as a unit once everything is measured (as `run` does): refuse
    // a folder it cannot replace before any work, and leave nothing half-written.
    if let Err(e) = crate::pipeline::publish::Target::resolve(out_dir).and_then(|t| t.check()) {
        eprintln!("error: {e}");
        return 2;
    }
    // The kernel table first: seconds, and it needs no bed.
    let schemes = schemes::measure(&scene, &progress);
    let mut ladder: Option<(BenchResult, Option<paper_point::PaperPoint>)> = None;
    if !options.schemes_only {
        let bed_start = Instant::now();
        let bed = match build_bed(&scene) {
            Ok(b) => b,
            Err(e) => return fail(e),
        };
        let bed_seconds = bed_start.elapsed().as_secs_f64();
        progress(&format!(
            "bed: {} spheres in {bed_seconds:.2} s; {} threads",
            bed.len(),
            rayon::current_num_threads()
        ));
        let mut result = match measure(&scene, &bed, bed_seconds, &progress) {
            Ok(r) => r,
            Err(e) => return fail(e),
        };
        result.name = name.clone();
        result.source = source.clone();
        let point = if options.percolation {
            match paper_point::compare(&scene, &bed, &progress) {
                Ok(p) => Some(p),
                Err(e) => return fail(e),
            }
        } else {
            None
        };
        ladder = Some((result, point));
    }
    let seconds = start.elapsed().as_secs_f64();
    let written = crate::pipeline::publish::publish(out_dir, |staging| {
        let mut paths = report::write_schemes(&schemes, staging)?;
        let mut text = String::new();
        match &ladder {
            None => text.push_str(&format!(
                "# {name} — the schemes on the hard cases

Scene: {source} (its particles; the \
                 contact of each case). Whole bench: {seconds:.1} s.
"
            )),
            Some((result, point)) => {
                paths.extend(report::write(result, staging, seconds)?);
                // report::write has written the ladder's report; the sections below follow.
                let report = staging.join("report.md");
                text = std::fs::read_to_string(&report)
                    .map_err(|e| format!("{}: {e}", report.display()))?;
                if let Some(point) = point {
                    text.push_str(&paper_point::markdown(point, point.runs[0].trap.fines));
                }
            }
        }
        text.push_str(&report::schemes_markdown(&schemes));
        let report = staging.join("report.md");
        crate::report::write_atomic(&report, text.as_bytes())
            .map_err(|e| format!("{}: {e}", report.display()))?;
        if !paths.contains(&report) {
            paths.push(report);
        }
        Ok(paths)
    });
    let paths = match written {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    for p in paths {
        println!("{}", p.display());
    }
    0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::percolation::FineRecord;
    use glam::DVec3;

    /// `n` fines trapped at depths below z0 drawn from an exponential of mean 5 d_l
    /// (independent draws from `seed`), in a 32 d_l bed.
    fn run_with_depths(scene: &Scene, bed: &Bed, n: usize, seed: u64) -> RunNumbers {
        let d_l = scene.scales.d_l;
        let fines: Vec<FineRecord> = (0..n)
            .map(|k| {
                // splitmix64 of (k, seed): independent uniforms, as a run's fines are.
                let mut z = (k as u64).wrapping_add(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                let u = (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64).max(1e-12);
                let depth = (2.0 + 5.0 * -u.ln()).min(29.0);
                FineRecord {
                    fine: k as u32,
                    position: DVec3::new(0.0, 0.0, bed.top() - depth * d_l),
                    state: FinalState::Trapped,
                    t_end: 1.0,
                    collisions: 1,
                    contacts_at_end: 1,
                    z_release: bed.top(),
                }
            })
            .collect();
        RunNumbers {
            stats: EngineStats::default(),
            trap: trap_numbers(scene, bed, &fines),
            cpu_seconds: 1.0,
            fines,
        }
    }

    /// The grouped jackknife of a paired difference: zero for two identical runs (however
    /// large each run's own SE), and for two unrelated runs close to the unpaired
    /// √(SE_a² + SE_b²), which it must reproduce when pairing carries no correlation (the
    /// jackknife's own scatter with 20 groups is about 1/√(2·19) ≈ 16 %; 35 % is 2 of those).
    #[test]
    fn paired_errors_vanish_for_identical_runs_and_match_the_unpaired_ones_for_unrelated_runs() {
        let scene = default_scene();
        let d_l = scene.scales.d_l;
        let bed = Bed {
            centres: vec![
                DVec3::new(0.0, 0.0, 0.5 * d_l),
                DVec3::new(0.0, 0.0, 31.5 * d_l),
            ],
            diameters: vec![d_l; 2],
            box_size: [16.0 * d_l, 16.0 * d_l, 32.0 * d_l],
        };
        let a = run_with_depths(&scene, &bed, 2000, 1);
        let same = paired_errors(&scene, &bed, &a, &a.clone());
        assert_eq!(same.dl_over_lambda_se, 0.0);
        assert!(a.trap.dl_over_lambda_se > 0.0);

        // Fine k of `b` is unrelated to fine k of `a`.
        let b = run_with_depths(&scene, &bed, 2000, 2);
        let p = paired_errors(&scene, &bed, &a, &b);
        let unpaired = (a.trap.dl_over_lambda_se.powi(2) + b.trap.dl_over_lambda_se.powi(2)).sqrt();
        let ratio = p.dl_over_lambda_se / unpaired;
        assert!((0.65..1.35).contains(&ratio), "paired/unpaired = {ratio}");
    }
}
