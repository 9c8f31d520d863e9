//! The bench's kernel probes: e_eff of head-on impacts against the 1-D
//! normal-collision reference, and the energy drift of an elastic bounce.

use percolate::bench::default_scene;
use percolate::bench::kernel::{elastic_energy_drift, impact_error, impact_restitution};
use percolate::scene::{Integrator, NormalSpec, Scene};

fn dt(scene: &Scene, dt_tc: f64) -> f64 {
    dt_tc * scene.scales.t_c
}

/// The bench scene's contact (DMT Bo = 8, e_n = 0.8): the phase-averaged e_eff error at
/// 0.1 t_c is 1.3e-3 (measured); 2e-3 is the bound.
#[test]
fn e_eff_error_at_a_tenth_of_t_c_is_below_2e_3() {
    let scene = default_scene();
    let e = impact_error(&scene, dt(&scene, 0.1), Integrator::Synchronized);
    assert!(e.mean_phase_error < 2e-3, "{e:?}");
    // Every speed rebounds (v_cr ≈ 0.03 v_g at Bo = 8, E = 10 MPa), so the comparison is
    // between two rebounds, not two zeros.
    assert!(e.rows.iter().all(|r| r.e_reference > 0.7), "{e:?}");
}

/// Without cohesion the reference is exact, e_eff = e_n for every speed (§3.4).
#[test]
fn e_eff_of_hertz_with_restitution_damping_is_e_n() {
    let mut scene = default_scene();
    scene.contact.normal = NormalSpec::Hertz;
    let e = impact_error(&scene, dt(&scene, 0.1), Integrator::Synchronized);
    for r in &e.rows {
        // Exactness of the reference: far below any integration error.
        assert!((r.e_reference - 0.8).abs() < 1e-8, "{r:?}");
    }
    assert!(e.mean_phase_error < 2e-3, "{e:?}");
}

/// First order: each halving of Δt divides the worst-phase error by ≈ 2. Measured ratios
/// 0.41, 0.60 (Bo = 8) and 0.41, 0.51 (Bo = 0); a ratio in [0.25, 0.75] is an order
/// between 0.4 and 2, and excludes both no convergence and a misread second order.
#[test]
fn e_eff_error_shrinks_at_first_order() {
    for bond in [true, false] {
        let mut scene = default_scene();
        if !bond {
            scene.contact.normal = NormalSpec::Hertz;
        }
        let worst: Vec<f64> = [0.1, 0.05, 0.025]
            .iter()
            .map(|&d| {
                impact_error(&scene, dt(&scene, d), Integrator::Synchronized).worst_phase_error
            })
            .collect();
        for w in worst.windows(2) {
            let ratio = w[1] / w[0];
            assert!((0.25..=0.75).contains(&ratio), "bond {bond}: {worst:?}");
        }
    }
}

/// A single head-on impact has a fixed normal, so the synchronized frame (§7.2) changes
/// nothing: both orderings give the same bits.
#[test]
fn head_on_impacts_do_not_see_the_ordering() {
    let scene = default_scene();
    let v0 = 0.5 * scene.scales.v_g;
    let a = impact_restitution(&scene, dt(&scene, 0.1), Integrator::Synchronized, v0, 0.3);
    let b = impact_restitution(&scene, dt(&scene, 0.1), Integrator::Standard, v0, 0.3);
    assert_eq!(a, b);
    assert!(a > 0.7 && a < 0.85, "{a}");
}

/// Energy of an elastic bounce: conserved in the limit, the drift shrinks with Δt (measured
/// 3.1e-2 at 0.1 t_c, 3.7e-5 at 0.025 t_c over 20 bounces).
#[test]
fn elastic_energy_drift_shrinks_with_dt() {
    let scene = default_scene();
    let coarse = elastic_energy_drift(&scene, dt(&scene, 0.1), Integrator::Synchronized);
    let fine = elastic_energy_drift(&scene, dt(&scene, 0.025), Integrator::Synchronized);
    assert!(coarse.is_finite() && fine.is_finite());
    assert!(fine.abs() < 1e-3, "{fine}");
    assert!(fine.abs() < 0.1 * coarse.abs(), "{coarse} {fine}");
}
