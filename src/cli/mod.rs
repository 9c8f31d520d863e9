//! The command line: `percolate run | check | plan`. Thin: parse arguments, load and check
//! scenarios, hand them to the pipeline, map failures to exit codes
//! (0 success, 1 a run failed, 2 bad input or usage).

/// `eprintln!` for the CLI's own `error:` and `warning:` lines: they quote user paths and
/// values, so control characters are shown escaped (the terminal's output boundary).
macro_rules! say {
    ($($arg:tt)*) => {
        eprintln!("{}", crate::diag::escape_controls_in_lines(&format!($($arg)*)))
    };
}

mod diff;
mod export_lammps;
pub mod slurm;

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};

mod cache;
mod outputs;

use crate::dsl;
use crate::pipeline::estimate::Estimate;
use crate::pipeline::publish::Target;
use crate::pipeline::{self, PlannedStage, Progress, Store};
use crate::report;
use crate::scene::Scenario;

/// Declarative DEM experiments on cohesive fines percolating through a static bed.
#[derive(Parser, Debug)]
#[command(name = "percolate", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run scenarios (default: the embedded quickstart) and write tables and a report.
    Run {
        /// Scenario files (.scn) or one folder of them; none = the embedded quickstart
        /// scenario. A folder writes each scenario to `<out>/<name>/` (default out:
        /// `reports/<folder name>/`) and a folder report `<out>/report.md`.
        files: Vec<PathBuf>,
        #[command(flatten)]
        common: Common,
        /// Output folder (default: reports/<name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        #[command(flatten)]
        cluster: Cluster,
    },
    /// Compare the tables of two output folders (all but `wall_s`, bit for bit).
    Diff { a: PathBuf, b: PathBuf },
    /// Validate scenarios and print what would run: experiment, sweep points, stages.
    Check {
        /// Scenario files (.scn) or folders of them.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
    /// List the language: blocks and their keys, contact models, measurements, scales.
    List,
    /// Speed against error: paired runs over time step, free flight and integrator.
    Bench {
        /// A percolation scenario to benchmark (default: the built-in benchmark scene).
        file: Option<PathBuf>,
        /// Output folder (default: reports/bench/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress lines.
        #[arg(long, short)]
        quiet: bool,
        /// Only the schemes on the hard cases (seconds; no percolation runs).
        #[arg(long)]
        schemes_only: bool,
        /// Also the paper point with the synchronized and the adaptive scheme (about a minute).
        #[arg(long, conflicts_with = "schemes_only")]
        percolation: bool,
    },
    /// Print the stages of a scenario with their keys and whether the cache holds them;
    /// with `--slurm`, a submit script for a Slurm cluster instead.
    Plan {
        /// A scenario file or a folder of them (none = the embedded quickstart, as for
        /// `run`). A folder lists every scenario's stages and the distinct keys of the set.
        file: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
        /// Write a Slurm submit script (job array + assembly job) to standard output.
        #[arg(long)]
        slurm: bool,
        /// Slurm partition (default: the cluster's default).
        #[arg(long, requires = "slurm")]
        partition: Option<String>,
        /// Time limit per task (Slurm syntax: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or
        /// D-HH:MM:SS; default: from the stage estimates).
        #[arg(long, requires = "slurm", value_parser = slurm::parse_time)]
        time: Option<String>,
        /// Memory per task (Slurm syntax: a whole number with K, M, G or T; default: from the
        /// stage estimates).
        #[arg(long, requires = "slurm", value_parser = slurm::parse_memory)]
        mem: Option<String>,
        /// CPUs (threads) per task, 1 to 1024.
        #[arg(long, default_value_t = 1, requires = "slurm",
              value_parser = clap::value_parser!(u16).range(1..=1024))]
        cpus: u16,
        /// Sweep points per array task (at least 1).
        #[arg(long, default_value_t = 1, requires = "slurm",
              value_parser = clap::value_parser!(u32).range(1..))]
        points_per_task: u32,
        /// Output folder of the assembly job (default: reports/<name>/ in its working folder).
        #[arg(long, requires = "slurm")]
        out: Option<PathBuf>,
    },
    /// Write input decks for other codes: `export lammps FILE` (stock LAMMPS, docs/lammps.md).
    Export {
        #[command(subcommand)]
        what: ExportCommand,
    },
    /// Look into the cache: `cache ls` (entries, sizes, last use), `cache gc` (trim it).
    Cache {
        #[command(subcommand)]
        action: cache::CacheCommand,
    },
}

#[derive(Subcommand, Debug)]
enum ExportCommand {
    /// A stock-LAMMPS input deck per sweep point of a `pair` or `percolation` scene (`pN.lammps`,
    /// `pN.json`, and a percolation point's bed as `pN-bed.data`).
    Lammps {
        /// The scenario file (.scn).
        file: PathBuf,
        #[command(flatten)]
        common: Common,
        /// Output folder (default: lammps/<name>/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Options of a run that is one part of a cluster job.
#[derive(Args, Debug, Clone, Default)]
struct Cluster {
    /// Compute only these sweep points (`I`, `A-B`, comma lists) into the cache, without
    /// writing tables or a report: one array task of `plan --slurm`.
    #[arg(long = "point", value_name = "I|A-B")]
    point: Vec<String>,
    /// Compute nothing: assemble tables and report from the cache. Points whose stages it
    /// lacks are named (exit 1); the others are still published.
    #[arg(long)]
    cached_only: bool,
    /// With --cached-only: points per array task, to name the task of a missing point.
    #[arg(long, default_value_t = 1, requires = "cached_only")]
    points_per_task: usize,
    /// With --cached-only: the tasks' log files, `%a` standing for the task index.
    #[arg(long, requires = "cached_only")]
    task_logs: Option<String>,
}

#[derive(Args, Debug, Clone)]
struct Common {
    /// Override a `let` variable: NAME=VALUE (an expression, checked like the file).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Cache folder (default: $PERCOLATE_CACHE, or ./cache when it is unset or empty).
    #[arg(long, value_parser = cache::parse_cache_flag)]
    cache: Option<PathBuf>,
    /// No progress or stage lines; warnings and errors only.
    #[arg(long, short)]
    quiet: bool,
    /// Multiply every percolation fine count by F (0 < F ≤ 1, at least one fine), for a
    /// quick run of a paper-size set; `--scale-bed` also shrinks the bed.
    #[arg(long, value_name = "F")]
    scale: Option<f64>,
    /// With --scale: shrink the generated bed's box by F^(1/3) in each direction (x and y
    /// at least 4 d_l, z at least 8 d_l), so that the bed and the fines shrink together.
    #[arg(long, requires = "scale")]
    scale_bed: bool,
    /// Go ahead past the work and output bounds (steps per fine, fine steps, adaptive
    /// sub-steps, table bytes) that otherwise refuse a scenario before any work.
    #[arg(long)]
    allow_large: bool,
}

impl Common {
    fn cache_dir(&self) -> PathBuf {
        Store::located(self.cache.as_deref()).root().to_path_buf()
    }
}

/// Entry point; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match cli.command {
        Command::Run {
            files,
            common,
            out,
            threads,
            cluster,
        } => {
            if let Err(e) = check_threads(threads) {
                say!("error: {e}");
                return 2;
            }
            let pool = match rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
            {
                Ok(p) => p,
                Err(e) => {
                    say!("error: cannot start {threads:?} threads: {e}");
                    return 2;
                }
            };
            let threads_used = pool.current_num_threads();
            pool.install(|| run(&files, &common, out.as_deref(), &cluster, threads_used))
        }
        Command::Diff { a, b } => diff::run(&a, &b),
        Command::Check { files, common } => check(&files, &common),
        Command::Plan {
            file,
            common,
            slurm,
            partition,
            time,
            mem,
            cpus,
            points_per_task,
            out,
        } => {
            if slurm {
                let resources = slurm::Resources {
                    partition,
                    time: time.unwrap_or_default(),
                    mem: mem.unwrap_or_default(),
                    assemble_mem: String::new(),
                    cpus: usize::from(cpus),
                    points_per_task: points_per_task as usize,
                };
                match &file {
                    Some(file) => slurm_script(file, &common, resources, out.as_deref()),
                    None => {
                        say!(
                            "error: `plan --slurm` needs a scenario file on the cluster's shared file system"
                        );
                        2
                    }
                }
            } else {
                plan(file.as_deref(), &common)
            }
        }
        Command::Bench {
            file,
            out,
            threads,
            quiet,
            schemes_only,
            percolation,
        } => {
            let options = crate::bench::Options {
                schemes_only,
                percolation,
            };
            if let Err(e) = check_threads(threads) {
                say!("error: {e}");
                return 2;
            }
            let out = out.unwrap_or_else(|| Path::new("reports").join("bench"));
            match rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
            {
                Ok(pool) => {
                    pool.install(|| crate::bench::run_with(file.as_deref(), &out, quiet, options))
                }
                Err(e) => {
                    say!("error: cannot start {threads:?} threads: {e}");
                    2
                }
            }
        }
        Command::Cache { action } => cache::main(action),
        Command::Export {
            what: ExportCommand::Lammps { file, common, out },
        } => export_lammps::run(&file, &common, out.as_deref()),
        Command::List => {
            print!("{}", dsl::registry::describe());
            0
        }
    }
}

/// Most worker threads per available core: more only add scheduling and memory (each
/// thread has its own stack), and thousands make thread start-up itself the run.
const THREADS_PER_CORE: usize = 4;

/// `--threads N`: 1 ≤ N ≤ 4 × the cores available to this process.
fn check_threads(threads: Option<usize>) -> Result<(), String> {
    let Some(n) = threads else { return Ok(()) };
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let max = THREADS_PER_CORE * cores;
    if n == 0 || n > max {
        return Err(format!(
            "--threads {n} is out of range: use 1 to {max} ({THREADS_PER_CORE} × the {cores} available cores), or leave it out to use every core"
        ));
    }
    Ok(())
}

/// The plan and the memory and work estimate of a checked scenario, refused (exit 2) if it
/// cannot fit in the memory available (`PERCOLATE_MEMORY_LIMIT` or /proc/meminfo) or is past
/// the work and output bounds without `--allow-large`.
fn fits(scenario: &Scenario, allow_large: bool) -> Result<(Vec<PlannedStage>, Estimate), i32> {
    let plan = pipeline::plan(scenario);
    let estimate = pipeline::estimate::estimate(scenario, &plan);

    match pipeline::estimate::memory_limit() {
        Err(e) => {
            say!("error: {e}");
            Err(2)
        }
        Ok(Some((limit, source))) => match estimate.check_fits(limit, &source) {
            Ok(()) => within_bounds(scenario, plan, estimate, allow_large),
            Err(refusal) => {
                refuse(scenario, &refusal);
                Err(2)
            }
        },
        Ok(None) => within_bounds(scenario, plan, estimate, allow_large),
    }
}

/// The work and output bounds of [`Estimate::check_bounds`], unless `--allow-large`.
fn within_bounds(
    scenario: &Scenario,
    plan: Vec<PlannedStage>,
    estimate: Estimate,
    allow_large: bool,
) -> Result<(Vec<PlannedStage>, Estimate), i32> {
    match estimate.check_bounds() {
        Err(refusal) if !allow_large => {
            refuse(scenario, &refusal);
            Err(2)
        }
        _ => Ok((plan, estimate)),
    }
}

/// Prints a refusal at the first written input that drives it (`file:line:col: error: …`).
fn refuse(scenario: &Scenario, refusal: &pipeline::estimate::Refusal) {
    let (line, column) = dsl::locate_key(&scenario.source, refusal.keys);
    say!(
        "{}:{line}:{column}: error: {}",
        scenario.path.display(),
        refusal.message
    );
}

/// The scenario files of the command line: a folder stands for its `*.scn` files in
/// file-name order (a stable order, so a folder always runs the same way). Also returns
/// the folder when the arguments are exactly one folder (a folder run, see [`run`]).
fn expand(files: &[PathBuf]) -> Result<(Vec<PathBuf>, Option<PathBuf>), i32> {
    let mut out = Vec::new();
    let mut folder = None;
    for f in files {
        if !f.is_dir() {
            out.push(f.clone());
            continue;
        }
        let entries = std::fs::read_dir(f).map_err(|e| {
            say!("error: {}: {e}", f.display());
            2
        })?;
        let scenarios: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "scn"))
            .collect();
        // A `.scn` that cannot be read as a file (a dangling link, a folder) is named, not
        // silently left out of the run.
        for p in scenarios.iter().filter(|p| !p.is_file()) {
            say!(
                "warning: {}: not a readable file (a dangling link or a folder?); left out",
                p.display()
            );
        }
        let mut found: Vec<PathBuf> = scenarios.into_iter().filter(|p| p.is_file()).collect();
        if found.is_empty() {
            say!("error: {}: the folder holds no .scn file", f.display());
            return Err(2);
        }
        found.sort();
        out.extend(found);
        folder = Some(f.clone());
    }
    if files.len() != 1 {
        folder = None;
    }
    Ok((out, folder))
}

/// `--scale F` (and `--scale-bed`): fewer fines (and a smaller generated bed) at every
/// percolation point, for a quick run of a paper-size set. Applied after the checker, so
/// the file's own values are checked as written; the scaled counts enter the stage keys.
fn apply_scale(scenario: &mut Scenario, common: &Common) -> Result<(), i32> {
    let Some(f) = common.scale else { return Ok(()) };
    if !(f > 0.0 && f <= 1.0) {
        say!("error: --scale {f} is out of range: use 0 < F ≤ 1");
        return Err(2);
    }
    if scenario
        .points
        .iter()
        .all(|p| !matches!(p.experiment, crate::scene::Experiment::Percolation { .. }))
    {
        say!(
            "warning: {}: --scale changes only percolation runs (their fine counts); this \
             scenario runs `{}` and is run as written",
            scenario.path.display(),
            scenario.points[0].experiment.keyword()
        );
    }
    for scene in &mut scenario.points {
        if let crate::scene::Experiment::Percolation { count, .. } = &mut scene.experiment {
            *count = ((*count as f64 * f).round() as usize).max(1);
        }
        if common.scale_bed
            && let Some(crate::scene::BedSpec::Generate { box_size, .. }) = &mut scene.bed
        {
            // Lengths shrink as F^(1/3), so the bed's volume follows the fine count.
            let d_l = scene.scales.d_l;
            let k = f.cbrt();
            let floors = [4.0 * d_l, 4.0 * d_l, 8.0 * d_l];
            for (l, floor) in box_size.iter_mut().zip(floors) {
                *l = (*l * k).max(floor.min(*l));
            }
        }
    }
    Ok(())
}

/// Load one scenario (a file, or the embedded quickstart when `file` is None).
fn load(file: Option<&Path>, common: &Common) -> Result<Scenario, i32> {
    let loaded = match file {
        Some(path) => dsl::load_file(path, &common.set),
        None => dsl::load_source(
            Path::new("<embedded>/quickstart.scn"),
            dsl::QUICKSTART,
            &common.set,
        ),
    };
    let mut scenario = loaded.map_err(|diagnostics| {
        eprint!("{}", diagnostics.render());
        2
    })?;
    apply_scale(&mut scenario, common)?;
    for w in &scenario.warnings {
        say!("{w}");
    }
    Ok(scenario)
}

fn load_all(files: &[PathBuf], common: &Common) -> Result<Vec<Scenario>, i32> {
    if files.is_empty() {
        return load(None, common).map(|s| vec![s]);
    }
    // Check every file before running any, and report every file's errors.
    let results: Vec<_> = files.iter().map(|f| load(Some(f), common)).collect();
    if results.iter().any(Result::is_err) {
        return Err(2);
    }
    Ok(results.into_iter().map(Result::unwrap).collect())
}

/// [`load_all`], then every scenario's estimate, all before any work.
fn load_all_fitting(
    files: &[PathBuf],
    common: &Common,
) -> Result<Vec<(Scenario, Vec<PlannedStage>, Estimate)>, i32> {
    let scenarios = load_all(files, common)?;
    let mut out = Vec::with_capacity(scenarios.len());
    let mut code = 0;
    for s in scenarios {
        match fits(&s, common.allow_large) {
            Ok((plan, estimate)) => out.push((s, plan, estimate)),
            Err(c) => code = c,
        }
    }
    if code != 0 { Err(code) } else { Ok(out) }
}

fn run(
    files: &[PathBuf],
    common: &Common,
    out: Option<&Path>,
    cluster: &Cluster,
    threads: usize,
) -> i32 {
    let started = std::time::Instant::now();
    let (files, folder) = match expand(files) {
        Ok(f) => f,
        Err(code) => return code,
    };
    let files = &files[..];
    let scenarios: Vec<Scenario> = match load_all_fitting(files, common) {
        Ok(s) => s.into_iter().map(|(s, _, _)| s).collect(),
        Err(code) => return code,
    };
    if !cluster.point.is_empty() {
        if cluster.cached_only || scenarios.len() != 1 {
            say!("error: --point takes one scenario and computes; it cannot be --cached-only");
            return 2;
        }
        return run_points(&scenarios[0], common, &cluster.point, threads);
    }
    let progress = Progress::new(common.quiet);
    let store = Store::new(common.cache_dir());
    let refs: Vec<&Scenario> = scenarios.iter().collect();
    // A folder run writes every scenario below one root, with the folder report beside them.
    let root = folder.as_ref().map(|f| {
        out.map(Path::to_path_buf).unwrap_or_else(|| {
            let name = f
                .canonicalize()
                .ok()
                .and_then(|c| c.file_name().map(|n| n.to_os_string()))
                .unwrap_or_else(|| "folder".into());
            Path::new("reports").join(name)
        })
    });
    let out_of = match (&root, scenarios.len()) {
        (Some(root), 1) => Some(root.join(&scenarios[0].name)),
        (Some(root), _) => Some(root.clone()),
        (None, _) => out.map(Path::to_path_buf),
    };
    let folders = match outputs::output_folders(&refs, out_of.as_deref(), true) {
        Ok(f) => f,
        Err(e) => {
            say!("error: {e}");
            return 2;
        }
    };
    if let Err(e) = store.check_root() {
        say!("error: {e}");
        return 2;
    }
    // An output folder is replaced as a whole when published: a cache inside it would be
    // lost with it (and the folder, holding it, refused as not percolate's).
    if let Ok(cache) = Target::resolve(&common.cache_dir()) {
        for folder in &folders {
            if let Ok(out) = Target::resolve(folder)
                && cache.dir.starts_with(&out.dir)
            {
                say!(
                    "error: the cache {} is inside the output folder {}, which a run replaces \
                     as a whole; put the cache beside it (e.g. --cache cache)",
                    common.cache_dir().display(),
                    folder.display()
                );
                return 2;
            }
        }
    }
    // The folder run's root, once every check has passed (a refused run creates nothing).
    if let Some(root) = &root
        && let Err(e) = std::fs::create_dir_all(root)
    {
        say!("error: {}: {e}", root.display());
        return 2;
    }
    store.remove_dead_temporaries();
    let mut code = 0;
    let mut written: Vec<(&Scenario, PathBuf)> = Vec::new();
    for (scenario, out_dir) in scenarios.iter().zip(folders.iter().cloned()) {
        progress.info(&format!(
            "{}: {} experiment, {} sweep point{}",
            scenario.name,
            scenario.points[0].experiment.keyword(),
            scenario.points.len(),
            if scenario.points.len() == 1 { "" } else { "s" }
        ));
        let mut provenance = report::Provenance::of_command(
            &std::env::args().collect::<Vec<_>>(),
            &common.set,
            rayon::current_num_threads(),
        );
        let selection = pipeline::Selection {
            points: None,
            cached_only: cluster.cached_only,
        };
        let pipeline::StagesRun {
            outputs,
            records,
            warnings,
            missing,
        } = match pipeline::run_selected(scenario, &selection, &store, &progress) {
            Ok(r) => r,
            Err(e) => {
                progress.end_work();
                say!("error: {}: {e}", scenario.path.display());
                code = 1;
                continue;
            }
        };
        // No point has results: nothing to publish (a report of no point would only fail
        // on its missing columns); name the points and their tasks.
        if !missing.is_empty() && missing.len() == scenario.points.len() {
            progress.end_work();
            report_missing(scenario, &missing, cluster);
            code = 1;
            continue;
        }
        // Every warning reaches the report: the checker's (located) and the run's.
        provenance.warnings = scenario.warnings.clone();
        provenance.warnings.extend(warnings);
        if !missing.is_empty() {
            provenance.warnings.push(format!(
                "{} sweep point(s) have no results (not in the cache; a cluster task failed or did not run): {:?}",
                missing.len(),
                missing
            ));
        }
        match report::write_outputs_with(scenario, &outputs, &records, &provenance, &out_dir) {
            Ok(_) => {
                if !missing.is_empty() {
                    report_missing(scenario, &missing, cluster);
                    code = 1;
                }
                written.push((scenario, out_dir.clone()));
                let ran = records.iter().filter(|r| !r.hit).count();
                progress.info(&format!(
                    "{}: {} stage{} ran, {} cached; report: {}",
                    scenario.name,
                    ran,
                    if ran == 1 { "" } else { "s" },
                    records.len() - ran,
                    out_dir.join("report.md").display()
                ));
            }
            Err(e) => {
                say!(
                    "error: {}: writing outputs to {}: {e}",
                    scenario.path.display(),
                    out_dir.display()
                );
                code = 1;
            }
        }
    }
    if let Some(root) = &root {
        let run = crate::paper::FolderRun {
            root,
            scenarios: &written,
            failed: scenarios.len() - written.len(),
            wall_s: started.elapsed().as_secs_f64(),
            threads,
            scale: common.scale,
            scale_bed: common.scale_bed,
            command: std::env::args().collect(),
        };
        // Output folders of scenarios no longer in the folder are left alone (they may hold
        // the user's files) but named, so that nobody mistakes them for this run's.
        for stale in stale_outputs(root, &folders) {
            say!(
                "warning: {} holds the outputs of an earlier run of a scenario that is not in \
                 this run (not in its folder report); delete it if it is no longer needed",
                stale.display()
            );
        }
        match crate::paper::write_report(&run) {
            Ok(path) => progress.info(&format!("folder report: {}", path.display())),
            Err(e) => {
                say!(
                    "error: writing the folder report in {}: {e}",
                    root.display()
                );
                code = 1;
            }
        }
    }
    code
}

/// Sub-folders of a folder run's `root` that hold a published run (`run.json`) but are not
/// among this run's output `folders`.
fn stale_outputs(root: &Path, folders: &[PathBuf]) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(root) else {
        return Vec::new();
    };
    let mut stale: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir() && p.join("run.json").is_file())
        .filter(|p| !folders.iter().any(|f| f == p))
        .collect();
    stale.sort();
    stale
}

fn check(files: &[PathBuf], common: &Common) -> i32 {
    let files = match expand(files) {
        Ok((f, _)) => f,
        Err(code) => return code,
    };
    let scenarios = match load_all_fitting(&files, common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    {
        let plain: Vec<&Scenario> = scenarios.iter().map(|(s, _, _)| s).collect();
        if let Err(e) = outputs::output_folders(&plain, None, false) {
            say!("error: {e}");
            return 2;
        }
    }
    for (scenario, stages, estimate) in &scenarios {
        print!("{}", describe(scenario, stages, estimate));
    }
    0
}

/// What `check` prints: experiment, sweep points, the stages of each point, and the memory
/// and work estimate.
fn describe(scenario: &Scenario, stages: &[PlannedStage], estimate: &Estimate) -> String {
    let first = &scenario.points[0];
    let mut text = format!(
        "{}: ok\n  name        {}\n  experiment  {}\n  points      {}{}\n  measures    {}\n",
        scenario.path.display(),
        scenario.name,
        first.experiment.keyword(),
        scenario.points.len(),
        if scenario.swept.is_empty() {
            String::new()
        } else {
            format!(" (sweep over {})", scenario.swept.join(", "))
        },
        first
            .measures
            .iter()
            .map(|m| m.keyword())
            .collect::<Vec<_>>()
            .join(", "),
    );
    // The first moving point's motion, and the range of Γ over the sweep.
    let moving = scenario.points.iter().find(|s| !s.motion.is_static());
    if let Some(crate::scene::Motion::Vibration {
        amplitude,
        frequency,
        direction,
    }) = moving.map(|s| s.motion)
    {
        let first = moving.expect("a moving point");
        let gammas: Vec<f64> = scenario
            .points
            .iter()
            .map(|s| s.motion.peak_acceleration_g(s.scales.g))
            .collect();
        let (lo, hi) = gammas
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), g| {
                (a.min(*g), b.max(*g))
            });
        let axis = ["x", "y", "z"][direction.iter().position(|c| *c == 1.0).unwrap_or(2)];
        let gamma = if scenario.points.len() > 1 {
            format!("Γ = {lo:.3} … {hi:.3} over the sweep")
        } else {
            format!("Γ = {hi:.3}")
        };
        text.push_str(&format!(
            "  motion      vibration along {axis} (first moving point: A = {:.4} d_l, f = \
             {frequency:.4} Hz, f t_g = {:.3}); peak acceleration {gamma}\n",
            amplitude / first.scales.d_l,
            frequency * first.scales.t_g,
        ));
    }
    // A bed file of several frames: the spheres' own motion (docs/physics.md §16.4).
    if let (Some(crate::scene::BedSpec::File { path, .. }), Some(m)) =
        (&first.bed, crate::pipeline::moving_bed(first))
    {
        text.push_str(&format!(
            "  motion      the frames of {}: {} frames {:.4e} s apart ({:.4e} s), spheres up \
             to {:.3} v_g\n",
            path.display(),
            m.frames,
            m.interval,
            m.duration,
            m.max_speed / first.scales.v_g,
        ));
    }
    let mut names: Vec<&str> = Vec::new();
    for s in stages {
        if !names.contains(&s.kind.name()) {
            names.push(s.kind.name());
        }
    }
    text += &format!(
        "  stages      {} per point ({} in all): {}\n",
        names.len(),
        stages.len(),
        names.join(" → ")
    );
    text += &estimate.summary();
    for w in &scenario.warnings {
        text += &format!("  {w}\n");
    }
    text
}

/// `plan DIR`: every scenario's stages, each key marked with the first scenario that
/// lists it (`=NAME`: the same stage, computed once and shared), then the set's totals.
fn plan_folder(dir: &Path, common: &Common) -> i32 {
    let files = match expand(&[dir.to_path_buf()]) {
        Ok((f, _)) => f,
        Err(code) => return code,
    };
    let scenarios = match load_all_fitting(&files, common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let store = Store::new(common.cache_dir());
    if let Err(e) = store.check_root() {
        say!("error: {e}");
        return 2;
    }
    let mut first: std::collections::HashMap<String, String> = std::collections::HashMap::new();
    let (mut listed, mut hits) = (0usize, 0usize);
    let mut work: std::collections::BTreeMap<&str, f64> = std::collections::BTreeMap::new();
    println!(
        "{:<24} {:<6} {:<20} {:<12} {:<6} {:<24} work",
        "scenario", "point", "stage", "key", "cache", "shared"
    );
    for (scenario, stages, estimate) in &scenarios {
        for (stage, e) in stages.iter().zip(&estimate.stages) {
            listed += 1;
            let key = stage.key.hex();
            let shared = match first.get(&key) {
                Some(owner) => format!("={owner}"),
                None => {
                    first.insert(key.clone(), scenario.name.clone());
                    *work.entry(e.work_unit).or_default() += e.work;
                    if store.contains(&stage.key) {
                        hits += 1;
                    }
                    String::new()
                }
            };
            println!(
                "{:<24} {:<6} {:<20} {:<12} {:<6} {:<24} ≤ {} {}",
                scenario.name,
                stage.point(),
                stage.kind.name(),
                stage.key.short(),
                if store.contains(&stage.key) {
                    "hit"
                } else {
                    "miss"
                },
                shared,
                pipeline::estimate::human_count(e.work),
                e.work_unit
            );
        }
    }
    println!(
        "{} scenarios, {listed} stages listed, {} distinct keys ({hits} in the cache)",
        scenarios.len(),
        first.len()
    );
    for (unit, w) in work {
        println!(
            "distinct work ≤ {} {unit} (upper bound)",
            pipeline::estimate::human_count(w)
        );
    }
    0
}

fn plan(file: Option<&Path>, common: &Common) -> i32 {
    if let Some(dir) = file.filter(|f| f.is_dir()) {
        return plan_folder(dir, common);
    }
    let scenario = match load(file, common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let (stages, estimate) = match fits(&scenario, common.allow_large) {
        Ok(f) => f,
        Err(code) => return code,
    };
    let store = Store::new(common.cache_dir());
    if let Err(e) = store.check_root() {
        say!("error: {e}");
        return 2;
    }
    println!(
        "{:<6} {:<22} {:<12} {:<6} {:>9}  work",
        "point", "stage", "key", "cache", "memory"
    );
    for (stage, e) in stages.iter().zip(&estimate.stages) {
        let status = if store.contains(&stage.key) {
            "hit"
        } else {
            "miss"
        };
        println!(
            "{:<6} {:<22} {:<12} {:<6} {:>9}  ≤ {} {}",
            stage.point(),
            stage.kind.name(),
            stage.key.short(),
            status,
            pipeline::estimate::human_bytes(e.bytes),
            pipeline::estimate::human_count(e.work),
            e.work_unit
        );
    }
    println!(
        "memory ≈ {} at peak (process + all outputs + the largest stage)",
        pipeline::estimate::human_bytes(estimate.peak_bytes)
    );
    0
}

/// `run --point`: compute the selected points' stages into the cache (one cluster task).
fn run_points(scenario: &Scenario, common: &Common, points: &[String], threads: usize) -> i32 {
    let points = match slurm::parse_points(points, scenario.points.len()) {
        Ok(p) => p,
        Err(e) => {
            say!("error: {}: {e}", scenario.path.display());
            return 2;
        }
    };
    let progress = Progress::new(common.quiet);
    let store = Store::new(common.cache_dir());
    // The cache is this command's only product: a cache it cannot write fails it, first.
    if let Err(e) = store.check_writable() {
        say!("error: {e}");
        return 2;
    }
    store.remove_dead_temporaries();
    let selection = pipeline::Selection {
        points: Some(points.clone()),
        cached_only: false,
    };
    match pipeline::run_selected(scenario, &selection, &store, &progress) {
        Ok(run) => {
            // What counts is what the cache holds now, whatever went wrong in between.
            let unstored: Vec<String> = run
                .records
                .iter()
                .filter(|r| !store.holds(&r.key))
                .map(|r| match r.point {
                    Some(p) => format!("{} (point {p})", r.stage),
                    None => r.stage.clone(),
                })
                .collect();
            if !unstored.is_empty() {
                progress.end_work();
                say!(
                    "error: {}: point(s) {:?} computed but not stored in the cache {}: {} of \
                     {} stage(s) missing ({}); see the warnings above for the cause",
                    scenario.path.display(),
                    points,
                    store.root().display(),
                    unstored.len(),
                    run.records.len(),
                    unstored.join(", ")
                );
                return 1;
            }
            let ran = run.records.iter().filter(|r| !r.hit).count();
            progress.info(&format!(
                "{}: point(s) {:?} in the cache ({} stage(s) ran, {} cached, {threads} thread(s))",
                scenario.name,
                points,
                ran,
                run.records.len() - ran
            ));
            0
        }
        Err(e) => {
            progress.end_work();
            say!("error: {}: {e}", scenario.path.display());
            1
        }
    }
}

/// `--cached-only` found points without results: name them with their task and its log.
fn report_missing(scenario: &Scenario, missing: &[usize], cluster: &Cluster) {
    let k = cluster.points_per_task.max(1);
    let published = if missing.len() == scenario.points.len() {
        "nothing was published"
    } else {
        "the report holds the others"
    };
    say!(
        "error: {}: {} of {} sweep point(s) have no results in the cache (their task failed or did not run); {published}",
        scenario.path.display(),
        missing.len(),
        scenario.points.len()
    );
    for &point in missing {
        let task = point / k;
        match &cluster.task_logs {
            Some(pattern) => say!(
                "  point {point}: array task {task}, log {}",
                pattern.replace("%a", &task.to_string())
            ),
            None => say!("  point {point}: array task {task}"),
        }
    }
}

/// `plan --slurm`: the submit script, resources from the stage estimates unless given.
fn slurm_script(
    file: &Path,
    common: &Common,
    mut resources: slurm::Resources,
    out: Option<&Path>,
) -> i32 {
    let scenario = match load(Some(file), common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    // Refused like `run` if it cannot fit, before a script is written.
    let (plan, estimate) = match fits(&scenario, common.allow_large) {
        Ok(f) => f,
        Err(code) => return code,
    };
    let (seconds, bytes) = task_estimate(&scenario, &plan, &estimate, resources.points_per_task);
    if resources.time.is_empty() {
        resources.time = slurm::time_limit(seconds);
    }
    if resources.mem.is_empty() {
        resources.mem = slurm::mem_limit(bytes);
        resources.assemble_mem = slurm::mem_limit(estimate.peak_bytes.max(bytes));
    } else {
        resources.assemble_mem = resources.mem.clone();
    }
    let binary = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("percolate"));
    let script = slurm::script(
        &slurm::Job {
            binary: &binary,
            scenario: &absolute(file),
            name: &scenario.name,
            points: scenario.points.len(),
            cache: &absolute(&common.cache_dir()),
            sets: &common.set,
            out: out.map(absolute).as_deref(),
            scale: common.scale,
            scale_bed: common.scale_bed,
        },
        &resources,
    );
    match script {
        Ok(text) => {
            print!("{text}");
            0
        }
        Err(e) => {
            say!("error: {e}");
            2
        }
    }
}

/// Estimated seconds and peak bytes of one array task of `k` points, the largest over the
/// groups: the stage estimates of `check`/`plan` (work in their units, converted to seconds
/// by [`slurm::seconds_per_unit`]; memory as the outputs the task holds plus its largest
/// working set).
fn task_estimate(
    scenario: &Scenario,
    plan: &[PlannedStage],
    estimate: &Estimate,
    k: usize,
) -> (f64, f64) {
    let k = k.max(1);
    let groups = scenario.points.len().div_ceil(k);
    let mut worst = (0.0f64, 0.0f64);
    for g in 0..groups {
        let range = g * k..((g + 1) * k).min(scenario.points.len());
        let (mut seconds, mut outputs, mut working) = (0.0, 0.0, 0.0f64);
        for (stage, e) in plan.iter().zip(&estimate.stages) {
            if stage.points.iter().any(|p| range.contains(p)) {
                seconds += e.work * slurm::seconds_per_unit(e.work_unit);
                outputs += e.output_bytes;
                working = working.max(e.bytes - e.output_bytes);
            }
        }
        worst = (worst.0.max(seconds), worst.1.max(outputs + working));
    }
    worst
}
