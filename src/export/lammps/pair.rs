//! The deck of a `pair` scene: one fine released onto one fixed sphere (docs/lammps.md,
//! docs/physics.md §10, §14.6).

use std::fmt::Write as _;

use super::coeffs::{PairCoeffs, write_pair_style};
use super::{Deck, SKIN_DF, header, num, point_json};
use crate::engine::pair::{SLIDE_CONTACT_TC, STICK_ANGLE_DEG};
use crate::engine::rest::REST_RADIUS_DF;
use crate::physics::pair_start;
use crate::scene::{Experiment, Scenario, Scene};

/// The deck of one pair point (its coefficients already checked).
pub(super) fn deck(scenario: &Scenario, scene: &Scene, coeffs: &PairCoeffs) -> Deck {
    let Experiment::Pair {
        drop,
        offset,
        until,
        dt,
        ..
    } = scene.experiment
    else {
        unreachable!("only pair scenes reach the deck writer")
    };
    let reach = coeffs.reach;
    // The checker refuses an offset that misses the target.
    let start = pair_start::start(scene, drop, offset).expect("checked pair start");
    let steps = (until / dt).ceil() as u64;
    let half = 2.0 * reach + drop;
    let mut d = String::new();
    let w = &mut d;
    header(
        w,
        scenario,
        scene,
        &[format!(
            "Writes p{P}-trajectory.txt: every step, the fine's centre relative to the target's, and its velocity (SI).",
            P = scene.point
        )],
    );
    let _ = writeln!(w, "boundary        m m m");
    let _ = writeln!(w, "newton          off");
    let _ = writeln!(w, "comm_modify     vel yes");
    let _ = writeln!(
        w,
        "region          box block {a} {b} {a} {b} {a} {b} units box",
        a = num(-half),
        b = num(half)
    );
    let _ = writeln!(w, "create_box      2 box");
    let _ = writeln!(
        w,
        "# atom 1: the target `{}`, held fixed; atom 2: the fine `{}`, released from rest",
        scene.large.name, scene.fine.name
    );
    let _ = writeln!(w, "create_atoms    2 single 0 0 0 units box");
    let _ = writeln!(
        w,
        "create_atoms    1 single {} {} {} units box",
        num(start.x),
        num(start.y),
        num(start.z)
    );
    for (ty, p) in [(1, &scene.fine), (2, &scene.large)] {
        let _ = writeln!(w, "set             type {ty} diameter {}", num(p.diameter));
        let _ = writeln!(w, "set             type {ty} density {}", num(p.density));
    }
    let _ = writeln!(w, "group           fine type 1");
    let _ = writeln!(w, "group           target type 2");
    let _ = writeln!(w);
    write_pair_style(w, coeffs);
    let _ = writeln!(
        w,
        "neighbor        {} bin",
        num(SKIN_DF * scene.fine.diameter)
    );
    let _ = writeln!(w, "neigh_modify    delay 0 every 1 check yes");
    let _ = writeln!(w);
    let _ = writeln!(w, "fix             freeze target freeze");
    let _ = writeln!(
        w,
        "fix             gravity fine gravity {} vector 0 0 -1",
        num(scene.scales.g)
    );
    let _ = writeln!(w, "fix             integrate fine nve/sphere");
    let _ = writeln!(w, "timestep        {}", num(dt));
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "variable        r equal sqrt((x[2]-x[1])^2+(y[2]-y[1])^2+(z[2]-z[1])^2)"
    );
    let _ = writeln!(
        w,
        "fix             trajectory all print 1 \"$(step) $(time:%.17g) $(x[2]-x[1]:%.17g) $(y[2]-y[1]:%.17g) $(z[2]-z[1]:%.17g) $(vx[2]:%.17g) $(vy[2]:%.17g) $(vz[2]:%.17g)\" file p{P}-trajectory.txt screen no title \"# step t_s x_m y_m z_m vx vy vz\"",
        P = scene.point
    );
    // percolate's pair run stops once the fine has left the target below its centre and
    // falls (§14.6); the deck does the same, so that it does not integrate a long fall.
    let _ = writeln!(
        w,
        "variable        gone equal \"(z[2] < z[1]) && (v_r > {}) && (vz[2] < 0)\"",
        num(coeffs.separation)
    );
    let _ = writeln!(
        w,
        "fix             gone all halt 1 v_gone > 0.5 error continue"
    );
    let _ = writeln!(w, "thermo          10000");
    let _ = writeln!(w, "run             {steps}");

    let json = serde_json::json!({
        "dt_s": dt,
        "until_s": until,
        "steps": steps,
        "reach_m": reach,
        "separation_m": coeffs.separation,
        "d_f_m": scene.fine.diameter,
        "t_c_s": scene.scales.t_c,
        "t_g_s": scene.scales.t_g,
        "slide_contact_tc": SLIDE_CONTACT_TC,
        "stick_angle_deg": STICK_ANGLE_DEG,
        "rest_radius_df": REST_RADIUS_DF,
    });
    Deck {
        point: scene.point,
        files: vec![
            (format!("p{}.lammps", scene.point), d),
            (format!("p{}.json", scene.point), point_json(scene, json)),
        ],
    }
}
