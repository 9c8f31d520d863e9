//! The 1-D normal-collision equation against the independent reference solver
//! (`tests/reference/`, made by an independent solver, docs/physics.md §12: SciPy DOP853 at rtol 1e-12,
//! m = m_eff) and analytic results.

use percolate::physics::collision::{NormalCollision, accuracy_table, force_curve};
use percolate::physics::params::PairConstants;
use percolate::scene::*;
use std::f64::consts::PI;

const REFERENCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference");

use crate::physics_support;

/// Baseline scene of docs/physics.md §1 with a normal law and optional restitution damping.
fn scene(young: f64, normal: NormalSpec, e_n: Option<f64>) -> Scene {
    let contact = ContactSpec {
        normal,
        damping: e_n.map(|restitution| DampingSpec::Restitution { restitution }),
        tangential: None,
        rolling: None,
        twisting: None,
    };
    physics_support::scene(young, contact, Experiment::Collision { speeds: vec![] })
}

/// σ from the DMT Bond number, `σ = Bo m_f g/(4π r_eff)` (§2.3).
fn surface_energy(bond: f64) -> f64 {
    let s = scene(1e7, NormalSpec::Hertz, None);
    let c = PairConstants::new(&s.large, &s.fine);
    bond * c.fine_mass * s.scales.g / (4.0 * PI * c.effective_radius)
}

fn dmt(young: f64, bond: f64, e_n: f64) -> Scene {
    scene(
        young,
        NormalSpec::Dmt {
            surface_energy: surface_energy(bond),
        },
        Some(e_n),
    )
}

/// Rows of a reference CSV (comment lines start with '#'; first other line is the header).
fn csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(format!("{REFERENCE}/{name}")).unwrap();
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty());
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn restitution_matches_reference_table() {
    // Tolerance 1e-4; the reference is good to 2e-11 and our rtol is 1e-10.
    let (header, rows) = csv("e_eff_vs_v0_en0.8_E1e7.csv");
    let mut worst = 0.0f64;
    for (col, name) in header.iter().enumerate().skip(2) {
        let bond: f64 = name.trim_start_matches("e_eff_Bo").parse().unwrap();
        let s = dmt(1e7, bond, 0.8);
        let collision = NormalCollision::from_scene(&s);
        for row in &rows {
            let v0: f64 = row[1].parse().unwrap();
            let expected: f64 = row[col].parse().unwrap();
            let got = collision.solve(v0);
            assert_eq!(got.stuck, expected == 0.0, "Bo {bond} v0 {v0}");
            worst = worst.max((got.e_eff - expected).abs());
        }
    }
    println!("max |Δe_eff| over the table = {worst:.3e}");
    assert!(worst <= 1e-4, "max |Δe_eff| = {worst}");
}

fn check_v_cr_table(file: &str, scene_of: impl Fn(&str, f64) -> Scene) {
    let (header, rows) = csv(file);
    let mut worst = 0.0f64;
    for row in &rows {
        let bond: f64 = row[0].parse().unwrap();
        for (col, name) in header.iter().enumerate().skip(1) {
            let s = scene_of(name, bond);
            let expected: f64 = row[col].parse::<f64>().unwrap() * s.scales.v_g;
            let got = NormalCollision::from_scene(&s).critical_velocity();
            worst = worst.max((got.v_cr / expected - 1.0).abs());
        }
    }
    println!("{file}: max relative Δv_cr = {worst:.3e}");
    // 0.5 %; bisection stops at a relative bracket of 1e-4.
    assert!(worst <= 5e-3, "relative Δv_cr = {worst}");
}

#[test]
fn critical_velocity_matches_reference_over_e_n() {
    check_v_cr_table("v_cr_vs_Bo_en_E1e7.csv", |name, bond| {
        dmt(
            1e7,
            bond,
            name.trim_start_matches("vcr_en").parse().unwrap(),
        )
    });
}

#[test]
fn critical_velocity_matches_reference_over_young() {
    check_v_cr_table("v_cr_vs_Bo_E_en0.8.csv", |name, bond| {
        dmt(name.trim_start_matches("vcr_E").parse().unwrap(), bond, 0.8)
    });
}

#[test]
fn critical_velocity_is_zero_without_cohesion() {
    let v =
        NormalCollision::from_scene(&scene(1e7, NormalSpec::Hertz, Some(0.5))).critical_velocity();
    assert_eq!((v.v_cr, v.solves), (0.0, 0));
}

#[test]
fn hertz_restitution_is_exact_for_every_speed() {
    // §3.4: the Bo = 0 equation is a linear oscillator in disguise, e_eff = e_n exactly;
    // at rtol 1e-10 the solve should be good to ~1e-9.
    for e_n in [0.2, 0.4, 0.6, 0.8, 0.95] {
        let c = NormalCollision::from_scene(&scene(1e7, NormalSpec::Hertz, Some(e_n)));
        for v0 in [1e-3, 1e-2, 0.15, 1.0, 5.0] {
            let s = c.solve(v0);
            assert!(!s.stuck);
            assert!(
                (s.e_eff - e_n).abs() < 1e-8,
                "e_n {e_n} v0 {v0}: {}",
                s.e_eff
            );
        }
    }
}

#[test]
fn contact_time_and_max_overlap_match_reference() {
    // Reference to 1e-10; the closed form (elastic) to 2e-13; tolerance 1e-7 relative.
    let (_, rows) = csv("hertz_collision_duration_v0.15.csv");
    for row in rows {
        let case = &row[0];
        let e_n = if case.starts_with("elastic") {
            None
        } else {
            Some(case.split("e_n=").nth(1).unwrap()[..3].parse().unwrap())
        };
        let s = NormalCollision::from_scene(&scene(1e7, NormalSpec::Hertz, e_n)).solve(0.15);
        let duration: f64 = row[1].parse().unwrap();
        let overlap: f64 = row[2].parse().unwrap();
        let e: f64 = row[4].parse().unwrap();
        assert!(
            (s.contact_time / duration - 1.0).abs() < 1e-7,
            "{case}: {s:?}"
        );
        assert!(
            (s.max_overlap / overlap - 1.0).abs() < 1e-7,
            "{case}: {s:?}"
        );
        assert!((s.e_eff - e).abs() < 1e-8, "{case}: {s:?}");
    }
}

#[test]
fn jkr_test_vectors() {
    // docs/physics.md §2.4, E = 1e7, Bo = 16 (σ = 1.2190e-2 rounded; the vectors use the exact
    // σ = 16 × 7.619048e-4): values given to 8 digits, so 1e-6 relative.
    let sigma = surface_energy(16.0);
    let s = scene(
        1e7,
        NormalSpec::Jkr {
            surface_energy: sigma,
        },
        None,
    );
    let curve = force_curve(&s, &[0.0, 1e-6]);
    let unloading: Vec<_> = curve.iter().filter(|c| c.branch == "unloading").collect();
    assert_eq!(unloading.len(), 2);
    assert!(
        (unloading[0].force / -2.553167e-5 - 1.0).abs() < 1e-6,
        "{curve:?}"
    );
    assert!(
        (unloading[1].force / 8.768012e-5 - 1.0).abs() < 1e-6,
        "{curve:?}"
    );
    let c = PairConstants::new(&s.large, &s.fine);
    use percolate::physics::contact::normal::jkr::jkr_contact_radius;
    let (r, e) = (c.effective_radius, c.effective_modulus);
    assert!((jkr_contact_radius(0.0, r, e, sigma) / 1.2297066e-5 - 1.0).abs() < 1e-6);
    assert!((jkr_contact_radius(1e-6, r, e, sigma) / 2.1176391e-5 - 1.0).abs() < 1e-6);
}

#[test]
fn jkr_force_curve_branches_and_pull_off() {
    let sigma = surface_energy(16.0);
    let s = scene(
        1e7,
        NormalSpec::Jkr {
            surface_energy: sigma,
        },
        None,
    );
    let c = PairConstants::new(&s.large, &s.fine);
    let r = c.effective_radius;
    let delta_c = (3.0 * PI * PI * sigma * sigma * r / (16.0 * c.effective_modulus.powi(2))).cbrt();
    assert!((delta_c / 1.37e-7 - 1.0).abs() < 5e-3); // §2.4 quotes 1.37e-7 m for Bo = 16
    let overlaps: Vec<f64> = (0..=2000)
        .map(|i| -2.0 * delta_c + i as f64 * 2e-9)
        .collect();
    let curve = force_curve(&s, &overlaps);
    let loading: Vec<_> = curve.iter().filter(|c| c.branch == "loading").collect();
    let unloading: Vec<_> = curve.iter().filter(|c| c.branch == "unloading").collect();
    assert!(loading.iter().all(|c| c.overlap > 0.0));
    let lowest = unloading
        .iter()
        .map(|c| c.overlap)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest > -delta_c && lowest < -delta_c + 2e-9,
        "separation at −δ_c"
    );
    // The unloading branch reaches its minimum −3πσR at separation (§2.4): the force at the
    // lowest sampled overlap is within the sampling step of it.
    let min_force = unloading
        .iter()
        .map(|c| c.force)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (min_force / (-3.0 * PI * sigma * r) - 1.0).abs() < 1e-3,
        "{min_force}"
    );
    // First touch: F(0) = −(8/3)πσR (§2.4).
    let f0 = force_curve(&s, &[0.0])[0].force;
    assert!((f0 / (-8.0 / 3.0 * PI * sigma * r) - 1.0).abs() < 1e-9);
}

#[test]
fn dmt_force_curve_jumps_by_pull_off() {
    let sigma = 0.003;
    let s = scene(
        1e7,
        NormalSpec::Dmt {
            surface_energy: sigma,
        },
        None,
    );
    let c = PairConstants::new(&s.large, &s.fine);
    let curve = force_curve(&s, &[-1e-7, 1e-12, 1e-6]);
    assert_eq!(curve.len(), 3);
    assert_eq!(curve[0].force, 0.0);
    assert!((curve[1].force + 4.0 * PI * sigma * c.effective_radius).abs() < 1e-12);
    let hertz = c.hertz_stiffness * 1e-9;
    assert!((curve[2].force - (hertz - 4.0 * PI * sigma * c.effective_radius)).abs() < 1e-15);
}

#[test]
fn jkr_collision_sticks_at_low_speed_and_rebounds_fast() {
    let s = scene(
        1e7,
        NormalSpec::Jkr {
            surface_energy: surface_energy(8.0),
        },
        Some(0.8),
    );
    let col = NormalCollision::from_scene(&s);
    let v = col.critical_velocity();
    assert!(v.v_cr > 0.0);
    assert!(col.solve(0.9 * v.v_cr).stuck);
    assert!(!col.solve(1.1 * v.v_cr).stuck);
    // JKR with the DMT-equivalent σ: pull-off is 0.75 F_c,DMT, so v_cr lies below DMT's.
    let v_dmt = NormalCollision::from_scene(&dmt(1e7, 8.0, 0.8)).critical_velocity();
    println!("v_cr jkr {:.5e} dmt {:.5e}", v.v_cr, v_dmt.v_cr);
    assert!(v.v_cr < v_dmt.v_cr);
}

#[test]
fn accuracy_table_error_falls_with_tolerance() {
    let rows = accuracy_table(&dmt(1e7, 8.0, 0.8));
    for r in &rows {
        println!("{r:?}");
    }
    assert!(rows.len() >= 3);
    assert!(rows.last().unwrap().error_e_eff_bo0 < 1e-9);
    assert!(rows[0].error_e_eff_bo0 > rows.last().unwrap().error_e_eff_bo0);
    assert!(
        rows.windows(2)
            .all(|w| w[1].steps_per_solve > w[0].steps_per_solve)
    );
}

/// A DMT scene at Bo with the dashpot from the net force (`restitution_net`, §3.2).
fn dmt_net(bond: f64, e_n: f64) -> Scene {
    let mut s = dmt(1e7, bond, e_n);
    s.contact.damping = Some(DampingSpec::RestitutionNet { restitution: e_n });
    s
}

/// For Hertz the dashpot from the net force is the same law: the solve gives e_n exactly.
#[test]
fn net_force_damping_is_the_hertz_dashpot_without_cohesion() {
    for e_n in [0.2, 0.8] {
        let mut s = scene(1e7, NormalSpec::Hertz, None);
        s.contact.damping = Some(DampingSpec::RestitutionNet { restitution: e_n });
        let c = NormalCollision::from_scene(&s);
        for v0 in [1e-3, 0.15, 1.0] {
            let sol = c.solve(v0);
            assert!((sol.e_eff - e_n).abs() < 1e-8, "{e_n} {v0}: {}", sol.e_eff);
        }
    }
}

/// e_eff of the net-force dashpot with DMT against an independent fixed-step RK4 of the
/// dimensional equation `m δ̈ = −(K δ^{3/2} − F_c) − damp √(m max(0, Kδ^{3/2} − F_c)/δ) δ̇`
/// (m = m_eff), and v_cr against the Hertz-stiffness dashpot: the note's factor 2 at
/// e_n = 0.8 and 3.6 at e_n = 0.2 (docs/physics.md §3.2), the same at every Bo.
#[test]
fn net_force_damping_collision_matches_an_independent_integration() {
    let (bond, e_n) = (8.0, 0.8);
    let s = dmt_net(bond, e_n);
    let c = PairConstants::new(&s.large, &s.fine);
    let (m, k) = (c.reduced_mass(), c.hertz_stiffness);
    let f_c = 4.0 * PI * surface_energy(bond) * c.effective_radius;
    let ln_e = f64::ln(e_n);
    let damp =
        1.5f64.sqrt() * 2.0 * (5.0f64 / 6.0).sqrt() * (-ln_e) / (PI * PI + ln_e * ln_e).sqrt();
    let accel = |d: f64, v: f64| {
        if d <= 0.0 {
            return 0.0;
        }
        let net = k * d.powf(1.5) - f_c;
        let eta = damp * (m * net.max(0.0) / d).sqrt();
        (-net - eta * v) / m
    };
    let solver = NormalCollision::from_scene(&s);
    let v_cr = solver.critical_velocity().v_cr;
    for v0 in [1.5 * v_cr, 4.0 * v_cr, 20.0 * v_cr] {
        let h = c.hertz_contact_time(m, v0) / 2e6;
        let (mut d, mut v) = (0.0f64, v0);
        let e_rk4 = loop {
            let k1 = (v, accel(d, v));
            let k2 = (
                v + 0.5 * h * k1.1,
                accel(d + 0.5 * h * k1.0, v + 0.5 * h * k1.1),
            );
            let k3 = (
                v + 0.5 * h * k2.1,
                accel(d + 0.5 * h * k2.0, v + 0.5 * h * k2.1),
            );
            let k4 = (v + h * k3.1, accel(d + h * k3.0, v + h * k3.1));
            let d1 = d + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            let v1 = v + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            if d1 <= 0.0 {
                // Separation inside the step: the velocity at δ = 0, linearly.
                let theta = d / (d - d1);
                break -(v + theta * (v1 - v)) / v0;
            }
            assert!(
                !(v < 0.0 && v1 >= 0.0),
                "RK4 sticks at {v0}, above v_cr {v_cr}"
            );
            (d, v) = (d1, v1);
        };
        let e = solver.solve(v0).e_eff;
        assert!((e - e_rk4).abs() < 2e-5, "v0 {v0}: solve {e}, RK4 {e_rk4}");
        // The Hertz-stiffness dashpot gives a clearly different rebound at the same speed.
        let e_hertz = NormalCollision::from_scene(&dmt(1e7, bond, e_n))
            .solve(v0)
            .e_eff;
        assert!((e - e_hertz).abs() > 1e-3, "v0 {v0}: {e} {e_hertz}");
    }
    for (e_n, ratio) in [(0.8, 2.04), (0.2, 3.60)] {
        for bond in [1.0, 8.0] {
            let hertz = NormalCollision::from_scene(&dmt(1e7, bond, e_n))
                .critical_velocity()
                .v_cr;
            let net = NormalCollision::from_scene(&dmt_net(bond, e_n))
                .critical_velocity()
                .v_cr;
            assert!(
                (hertz / net - ratio).abs() < 0.01,
                "e_n {e_n} Bo {bond}: v_cr {hertz} against {net}, ratio {}",
                hertz / net
            );
        }
    }
}
