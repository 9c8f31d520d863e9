//! Dispatch from a planned stage to its pure compute function, and the (de)serialisation of
//! a stage's [`MeasureOutput`] to cache artifacts (Parquet tables + `scalars.json`).

use crate::measure::{self, MeasureOutput, Scalar};
use crate::physics::collision::accuracy_table;
use crate::scene::Scene;
use crate::tables::{self, Table};

use super::progress::Progress;
use super::stage::StageKind;
use super::stages;
use super::store::Artifacts;

pub fn execute(
    kind: &StageKind,
    scene: &Scene,
    inputs: &[&MeasureOutput],
    progress: &Progress,
) -> Result<MeasureOutput, String> {
    Ok(match kind {
        StageKind::Restitution => measure::restitution::restitution(scene),
        StageKind::CriticalVelocity => measure::critical_velocity::critical_velocity(scene),
        StageKind::ForceCurve => measure::force_curve::force_curve(scene),
        StageKind::SolverAccuracy => solver_accuracy(scene),
        StageKind::Bed => stages::bed(scene)?,
        StageKind::Pair => stages::pair(scene)?,
        StageKind::Percolation => stages::percolation(scene, inputs[0], progress)?,
        StageKind::PercolationMeasure(m) => stages::percolation_measure(m, scene, inputs)?,
    })
}

fn solver_accuracy(scene: &Scene) -> MeasureOutput {
    let rows = accuracy_table(scene);
    let table = Table::new()
        .u64("point", vec![scene.point as u64; rows.len()])
        .f64("rtol", rows.iter().map(|r| r.rtol).collect())
        .f64(
            "steps_per_solve",
            rows.iter().map(|r| r.steps_per_solve).collect(),
        )
        .f64(
            "seconds_per_solve",
            rows.iter().map(|r| r.seconds_per_solve).collect(),
        )
        .f64(
            "error_e_eff_bo0",
            rows.iter().map(|r| r.error_e_eff_bo0).collect(),
        );
    MeasureOutput {
        tables: vec![("solver_accuracy".into(), table)],
        scalars: vec![],
    }
}

const SCALARS: &str = "scalars.json";

pub fn to_artifacts(output: &MeasureOutput) -> Result<Artifacts, String> {
    let mut artifacts = Artifacts::default();
    for (name, table) in &output.tables {
        let bytes = tables::parquet_bytes(table).map_err(|e| e.to_string())?;
        artifacts.insert(&format!("{name}.parquet"), bytes);
    }
    let scalars = serde_json::to_vec(&output.scalars).map_err(|e| e.to_string())?;
    artifacts.insert(SCALARS, scalars);
    Ok(artifacts)
}

pub fn from_artifacts(artifacts: &Artifacts) -> Result<MeasureOutput, String> {
    let mut output = MeasureOutput::default();
    for (file, bytes) in &artifacts.files {
        if let Some(name) = file.strip_suffix(".parquet") {
            let table =
                tables::table_from_parquet_bytes(bytes).map_err(|e| format!("{file}: {e}"))?;
            output.tables.push((name.to_string(), table));
        }
    }
    let scalars = artifacts.get(SCALARS).ok_or("missing scalars.json")?;
    output.scalars =
        serde_json::from_slice::<Vec<(String, Scalar)>>(scalars).map_err(|e| e.to_string())?;
    Ok(output)
}
