//! Checks of a built sweep point that `run` would otherwise fail on: the bed's inputs or file,
//! the neighbour grid's box width, the pair experiment's start.

use super::structure::Checked;
use crate::diag::Diagnostics;
use crate::scene::*;

/// A bed file's box and bed diameter (their bits), and what loading it gave: the largest
/// sphere diameter, or the error message of `crate::bed::load`.
type LoadedBed = (([u64; 3], u64), Result<f64, String>);

/// Bed files already loaded for the checks (a sweep loads each box once).
#[derive(Default)]
pub(super) struct BedFiles(Vec<LoadedBed>);

/// The checks `run` would otherwise fail on: a generated bed's inputs (the same checks and
/// messages as `crate::bed::generate`), a bed file's contents (loaded here exactly as the bed
/// stage loads it), and the neighbour grid's minimum box width.
pub(super) fn bed_checks(c: &Checked, scene: &Scene, beds: &mut BedFiles, d: &mut Diagnostics) {
    let (Some(bed_def), Some(bed)) = (&c.bed, &scene.bed) else {
        return;
    };
    let path = c.prog.files[0].clone();
    let span_of = |key: &str| {
        bed_def
            .get(key)
            .map_or(bed_def.span.start..bed_def.span.start + 3, |s| {
                s.value.span.clone()
            })
    };
    let d_l = scene.large.diameter;
    let (box_size, r_max) = match bed {
        BedSpec::Generate {
            box_size,
            solid_fraction,
        } => {
            if let Err(e) = crate::bed::checks::generate_inputs(*box_size, *solid_fraction, d_l) {
                let key = match e {
                    crate::bed::BedError::InvalidSolidFraction { .. } => "solid_fraction",
                    // The box would hold a sphere at the densest accepted packing: the
                    // solid fraction is what leaves it empty.
                    crate::bed::BedError::NoSpheres {
                        volume, diameter, ..
                    } if crate::bed::checks::MAX_SOLID_FRACTION * volume
                        >= std::f64::consts::PI / 6.0 * diameter.powi(3) =>
                    {
                        "solid_fraction"
                    }
                    _ => "box",
                };
                d.error(&path, span_of(key), e.to_string());
                return;
            }
            (*box_size, 0.5 * d_l)
        }
        BedSpec::File {
            path: file,
            box_size,
            ..
        } => {
            let key = (box_size.map(f64::to_bits), d_l.to_bits());
            let found = beds
                .0
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, r)| r.clone());
            let result = found.unwrap_or_else(|| {
                let r = crate::bed::load(file, *box_size, Some(d_l))
                    .map(|b| b.max_diameter())
                    .map_err(|e| e.to_string());
                beds.0.push((key, r.clone()));
                r
            });
            match result {
                Ok(d_max) => (*box_size, 0.5 * d_max),
                Err(message) => {
                    d.error(&path, span_of("from"), message);
                    return;
                }
            }
        }
    };
    if let Err(message) = grid_fits(scene, box_size, r_max) {
        d.error(&path, span_of("box"), message);
    }
}

/// The pair experiment's start ([`crate::physics::pair_start`], the check and message of the
/// pair stage): the offset must let the fine hit the target.
pub(super) fn pair_checks(c: &Checked, scene: &Scene, d: &mut Diagnostics) {
    let Experiment::Pair { drop, offset, .. } = scene.experiment else {
        return;
    };
    if let Err(e) = crate::physics::pair_start::start(scene, drop, offset) {
        let span = c
            .experiment
            .as_ref()
            .and_then(|(_, b)| b.get("offset").map(|s| s.value.span.clone()))
            .unwrap_or(0..0);
        d.error(&c.prog.files[0].clone(), span, e.to_string());
    }
}

/// Time and place settings a run would otherwise take at their word and answer nonsense
/// for: a step longer than the run, a pair run that ends before the fine reaches the target,
/// fines released inside the top bed sphere, snapshots after the run.
pub(super) fn experiment_checks(c: &Checked, scene: &Scene, d: &mut Diagnostics) {
    let path = c.prog.files[0].clone();
    let span_of = |key: &str| {
        c.experiment
            .as_ref()
            .and_then(|(_, b)| b.get(key).map(|s| s.value.span.clone()))
            .unwrap_or(0..0)
    };
    let (Some(dt), Some(until)) = (scene.experiment.dt(), scene.experiment.until()) else {
        return;
    };
    if dt > until {
        d.error(
            &path,
            span_of("dt"),
            format!(
                "dt = {dt:.4e} s is longer than `until` = {until:.4e} s: the run would be a \
                 single step past its end; use dt ≤ until (e.g. `dt = 0.1 t_c`)"
            ),
        );
    }
    match scene.experiment {
        Experiment::Pair { drop, .. } => {
            // Released at rest `drop` above touching: contact after a free fall of √(2 drop/g).
            // The pair stage also runs the paper's fall of 2 d_f for comparison, with the
            // same `until`, so the longer of the two falls bounds it.
            let g = scene.scales.g;
            let fall_of = |h: f64| {
                if g > 0.0 {
                    (2.0 * h / g).sqrt()
                } else {
                    f64::INFINITY
                }
            };
            let paper = crate::scene::PAPER_DROP_DF * scene.scales.d_f;
            let (fall, what) = if drop >= paper {
                (
                    fall_of(drop),
                    format!("a fall of `drop` = {drop:.4e} m from rest"),
                )
            } else {
                (
                    fall_of(paper),
                    format!(
                        "in the comparison run from the paper's fall of {} d_f = {paper:.4e} m, \
                         which the pair stage makes beside the scenario's own",
                        crate::scene::PAPER_DROP_DF
                    ),
                )
            };
            if until <= fall {
                d.error(
                    &path,
                    span_of("until"),
                    format!(
                        "the fine reaches the target only after {fall:.4e} s ({what}), and \
                         `until` = {until:.4e} s ends the run before: \
                         there would be no contact to classify; use until > {fall:.3e} s \
                         (e.g. `until = 4 t_g`)"
                    ),
                );
            }
        }
        Experiment::Percolation { release, .. } => {
            let reach = scene.large.radius() + scene.fine.radius();
            if release < reach {
                d.error(
                    &path,
                    span_of("release"),
                    format!(
                        "`release` = {release:.4e} m above the highest bed centre puts fines \
                         inside the top bed sphere; use release ≥ R_l + R_f = {reach:.4e} m \
                         (e.g. `release = d_f + d_l`)"
                    ),
                );
            }
            // What a measurement checks against its scene is its own file's
            // (`Observed::check`); the error sits at the parameter it names.
            for measure in &scene.measures {
                let Some((param, message)) = crate::measure::check(measure, scene) else {
                    continue;
                };
                let span = c
                    .measures
                    .iter()
                    .find(|(name, _)| name.name == measure.keyword())
                    .and_then(|(_, body)| body.iter().find(|s| s.key.name == param))
                    .map_or(0..0, |s| s.value.span.clone());
                d.error(&path, span, message);
            }
        }
        Experiment::Collision { .. } => {}
    }
}

/// The neighbour grid of the percolation engine (`BedGrid::new` in the engine) needs
/// `Lx, Ly > 2 (R_max + R_f + margin) + one cell`, so that no two periodic images of a sphere
/// reach one cell; margin and cell width are computed as the engine computes them.
fn grid_fits(scene: &Scene, box_size: [f64; 3], r_max: f64) -> Result<(), String> {
    struct Reach;
    impl crate::physics::contact::ContactVisitor for Reach {
        type Output = f64;
        fn visit<L: crate::physics::contact::ContactLaw + 'static>(self, law: L) -> f64 {
            law.reach()
        }
    }
    let reach = crate::physics::contact::visit_contact_law(scene, Reach);
    let margin = (crate::physics::params::GRID_MARGIN_DL * scene.scales.d_l).max(2.0 * reach);
    let fine_radius = scene.fine.radius();
    let target = (2.0 * fine_radius).max(0.5 * r_max);
    for (axis, length) in [('x', box_size[0]), ('y', box_size[1])] {
        let cells = ((length / target).round()).max(1.0);
        let cell = length / cells;
        let needed = 2.0 * (r_max + fine_radius + margin) + cell;
        if length <= needed {
            return Err(format!(
                "bed box is too narrow in {axis} for the neighbour grid: {length} m, it must be more than {needed:.6e} m = 2 (R_bed {r_max:.6e} + R_fine {fine_radius:.6e} + margin {margin:.6e}) + one cell {cell:.6e} m; widen the box"
            ));
        }
    }
    Ok(())
}
