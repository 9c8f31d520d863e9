//! Assemble a run: the summary table (one row per sweep point), the per-measurement tables
//! (all points concatenated), `run.json`, and the report (written by the caller's function,
//! `report::write_report`: the pipeline does not know the report), into a staging folder
//! that is then published as the output folder in one step (see [`super::publish`]).

use serde::Serialize;
use std::path::{Path, PathBuf};

use crate::measure::Scalar;
use crate::scene::{Scenario, VariableValue};
use crate::tables::{self, Table, schema};

use super::StageOutput;
use super::provenance::Provenance;
use super::publish;
use super::runner::StageRecord;

/// Tables whose name starts with this are stage-internal (e.g. the engine's raw v_hor
/// samples): cached, read by measurements, not written to the report folder.
pub const RAW_PREFIX: &str = schema::RAW_PREFIX;

/// Published tables too large to hold combined in memory (one event per collision): written
/// part by part, straight from the stage outputs, and not offered to the report.
pub const STREAMED: &[&str] = &[schema::collisions::TABLE];

/// Everything a run produced, as plain data (the report reads this).
pub struct RunOutputs<'a> {
    pub scenario: &'a Scenario,
    pub stages: &'a [StageOutput],
    pub records: &'a [StageRecord],
    /// One row per sweep point.
    pub summary: Table,
    /// Per-measurement tables with every point's rows, by name, in first-appearance order.
    pub tables: Vec<(String, Table)>,
    /// How the run was invoked (command line, `--set`, threads, warnings), for the report.
    pub provenance: &'a Provenance,
}

#[derive(Serialize)]
struct RunJson<'a> {
    scenario: &'a str,
    stages: &'a [StageRecord],
}

/// What writes a run's report into the staging folder (`report::write_report`); returns
/// the paths it wrote.
pub type ReportWriter<'w> = &'w dyn Fn(&RunOutputs, &Path) -> Result<Vec<PathBuf>, String>;

/// Build the summary and combined tables, then write them, `run.json` and the report
/// (`write_report`, which states `provenance`) into a staging folder and publish it as
/// `out_dir` in one step ([`publish`]): the folder is either wholly the previous run or
/// wholly this one. Returns the paths published.
pub fn publish_run(
    scenario: &Scenario,
    stages: &[StageOutput],
    records: &[StageRecord],
    provenance: &Provenance,
    out_dir: &Path,
    write_report: ReportWriter,
) -> Result<Vec<PathBuf>, String> {
    let layout = Layout::of(scenario, stages);
    let summary = summary_table(scenario, stages, &layout)?;
    let combined = combined_tables(stages, &layout)?;
    let outputs = RunOutputs {
        scenario,
        stages,
        records,
        summary,
        tables: combined,
        provenance,
    };
    publish::publish(out_dir, |staging| {
        let mut written = write_files(&outputs, &layout, staging)?;
        written.extend(write_report(&outputs, staging)?);
        Ok(written)
    })
}

/// Write every table and `run.json` of a run into `dir` (a fresh staging folder).
fn write_files(outputs: &RunOutputs, layout: &Layout, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut written = Vec::new();
    // Every published table, each written from its parts (one per point, or one in all).
    let mut published: Vec<(&str, TableParts)> = vec![(
        schema::summary::TABLE,
        TableParts::Whole(vec![&outputs.summary]),
    )];
    for name in STREAMED {
        let parts = layout.parts(outputs.stages, name);
        if !parts.is_empty() {
            published.push((name, TableParts::Labelled(parts.label, parts.parts)));
        }
    }
    published.extend(
        outputs
            .tables
            .iter()
            .map(|(n, t)| (n.as_str(), TableParts::Whole(vec![t]))),
    );
    for (name, parts) in published {
        let path = dir.join(format!("{name}.parquet"));
        let bytes = match &parts {
            TableParts::Whole(parts) => tables::parquet_bytes_of_parts(parts),
            TableParts::Labelled(label, parts) => {
                tables::parquet_bytes_of_labelled_parts(label, parts)
            }
        }
        .map_err(|e| format!("{}: {e}", path.display()))?;
        publish::write_staged(&path, &bytes)?;
        written.push(path);
    }
    written.extend(super::export::write_exports(
        outputs.scenario,
        &outputs.tables,
        dir,
    )?);
    let run_json = serde_json::to_vec_pretty(&RunJson {
        scenario: &outputs.scenario.name,
        stages: outputs.records,
    })
    .map_err(|e| e.to_string())?;
    let run_path = dir.join("run.json");
    publish::write_staged(&run_path, &run_json)?;
    written.push(run_path);
    Ok(written)
}

/// The rows of one published table: whole tables, or stage tables each labelled with the
/// point (or bed) it belongs to.
enum TableParts<'a> {
    Whole(Vec<&'a Table>),
    Labelled(&'static str, Vec<(u64, &'a Table)>),
}

/// The labelled parts of one table name.
struct LabelledParts<'a> {
    label: &'static str,
    parts: Vec<(u64, &'a Table)>,
}

impl LabelledParts<'_> {
    fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }
}

/// Which stages serve which point, and the index of each distinct bed: the runner's map
/// from (cached, point-free) stage outputs to the run's rows. Built once, linear in the
/// number of (stage, point) pairs.
struct Layout {
    /// For each point, the stages (indices into the outputs) it depends on, in plan order.
    per_point: Vec<Vec<usize>>,
    /// For each stage with shared tables (the bed), its index among them (0, 1, …).
    shared_index: Vec<Option<u64>>,
}

impl Layout {
    fn of(scenario: &Scenario, stages: &[StageOutput]) -> Layout {
        let mut per_point = vec![Vec::new(); scenario.points.len()];
        let mut shared_index = vec![None; stages.len()];
        let mut shared = 0;
        for (index, stage) in stages.iter().enumerate() {
            for &point in &stage.points {
                per_point[point].push(index);
            }
            if stage.kind.shared_tables() {
                shared_index[index] = Some(shared);
                shared += 1;
            }
        }
        Layout {
            per_point,
            shared_index,
        }
    }

    /// The parts of table `name`: per point (ascending), every serving stage's table labelled
    /// with that point; tables of shared stages (the bed) once each, labelled `bed`.
    fn parts<'a>(&self, stages: &'a [StageOutput], name: &str) -> LabelledParts<'a> {
        let find = |stage: &'a StageOutput| {
            stage
                .output
                .tables
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, t)| t)
        };
        let shared: Vec<(u64, &Table)> = stages
            .iter()
            .zip(&self.shared_index)
            .filter_map(|(stage, index)| Some(((*index)?, find(stage)?)))
            .collect();
        if !shared.is_empty() {
            return LabelledParts {
                label: BED_LABEL,
                parts: shared,
            };
        }
        let parts = self
            .per_point
            .iter()
            .enumerate()
            .flat_map(|(point, served)| {
                served
                    .iter()
                    .filter_map(move |&i| Some((point as u64, find(&stages[i])?)))
            })
            .collect();
        LabelledParts {
            label: POINT_LABEL,
            parts,
        }
    }
}

/// The column that says which sweep point a row belongs to.
pub const POINT_LABEL: &str = schema::POINT;
/// The column that says which distinct bed a row of a bed table belongs to (the summary's
/// `bed` column maps each point to it).
pub const BED_LABEL: &str = schema::BED;

/// A scalar as a summary cell: NaN (a result that does not apply) and ±∞ (λ when nothing
/// is trapped) are written as null, as is a result the point does not have.
fn cell(value: Option<&Scalar>) -> Option<f64> {
    match value {
        Some(Scalar::Number(x)) if x.is_finite() => Some(*x),
        _ => None,
    }
}

/// The column type of a summary scalar.
#[derive(Clone, Copy)]
enum ScalarKind {
    Number,
    Count,
    Text,
}

impl ScalarKind {
    fn of(value: &Scalar) -> Self {
        match value {
            Scalar::Number(_) => ScalarKind::Number,
            Scalar::Count(_) => ScalarKind::Count,
            Scalar::Text(_) => ScalarKind::Text,
        }
    }
}

fn summary_table(
    scenario: &Scenario,
    stages: &[StageOutput],
    layout: &Layout,
) -> Result<Table, String> {
    let points = scenario.points.len();
    let mut table = Table::new().u64(POINT_LABEL, (0..points as u64).collect());
    // One column per `let` variable, SI value or canonical model text.
    for (index, name) in scenario.lets.iter().enumerate() {
        let values: Vec<&VariableValue> = scenario
            .points
            .iter()
            .map(|p| &p.variables[index].value)
            .collect();
        if values.iter().all(|v| matches!(v, VariableValue::Number(_))) {
            let numbers = values
                .iter()
                .map(|v| match v {
                    VariableValue::Number(x) => *x,
                    VariableValue::Text(_) => unreachable!(),
                })
                .collect();
            table = table.f64(name, numbers);
        } else {
            let texts = values
                .iter()
                .map(|v| match v {
                    VariableValue::Number(x) => format!("{x}"),
                    VariableValue::Text(t) => t.clone(),
                })
                .collect();
            table = table.string(name, texts);
        }
    }
    // The distinct bed each point runs on (a key into the bed tables); null for a point
    // without results (`--cached-only` with stages missing), which no bed table row serves.
    if layout.shared_index.iter().any(Option::is_some) {
        let beds: Vec<Option<u64>> = layout
            .per_point
            .iter()
            .map(|served| served.iter().find_map(|&i| layout.shared_index[i]))
            .collect();
        table = if beds.iter().all(Option::is_some) {
            table.u64(BED_LABEL, beds.into_iter().flatten().collect())
        } else {
            table.opt_u64(BED_LABEL, beds)
        };
    }
    // One column per scalar result, in first-appearance order, typed by its first value.
    // Numbers are nullable (see [`cell`]); counts are unsigned integers, null where a point
    // has none; texts absent at a point are "".
    let mut names: Vec<(String, ScalarKind)> = Vec::new();
    for stage in stages {
        for (name, value) in &stage.output.scalars {
            if !names.iter().any(|(n, _)| n == name) {
                names.push((name.clone(), ScalarKind::of(value)));
            }
        }
    }
    for (name, kind) in names {
        let lookup = |point: usize| {
            layout.per_point[point]
                .iter()
                .flat_map(|&i| stages[i].output.scalars.iter())
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v)
        };
        table = match kind {
            ScalarKind::Number => {
                table.opt_f64(&name, (0..points).map(|p| cell(lookup(p))).collect())
            }
            ScalarKind::Count => {
                let column: Vec<Option<u64>> = (0..points)
                    .map(|p| match lookup(p) {
                        Some(Scalar::Count(n)) => Ok(Some(*n)),
                        None => Ok(None),
                        Some(other) => Err(format!(
                            "summary column `{name}` is a count at one point and {other:?} at another"
                        )),
                    })
                    .collect::<Result<_, String>>()?;
                if column.iter().all(Option::is_some) {
                    table.u64(&name, column.into_iter().flatten().collect())
                } else {
                    table.opt_u64(&name, column)
                }
            }
            ScalarKind::Text => {
                let column = (0..points)
                    .map(|p| match lookup(p) {
                        Some(Scalar::Text(t)) => t.clone(),
                        Some(Scalar::Number(x)) => format!("{x}"),
                        Some(Scalar::Count(n)) => format!("{n}"),
                        None => String::new(),
                    })
                    .collect();
                table.string(&name, column)
            }
        };
    }
    let wall = (0..points)
        .map(|p| {
            layout.per_point[p]
                .iter()
                .map(|&i| stages[i].compute_seconds)
                .sum()
        })
        .collect();
    Ok(table.f64(schema::summary::WALL_S, wall))
}

fn combined_tables(
    stages: &[StageOutput],
    layout: &Layout,
) -> Result<Vec<(String, Table)>, String> {
    let mut names: Vec<String> = Vec::new();
    for stage in stages {
        for (name, _) in &stage.output.tables {
            if !names.contains(name)
                && !name.starts_with(RAW_PREFIX)
                && !STREAMED.contains(&name.as_str())
            {
                names.push(name.clone());
            }
        }
    }
    names
        .into_iter()
        .map(|name| {
            let parts = layout.parts(stages, &name);
            let table = Table::concat_labelled(parts.label, &parts.parts)
                .map_err(|e| format!("table {name}: {e}"))?;
            Ok((name, table))
        })
        .collect()
}
