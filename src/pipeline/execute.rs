//! Dispatch from a planned stage to its pure compute function, and the (de)serialisation of
//! a stage's [`MeasureOutput`] to cache artifacts (Parquet tables + `scalars.json`).

use crate::measure::{self, MeasureOutput, Scalar};
use crate::tables;

use super::experiments;
use super::input::StageInput;
use super::progress::Progress;
use super::stage::StageKind;
use super::store::Artifacts;

/// Run one stage on its input (and its input stages' outputs). The input is all a stage
/// sees: see [`super::input`].
pub fn execute(
    kind: &StageKind,
    input: &StageInput,
    inputs: &[&MeasureOutput],
    progress: &Progress,
) -> Result<MeasureOutput, String> {
    let mismatch = || format!("stage `{}` planned with a wrong input", kind.name());
    Ok(match (kind, input) {
        (StageKind::Restitution, StageInput::Collision(scene)) => {
            measure::restitution::restitution(scene)
        }
        (StageKind::CriticalVelocity, StageInput::Collision(scene)) => {
            measure::critical_velocity::critical_velocity(scene)
        }
        (StageKind::ForceCurve, StageInput::Collision(scene)) => {
            measure::force_curve::force_curve(scene)
        }
        (StageKind::SolverAccuracy, StageInput::Collision(scene)) => {
            experiments::collision::solver_accuracy(scene)
        }
        (StageKind::Bed, StageInput::Bed(bed)) => experiments::percolation::bed(bed)?,
        (StageKind::Pair, StageInput::Pair(scene)) => experiments::pair::pair(scene)?,
        (StageKind::Percolation, StageInput::Percolation(run)) => {
            experiments::percolation::percolation(run, inputs[0], progress)?
        }
        (StageKind::PercolationMeasure(_), StageInput::Measure(m)) => {
            experiments::percolation::percolation_measure(m, inputs)?
        }
        _ => return Err(mismatch()),
    })
}

const SCALARS: &str = "scalars.json";

pub fn to_artifacts(output: &MeasureOutput) -> Result<Artifacts, String> {
    let mut artifacts = Artifacts::default();
    for (name, table) in &output.tables {
        let bytes = tables::parquet_bytes(table).map_err(|e| e.to_string())?;
        artifacts.insert(&format!("{name}.parquet"), bytes);
    }
    let stored: Vec<(&str, StoredScalar)> = output
        .scalars
        .iter()
        .map(|(n, v)| (n.as_str(), StoredScalar::from(v)))
        .collect();
    let scalars = serde_json::to_vec(&stored).map_err(|e| e.to_string())?;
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
    let stored = serde_json::from_slice::<Vec<(String, StoredScalar)>>(scalars)
        .map_err(|e| e.to_string())?;
    output.scalars = stored.into_iter().map(|(n, v)| (n, v.into())).collect();
    Ok(output)
}

/// A scalar as stored in the cache: numbers by their IEEE bits, so NaN (a result that does
/// not apply) and ±∞ (e.g. λ when nothing traps) round-trip exactly; JSON has no NaN.
#[derive(serde::Serialize, serde::Deserialize)]
enum StoredScalar {
    Bits(u64),
    Count(u64),
    Text(String),
}

impl From<&Scalar> for StoredScalar {
    fn from(value: &Scalar) -> Self {
        match value {
            Scalar::Number(x) => StoredScalar::Bits(x.to_bits()),
            Scalar::Count(n) => StoredScalar::Count(*n),
            Scalar::Text(t) => StoredScalar::Text(t.clone()),
        }
    }
}

impl From<StoredScalar> for Scalar {
    fn from(value: StoredScalar) -> Self {
        match value {
            StoredScalar::Bits(b) => Scalar::Number(f64::from_bits(b)),
            StoredScalar::Count(n) => Scalar::Count(n),
            StoredScalar::Text(t) => Scalar::Text(t),
        }
    }
}
