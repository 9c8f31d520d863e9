//! The study reproduced figure by figure: the report of a folder run,
//! `percolate run scenarios/paper/` → `reports/paper/report.md`.
//!
//! Each scenario of the folder has already been run and published in `ROOT/<name>/`; this
//! module reads only those published tables (`summary.parquet`, `trap_depth.parquet`,
//! `fines.parquet`, …), never the cache or the engine, and writes the figures numbered as
//! the study numbers them (docs/physics.md §15) ([`figures`]), the study's λ fit beside ours ([`fit`]), the agreement
//! table of the study's statements ([`agreement`]), the run time and the versions.
//! A scenario is recognised by its name: `figNN-…` is figure NN, `…-adaptive` its run with
//! the adaptive integrator, `figSn-…` supplementary figure Sn ([`supplementary`]: the
//! statements against a parameter the study does not give). A folder without such names
//! gets an index of its scenarios.

mod agreement;
mod figures;
pub mod fit;
mod lammps;
mod mechanism;
mod out;
mod parameters;
mod supplementary;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::scene::{Experiment, Integrator, Scenario};
use crate::tables::{ColumnData, Table, read_parquet};

/// What the command line hands over after a folder run.
pub struct FolderRun<'a> {
    /// `reports/<folder>/`: the scenarios' folders are below it.
    pub root: &'a Path,
    /// Every scenario whose outputs were published, with its folder.
    pub scenarios: &'a [(&'a Scenario, PathBuf)],
    /// Scenarios that failed (their figures are missing).
    pub failed: usize,
    /// Wall time of the whole folder run, s.
    pub wall_s: f64,
    pub threads: usize,
    /// `--scale F` (None = the files' own counts).
    pub scale: Option<f64>,
    pub scale_bed: bool,
    pub command: Vec<String>,
}

/// One published scenario: its figure number, scheme and tables.
pub(crate) struct Run<'a> {
    pub scenario: &'a Scenario,
    pub fig: Option<u32>,
    /// `figSn-…`: supplementary figure n.
    pub supplement: Option<u32>,
    pub adaptive: bool,
    pub dir: PathBuf,
    pub summary: Table,
}

impl Run<'_> {
    /// A numeric summary column as floats (counts too; null → NaN); NaNs if absent.
    pub fn col(&self, name: &str) -> Vec<f64> {
        numeric(&self.summary, name).unwrap_or_else(|| vec![f64::NAN; self.summary.len()])
    }

    /// A text summary column (empty strings if absent).
    pub fn strs(&self, name: &str) -> Vec<String> {
        match self.summary.column(name).map(|c| &c.data) {
            Some(ColumnData::Str(v)) => v.clone(),
            _ => vec![String::new(); self.summary.len()],
        }
    }

    /// Another published table of this scenario, if it wrote one.
    pub fn table(&self, file: &str) -> Option<Table> {
        let path = self.dir.join(file);
        path.exists().then(|| read_parquet(&path).ok()).flatten()
    }

    /// The fine count of point `p` (after `--scale`).
    pub fn count(&self, p: usize) -> f64 {
        match self.scenario.points.get(p).map(|s| &s.experiment) {
            Some(Experiment::Percolation { count, .. }) => *count as f64,
            _ => f64::NAN,
        }
    }

    /// The integrator's name, as the scenario declares it.
    pub fn scheme(&self) -> &'static str {
        match self
            .scenario
            .points
            .first()
            .and_then(|s| s.experiment.integrator())
        {
            Some(Integrator::Synchronized) => "synchronized",
            Some(Integrator::Standard) => "standard",
            Some(Integrator::Adaptive { .. }) => "adaptive",
            None => "1-D solver",
        }
    }
}

/// A numeric column of any stored kind as f64 (null → NaN; the report's reading).
pub(crate) fn numeric(table: &Table, name: &str) -> Option<Vec<f64>> {
    crate::report::context::numbers(table, name)
}

/// `fig06-…-adaptive` → (Some(6), None, true); `figS2-…` → (None, Some(2), false).
fn figure_of(name: &str) -> (Option<u32>, Option<u32>, bool) {
    let fig = name
        .strip_prefix("fig")
        .and_then(|r| r.get(..2))
        .and_then(|d| d.parse().ok());
    let supplement = name
        .strip_prefix("figS")
        .and_then(|r| r.split('-').next())
        .and_then(|d| d.parse().ok());
    (fig, supplement, name.ends_with("-adaptive"))
}

/// All published runs, by figure.
pub(crate) struct Data<'a> {
    pub runs: Vec<Run<'a>>,
}

impl Data<'_> {
    /// The run of figure `fig` with the study's scheme (`adaptive` false) or the adaptive one.
    pub fn fig(&self, fig: u32, adaptive: bool) -> Option<&Run<'_>> {
        self.runs
            .iter()
            .find(|r| r.fig == Some(fig) && r.adaptive == adaptive)
    }
}

/// Writes `ROOT/report.md` and its figures; returns the report's path.
pub fn write_report(run: &FolderRun) -> Result<PathBuf, String> {
    let mut runs = Vec::new();
    for (scenario, dir) in run.scenarios {
        let summary = read_parquet(&dir.join("summary.parquet")).map_err(|e| e.to_string())?;
        let (fig, supplement, adaptive) = figure_of(&scenario.name);
        runs.push(Run {
            scenario,
            fig,
            supplement,
            adaptive,
            dir: dir.clone(),
            summary,
        });
    }
    let data = Data { runs };
    let mut md = String::new();
    let folder = run
        .root
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    if data
        .runs
        .iter()
        .all(|r| r.fig.is_none() && r.supplement.is_none())
    {
        writeln!(md, "# {folder}\n\nScenarios of this folder run:\n").ok();
        for r in &data.runs {
            let rel = r.dir.strip_prefix(run.root).unwrap_or(&r.dir);
            writeln!(md, "- [{}]({}/report.md)", r.scenario.name, rel.display()).ok();
        }
    } else {
        intro(
            &mut md,
            run,
            data.runs.iter().any(|r| r.supplement.is_some()),
        );
        // The summary opens the report, right under its title.
        let rows = agreement::rows(&data);
        let title_end = md.find("\n\n").map_or(md.len(), |i| i + 2);
        md.insert_str(title_end, &agreement::summary(&rows, &data));
        let mut out = out::Out {
            root: run.root,
            md: &mut md,
            files: Vec::new(),
        };
        figures::write_all(&data, &mut out)?;
        mechanism::write(&data, &mut out)?;
        let mut figs = out.files;
        // The appendices: the clauses (A), the supplementary figures (B), run time and
        // versions (C), λ of every point (D).
        let mut clauses = String::new();
        let mut supplements = String::new();
        let mut out = out::Out {
            root: run.root,
            md: &mut supplements,
            files: Vec::new(),
        };
        supplementary::write_all(&data, &mut out)?;
        figs.extend(out.files);
        let mut lambda_table = String::new();
        lambda_fit_section(&data, &mut md, &mut lambda_table);
        lammps::section(&mut md);
        agreement::section(&rows, &data, &mut md, &mut clauses);
        parameters::section(&data, &mut md);
        let bed_lambda = fig08_lambda_within(&data).and_then(|within| {
            agreement::realisation(&data, 24.0, 0.01, "lambda_dl", |r, q| {
                r.col("lambda_dl")[q] / r.col("trapped_below")[q].sqrt()
            })
            .map(|(sd, _)| (sd, within))
        });
        md.push_str(&supplementary::chart(&data, bed_lambda));
        md.push_str(&clauses);
        md.push_str(&supplements);
        timing_section(&data, run, &figs, &mut md);
        md.push_str(&lambda_table);
    }
    let path = run.root.join("report.md");
    crate::tables::write_atomic(&path, md.as_bytes()).map_err(|e| e.to_string())?;
    Ok(path)
}

fn intro(md: &mut String, run: &FolderRun, supplements: bool) {
    md.push_str(
        "# The study reproduced, figure by figure\n\n\
         Zhang, Zhang, Ottino, Umbanhowar & Lueptow, *Percolation of a cohesive fine particle \
         in a static bed*, arXiv:2605.19845 (2026) — \"the study\". Single cohesive fine \
         spheres (d_f = d_l/7, glass, ρ = 2500 kg/m³, E = 10 MPa, ν = 0.17, e_n = 0.8 unless \
         a figure varies them) fall from rest under gravity through a frozen random packing of \
         large spheres (16 × 16 × 32 d_l, periodic in x and y, solid fraction 0.6, open bottom) \
         and stop where cohesion (DMT, Bond number Bo = pull-off force / weight) and friction \
         (sliding μ, rolling μ_r = 0.5) hold them. Fines do not interact; each point releases \
         10⁴ of them at random x, y just above the bed and runs for 500 t_g (t_g = √(d_l/g)). \
         Depths are in d_l, z = 0 at the bed top, z0 = −2 d_l; λ is the trapping distance \
         below z0 (censored maximum likelihood with the exits, docs/physics.md §11.2), SE = λ/√n \
         with n the fines trapped below z0. Every figure is drawn from the tables in the \
         scenario folders beside this file. Figure n is the study's Fig. n. Figures 1 and 19, \
         which the study draws by hand (the bed, and a fine held between two spheres), are \
         drawn here from the runs: the bed every percolation figure shares, and measured \
         double-contact traps.",
    );
    if supplements {
        md.push_str(
            " Supplementary figures S1–S7 (appendix B) vary the contact parameters the study \
             does not give (rolling stiffness and damping, tangential damping, twisting \
             stiffness, the reading of the normal dashpot), its time step and its rolling \
             friction.",
        );
    }
    md.push_str("\n\n");
    if let Some(f) = run.scale {
        let _ = writeln!(
            md,
            "**Quick run at `--scale {f}`{}**: every fine count is multiplied by {f}, so the \
             statistical errors are about {:.1}× the study-size ones and statements may not \
             be resolved; the numbers below are not the reproduction.\n",
            if run.scale_bed {
                " with a shrunk bed (`--scale-bed`)"
            } else {
                ""
            },
            1.0 / f.sqrt()
        );
    }
    if run.failed > 0 {
        let _ = writeln!(
            md,
            "**{} scenario(s) failed**; their figures and rows are missing (see the run's \
             errors).\n",
            run.failed
        );
    }
}

/// The within-run SE of λ at Bo 24, μ 0.01 in figure 8's run (the point of statement 2).
fn fig08_lambda_within(data: &Data) -> Option<f64> {
    let run = data.fig(8, false)?;
    let (bo, mu) = (run.col("Bo"), run.col("mu"));
    let p = (0..bo.len()).find(|&p| bo[p] == 24.0 && mu[p] == 0.01)?;
    Some(run.col("lambda_dl")[p] / run.col("trapped_below")[p].sqrt())
}

/// A short label of a percolation point, e.g. `Bo 8, μ 0.1`.
pub(crate) fn label(run: &Run, p: usize) -> String {
    let mut parts = Vec::new();
    for (col, name) in [("Bo", "Bo"), ("mu", "μ"), ("e_n", "e_n")] {
        if run.scenario.swept.iter().any(|s| s == col) {
            parts.push(format!("{name} {}", fmt(run.col(col)[p])));
        }
    }
    if run.scenario.swept.iter().any(|s| s == "E") {
        parts.push(format!("E {} MPa", fmt(run.col("E")[p] / 1e6)));
    }
    if run.scenario.swept.iter().any(|s| s == "law") {
        parts.push(run.strs("law")[p].clone());
    }
    parts.extend(supplementary::label_part(run, p));
    parts.join(", ")
}

/// A number in 3 significant digits with a typographic minus (— for NaN).
pub(crate) fn fmt(x: f64) -> String {
    if x.is_finite() {
        let text = crate::tables::format_significant(x, 3);
        match text.strip_prefix('-') {
            Some(rest) => format!("−{rest}"),
            None => text,
        }
    } else {
        "—".to_string()
    }
}

/// The study's least-squares λ (from the trap-depth PDF) of every point of `run`, by point.
pub(crate) fn ls_lambda(run: &Run) -> Vec<Option<f64>> {
    let n = run.summary.len();
    let Some(table) = run.table("trap_depth.parquet") else {
        return vec![None; n];
    };
    let (Some(point), Some(z), Some(pdf)) = (
        numeric(&table, "point"),
        numeric(&table, "z_dl"),
        numeric(&table, "pdf"),
    ) else {
        return vec![None; n];
    };
    (0..n)
        .map(|p| {
            let z0 = run.scenario.points[p].z0_dl();
            let bins: Vec<(f64, f64)> = (0..point.len())
                .filter(|&k| point[k] as usize == p)
                .map(|k| (z0 - z[k], pdf[k]))
                .collect();
            fit::exponential_ls(&bins)
        })
        .collect()
}

/// The study's λ fit beside ours for every distinct percolation point of the set.
/// The λ fit comparison: its summary (main text) and its per-point table (appendix).
fn lambda_fit_section(data: &Data, main: &mut String, appendix: &mut String) {
    main.push_str(
        "## λ: the study's fit against the censored maximum likelihood\n\n\
         The study fits an exponential to the PDF of trap depths below z0. We fit \
         `A e^{−s/λ}` to the same histogram (`trap_depth.parquet`, 40 bins from z0 to the bed \
         bottom, equal weights, least squares; `src/paper/fit.rs`) and compare with our \
         primary estimator, the censored maximum likelihood, which also counts the fines that \
         left through the bottom or were still moving. Δ = d_l/λ_fit − d_l/λ_MLE, in units of \
         the MLE's SE. Every point is listed in appendix D (a point shared by several \
         figures once).\n",
    );
    let md = appendix;
    md.push_str(
        "## Appendix D. λ of every point, the study's fit beside the censored MLE\n\n\
         | figure | point | scheme | n | d_l/λ (MLE) ± SE | d_l/λ (LS fit) | Δ | Δ/SE |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let mut seen = std::collections::HashSet::new();
    let mut ratios: Vec<f64> = Vec::new();
    let mut rel: Vec<f64> = Vec::new();
    for run in &data.runs {
        if run.summary.column("inv_lambda").is_none() {
            continue;
        }
        let ls = ls_lambda(run);
        let (inv, err, n) = (
            run.col("inv_lambda"),
            run.col("inv_lambda_err"),
            run.col("trapped_below"),
        );
        for p in 0..run.summary.len() {
            let id = format!("{} {}", run.scheme(), point_identity(run, p));
            if !seen.insert(id) {
                continue;
            }
            let fit_inv = ls[p].map_or(f64::NAN, |l| 1.0 / l);
            let delta = fit_inv - inv[p];
            let ratio = delta / err[p];
            if ratio.is_finite() && n[p] >= 100.0 {
                ratios.push(ratio);
                rel.push(delta / inv[p]);
            }
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} ± {} | {} | {} | {} |",
                match (run.fig, run.supplement) {
                    (Some(f), _) => f.to_string(),
                    (None, Some(s)) => format!("S{s}"),
                    (None, None) => String::from("—"),
                },
                label(run, p),
                run.scheme(),
                n[p],
                fmt(inv[p]),
                fmt(err[p]),
                fmt(fit_inv),
                fmt(delta),
                fmt(ratio)
            );
        }
    }
    if !ratios.is_empty() {
        let mut abs: Vec<f64> = ratios.iter().map(|r| r.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let mut arel: Vec<f64> = rel.iter().map(|r| r.abs()).collect();
        arel.sort_by(f64::total_cmp);
        let _ = writeln!(
            main,
            "\nOver the {} points with n ≥ 100: the median |Δ| is {} SE ({} % of d_l/λ), the \
             largest {} SE ({} %); the fit is higher at {} of them. The choice of estimator \
             moves d_l/λ by more than 2 SE at {} points.\n",
            abs.len(),
            fmt(abs[abs.len() / 2]),
            fmt(100.0 * arel[arel.len() / 2]),
            fmt(abs[abs.len() - 1]),
            fmt(100.0 * arel[arel.len() - 1]),
            ratios.iter().filter(|r| **r > 0.0).count(),
            abs.iter().filter(|r| **r > 2.0).count()
        );
    }
}

/// The physics of point `p` without names (the same point in two figures is one text).
fn point_identity(run: &Run, p: usize) -> String {
    ["Bo", "mu", "e_n", "E"]
        .iter()
        .map(|c| format!("{:e}", run.col(c)[p]))
        .chain(std::iter::once(run.strs("law")[p].clone()))
        .chain(std::iter::once(supplementary::identity(run, p)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// From a scenario's `run.json`: seconds computed in this run, cache hits, stages, and the
/// recorded compute cost of every stage by key (this run's on a miss, the cache entry's on a
/// hit), so that shared stages count once across the set.
fn stage_seconds(dir: &Path) -> (f64, usize, usize, BTreeMap<String, f64>) {
    let mut costs = BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(dir.join("run.json")) else {
        return (0.0, 0, 0, costs);
    };
    let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) else {
        return (0.0, 0, 0, costs);
    };
    let stages = json["stages"].as_array().cloned().unwrap_or_default();
    // `+ 0.0`: an empty f64 sum is −0.0, printed "-0.0".
    let computed: f64 = stages
        .iter()
        .filter(|s| s["hit"] == false)
        .filter_map(|s| s["seconds"].as_f64())
        .sum::<f64>()
        + 0.0;
    let hits = stages.iter().filter(|s| s["hit"] == true).count();
    for s in &stages {
        if let (Some(key), Some(cost)) = (s["key"].as_str(), s["compute_seconds"].as_f64()) {
            costs.insert(key.to_string(), cost);
        }
    }
    (computed, hits, stages.len(), costs)
}

/// Peak resident memory of this process (VmHWM of /proc/self/status), bytes.
fn peak_memory() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

fn timing_section(data: &Data, run: &FolderRun, figs: &[String], md: &mut String) {
    let _ = write!(
        md,
        "## Appendix C. Run time and versions\n\n\
         This report: {} scenarios, {} figure files, written by `{}` in {:.0} s of wall time on \
         {} thread(s){}; peak resident memory {}.\n\n\
         | scenario | blake3 of the file (first 12) | points | stages | cache hits | computed in this run (s) |\n|---|---|---|---|---|---|\n",
        data.runs.len(),
        figs.len(),
        run.command
            .iter()
            .map(|w| crate::pipeline::shell_quote(w))
            .collect::<Vec<_>>()
            .join(" "),
        run.wall_s,
        run.threads,
        run.scale
            .map_or(String::new(), |f| format!(", --scale {f}")),
        peak_memory().map_or("—".into(), crate::pipeline::estimate::human_bytes),
    );
    let mut total = 0.0;
    let mut costs: BTreeMap<String, f64> = BTreeMap::new();
    for r in &data.runs {
        let (s, hits, n, c) = stage_seconds(&r.dir);
        total += s;
        costs.extend(c);
        let _ = writeln!(
            md,
            "| {} | `{}` | {} | {n} | {hits} | {s:.1} |",
            r.scenario.name,
            &blake3::hash(r.scenario.source.as_bytes()).to_hex()[..12],
            r.summary.len()
        );
    }
    let _ = writeln!(
        md,
        "\nStage time computed in this run: {total:.0} s (a stage shared by several scenarios \
         is computed once, by the first scenario that needs it, and is a cache hit for the \
         others; a rerun after editing one scenario recomputes only that scenario's new \
         stages).\n"
    );
    if !costs.is_empty() {
        let cost: f64 = costs.values().sum();
        let _ = writeln!(
            md,
            "What the results cost: {cost:.0} s ({:.1} h) of stage time over the {} distinct \
             stages of the set, each counted once, as recorded when it was computed (in this \
             run or in the earlier one that filled the cache; the wall time of each stage on \
             that run's threads).\n",
            cost / 3600.0,
            costs.len(),
        );
    }
    let mut schemes: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for r in &data.runs {
        schemes
            .entry(r.scheme())
            .or_default()
            .push(&r.scenario.name);
    }
    md.push_str("Schemes used (docs/physics.md §7):\n\n");
    for (scheme, names) in &schemes {
        let what = match *scheme {
            "synchronized" => "the study's synchronized velocity Verlet (§7.2), fixed dt = 0.1 t_c",
            "adaptive" => "percolate's adaptive integrator (default tolerance 1e-4 per impact)",
            "standard" => "LAMMPS velocity Verlet (§7.1)",
            _ => "the 1-D normal-collision solver (§12)",
        };
        let _ = writeln!(md, "- {scheme}: {what} — {}", names.join(", "));
    }
    use crate::pipeline::StageKind as K;
    let versions = [
        K::Bed,
        K::Percolation,
        K::Pair,
        K::Restitution,
        K::CriticalVelocity,
        K::ForceCurve,
    ]
    .iter()
    .map(|k| format!("{} v{}", k.name(), k.version()))
    .collect::<Vec<_>>()
    .join(", ");
    let _ = writeln!(
        md,
        "\nStage code versions: {versions}, measurements v{}, adaptive scheme r{}. percolate {}{}.\n",
        K::PercolationMeasure(crate::scene::Measure::new("collisions", Vec::new())).version(),
        crate::pipeline::ADAPTIVE_REVISION,
        crate::report::provenance::version(),
        crate::report::provenance::git_commit().map_or(String::new(), |c| format!(", commit {c}"))
    );
}
