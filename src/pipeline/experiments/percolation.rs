//! The `percolation` experiment's run: the bed, the engine run, and one stage per declared
//! (or implied) measurement over the engine's tables.

use crate::engine::percolation::{EngineConstants, EngineSettings};
use crate::measure::recording::Recording;
use crate::measure::{self, MeasureOutput, Scalar, f64s, scalar, table};
use crate::scene::{BedSpec, Experiment, Measure, Scene};
use crate::tables::{Table, schema};

use crate::pipeline::input::{BedInput, MeasureInput, PercolationInput, StageInput, reduced};
use crate::pipeline::progress::Progress;
use crate::pipeline::stage::{Plan, StageKind};

/// The engine's v_hor samples (stage-internal), which `trapping_probability` integrates.
pub const RAW_SAMPLES: &str = schema::raw_horizontal_samples::TABLE;

/// The stages of a percolation scene, in dependency order.
pub fn plan(plan: &mut Plan, scene: &Scene) {
    let point = scene.point;
    let Some(bed_input) = bed_input(scene) else {
        return; // the checker requires a bed; nothing to plan without one
    };
    let bed = plan.add(point, StageKind::Bed, bed_input, vec![]);
    let run = plan.add(point, StageKind::Percolation, input(scene), vec![bed]);
    let mut measured: Vec<usize> = Vec::new();
    for measure in implied_measures(scene) {
        let inputs = if measure.is(crate::measure::trapping_probability::ROW.name) {
            let v_cr = plan.add(
                point,
                StageKind::CriticalVelocity,
                super::collision::collision(scene, Vec::new()),
                vec![],
            );
            let mut inputs = vec![run, v_cr];
            inputs.extend(measured.iter().copied());
            inputs
        } else {
            vec![bed, run]
        };
        let input = measure_input(scene, measure.clone());
        let kind = StageKind::PercolationMeasure(measure);
        measured.push(plan.add(point, kind, input, inputs));
    }
}

/// The bed stage. `None` if the scene declares no bed.
pub fn bed_input(scene: &Scene) -> Option<StageInput> {
    Some(StageInput::Bed(BedInput {
        spec: scene.bed.clone()?,
        diameter: scene.large.diameter,
        seed: scene.seed,
    }))
}

/// The measurements that `trapping_probability` needs, at their registry defaults
/// ([`crate::dsl::defaults::measure`]) when the file does not declare them.
pub fn implied_measures(scene: &Scene) -> Vec<Measure> {
    let mut measures = scene.measures.clone();
    let trapping_probability = crate::measure::trapping_probability::ROW.name;
    if measures.iter().any(|m| m.is(trapping_probability)) {
        for needed in ["collisions", "horizontal_velocity", "trap_depth"] {
            if !measures.iter().any(|m| m.keyword() == needed) {
                measures.push(crate::dsl::defaults::measure(needed, &scene.scales));
            }
        }
    }
    // trapping_probability reads the other measurements' outputs, so it comes last.
    measures.sort_by_key(|m| m.is(trapping_probability));
    measures
}

/// What the engine records for the scene's measurements, the implied ones included (those
/// `trapping_probability` reads: `collisions`, `horizontal_velocity`), so that a measurement
/// asks only for itself.
pub fn recording(scene: &Scene) -> Recording {
    let mut implied = scene.clone();
    implied.measures = implied_measures(scene);
    Recording::of(&implied, &EngineSettings::default())
}

/// The percolation engine stage.
pub fn input(scene: &Scene) -> StageInput {
    StageInput::Percolation(Box::new(PercolationInput {
        recording: recording(scene),
        settings: EngineSettings::default(),
        constants: EngineConstants::CURRENT,
        scene: reduced(
            scene,
            scene.contact.clone(),
            scene.experiment.clone(),
            scene.bed.clone(),
            scene.seed,
            Vec::new(),
        ),
    }))
}

/// z0 of the scene in d_l: its `trap_depth { below }`, else [`crate::scene::DEFAULT_Z0_DL`].
pub fn z0_dl(scene: &Scene) -> f64 {
    scene.z0_dl()
}

/// A percolation measurement stage.
pub fn measure_input(scene: &Scene, measure: Measure) -> StageInput {
    let dt = scene.experiment.dt().unwrap_or(0.0);
    // Exports are written on assembly: not part of the measurement's input.
    let measure = measure.without_exports();
    StageInput::Measure(MeasureInput {
        measure,
        d_l: scene.scales.d_l,
        z0_dl: z0_dl(scene),
        dt,
    })
}
/// The static bed: generated (docs/physics.md §9) or loaded, with its acceptance numbers.
pub fn bed(input: &BedInput) -> Result<MeasureOutput, String> {
    let built = crate::engine::percolation::build_bed(&input.spec, input.diameter, input.seed)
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

/// A moving bed's frames, as `check` shows them (docs/physics.md §16.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovingBed {
    pub frames: usize,
    /// s.
    pub interval: f64,
    /// s.
    pub duration: f64,
    /// The fastest sphere at any frame, m/s.
    pub max_speed: f64,
}

/// The scene's bed file as a moving bed, when it is a dump of several frames in which the
/// spheres move (`None` for any other bed, or a file that does not read).
pub fn moving_bed(scene: &Scene) -> Option<MovingBed> {
    let Some(BedSpec::File { path, box_size, .. }) = &scene.bed else {
        return None;
    };
    let t = crate::bed::import::load_trajectory(path, *box_size, Some(scene.scales.d_l)).ok()??;
    (!t.is_static()).then(|| MovingBed {
        frames: t.frames.len(),
        interval: t.interval,
        duration: t.duration(),
        max_speed: t
            .frames
            .iter()
            .flat_map(|f| f.velocities.iter().map(|v| v.length()))
            .fold(0.0, f64::max),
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
    // A bed file of several frames is a moving bed (docs/physics.md §16.4): its trajectory
    // is read from the bytes the scenario's key was made from.
    let trajectory = match &scene.bed {
        Some(BedSpec::File {
            path,
            box_size,
            content_hash,
        }) => crate::bed::load_trajectory_expecting(
            path,
            *box_size,
            Some(scene.scales.d_l),
            content_hash,
        )
        .map_err(|e| e.to_string())?,
        _ => None,
    };
    let result = measure::recording::run_percolation_among(
        scene,
        &bed,
        trajectory.as_ref(),
        recording,
        &input.settings,
        &report,
    );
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
