//! `percolation { fines, count, release, until, dt }`: fines released above the static bed
//! and followed until they are trapped, leave at the bottom or the run ends
//! (docs/physics.md §11).

use crate::scene::{Experiment, Integrator, Scene};
use crate::spec::args::Args;
use crate::spec::{Block, ExperimentRow, Kind, Range, key};
use crate::units::LENGTH;

/// Release heights, up to 10 km either way.
const RELEASE: Range = Range::closed(-1e4, 1e4);
/// Fines are numbered with `u32`.
const COUNT: Range = Range {
    lo: Some((1.0, true)),
    hi: Some((u32::MAX as f64, true)),
};

pub const ROW: ExperimentRow = ExperimentRow {
    block: Block {
        keyword: "percolation",
        names: 0,
        experiment: true,
        doc: "fines percolating through the static bed",
        keys: &[
            key("fines", Kind::Particle, Range::ANY, "the fine particle"),
            key("count", Kind::Integer, COUNT, "number of fines"),
            key(
                "release",
                Kind::Quantity(LENGTH),
                RELEASE,
                "release height above the highest bed centre",
            ),
            super::UNTIL,
            super::DT,
            super::INTEGRATOR,
        ],
    },
    fine: "fines",
    large: None,
    bed: true,
    build,
    check,
};

fn build(args: &Args, integrator: Integrator) -> Experiment {
    Experiment::Percolation {
        count: args.count("count") as usize,
        release: args.number("release"),
        until: args.number("until"),
        dt: args.number("dt"),
        integrator,
    }
}

/// A step longer than the run, and fines released inside the top bed sphere.
fn check(scene: &Scene) -> Vec<(&'static str, String)> {
    let Experiment::Percolation {
        release, until, dt, ..
    } = scene.experiment
    else {
        return Vec::new();
    };
    let mut problems: Vec<_> = super::step_longer_than_run(dt, until).into_iter().collect();
    let reach = scene.large.radius() + scene.fine.radius();
    if release < reach {
        problems.push((
            "release",
            format!(
                "`release` = {release:.4e} m above the highest bed centre puts fines \
                 inside the top bed sphere; use release ≥ R_l + R_f = {reach:.4e} m \
                 (e.g. `release = d_f + d_l`)"
            ),
        ));
    }
    problems
}
