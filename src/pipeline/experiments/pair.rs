//! The `pair` experiment's run: one stage, the fine dropped onto the fixed sphere at the
//! scenario's geometry and at the paper's fall (docs/physics.md §10).

use crate::engine::pair::TrajectoryRow;
use crate::measure::{self, MeasureOutput, Scalar};
use crate::scene::{Experiment, Measure, Scene};
use crate::tables::{Table, schema};

use crate::pipeline::input::{StageInput, reduced};
use crate::pipeline::stage::{Plan, StageKind};

/// The stage of a pair scene.
pub fn plan(plan: &mut Plan, scene: &Scene) {
    let point = scene.point;
    plan.add(point, StageKind::Pair, input(scene), vec![]);
}

/// The pair stage: the scene's physics and which of `trajectory` / `outcome` it records.
pub fn input(scene: &Scene) -> StageInput {
    // Which of them is recorded, not how it is exported (files written on assembly).
    let measures = scene
        .measures
        .iter()
        .filter(|m| {
            m.is(crate::measure::trajectory::ROW.name) || m.is(crate::measure::outcome::ROW.name)
        })
        .map(Measure::without_exports)
        .collect();
    StageInput::Pair(reduced(
        scene,
        scene.contact.clone(),
        scene.experiment.clone(),
        None,
        0,
        measures,
    ))
}

fn trajectory_table(rows: &[TrajectoryRow]) -> Table {
    use schema::trajectory as c;
    let col = |f: &dyn Fn(&TrajectoryRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    Table::new()
        .f64(c::T_S, col(&|r| r.t_s))
        .f64(c::X_M, col(&|r| r.position[0]))
        .f64(c::Y_M, col(&|r| r.position[1]))
        .f64(c::Z_M, col(&|r| r.position[2]))
        .f64(c::VX, col(&|r| r.velocity[0]))
        .f64(c::VY, col(&|r| r.velocity[1]))
        .f64(c::VZ, col(&|r| r.velocity[2]))
        .f64(c::WX, col(&|r| r.angular_velocity[0]))
        .f64(c::WY, col(&|r| r.angular_velocity[1]))
        .f64(c::WZ, col(&|r| r.angular_velocity[2]))
        .f64(c::OVERLAP_M, col(&|r| r.overlap_m))
        .bool(c::IN_CONTACT, rows.iter().map(|r| r.in_contact).collect())
}

/// The fall the paper states for its two-particle figure (docs/physics.md §10): 2 d_f.
pub use crate::scene::PAPER_DROP_DF;

/// The pair experiment at the scenario's geometry and, for comparison, at the paper's
/// stated fall of 2 d_f (docs/physics.md §10: the two disagree, and the report says why).
pub fn pair(scene: &Scene) -> Result<MeasureOutput, String> {
    let Experiment::Pair { drop, offset, .. } = scene.experiment else {
        return Err("not a pair scene".into());
    };
    let mut paper_scene = scene.clone();
    if let Experiment::Pair {
        drop: ref mut d, ..
    } = paper_scene.experiment
    {
        *d = PAPER_DROP_DF * scene.scales.d_f;
    }
    let run = crate::engine::pair::run_pair(scene).map_err(|e| e.to_string())?;
    let paper = crate::engine::pair::run_pair(&paper_scene).map_err(|e| {
        format!("at the paper's fall of {PAPER_DROP_DF} d_f (run for comparison): {e}")
    })?;
    let g = scene.scales.g;
    let reach = scene.large.radius() + scene.fine.radius();
    // Free fall from rest: impact speed √(2 g drop); its normal part along the contact normal,
    // whose polar angle has sin θ = offset/(R_l + R_f).
    let impact = |d: f64| {
        (
            (2.0 * g * d).sqrt(),
            (2.0 * g * d).sqrt() * (1.0 - (offset / reach).powi(2)).sqrt(),
        )
    };
    // v_cr of the scene's law with the fine's own mass: the target is fixed, so the fine
    // alone carries the momentum (docs/physics.md §14.2); the report compares v_n with it.
    let v_cr_ms = crate::physics::collision::NormalCollision::fixed_sphere(scene)
        .critical_velocity()
        .v_cr;
    use schema::pair_outcomes as o;
    let rows = [
        (o::SCENARIO, drop, &run),
        (o::PAPER, PAPER_DROP_DF * scene.scales.d_f, &paper),
    ];
    let outcomes = Table::new()
        .string(o::GEOMETRY, rows.iter().map(|r| r.0.to_string()).collect())
        .f64(o::DROP_M, rows.iter().map(|r| r.1).collect())
        .f64(
            o::IMPACT_SPEED_MS,
            rows.iter().map(|r| impact(r.1).0).collect(),
        )
        .f64(
            o::IMPACT_NORMAL_MS,
            rows.iter().map(|r| impact(r.1).1).collect(),
        )
        .f64(o::V_CR_MS, vec![v_cr_ms; rows.len()])
        .string(
            o::OUTCOME,
            rows.iter()
                .map(|r| r.2.outcome.as_str().to_string())
                .collect(),
        )
        .f64(
            o::CONTACT_TIME_S,
            rows.iter().map(|r| r.2.contact_time_s).collect(),
        )
        .f64(
            o::SLIDE_ANGLE_DEG,
            rows.iter().map(|r| r.2.slide_angle_deg).collect(),
        )
        // Null where the fine does not come to rest (docs/outputs.md, "Tables": never a NaN).
        .opt_f64(
            o::REST_ANGLE_DEG,
            rows.iter().map(|r| r.2.rest_angle_deg).collect(),
        );
    let mut output = MeasureOutput {
        tables: vec![(o::TABLE.into(), outcomes)],
        scalars: vec![],
    };
    if scene
        .measures
        .iter()
        .any(|m| m.is(measure::trajectory::ROW.name))
    {
        output.tables.push((
            schema::trajectory::TABLE.into(),
            trajectory_table(&run.trajectory),
        ));
        output.tables.push((
            schema::trajectory::PAPER_TABLE.into(),
            trajectory_table(&paper.trajectory),
        ));
    }
    if scene
        .measures
        .iter()
        .any(|m| m.is(measure::outcome::ROW.name))
    {
        output.scalars = vec![
            (
                schema::summary::OUTCOME.into(),
                Scalar::Text(run.outcome.as_str().to_string()),
            ),
            (
                schema::summary::CONTACT_TIME_S.into(),
                Scalar::Number(run.contact_time_s),
            ),
            (
                schema::summary::SLIDE_ANGLE_DEG.into(),
                Scalar::Number(run.slide_angle_deg),
            ),
            (
                schema::summary::REST_ANGLE_DEG.into(),
                Scalar::Number(run.rest_angle_deg.unwrap_or(f64::NAN)),
            ),
            (
                schema::summary::SETTLED.into(),
                Scalar::Text(run.settled.to_string()),
            ),
            (
                schema::summary::OUTCOME_PAPER_DROP.into(),
                Scalar::Text(paper.outcome.as_str().to_string()),
            ),
        ];
    }
    for (name, table) in &output.tables {
        finite_cells(name, table)?;
    }
    Ok(output)
}

/// A pair table holds no NaN or ±∞: a value that does not exist is a null, and a non-finite
/// one that slipped past the engine's guards stops the stage instead of reaching a file.
fn finite_cells(name: &str, table: &Table) -> Result<(), String> {
    for column in table.columns() {
        if let crate::tables::ColumnData::F64(values) = &column.data
            && let Some(row) = values.iter().position(|v| !v.is_finite())
        {
            return Err(format!(
                "pair table `{name}`, column `{}`, row {row}: {} is not finite",
                column.name, values[row]
            ));
        }
    }
    Ok(())
}
