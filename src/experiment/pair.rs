//! `pair { target, projectile, drop, offset, until, dt }`: one fine released from rest onto
//! one fixed large sphere (docs/physics.md §10).

use crate::scene::{Experiment, Integrator, PAPER_DROP_DF, Scene};
use crate::spec::args::Args;
use crate::spec::{Block, ExperimentRow, Kind, Range, key};
use crate::units::LENGTH;

/// Heights and offsets of the experiment, up to 10 km.
const DROP: Range = Range::closed(0.0, 1e4);
const OFFSET: Range = Range::closed(-1e4, 1e4);

pub const ROW: ExperimentRow = ExperimentRow {
    block: Block {
        keyword: "pair",
        names: 0,
        experiment: true,
        doc: "one fine dropped onto one fixed large sphere",
        keys: &[
            key(
                "target",
                Kind::Particle,
                Range::ANY,
                "the fixed large particle",
            ),
            key(
                "projectile",
                Kind::Particle,
                Range::ANY,
                "the fine, released from rest",
            ),
            key(
                "drop",
                Kind::Quantity(LENGTH),
                DROP,
                "fall height above first contact",
            ),
            key(
                "offset",
                Kind::Quantity(LENGTH),
                OFFSET,
                "horizontal offset from the target's axis",
            ),
            super::UNTIL,
            super::DT,
            super::INTEGRATOR,
        ],
    },
    fine: "projectile",
    large: Some("target"),
    bed: false,
    build,
    check,
};

fn build(args: &Args, integrator: Integrator) -> Experiment {
    Experiment::Pair {
        drop: args.number("drop"),
        offset: args.number("offset"),
        until: args.number("until"),
        dt: args.number("dt"),
        integrator,
    }
}

/// The offset must let the fine hit the target ([`crate::physics::pair_start`], the check
/// and message of the pair stage), and the run must last until it does.
fn check(scene: &Scene) -> Vec<(&'static str, String)> {
    let Experiment::Pair {
        drop,
        offset,
        until,
        dt,
        ..
    } = scene.experiment
    else {
        return Vec::new();
    };
    let mut problems = Vec::new();
    if let Err(e) = crate::physics::pair_start::start(scene, drop, offset) {
        problems.push(("offset", e.to_string()));
    }
    problems.extend(super::step_longer_than_run(dt, until));
    // Released at rest `drop` above touching: contact after a free fall of √(2 drop/g).
    // The pair stage also runs the paper's fall of 2 d_f for comparison, with the same
    // `until`, so the longer of the two falls bounds it.
    let g = scene.scales.g;
    let fall_of = |h: f64| {
        if g > 0.0 {
            (2.0 * h / g).sqrt()
        } else {
            f64::INFINITY
        }
    };
    let paper = PAPER_DROP_DF * scene.scales.d_f;
    let (fall, what) = if drop >= paper {
        (
            fall_of(drop),
            format!("a fall of `drop` = {drop:.4e} m from rest"),
        )
    } else {
        (
            fall_of(paper),
            format!(
                "in the comparison run from the paper's fall of {PAPER_DROP_DF} d_f = \
                 {paper:.4e} m, which the pair stage makes beside the scenario's own"
            ),
        )
    };
    if until <= fall {
        problems.push((
            "until",
            format!(
                "the fine reaches the target only after {fall:.4e} s ({what}), and \
                 `until` = {until:.4e} s ends the run before: \
                 there would be no contact to classify; use until > {fall:.3e} s \
                 (e.g. `until = 4 t_g`)"
            ),
        ));
    }
    problems
}
