//! Head-on impacts just above the sticking threshold, where trapping is decided: the
//! adaptive default against the gravity-consistent 1-D reference (`head_on_reference`,
//! adaptive Dormand–Prince at rtol 1e-10), over the laws of the accuracy grid.
//!
//! Why these speeds: e_eff ∝ √(v − v_cr) magnifies any energy error of the impact near v_cr,
//! and a contact just above it crawls out against the full pull-off for far longer than a
//! Hertz contact time, so a scheme that is accurate at 0.3 and 1 v_g can still stick where
//! the reference rebounds.

use crate::physics_support::*;
use percolate::bench::kernel::{HEAD_ON_PHASES, HeadOnProbe, head_on_reference};
use percolate::scene::*;

/// A head-on pair scene with the normal law and its dashpot only (e_n = 1: undamped).
fn head_on_scene(young: f64, normal: NormalSpec, e_n: f64) -> Scene {
    scene(
        young,
        normal_only(normal, (e_n < 1.0).then_some(e_n)),
        Experiment::Pair {
            drop: 0.0,
            offset: 0.0,
            until: 1.0,
            dt: 1e-5,
            integrator: Integrator::default(),
        },
    )
}

const ADAPTIVE: Integrator = Integrator::Adaptive {
    tolerance: Integrator::DEFAULT_TOLERANCE,
};

/// The cohesive laws of the accuracy grid (E × Bo × DMT/JKR × e_n), plus the off-grid laws
/// on which sticking was misjudged.
fn laws() -> Vec<(String, Scene)> {
    let mut out = Vec::new();
    for young in [1e5, 1e7, 1e9] {
        for bo in [8.0, 100.0] {
            for (name, normal) in [("dmt", dmt(bo)), ("jkr", jkr(bo))] {
                for e_n in [0.05, 0.2, 0.4, 0.8] {
                    let label = format!("E {young:e} {name} Bo {bo} e_n {e_n}");
                    out.push((label, head_on_scene(young, normal.clone(), e_n)));
                }
            }
        }
    }
    for (label, young, normal, e_n) in [
        ("off-grid JKR Bo 50 e_n 0.5 E 5e6", 5e6, jkr(50.0), 0.5),
        ("off-grid DMT Bo 2 e_n 0.95 E 1e7", 1e7, dmt(2.0), 0.95),
        ("off-grid DMT Bo 2 e_n 0.2 E 5e10", 5e10, dmt(2.0), 0.2),
    ] {
        out.push((label.to_string(), head_on_scene(young, normal, e_n)));
    }
    out
}

/// Target: at 1.001, 1.003, 1.01 and 1.1 v_cr, every onset phase sticks exactly when the
/// reference does, and |e_eff − e_ref| ≤ 1e-4 (≤ 1e-3 at 1.001 and 1.003 v_cr, where
/// d e_eff / d v ∝ 1/√(v − v_cr) is 3–5× steeper than at 1.01).
#[test]
fn adaptive_near_threshold_classifies_every_phase_as_the_reference() {
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for (label, s) in laws() {
        let reference = head_on_reference(&s);
        let v_cr = reference.critical_velocity().v_cr;
        let probe = HeadOnProbe::new(&s, 0.1 * s.scales.t_c, ADAPTIVE);
        for (factor, bound) in [(1.001, 1e-3), (1.003, 1e-3), (1.01, 1e-4), (1.1, 1e-4)] {
            let v0 = factor * v_cr;
            let e_ref = reference.solve(v0).e_eff;
            let mut stuck = 0;
            let mut err = 0.0f64;
            for k in 0..HEAD_ON_PHASES {
                let e = probe.run(v0, k as f64 / HEAD_ON_PHASES as f64).e_eff;
                if (e == 0.0) != (e_ref == 0.0) {
                    stuck += 1;
                }
                err = err.max((e - e_ref).abs());
            }
            worst = worst.max(err / bound);
            if stuck > 0 || err > bound {
                failures.push(format!(
                    "{label} at {factor} v_cr: e_ref {e_ref:.5}, {stuck}/{HEAD_ON_PHASES} \
                     phases classified otherwise, worst error {err:.2e} (bound {bound:.0e})"
                ));
            }
        }
    }
    println!("worst error / bound: {worst:.3}");
    for f in &failures {
        println!("{f}");
    }
    assert!(failures.is_empty(), "{} failures", failures.len());
}
