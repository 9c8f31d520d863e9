//! `measure force_curve`: the static normal force law F(δ) (docs/physics.md §2), without damping;
//! JKR on its loading and unloading branches.

use crate::spec::{Kind, MeasureRow, OVERLAP, with_default};
use crate::units::{LENGTH};
use super::MeasureOutput;
use crate::physics::collision::force_curve as sample_force_law;
use crate::scene::{Measure, Scene};
use crate::tables::Table;
use crate::tables::schema::force_curve as fc;

/// Its row in the language (`percolate list`).
pub const ROW: MeasureRow = MeasureRow {
    name: "force_curve",
    experiment: "collision",
    params: &[with_default(
        "overlap",
        Kind::Quantities(LENGTH),
        "linspace(-0.002, 0.01, 241) * d_f",
        OVERLAP,
        "overlaps to sample",
    )],
    doc: "static normal force against overlap",
};

/// The sampled overlaps of `measure force_curve { overlap }`, m.
pub fn overlaps(measure: &Measure) -> &[f64] {
    measure.numbers("overlap")
}

pub fn force_curve(scene: &Scene) -> MeasureOutput {
    let overlaps: &[f64] = scene
        .measures
        .iter()
        .find(|m| m.is(ROW.name))
        .map_or(&[], overlaps);
    let samples = sample_force_law(scene, overlaps);
    let weight = scene.fine.mass() * scene.scales.g;
    let d_f = scene.scales.d_f;
    let table = Table::new()
        .f64(fc::OVERLAP_M, samples.iter().map(|s| s.overlap).collect())
        .f64(
            fc::OVERLAP_DF,
            samples.iter().map(|s| s.overlap / d_f).collect(),
        )
        .f64(fc::FORCE_N, samples.iter().map(|s| s.force).collect())
        .f64(
            fc::FORCE_OVER_WEIGHT,
            samples.iter().map(|s| s.force / weight).collect(),
        )
        .string(
            fc::BRANCH,
            samples.iter().map(|s| s.branch.to_string()).collect(),
        );
    MeasureOutput {
        tables: vec![(fc::TABLE.into(), table)],
        scalars: vec![],
    }
}
