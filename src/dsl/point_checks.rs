//! Checks of a built sweep point that `run` would otherwise fail on: the bed's inputs or file,
//! the neighbour grid's box width, the pair experiment's start, a damping law that the
//! normal law or the integrator does not support.

use super::structure::Checked;
use crate::diag::Diagnostics;
use crate::scene::*;

/// A bed file's box and bed diameter (their bits), and what loading it gave: the largest
/// sphere diameter and, for a moving bed, its frame count and interval (s); or the error
/// message of `crate::bed::load`.
type LoadedBed = (([u64; 3], u64), Result<(f64, Option<(usize, f64)>), String>);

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
    if let Some(message) = motion_problem(scene) {
        d.error(&path, span_of("motion"), message);
    }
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
                    .and_then(|b| {
                        let moving =
                            crate::bed::import::load_trajectory(file, *box_size, Some(d_l))?
                                .filter(|t| !t.is_static())
                                .map(|t| (t.frames.len(), t.interval));
                        Ok((b.max_diameter(), moving))
                    })
                    .map_err(|e| e.to_string());
                beds.0.push((key, r.clone()));
                r
            });
            match result {
                Ok((d_max, moving)) => {
                    if let Some((frames, interval)) = moving {
                        for message in moving_bed_problems(scene, frames, interval) {
                            d.error(&path, span_of("from"), message);
                        }
                    }
                    (*box_size, 0.5 * d_max)
                }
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

/// What a bed moving along a dump's frames does not support (docs/physics.md §16.4).
fn moving_bed_problems(scene: &Scene, frames: usize, interval: f64) -> Vec<String> {
    let what = format!(
        "the bed file is a moving bed ({frames} frames, {interval:.4e} s apart, {:.4e} s in all)",
        (frames - 1) as f64 * interval
    );
    let mut problems = Vec::new();
    if let Some(Integrator::Adaptive { .. }) = scene.experiment.integrator() {
        problems.push(format!(
            "{what}; the default adaptive integrator calibrates its impacts on fixed spheres:              add `integrator = synchronized` (with `dt = 0.1 t_c`) to the experiment block"
        ));
    }
    if !scene.motion.is_static() {
        problems.push(format!(
            "{what}, and the bed block also has a `motion`: remove the `motion` (a moving              bed moves as its frames say)"
        ));
    }
    if let Some(until) = scene.experiment.until()
        && until > (frames - 1) as f64 * interval * (1.0 + 1e-12)
    {
        problems.push(format!(
            "{what}, and the run lasts until = {until:.4e} s, past its last frame: use              until ≤ {:.4e} s, or write more frames",
            (frames - 1) as f64 * interval
        ));
    }
    if scene.measures.iter().any(|m| m.is("energy")) {
        problems.push(format!(
            "{what}; `measure energy` balances a fine's energy among fixed spheres, and moving              spheres do work on it that the account does not hold: remove `measure energy`"
        ));
    }
    problems
}

/// A vibration that the engine's staircase of frame gravity cannot resolve, or a
/// measurement that has no meaning in a moving frame (docs/physics.md §16.1).
fn motion_problem(scene: &Scene) -> Option<String> {
    let Motion::Vibration { frequency, .. } = scene.motion else {
        return None;
    };
    let pieces = crate::physics::params::VIBRATION_PIECES_PER_PERIOD;
    if let Some(dt) = scene.experiment.dt()
        && frequency * dt * pieces > 1.0
    {
        return Some(format!(
            "a vibration at {frequency:.4e} Hz has fewer than {pieces} steps per period at \
             dt = {dt:.4e} s: the bed's acceleration is held over whole steps, {pieces} pieces \
             per period, for an error below 1e-4 of the amplitude; use frequency ≤ \
             {:.4e} Hz or a shorter dt",
            1.0 / (pieces * dt)
        ));
    }
    if scene.measures.iter().any(|m| m.is("energy")) {
        return Some(
            "`measure energy` balances a fine's energy in a static bed; in a vibrating bed \
             the frame's inertial force does work that the account does not hold; remove \
             `measure energy`, or use `motion = static`"
                .into(),
        );
    }
    None
}

/// What the experiment's own file checks against its scene (a step longer than the run, a
/// pair run that ends before the fine reaches the target or whose offset misses it, fines
/// released inside the top bed sphere), then what each measurement's file checks
/// (snapshots after the run): reported before any work, each at the key it names.
pub(super) fn experiment_checks(c: &Checked, scene: &Scene, d: &mut Diagnostics) {
    let path = c.prog.files[0].clone();
    let span_of = |key: &str| {
        c.experiment
            .as_ref()
            .and_then(|(_, b)| b.get(key).map(|s| s.value.span.clone()))
            .unwrap_or(0..0)
    };
    let row = crate::experiment::row(scene.experiment.keyword()).expect("an experiment's row");
    for (key, message) in (row.check)(scene) {
        d.error(&path, span_of(key), message);
    }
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

/// The dashpot built from the net force (`restitution_net`, docs/physics.md §3.2) is
/// defined for the laws whose force is `K δ^{3/2} − F_c` (`hertz`, `dmt`), and the adaptive
/// integrator is calibrated and verified for `η_n = C δ^{1/4}` only: refuse it with `jkr`
/// (at the contact's `damping`) and with `integrator = adaptive` (at the experiment's
/// `integrator`, or its block when the default is taken).
pub(super) fn damping_checks(c: &Checked, scene: &Scene, d: &mut Diagnostics) {
    let Some(damping) = scene
        .contact
        .damping
        .as_ref()
        .filter(|s| s.from_net_force())
    else {
        return;
    };
    let path = c.prog.files[0].clone();
    let e = damping.hertz_restitution().unwrap_or(0.8);
    let label = damping.label(&|x| format!("{x}"));
    if let NormalSpec::Jkr { .. } = scene.contact.normal {
        let span = c.contact.as_ref().map_or(0..0, |b| {
            b.get("damping")
                .map_or(b.span.clone(), |s| s.value.span.clone())
        });
        d.error_with(
            &path,
            span,
            format!(
                "`{label}` builds the dashpot from the net force K δ^{{3/2}} − F_c, which is defined for `normal = hertz` or `dmt`, not for `jkr`"
            ),
            vec![format!(
                "valid: `damping = restitution({e})` with `jkr`, or `normal = dmt(…)` or `hertz` with `{label}`"
            )],
        );
    }
    if let Some(Integrator::Adaptive { .. }) = scene.experiment.integrator() {
        let span = c.experiment.as_ref().map_or(0..0, |(_, b)| {
            b.get("integrator")
                .map_or(b.span.clone(), |s| s.value.span.clone())
        });
        d.error_with(
            &path,
            span,
            format!(
                "`{label}` is not supported by the adaptive integrator (the default), which is calibrated and verified for the dashpot η_n = C δ^{{1/4}} of `restitution` only"
            ),
            vec![format!(
                "valid: `integrator = synchronized` or `integrator = standard`, or `damping = restitution({e})`"
            )],
        );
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
