//! `collision { target, projectile, speeds }`: head-on impacts from the 1-D normal-collision
//! equation with the two-body reduced mass (docs/physics.md §9, §14.2).

use crate::scene::{Experiment, Integrator, Scene};
use crate::spec::args::Args;
use crate::spec::{Block, ExperimentRow, Kind, Range, key};
use crate::units::VELOCITY;

/// Impact speeds, from 1 nm/s (slower, the contact's scales underflow long before any
/// physics changes: a fine at 1 nm/s sticks at any cohesion) up to 10 km/s (beyond, impacts
/// are no longer elastic–plastic contacts).
const SPEED: Range = Range::closed(1e-9, 1e4);

pub const ROW: ExperimentRow = ExperimentRow {
    block: Block {
        keyword: "collision",
        names: 0,
        experiment: true,
        doc: "head-on normal collision, the 1-D overlap equation",
        keys: &[
            key("target", Kind::Particle, Range::ANY, "the large particle"),
            key(
                "projectile",
                Kind::Particle,
                Range::ANY,
                "the fine particle",
            ),
            key("speeds", Kind::Quantities(VELOCITY), SPEED, "impact speeds"),
        ],
    },
    fine: "projectile",
    large: Some("target"),
    bed: false,
    build,
    check,
};

fn build(args: &Args, _: Integrator) -> Experiment {
    Experiment::Collision {
        speeds: args.numbers("speeds"),
    }
}

fn check(_: &Scene) -> Vec<(&'static str, String)> {
    Vec::new()
}
