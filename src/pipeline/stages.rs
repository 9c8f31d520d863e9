//! Compute functions of the bed, pair and percolation stages and of the percolation
//! measurements: pure functions from a scene and their inputs' outputs to tables.

use crate::engine::pair::TrajectoryRow;
use crate::measure::{self, MeasureOutput, Scalar, f64s, scalar, table};
use crate::scene::{BedSpec, Experiment, Scene};
use crate::tables::{Table, schema};

use super::input::{BedInput, MeasureInput, PercolationInput};
use super::progress::Progress;

/// The engine's v_hor samples (stage-internal), which `trapping_probability` integrates.
pub const RAW_SAMPLES: &str = schema::raw_horizontal_samples::TABLE;

/// The static bed: generated (docs/physics.md §9) or loaded, with its acceptance numbers.
pub fn bed(input: &BedInput) -> Result<MeasureOutput, String> {
    let built = match &input.spec {
        BedSpec::Generate {
            box_size,
            solid_fraction,
        } => crate::bed::generate(*box_size, *solid_fraction, input.diameter, input.seed),
        BedSpec::File {
            path,
            box_size,
            content_hash,
        } => crate::bed::load_expecting(path, *box_size, Some(input.diameter), content_hash),
    }
    .map_err(|e| e.to_string())?;
    let stats = crate::bed::stats(&built);
    let d_l = input.diameter;
    use schema::{bed as b, bed_phi, bed_rdf, summary as sum};
    let bed_table = Table::new()
        .f64(b::X_M, built.centres.iter().map(|c| c.x).collect())
        .f64(b::Y_M, built.centres.iter().map(|c| c.y).collect())
        .f64(b::Z_M, built.centres.iter().map(|c| c.z).collect())
        .f64(b::DIAMETER_M, built.diameters.clone());
    let rdf = Table::new()
        .f64(bed_rdf::R_D, stats.rdf.iter().map(|r| r.0).collect())
        .f64(bed_rdf::G, stats.rdf.iter().map(|r| r.1).collect());
    let phi = Table::new()
        .f64(
            bed_phi::Z_D,
            stats.phi_profile.iter().map(|r| r.0).collect(),
        )
        .f64(
            bed_phi::PHI,
            stats.phi_profile.iter().map(|r| r.1).collect(),
        );
    let number = Scalar::Number;
    Ok(MeasureOutput {
        tables: vec![
            (b::TABLE.into(), bed_table),
            (bed_rdf::TABLE.into(), rdf),
            (bed_phi::TABLE.into(), phi),
        ],
        scalars: vec![
            (sum::BED_SPHERES.into(), Scalar::Count(stats.count as u64)),
            (
                sum::BED_SOLID_FRACTION_INTERIOR.into(),
                number(stats.solid_fraction_interior),
            ),
            (sum::BED_MAX_OVERLAP_D.into(), number(stats.max_overlap)),
            (
                sum::BED_MEAN_CONTACTS.into(),
                number(stats.mean_contact_number),
            ),
            (sum::BED_HEIGHT_DL.into(), number(built.height() / d_l)),
            // Packing anisotropy: the spread of the contact fabric's eigenvalues (0 for an
            // isotropic packing) and its vertical component (1/3 if isotropic).
            (
                sum::BED_FABRIC_ANISOTROPY.into(),
                number(stats.fabric_eigenvalues[0] - stats.fabric_eigenvalues[2]),
            ),
            (sum::BED_FABRIC_ZZ.into(), number(stats.fabric_zz)),
        ],
    })
}

/// Rebuild the bed from the bed stage's table (the percolation stage's input).
pub fn bed_from_output(scene: &Scene, output: &MeasureOutput) -> Result<crate::bed::Bed, String> {
    use schema::bed as b;
    let t = table(output, b::TABLE)?;
    let (x, y, z) = (f64s(t, b::X_M)?, f64s(t, b::Y_M)?, f64s(t, b::Z_M)?);
    let box_size = match &scene.bed {
        Some(BedSpec::Generate { box_size, .. }) | Some(BedSpec::File { box_size, .. }) => {
            *box_size
        }
        None => return Err("no bed".into()),
    };
    Ok(crate::bed::Bed {
        centres: (0..x.len())
            .map(|i| glam::DVec3::new(x[i], y[i], z[i]))
            .collect(),
        diameters: f64s(t, b::DIAMETER_M)?.to_vec(),
        box_size,
    })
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

/// The percolation engine run: the `fines` table, plus the raw records that the declared
/// measurements need (collision events, v_hor samples, snapshots), all in the paper's frame
/// (lengths in d_l, z = 0 at the bed top, docs/physics.md §0).
pub fn percolation(
    input: &PercolationInput,
    bed_output: &MeasureOutput,
    progress: &Progress,
) -> Result<MeasureOutput, String> {
    use crate::engine::percolation::FinalState;
    let (scene, recording) = (&input.scene, &input.recording);
    let bed = bed_from_output(scene, bed_output)?;
    let count = match scene.experiment {
        Experiment::Percolation { count, .. } => count,
        _ => return Err("not a percolation scene".into()),
    };
    let bar = progress.start_work("percolation (fines)", count as u64);
    // The engine reports the running number of finished fines.
    let report = |done: u64| bar.set_done(done);
    let result =
        measure::recording::run_percolation(scene, &bed, recording, &input.settings, &report);
    progress.end_work();
    let mut run = result.map_err(|e| e.to_string())?;
    let (d_l, top) = (scene.scales.d_l, bed.top());
    let z_dl = |z: f64| (z - top) / d_l;
    let fines = &run.fines;
    let state_text = |s: &FinalState| match s {
        FinalState::Trapped => schema::fines::TRAPPED,
        FinalState::Exited => schema::fines::EXITED,
        FinalState::Free => schema::fines::FREE,
    };
    let fines_table = Table::new()
        .u64(
            schema::fines::FINE,
            fines.iter().map(|f| f.fine as u64).collect(),
        )
        .f64(
            schema::fines::X_DL,
            fines.iter().map(|f| f.position.x / d_l).collect(),
        )
        .f64(
            schema::fines::Y_DL,
            fines.iter().map(|f| f.position.y / d_l).collect(),
        )
        .f64(
            schema::fines::Z_DL,
            fines.iter().map(|f| z_dl(f.position.z)).collect(),
        )
        .string(
            schema::fines::STATE,
            fines
                .iter()
                .map(|f| state_text(&f.state).to_string())
                .collect(),
        )
        .f64(
            schema::fines::T_END_S,
            fines.iter().map(|f| f.t_end).collect(),
        )
        .u64(
            schema::fines::COLLISIONS,
            fines.iter().map(|f| f.collisions as u64).collect(),
        )
        .u64(
            schema::fines::CONTACTS_AT_END,
            fines.iter().map(|f| f.contacts_at_end as u64).collect(),
        )
        .f64(
            schema::fines::Z_RELEASE_DL,
            fines.iter().map(|f| z_dl(f.z_release)).collect(),
        );
    let mut tables = vec![(schema::fines::TABLE.to_string(), fines_table)];
    let observed = std::mem::take(&mut run.observed);
    tables.extend(recording.raw_tables(scene, top, &run.fines, observed));
    let stats = &run.stats;
    let number = Scalar::Number;
    Ok(MeasureOutput {
        tables,
        scalars: vec![
            (
                schema::summary::CONTACT_STEPS.into(),
                Scalar::Count(stats.contact_steps),
            ),
            (
                schema::summary::FREE_FLIGHT_JUMPS.into(),
                Scalar::Count(stats.free_flight_jumps),
            ),
            (
                schema::summary::STEPS_SKIPPED.into(),
                Scalar::Count(stats.steps_skipped),
            ),
            (
                schema::summary::MAX_OVERLAP_DF.into(),
                number(stats.max_overlap / scene.scales.d_f),
            ),
        ],
    })
}

/// A percolation measurement. Inputs: `[bed, run]`, or for trapping_probability
/// `[run, critical_velocity, the other measurements…]`.
pub fn percolation_measure(
    input: &MeasureInput,
    inputs: &[&MeasureOutput],
) -> Result<MeasureOutput, String> {
    let (d_l, z0_dl, dt) = (input.d_l, input.z0_dl, input.dt);
    if input.measure.is(measure::trapping_probability::ROW.name) {
        let run = inputs[0];
        let v_cr_vg = scalar(&inputs[1..2], schema::summary::V_CR_VG)?;
        let k_dl = scalar(&inputs[2..], schema::summary::K_DL)?;
        let samples = table(run, RAW_SAMPLES)?;
        let p_t = measure::horizontal_velocity::cdf_at(
            f64s(samples, schema::raw_horizontal_samples::V_HOR_VG)?,
            f64s(samples, schema::raw_horizontal_samples::Z_DL)?,
            samples
                .column_bool(schema::raw_horizontal_samples::IN_CONTACT)
                .ok_or("column `in_contact` missing")?,
            z0_dl,
            v_cr_vg,
        );
        return Ok(measure::trapping_probability::output(p_t, k_dl));
    }
    let reads = measure::StageReads {
        bed: inputs[0],
        run: inputs[1],
        d_l,
        z0_dl,
        dt,
    };
    measure::observed_measure(&input.measure, &reads).unwrap_or_else(|| {
        Err(format!(
            "`{}` is not a percolation measurement",
            input.measure.keyword()
        ))
    })
}
