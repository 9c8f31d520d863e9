//! Memory and work of every planned stage, estimated from the scene alone, before any work:
//! `check` and `plan` print them, and a scenario whose estimate exceeds the machine's memory
//! is refused with the estimate and the input that drives it.
//!
//! Memory counts what each stage holds at its peak: the arrays sized by the inputs (fines,
//! bins, snapshots, bed spheres, neighbour-grid cells, trajectory rows, overlaps, speeds) at
//! the byte sizes of their element types, plus a per-fine rate for the records whose number
//! the physics decides (collision events, v_hor samples; the rates are stated below and are
//! typical, not bounds). A run keeps every stage's published tables until the report is
//! written, so the peak of a run is a process baseline plus the sum of all outputs plus the
//! largest working set; [`BASELINE_BYTES`] gives the measurements it was compared with.
//!
//! Work is the number of the stage's elementary steps, an upper bound (free flight and
//! retirement of fines skip most of the percolation steps).

use crate::bed::checks::generated_count;
use crate::measure;
use crate::scene::{BedSpec, Experiment, Integrator, Scenario, Scene};

use super::stage::{PlannedStage, StageKind};

/// Bytes held per fine by the engine and the final-state table: the fine's record and
/// output slot (≈ 200 B), the `fines` table (≈ 10 columns) and its Parquet encoding.
const FINE_BYTES: f64 = 400.0;
/// The per-measurement sizes (events, samples, snapshots, histogram bins) are each
/// measurement's own ([`crate::measure::Observed::raw_bytes`], `stage_bytes`).
/// The process itself: binary, thread stacks, allocator, Parquet writers, report. Measured
/// maximum resident set of `percolate run` (2 threads): the quickstart 31.6 MB (estimate
/// with this baseline 41 MB); the quickstart with 10 000 fines, `horizontal_velocity`,
/// `trapping_probability` and three `positions` snapshots 500 MB (estimate 0.6 GB).
const BASELINE_BYTES: f64 = 32.0 * 1024.0 * 1024.0;
/// Bytes per bed sphere during growth: positions, velocities, forces (FIRE), the Verlet list
/// (≈ 10 pairs of 8 B), the cell list and the output table.
const GROWTH_SPHERE_BYTES: f64 = 512.0;
/// Bytes per loaded bed sphere: the parsed row, the bed and the cell list of the overlap check.
const LOADED_SPHERE_BYTES: f64 = 256.0;
/// Bytes per published bed sphere (the `bed` table: x, y, z, diameter).
const BED_TABLE_SPHERE_BYTES: f64 = 32.0;
/// Bytes per neighbour-grid cell (start index, clearance floor, ≈ 2.5 candidates of 4 B) and
/// per periodic sphere image (40 B, ≈ 1.5 images per sphere): `crate::engine::grid`.
const GRID_CELL_BYTES: f64 = 24.0;
const GRID_IMAGE_BYTES: f64 = 60.0;
/// Bytes per trajectory row of the pair experiment (record and 13-column table row). The
/// engine keeps one row every 10 steps in contact and every 50 in flight, for two
/// geometries, and stops once the fine rests or falls away: one row per
/// [`TRAJECTORY_STEPS_PER_ROW`] steps of `until` is typical (a run that stays in contact to
/// `until` keeps up to five times more).
const TRAJECTORY_ROW_BYTES: f64 = 128.0;
const TRAJECTORY_STEPS_PER_ROW: f64 = 50.0;
/// Bytes per sample of a force curve or speed of a restitution table (2 rows per overlap).
const CURVE_SAMPLE_BYTES: f64 = 128.0;
/// Fixed overhead per stage (its output's scalars, names, small tables).
const STAGE_BYTES: f64 = 64.0 * 1024.0;
/// Bytes per CSV row of a bed file, lower bound (the shortest row `0,0,0,1` is 8 bytes), to
/// bound its sphere count from its size before reading it.
const MIN_CSV_ROW_BYTES: f64 = 8.0;

/// The estimate of one planned stage.
#[derive(Clone, Debug, PartialEq)]
pub struct StageEstimate {
    pub point: usize,
    pub stage: &'static str,
    /// Peak memory while the stage runs, bytes.
    pub bytes: f64,
    /// Memory its published outputs keep until the report is written, bytes.
    pub output_bytes: f64,
    /// Elementary steps (upper bound), in `work_unit`.
    pub work: f64,
    pub work_unit: &'static str,
    /// The inputs that size it, e.g. `count = 1000 fines × 1 snapshot`.
    pub drivers: String,
    /// The keys (or measures) of those inputs, the one driving it most first.
    pub keys: &'static [&'static str],
    /// Time steps of one fine or geometry, until/dt (0 for stages without steps).
    pub steps_each: f64,
    /// Upper bound of the adaptive integrator's impact sub-steps, all fines (0 for the
    /// fixed-step schemes): every fine in an impact for all of `until`, at √(3/tolerance)
    /// sub-steps per contact time (`crate::engine::step::ImpactSteps::for_tolerance`).
    pub substeps: f64,
}

/// Bounds past which `check`, `plan` and `run` refuse a scenario unless `--allow-large`
/// is given: each is days of work or gigabytes of files, far past every reference
/// scenario (the largest: 6.5e11 fine steps, 1.1e13 sub-steps, tens of MB of tables),
/// and what a mistyped unit or exponent (`dt = 1e-12 t_c`) produces.
///
/// Steps of one fine (or one pair geometry): 10^10 is 10^9 contact times at 0.1 t_c.
pub const MAX_STEPS_EACH: f64 = 1e10;
/// Fine steps of a run: 10^14 at ≈ 6 ns each is about a week of one core.
pub const MAX_FINE_STEPS: f64 = 1e14;
/// Adaptive impact sub-steps of a run (an upper bound, see [`StageEstimate::substeps`]).
pub const MAX_SUBSTEPS: f64 = 1e15;
/// Bytes of the tables a run publishes.
pub const MAX_OUTPUT_BYTES: f64 = 4e9;
/// The command-line flag that lifts these bounds.
pub const ALLOW_LARGE_FLAG: &str = "--allow-large";

/// The estimate of a scenario's whole run.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub stages: Vec<StageEstimate>,
    /// The process baseline, plus the sum of all outputs and the largest working set, bytes.
    pub peak_bytes: f64,
    /// Index (in `stages`) of the stage with the largest working set.
    pub largest: Option<usize>,
}

/// Estimates every stage of `plan` (the stages of `scenario`, see [`super::plan`]).
pub fn estimate(scenario: &Scenario, plan: &[PlannedStage]) -> Estimate {
    let stages: Vec<StageEstimate> = plan
        .iter()
        .map(|p| stage(&p.kind, &scenario.points[p.point()]))
        .collect();
    let outputs: f64 = stages.iter().map(|s| s.output_bytes).sum();
    let largest = stages
        .iter()
        .enumerate()
        .max_by(|a, b| (a.1.bytes - a.1.output_bytes).total_cmp(&(b.1.bytes - b.1.output_bytes)))
        .map(|(i, _)| i);
    let working = largest.map_or(0.0, |i| stages[i].bytes - stages[i].output_bytes);
    Estimate {
        stages,
        peak_bytes: BASELINE_BYTES + outputs + working,
        largest,
    }
}

/// Bed spheres of a scene: the generator's count, or a bound from the file's size.
fn bed_spheres(scene: &Scene) -> (f64, String) {
    match &scene.bed {
        Some(BedSpec::Generate {
            box_size,
            solid_fraction,
        }) => {
            let n = generated_count(*box_size, *solid_fraction, scene.large.diameter).max(0.0);
            (n, format!("{n} bed spheres"))
        }
        Some(BedSpec::File { path, .. }) => {
            let size = std::fs::metadata(path).map_or(0, |m| m.len()) as f64;
            let n = (size / MIN_CSV_ROW_BYTES).ceil();
            (n, format!("≤ {n} spheres from a {size} B bed file"))
        }
        None => (0.0, String::new()),
    }
}

/// Neighbour-grid cells of the percolation engine (`crate::engine::grid::BedGrid`): cells
/// of `max(d_f, d_l/4)` over the box, z extended by the reach.
fn grid_cells(scene: &Scene) -> f64 {
    let box_size = match &scene.bed {
        Some(BedSpec::Generate { box_size, .. } | BedSpec::File { box_size, .. }) => *box_size,
        None => return 0.0,
    };
    let target = scene.fine.diameter.max(0.25 * scene.large.diameter);
    let along = |l: f64| (l / target).ceil().max(1.0);
    along(box_size[0]) * along(box_size[1]) * (along(box_size[2]) + 4.0)
}

/// The estimate of one stage of one scene.
pub fn stage(kind: &StageKind, scene: &Scene) -> StageEstimate {
    let mut e = StageEstimate {
        point: scene.point,
        stage: kind.name(),
        bytes: STAGE_BYTES,
        output_bytes: STAGE_BYTES,
        work: 1.0,
        work_unit: "steps",
        drivers: String::new(),
        keys: &[],
        steps_each: 0.0,
        substeps: 0.0,
    };
    match kind {
        StageKind::Bed => {
            let (n, drivers) = bed_spheres(scene);
            let generated = matches!(scene.bed, Some(BedSpec::Generate { .. }));
            let per = if generated {
                GROWTH_SPHERE_BYTES
            } else {
                LOADED_SPHERE_BYTES
            };
            e.output_bytes += n * BED_TABLE_SPHERE_BYTES;
            e.bytes = e.output_bytes + n * per;
            // Growth: ≈ 35 stages of φ, each a relaxation over all spheres.
            e.work = if generated { 35.0 * n } else { n };
            e.work_unit = if generated {
                "sphere relaxations"
            } else {
                "spheres read"
            };
            e.drivers = drivers;
            e.keys = if generated {
                &["box", "solid_fraction", "diameter"]
            } else {
                &["from", "box"]
            };
        }
        StageKind::Percolation => {
            let Experiment::Percolation {
                count,
                until,
                dt,
                integrator,
                ..
            } = scene.experiment
            else {
                return e;
            };
            let fines = count as f64;
            let recording = super::experiments::percolation::recording(scene);
            let snapshots = recording
                .positions
                .as_ref()
                .map_or(0.0, |r| r.times.len() as f64);
            let height_dl = match &scene.bed {
                Some(BedSpec::Generate { box_size, .. } | BedSpec::File { box_size, .. }) => {
                    box_size[2] / scene.large.diameter
                }
                None => 0.0,
            };
            // Published and kept until the report: the final states and the recorded tables
            // the measurements publish (the collision events); stage-internal, dropped once
            // the measurements read them: snapshots, samples.
            let (published, raw) = recording.raw_bytes(fines, height_dl);
            let out = fines * FINE_BYTES + published;
            let (spheres, _) = bed_spheres(scene);
            let grid = grid_cells(scene) * GRID_CELL_BYTES + spheres * GRID_IMAGE_BYTES;
            e.output_bytes += out;
            // The engine gathers every fine's records, then the tables copy them.
            e.bytes = e.output_bytes + out + raw + grid;
            let steps = (until / dt).ceil();
            e.work = fines * steps;
            e.work_unit = "fine steps";
            e.steps_each = steps;
            e.substeps = fines * impact_substeps(scene, until, integrator);
            e.keys = if snapshots > 0.0 {
                &["positions", "count", "until"]
            } else {
                &["count", "until", "dt"]
            };
            e.drivers = format!(
                "count = {count} fines{}, ≤ {steps} steps each",
                if snapshots > 0.0 {
                    format!(" × {snapshots} snapshots")
                } else {
                    String::new()
                }
            );
        }
        StageKind::PercolationMeasure(m) => {
            let fines = match scene.experiment {
                Experiment::Percolation { count, .. } => count as f64,
                _ => 0.0,
            };
            // Each measurement reads the engine's tables (a column copy per fine) and builds
            // its own.
            let (own, drivers, keys) = match crate::measure::observed_stage_bytes(m, fines) {
                Some(b) => (b.bytes, b.drivers, b.keys),
                None => (0.0, format!("{fines} fines"), &["count"][..]),
            };
            e.keys = keys;
            e.output_bytes += own;
            e.bytes = e.output_bytes + fines * 64.0 + own;
            e.work = fines.max(1.0) + own / crate::measure::BIN_BYTES;
            e.work_unit = "rows";
            e.drivers = drivers;
        }
        StageKind::Pair => {
            if let Experiment::Pair {
                until,
                dt,
                integrator,
                ..
            } = scene.experiment
            {
                let steps = (until / dt).ceil();
                e.steps_each = steps;
                e.substeps = 2.0 * impact_substeps(scene, until, integrator);
                let rows = if scene
                    .measures
                    .iter()
                    .any(|m| m.is(measure::trajectory::ROW.name))
                {
                    2.0 * steps / TRAJECTORY_STEPS_PER_ROW
                } else {
                    0.0
                };
                e.output_bytes += rows * TRAJECTORY_ROW_BYTES;
                e.bytes = 2.0 * e.output_bytes;
                e.work = 2.0 * steps;
                e.drivers = format!("until/dt = {steps} steps, two geometries");
                e.keys = &["until", "dt", "trajectory"];
            }
        }
        StageKind::Restitution => {
            let n = match &scene.experiment {
                Experiment::Collision { speeds } => speeds.len() as f64,
                _ => 0.0,
            };
            e.output_bytes += n * CURVE_SAMPLE_BYTES;
            e.bytes = 2.0 * e.output_bytes;
            e.work = n;
            e.work_unit = "collision solves";
            e.drivers = format!("{n} speeds");
            e.keys = &["speeds"];
        }
        StageKind::ForceCurve => {
            let n = scene
                .measures
                .iter()
                .find(|m| m.is(measure::force_curve::ROW.name))
                .map_or(0.0, |m| measure::force_curve::overlaps(m).len() as f64);
            e.output_bytes += 2.0 * n * CURVE_SAMPLE_BYTES;
            e.bytes = 2.0 * e.output_bytes;
            e.work = 2.0 * n;
            e.work_unit = "force evaluations";
            e.drivers = format!("{n} overlaps");
            e.keys = &["force_curve", "overlaps"];
        }
        StageKind::CriticalVelocity | StageKind::SolverAccuracy => {
            e.work = 100.0;
            e.work_unit = "collision solves";
        }
    }
    e
}

/// Upper bound of one fine's adaptive impact sub-steps over `until`: √(3/tolerance) per
/// contact time scale; 0 for the fixed-step schemes (their steps are the work).
fn impact_substeps(scene: &Scene, until: f64, integrator: Integrator) -> f64 {
    match integrator {
        Integrator::Adaptive { tolerance } => {
            let tau = crate::physics::stability::contact_time_scale(scene);
            let per_contact = crate::engine::step::ImpactSteps::for_tolerance(tolerance).uniform;
            (until / tau).ceil() * per_contact
        }
        _ => 0.0,
    }
}

/// The memory a run may use, bytes, and where the number comes from: the environment
/// variable `PERCOLATE_MEMORY_LIMIT` (see [`parse_size`]: `8GB` = 8·10^9, `8GiB` = 8·2^30),
/// else `MemAvailable` (else `MemTotal`) of `/proc/meminfo`. `None` if neither is known.
pub fn memory_limit() -> Result<Option<(f64, String)>, String> {
    if let Some(v) = std::env::var_os("PERCOLATE_MEMORY_LIMIT") {
        let text = v.to_string_lossy().to_string();
        return parse_size(&text)
            .map(|b| Some((b, "PERCOLATE_MEMORY_LIMIT".to_string())))
            .ok_or_else(|| {
                format!(
                    "PERCOLATE_MEMORY_LIMIT = `{text}` is not a size; write bytes or a number with kB, MB, GB, TB (powers of 1000) or KiB, MiB, GiB, TiB (powers of 1024), e.g. `8GB`"
                )
            });
    }
    let Ok(info) = std::fs::read_to_string("/proc/meminfo") else {
        return Ok(None);
    };
    Ok(meminfo(&info, "MemAvailable")
        .map(|b| (b, "MemAvailable in /proc/meminfo".to_string()))
        .or_else(|| meminfo(&info, "MemTotal").map(|b| (b, "MemTotal in /proc/meminfo".into()))))
}

/// A `/proc/meminfo` field, bytes (the file gives kB).
fn meminfo(info: &str, field: &str) -> Option<f64> {
    info.lines().find_map(|l| {
        let rest = l.strip_prefix(field)?.strip_prefix(':')?;
        let kb: f64 = rest.trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kb * 1024.0)
    })
}

/// `123`, `64kB`, `1.5G`, `2TiB` … → bytes: the one size parser (`PERCOLATE_MEMORY_LIMIT`,
/// `cache gc --max-size`). SI like [`human_bytes`]: k/M/G/T (with or without `B`) are powers
/// of 1000, KiB/MiB/GiB/TiB powers of 1024; case is ignored.
pub fn parse_size(text: &str) -> Option<f64> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let x: f64 = number.parse().ok()?;
    let unit = unit.trim().to_ascii_lowercase();
    let (prefix, binary) = match unit.strip_suffix("ib") {
        Some(p) if !p.is_empty() => (p, true),
        _ => (unit.strip_suffix('b').unwrap_or(&unit), false),
    };
    let power = match prefix {
        "" if !binary => 0,
        "k" => 1,
        "m" => 2,
        "g" => 3,
        "t" => 4,
        _ => return None,
    };
    let base: f64 = if binary { 1024.0 } else { 1000.0 };
    let bytes = x * base.powi(power);
    (bytes.is_finite() && bytes >= 0.0).then_some(bytes)
}

/// `1.5 GB`, `312 kB`: bytes for people (powers of 1000).
pub fn human_bytes(b: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut x = b;
    let mut k = 0;
    while x >= 1000.0 && k + 1 < units.len() {
        x /= 1000.0;
        k += 1;
    }
    if k == 0 {
        format!("{x:.0} {}", units[k])
    } else {
        format!("{x:.1} {}", units[k])
    }
}

/// `3.2e9` style for work counts.
pub fn human_count(x: f64) -> String {
    if x < 1e6 {
        format!("{x:.0}")
    } else {
        format!("{x:.2e}")
    }
}

/// A run refused on its estimate: the message, and the keys of the inputs that drive it, in
/// the order the user should look at them (the CLI points to the first one written).
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    pub message: String,
    pub keys: &'static [&'static str],
}

impl Estimate {
    /// Refuses a run whose peak exceeds `limit` bytes (from `source`), naming the stage and
    /// inputs that drive it and what to change.
    pub fn check_fits(&self, limit: f64, source: &str) -> Result<(), Refusal> {
        if self.peak_bytes <= limit {
            return Ok(());
        }
        let mut biggest: Vec<&StageEstimate> = self.stages.iter().collect();
        biggest.sort_by(|a, b| b.bytes.total_cmp(&a.bytes));
        let named: Vec<String> = biggest
            .iter()
            .take(2)
            .map(|s| {
                format!(
                    "`{}` of point {}: {} ({})",
                    s.stage,
                    s.point,
                    human_bytes(s.bytes),
                    s.drivers
                )
            })
            .collect();
        Err(Refusal {
            keys: biggest.first().map_or(&[][..], |s| s.keys),
            message: format!(
                "the run needs about {} of memory, more than the {} available ({source}); largest stages: {}; reduce what drives them (`count`, `bins`, the number of `positions` snapshots, the bed box or the sweep points), or set PERCOLATE_MEMORY_LIMIT (e.g. `PERCOLATE_MEMORY_LIMIT=64GB`) if more memory is in fact available",
                human_bytes(self.peak_bytes),
                human_bytes(limit),
                named.join("; ")
            ),
        })
    }

    /// Refuses a run past [`MAX_STEPS_EACH`], [`MAX_FINE_STEPS`], [`MAX_SUBSTEPS`] or
    /// [`MAX_OUTPUT_BYTES`], with the estimate, the stage and inputs that drive it, and the
    /// flag that runs it anyway.
    pub fn check_bounds(&self) -> Result<(), Refusal> {
        let refuse = |keys, message| Err(Refusal { message, keys });
        let go_ahead = format!("pass {ALLOW_LARGE_FLAG} to run it anyway");
        let at = |s: &StageEstimate| format!("`{}` of point {}: {}", s.stage, s.point, s.drivers);
        let worst = |f: fn(&StageEstimate) -> f64| {
            self.stages
                .iter()
                .max_by(|a, b| f(a).total_cmp(&f(b)))
                .filter(|s| f(s) > 0.0)
        };
        if let Some(s) = worst(|s| s.steps_each).filter(|s| s.steps_each > MAX_STEPS_EACH) {
            return refuse(
                &["dt", "until"],
                format!(
                    "`until`/`dt` is {} time steps, more than the bound of {} ({}); a `dt` this small is usually a mistyped exponent or unit: use a larger `dt` (e.g. `dt = 0.1 t_c`) or a shorter `until`, or {go_ahead}",
                    human_count(s.steps_each),
                    human_count(MAX_STEPS_EACH),
                    at(s)
                ),
            );
        }
        let fine_steps: f64 = self
            .stages
            .iter()
            .filter(|s| s.work_unit == "fine steps")
            .map(|s| s.work)
            .sum();
        if fine_steps > MAX_FINE_STEPS {
            let s = worst(|s| s.work * f64::from(s.work_unit == "fine steps")).unwrap();
            return refuse(
                &["count", "until", "dt"],
                format!(
                    "the run is about {} fine steps (≈ {:.0} core-hours at 6 ns each), more than the bound of {}; largest: {}; reduce `count`, `until`, the sweep points or raise `dt`, or {go_ahead}",
                    human_count(fine_steps),
                    fine_steps * 6e-9 / 3600.0,
                    human_count(MAX_FINE_STEPS),
                    at(s)
                ),
            );
        }
        let substeps: f64 = self.stages.iter().map(|s| s.substeps).sum();
        if substeps > MAX_SUBSTEPS {
            let s = worst(|s| s.substeps).unwrap();
            return refuse(
                &["tolerance", "integrator", "count", "until"],
                format!(
                    "the adaptive integrator may take up to {} impact sub-steps, more than the bound of {}; largest: {}; the tolerance sets √(3/tolerance) sub-steps per contact: loosen `adaptive(tolerance = …)` (default 1e-4), reduce `count` or `until`, or {go_ahead}",
                    human_count(substeps),
                    human_count(MAX_SUBSTEPS),
                    at(s)
                ),
            );
        }
        let output: f64 = self.stages.iter().map(|s| s.output_bytes).sum();
        if output > MAX_OUTPUT_BYTES {
            let s = worst(|s| s.output_bytes).unwrap();
            return refuse(
                s.keys,
                format!(
                    "the run would write about {} of tables, more than the bound of {}; largest: {} ({}); reduce what drives it (`bins`, `positions` snapshots, `count`, trajectory length), or {go_ahead}",
                    human_bytes(output),
                    human_bytes(MAX_OUTPUT_BYTES),
                    at(s),
                    human_bytes(s.output_bytes)
                ),
            );
        }
        Ok(())
    }

    /// The table `check` and `plan` print: per stage kind (summed over points), memory and work.
    pub fn summary(&self) -> String {
        let mut rows: Vec<(&str, f64, f64, &str, usize)> = Vec::new();
        for s in &self.stages {
            match rows.iter_mut().find(|r| r.0 == s.stage) {
                Some(r) => {
                    r.1 = r.1.max(s.bytes);
                    r.2 += s.work;
                    r.4 += 1;
                }
                None => rows.push((s.stage, s.bytes, s.work, s.work_unit, 1)),
            }
        }
        let mut out = format!(
            "  memory      ≈ {} at peak (process + all outputs + the largest stage)\n",
            human_bytes(self.peak_bytes)
        );
        for (stage, bytes, work, unit, n) in rows {
            out.push_str(&format!(
                "    {stage:<22} {:>9} peak{}, ≤ {} {unit}{}\n",
                human_bytes(bytes),
                if n > 1 { " (largest)" } else { "" },
                human_count(work),
                if n > 1 {
                    format!(" over {n} stages")
                } else {
                    String::new()
                }
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_si_and_binary() {
        assert_eq!(parse_size("123"), Some(123.0));
        assert_eq!(parse_size("64K"), Some(64e3));
        assert_eq!(parse_size("64KiB"), Some(65536.0));
        assert_eq!(parse_size("2 GiB"), Some(2.0 * 1024.0 * 1024.0 * 1024.0));
        assert_eq!(parse_size("2GB"), Some(2e9));
        assert_eq!(parse_size("1.5g"), Some(1.5e9));
        assert_eq!(parse_size("5 parsecs"), None);
        assert_eq!(parse_size("3 ib"), None);
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size("-1"), None);
    }

    #[test]
    fn meminfo_fields_are_kilobytes() {
        let info = "MemTotal:       16318480 kB\nMemFree:  1 kB\nMemAvailable:   9000000 kB\n";
        assert_eq!(meminfo(info, "MemAvailable"), Some(9000000.0 * 1024.0));
        assert_eq!(meminfo(info, "MemTotal"), Some(16318480.0 * 1024.0));
        assert_eq!(meminfo(info, "Nope"), None);
    }
}
