//! The pipeline around the stages: plan the stage graph of every sweep point, run each
//! stage through the content-addressed cache, then assemble the run's tables and report.

mod assemble;
pub mod estimate;
pub mod execute;
mod experiments;
pub mod export;
pub mod fault;
pub mod input;
pub mod key;
pub mod progress;
mod provenance;
pub mod publish;
pub mod runner;
pub mod stage;
pub mod store;

pub use assemble::{ReportWriter, RunOutputs, publish_run};
pub use experiments::percolation::{MovingBed, moving_bed};
pub use experiments::plan_scene;
pub use key::StageKey;
pub use progress::Progress;
pub use provenance::{Provenance, shell_quote};
pub use runner::{Runner, StageError, StageRecord};
pub use stage::{ADAPTIVE_REVISION, Plan, PlannedStage, StageKind};
pub use store::Store;

use std::path::PathBuf;

use crate::measure::MeasureOutput;
use crate::scene::Scenario;

/// Options of one run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder (`reports/<name>/` by default).
    pub out_dir: PathBuf,
    /// Cache root.
    pub cache_dir: PathBuf,
}

/// The outputs of one planned stage. They hold nothing that depends on the point that
/// uses them (a cached entry may serve other scenarios' points): the tables are labelled
/// with `points` when the run's tables are assembled.
#[derive(Clone, Debug)]
pub struct StageOutput {
    pub kind: StageKind,
    /// Every sweep point whose results depend on this stage, ascending.
    pub points: Vec<usize>,
    pub key: StageKey,
    pub output: MeasureOutput,
    /// Seconds the stage took when it was computed (the cached value on a hit).
    pub compute_seconds: f64,
}

/// What [`run_stages`] returns: every stage's outputs, the records for `run.json`, and the
/// warnings (e.g. corrupt cache entries that were recomputed).
pub struct StagesRun {
    pub outputs: Vec<StageOutput>,
    pub records: Vec<StageRecord>,
    pub warnings: Vec<String>,
    /// Sweep points without results because a stage was not in the cache (only with
    /// [`Selection::cached_only`]); ascending.
    pub missing: Vec<usize>,
}

/// Plan every sweep point (for `percolate plan` and `check`); shared stages appear once.
pub fn plan(scenario: &Scenario) -> Vec<PlannedStage> {
    Plan::of(&scenario.points).stages
}

/// Which points a run computes, and what it does with a stage the cache lacks.
#[derive(Clone, Debug, Default)]
pub struct Selection {
    /// Only these sweep points (and the stages they need); `None` = every point.
    pub points: Option<Vec<usize>>,
    /// Never compute: a stage the cache lacks is skipped with its dependents, and its points
    /// are reported in [`StagesRun::missing`] (the assembly job of a cluster run).
    pub cached_only: bool,
}

/// Run every stage of every point (cached), returning their outputs and the stage records.
pub fn run_stages(
    scenario: &Scenario,
    store: &Store,
    progress: &Progress,
) -> Result<StagesRun, StageError> {
    run_selected(scenario, &Selection::default(), store, progress)
}

/// [`run_stages`] for a selection of points, or from the cache only.
pub fn run_selected(
    scenario: &Scenario,
    selection: &Selection,
    store: &Store,
    progress: &Progress,
) -> Result<StagesRun, StageError> {
    let mut runner = Runner::new(store, progress);
    let plan = match &selection.points {
        None => plan(scenario),
        Some(points) => {
            let scenes: Vec<_> = points.iter().map(|&p| scenario.points[p].clone()).collect();
            Plan::of(&scenes).stages
        }
    };
    let mut missing: Vec<usize> = Vec::new();
    let mut absent = vec![false; plan.len()];
    let mut outputs: Vec<StageOutput> = Vec::with_capacity(plan.len());
    // The last stage that reads each stage's outputs: after it, the stage-internal (`raw_`)
    // tables — the engine's v_hor samples and snapshots — are dropped, so a sweep holds them
    // for one point at a time, not for all.
    let mut last_reader: Vec<Option<usize>> = vec![None; plan.len()];
    for (index, planned) in plan.iter().enumerate() {
        for &input in &planned.inputs {
            last_reader[input] = Some(index);
        }
    }
    for (index, planned) in plan.into_iter().enumerate() {
        let PlannedStage {
            kind,
            input,
            key,
            inputs: input_stages,
            points,
        } = planned;
        if selection.cached_only
            && (input_stages.iter().any(|&i| absent[i]) || !store.contains(&key))
        {
            // Not in the cache (its task failed or never ran): skipped with its dependents.
            absent[index] = true;
            missing.extend(points.iter().copied());
            outputs.push(StageOutput {
                kind,
                points: Vec::new(),
                key,
                output: MeasureOutput::default(),
                compute_seconds: 0.0,
            });
            continue;
        }
        let inputs: Vec<&MeasureOutput> =
            input_stages.iter().map(|&i| &outputs[i].output).collect();
        progress.set_point(points[0], scenario.points.len());
        let (output, compute_seconds) = runner.run(
            kind.name(),
            Some(points[0]),
            key,
            |progress| {
                let mut output = execute::execute(&kind, &input, &inputs, progress)?;
                // The order a cache hit decodes them in (by name), so that a fresh run and a
                // cached one assemble the same report.
                output.tables.sort_by(|a, b| a.0.cmp(&b.0));
                let artifacts = execute::to_artifacts(&output)?;
                Ok((output, artifacts))
            },
            execute::from_artifacts,
        )?;
        outputs.push(StageOutput {
            kind,
            points,
            key,
            output,
            compute_seconds,
        });
        for &input in &input_stages {
            if last_reader[input] == Some(index) {
                outputs[input]
                    .output
                    .tables
                    .retain(|(name, _)| !name.starts_with(assemble::RAW_PREFIX));
            }
        }
    }
    missing.sort_unstable();
    missing.dedup();
    // A point with a missing stage has no results at all: its other stages' outputs are not
    // published for it, so no half of a point appears.
    if !missing.is_empty() {
        for output in &mut outputs {
            output.points.retain(|p| missing.binary_search(p).is_err());
        }
    }
    outputs.retain(|o| !o.points.is_empty());
    Ok(StagesRun {
        outputs,
        records: runner.records,
        warnings: runner.warnings,
        missing,
    })
}
