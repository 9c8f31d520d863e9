//! The `collision` experiment's run: one stage per declared measurement of the 1-D normal
//! collision (`restitution`, `critical_velocity`, `force_curve`), plus the solver's accuracy
//! table when the equation is solved.

use crate::measure::MeasureOutput;
use crate::physics::collision::accuracy_table;
use crate::scene::{Experiment, Measure, Scene};
use crate::tables::{Table, schema::solver_accuracy as acc};

use crate::pipeline::input::{StageInput, normal_only, reduced};
use crate::pipeline::stage::{Plan, StageKind};

/// The stages of a collision scene.
pub fn plan(plan: &mut Plan, scene: &Scene) {
    let point = scene.point;
    let Experiment::Collision { speeds } = &scene.experiment else {
        return;
    };
    let mut solver = false;
    for measure in &scene.measures {
        // The collision experiment's measurements, each its own stage.
        if measure.is(crate::measure::restitution::ROW.name) {
            let input = super::collision::collision(scene, speeds.clone());
            plan.add(point, StageKind::Restitution, input, vec![]);
            solver = true;
        } else if measure.is(crate::measure::critical_velocity::ROW.name) {
            let input = super::collision::collision(scene, Vec::new());
            plan.add(point, StageKind::CriticalVelocity, input, vec![]);
            solver = true;
        } else if measure.is(crate::measure::force_curve::ROW.name) {
            let input = force_curve(scene, measure);
            plan.add(point, StageKind::ForceCurve, input, vec![]);
        }
    }
    if solver {
        let input = solver_accuracy_input(scene);
        plan.add(point, StageKind::SolverAccuracy, input, vec![]);
    }
}

/// The 1-D collision scene of `restitution` (over `speeds`), `critical_velocity` and
/// `solver_accuracy` (no speeds). The same physics gives the same key whichever
/// experiment asked for it (a percolation scene's v_cr shares the collision scene's).
pub fn collision(scene: &Scene, speeds: Vec<f64>) -> StageInput {
    StageInput::Collision(reduced(
        scene,
        normal_only(scene, true),
        Experiment::Collision { speeds },
        None,
        0,
        Vec::new(),
    ))
}

/// `solver_accuracy`: Hertz at this scene's e_n and E (the law is not read).
pub fn solver_accuracy_input(scene: &Scene) -> StageInput {
    let mut contact = normal_only(scene, true);
    contact.normal = crate::scene::NormalSpec::Hertz;
    StageInput::Collision(reduced(
        scene,
        contact,
        Experiment::Collision { speeds: Vec::new() },
        None,
        0,
        Vec::new(),
    ))
}

/// `force_curve`: the undamped law at the requested overlaps (`measure` is the scene's
/// `force_curve`).
pub fn force_curve(scene: &Scene, measure: &Measure) -> StageInput {
    StageInput::Collision(reduced(
        scene,
        normal_only(scene, false),
        Experiment::Collision { speeds: Vec::new() },
        None,
        0,
        vec![measure.clone()],
    ))
}

/// The 1-D solver's cost against its error (docs/physics.md §9.3), for the report.
pub fn solver_accuracy(scene: &Scene) -> MeasureOutput {
    let rows = accuracy_table(scene);
    let table = Table::new()
        .f64(acc::RTOL, rows.iter().map(|r| r.rtol).collect())
        .f64(
            acc::STEPS_PER_SOLVE,
            rows.iter().map(|r| r.steps_per_solve).collect(),
        )
        .f64(
            acc::ERROR_E_EFF_BO0,
            rows.iter().map(|r| r.error_e_eff_bo0).collect(),
        );
    // Wall-clock timings are not reproducible: they stay out of the published tables and
    // reach the report only through the stage-internal table.
    let timing = Table::new()
        .f64(acc::RTOL, rows.iter().map(|r| r.rtol).collect())
        .f64(
            acc::SECONDS_PER_SOLVE,
            rows.iter().map(|r| r.seconds_per_solve).collect(),
        );
    MeasureOutput {
        tables: vec![
            (acc::TABLE.into(), table),
            (acc::TIMING_TABLE.into(), timing),
        ],
        scalars: vec![],
    }
}
