//! Compute functions of the bed, pair and percolation stages and of the percolation
//! measurements: pure functions from a scene and their inputs' outputs to tables.

use crate::measure::{self, MeasureOutput, Scalar};
use crate::scene::{Measure, Scene};
use crate::tables::Table;

use super::progress::Progress;

/// Name of the engine's raw v_hor sample table (not written to the report folder).
pub const RAW_SAMPLES: &str = "raw_horizontal_samples";

pub fn bed(_scene: &Scene) -> Result<MeasureOutput, String> {
    Err("the bed stage is not available yet".into())
}

pub fn pair(_scene: &Scene) -> Result<MeasureOutput, String> {
    Err("the pair experiment is not available yet".into())
}

pub fn percolation(
    _scene: &Scene,
    _bed: &MeasureOutput,
    _progress: &Progress,
) -> Result<MeasureOutput, String> {
    Err("percolation is not available yet: checking and planning work, the engine lands in issue #4".into())
}

fn table<'a>(output: &'a MeasureOutput, name: &str) -> Result<&'a Table, String> {
    output
        .tables
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
        .ok_or_else(|| format!("input table `{name}` missing"))
}

fn scalar(outputs: &[&MeasureOutput], name: &str) -> Result<f64, String> {
    outputs
        .iter()
        .flat_map(|o| o.scalars.iter())
        .find_map(|(n, v)| match v {
            Scalar::Number(x) if n == name => Some(*x),
            _ => None,
        })
        .ok_or_else(|| format!("input scalar `{name}` missing"))
}

fn f64s<'a>(t: &'a Table, name: &str) -> Result<&'a [f64], String> {
    t.column_f64(name)
        .ok_or_else(|| format!("column `{name}` missing"))
}

/// A percolation measurement. Inputs: `[bed, run]`, or for trapping_probability
/// `[run, critical_velocity, the other measurements…]`.
pub fn percolation_measure(
    measure: &Measure,
    scene: &Scene,
    inputs: &[&MeasureOutput],
) -> Result<MeasureOutput, String> {
    let d_l = scene.scales.d_l;
    let dt = match scene.experiment {
        crate::scene::Experiment::Percolation { dt, .. } => dt,
        _ => return Err("not a percolation scene".into()),
    };
    if let Measure::TrappingProbability = measure {
        let run = inputs[0];
        let v_cr_vg = scalar(&inputs[1..2], "v_cr_vg")?;
        let k_dl = scalar(&inputs[2..], "k_dl")?;
        let z0_dl = trap_depth_z0(scene) / d_l;
        let samples = table(run, RAW_SAMPLES)?;
        let p_t = measure::horizontal_velocity::cdf_at(
            f64s(samples, "v_hor_vg")?,
            f64s(samples, "z_dl")?,
            samples
                .column_bool("in_contact")
                .ok_or("column `in_contact` missing")?,
            z0_dl,
            v_cr_vg,
        );
        return Ok(measure::trapping_probability::output(p_t, k_dl));
    }
    let (bed, run) = (inputs[0], inputs[1]);
    let fines = table(run, "fines")?;
    let z = f64s(fines, "z_dl")?;
    let state = fines
        .column_string("state")
        .ok_or("column `state` missing")?;
    let z_bottom_dl = -scalar(&[bed], "bed_height_dl")?;
    Ok(match measure {
        Measure::TrapDepth { below, bins } => {
            let result = measure::trap_depth::estimate(z, state, below / d_l, z_bottom_dl, *bins);
            measure::trap_depth::output(scene.point, &result)
        }
        Measure::Collisions => {
            let events = table(run, "collisions")?;
            let (k, k_debounced) = measure::collisions::collisions_per_dl(
                f64s(events, "z_dl")?,
                f64s(events, "free_before_s")?,
                z,
                trap_depth_z0(scene) / d_l,
                z_bottom_dl,
                10.0 * dt,
            );
            let mut output = measure::collisions::output(k, k_debounced);
            output.tables.push(("collisions".into(), events.clone()));
            output
        }
        Measure::ContactFraction => {
            let contacts = fines
                .column_u64("contacts_at_end")
                .ok_or("column `contacts_at_end` missing")?;
            let (fraction, _) = measure::contact_fraction::single_contact_fraction(state, contacts);
            measure::contact_fraction::output(fraction)
        }
        Measure::HorizontalVelocity { bins } => {
            let samples = table(run, RAW_SAMPLES)?;
            let (centres, free, all) = measure::horizontal_velocity::pdf(
                f64s(samples, "v_hor_vg")?,
                f64s(samples, "z_dl")?,
                samples
                    .column_bool("in_contact")
                    .ok_or("column `in_contact` missing")?,
                trap_depth_z0(scene) / d_l,
                *bins,
            );
            measure::horizontal_velocity::output(scene.point, centres, free, all)
        }
        Measure::Positions { .. } => {
            let snapshots = table(run, "positions")?;
            MeasureOutput {
                tables: vec![("positions".into(), snapshots.clone())],
                scalars: vec![],
            }
        }
        other => {
            return Err(format!(
                "`{}` is not a percolation measurement",
                other.keyword()
            ));
        }
    })
}

/// z0 of the scene's `trap_depth` (default −2 d_l, physics.md §0): the level below which
/// collisions, descent and v_hor samples count.
pub fn trap_depth_z0(scene: &Scene) -> f64 {
    scene
        .measures
        .iter()
        .find_map(|m| match m {
            Measure::TrapDepth { below, .. } => Some(*below),
            _ => None,
        })
        .unwrap_or(-2.0 * scene.scales.d_l)
}
