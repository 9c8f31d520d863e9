//! The 3-D contact law and the single-fine step against analytic results and the 1-D solve.

use crate::physics_support;

use glam::DVec3;
use percolate::engine::fine::{ActiveContacts, FineState};
use percolate::engine::integrator::{StepParams, initial_forces, step};
use percolate::physics::collision::NormalCollision;
use percolate::physics::contact::{ContactLaw, ContactVisitor, Kinematics, visit_contact_law};
use percolate::physics::params::PairConstants;
use percolate::scene::*;
use physics_support::*;
use std::f64::consts::PI;

fn params(s: &Scene, dt: f64, gravity: bool) -> StepParams {
    let c = PairConstants::new(&s.large, &s.fine);
    StepParams {
        dt,
        gravity: if gravity {
            DVec3::new(0.0, 0.0, -s.scales.g)
        } else {
            DVec3::ZERO
        },
        fine_mass: c.fine_mass,
        fine_inertia: c.fine_inertia,
        fine_radius: c.fine_radius,
        sphere_radius: c.large_radius,
        integrator: Integrator::Synchronized,
        cap_margin: None,
        impact_steps: percolate::engine::integrator::ImpactSteps::uniform(0.0),
    }
}

fn target(visit: &mut dyn FnMut(u32, DVec3)) {
    visit(0, DVec3::ZERO)
}

fn reach(s: &Scene) -> f64 {
    s.large.radius() + s.fine.radius()
}

/// Head-on impact at v0 (no gravity, as in the 1-D equation), starting `phase` of a step's
/// travel above contact; e_eff = v_z after separation / v0 (0 if stuck).
struct HeadOn {
    scene: Scene,
    v0: f64,
    dt: f64,
    phase: f64,
}

impl ContactVisitor for HeadOn {
    type Output = f64;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> f64 {
        let p = params(&self.scene, self.dt, false);
        let gap = self.v0 * self.dt * (1.0 + self.phase);
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach(&self.scene) + gap));
        fine.velocity = DVec3::new(0.0, 0.0, -self.v0);
        let mut contacts = ActiveContacts::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let mut touched = false;
        for _ in 0..200_000 {
            let ev = step(&law, &mut fine, &mut contacts, target, &p);
            touched |= ev.contacts_after > 0;
            if touched && ev.contacts_after == 0 {
                return fine.velocity.z / self.v0;
            }
        }
        0.0
    }
}

/// Phase-averaged 3-D e_eff (16 phases of the contact start against the step grid).
fn e_eff_3d(s: &Scene, v0: f64, dt: f64) -> f64 {
    const PHASES: usize = 16;
    (0..PHASES)
        .map(|k| {
            let h = HeadOn {
                scene: s.clone(),
                v0,
                dt,
                phase: k as f64 / PHASES as f64,
            };
            visit_contact_law(s, h)
        })
        .sum::<f64>()
        / PHASES as f64
}

fn collision_scene(normal: NormalSpec, e_n: f64) -> Scene {
    scene(
        1e7,
        normal_only(normal, Some(e_n)),
        Experiment::Collision { speeds: vec![] },
    )
}

#[test]
fn head_on_impacts_match_the_1d_solve() {
    // The 3-D kernel's bound: |Δ| ≤ 2e-3 at dt = 0.1 t_c, phase-averaged, against the 1-D solve with m = m_f
    // (§14.2), at the study's e_n = 0.8 (§13.1 quotes 1.5e-3). Speeds are ≥ 8 v_cr
    // (v_cr(Bo 8, e_n 0.8) ≈ 0.006 m/s), away from the threshold. The dashpot's half-step
    // velocity makes the error first order and growing with damping (e_n = 0.4: ~1.5e-2 at
    // this step, see head_on_error_converges_at_first_order).
    let mut worst = 0.0f64;
    for (name, normal) in [
        ("hertz", NormalSpec::Hertz),
        ("dmt", dmt(8.0)),
        ("jkr", jkr(8.0)),
    ] {
        for e_n in [0.8] {
            let s = collision_scene(normal.clone(), e_n);
            let one_d = NormalCollision::with_mass(&s, s.fine.mass());
            for v0 in [0.05, 0.15, 0.4] {
                let reference = one_d.solve(v0).e_eff;
                let got = e_eff_3d(&s, v0, 0.1 * s.scales.t_c);
                println!(
                    "{name} e_n {e_n} v0 {v0}: 3-D {got:.6} 1-D {reference:.6} Δ {:+.2e}",
                    got - reference
                );
                worst = worst.max((got - reference).abs());
            }
        }
    }
    println!("max |Δe_eff| = {worst:.3e}");
    assert!(worst <= 2e-3);
}

#[test]
fn head_on_error_converges_at_first_order() {
    // §8: the half-step velocity in the dashpot makes the scheme first order for dissipation.
    // Errors at dt, dt/2, dt/4, dt/8 must fall, with an observed order of at least 0.8.
    for (name, normal) in [
        ("hertz", NormalSpec::Hertz),
        ("dmt", dmt(8.0)),
        ("jkr", jkr(8.0)),
    ] {
        let s = collision_scene(normal, 0.4);
        let v0 = 0.05;
        let reference = NormalCollision::with_mass(&s, s.fine.mass())
            .solve(v0)
            .e_eff;
        let errors: Vec<f64> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|k| (e_eff_3d(&s, v0, 0.1 * s.scales.t_c / k) - reference).abs())
            .collect();
        let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        println!("{name}: errors {errors:.3?} orders {orders:.2?}");
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{name}: {errors:?}");
        let overall = (errors[0] / errors[3]).log2() / 3.0;
        assert!(overall >= 0.8, "{name}: order {overall}");
    }
}

/// Bouncing ball: energy at the apexes over `bounces` bounces.
struct Bounces {
    scene: Scene,
    drop: f64,
    bounces: usize,
    dt: f64,
}

impl ContactVisitor for Bounces {
    type Output = Vec<f64>;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Vec<f64> {
        let s = &self.scene;
        let p = params(s, self.dt, true);
        let m = p.fine_mass;
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach(s) + self.drop));
        let mut contacts = ActiveContacts::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let energy =
            |f: &FineState| 0.5 * m * f.velocity.length_squared() + m * s.scales.g * f.position.z;
        let mut apexes = vec![energy(&fine)];
        let mut bounces = 0;
        let mut was_touching = false;
        while apexes.len() <= self.bounces {
            let vz = fine.velocity.z;
            let ev = step(&law, &mut fine, &mut contacts, target, &p);
            if was_touching && ev.contacts_after == 0 {
                bounces += 1;
            }
            was_touching = ev.contacts_after > 0;
            if vz > 0.0 && fine.velocity.z <= 0.0 && ev.contacts_after == 0 {
                apexes.push(energy(&fine));
            }
        }
        assert_eq!(bounces, self.bounces);
        apexes
    }
}

#[test]
fn elastic_bounces_conserve_energy() {
    // Bo = 0, e_n = 1, μ = 0: drift ≤ 1e-4 of the drop energy over 20 bounces.
    // Free flight under constant gravity is exact for velocity Verlet; each contact leaves an
    // energy error of random sign that scales as (Δt/t_c)^{5/2} (the force switches on inside
    // a step with F ∝ δ^{3/2}). Measured: drift 2.7e-3 (t_c/10), 2.3e-3 (t_c/20), 1.5e-4
    // (t_c/40), so the 1e-4 bound is checked at dt = t_c/80; coarser steps are printed.
    let s = scene(
        1e7,
        normal_only(NormalSpec::Hertz, None),
        Experiment::Collision { speeds: vec![] },
    );
    let drop = s.scales.d_f;
    let drop_energy = s.fine.mass() * s.scales.g * drop;
    let mut drift = f64::NAN;
    for k in [10.0, 20.0, 40.0, 80.0] {
        let dt = s.scales.t_c / k;
        let apexes = visit_contact_law(
            &s,
            Bounces {
                scene: s.clone(),
                drop,
                bounces: 20,
                dt,
            },
        );
        drift = apexes
            .iter()
            .map(|e| (e - apexes[0]).abs())
            .fold(0.0, f64::max)
            / drop_energy;
        println!("dt = t_c/{k}: max energy drift over 20 bounces = {drift:.3e} of m g h");
    }
    assert!(drift <= 1e-4);
}

/// A fine placed at rest at polar angle θ on the sphere, at its static normal overlap.
/// Returns the centre's displacement after `steps` steps, in d_f.
struct Placed {
    scene: Scene,
    theta: f64,
    steps: usize,
}

impl ContactVisitor for Placed {
    type Output = f64;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> f64 {
        let s = &self.scene;
        let c = PairConstants::new(&s.large, &s.fine);
        let p = params(s, 0.1 * s.scales.t_c, true);
        let weight = c.fine_mass * s.scales.g;
        let pull_off = match s.contact.normal {
            NormalSpec::Dmt { surface_energy } => 4.0 * PI * surface_energy * c.effective_radius,
            _ => 0.0,
        };
        // K δ^{3/2} − F_c = W cos θ (§2.2).
        let overlap = ((weight * self.theta.cos() + pull_off) / c.hertz_stiffness).powf(2.0 / 3.0);
        let n = DVec3::new(self.theta.sin(), 0.0, self.theta.cos());
        let start = (reach(s) - overlap) * n;
        let mut fine = FineState::at_rest(start);
        let mut contacts = ActiveContacts::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        for _ in 0..self.steps {
            step(&law, &mut fine, &mut contacts, target, &p);
        }
        (fine.position - start).length() / s.scales.d_f
    }
}

fn stays(bond: f64, mu: f64, theta: f64, steps: usize) -> bool {
    let s = scene(
        1e7,
        full_contact(bond, 0.2, mu),
        Experiment::Collision { speeds: vec![] },
    );
    let moved = visit_contact_law(
        &s,
        Placed {
            scene: s.clone(),
            theta,
            steps,
        },
    );
    // §14.5: at rest = within 0.01 d_f.
    moved < 0.01
}

#[test]
fn static_friction_holds_iff_coulomb_allows() {
    // §11.5: stays iff μ(cosθ + 2Bo) ≥ sinθ; test ±10 % around the critical μ*(θ).
    for (bond, theta_deg) in [(2.0, 60.0), (2.0, 120.0), (4.0, 95.0)] {
        let theta = f64::to_radians(theta_deg);
        let mu_star = theta.sin() / (theta.cos() + 2.0 * bond);
        assert!(
            stays(bond, 1.1 * mu_star, theta, 100_000),
            "Bo {bond} θ {theta_deg}: should stay"
        );
        assert!(
            !stays(bond, 0.9 * mu_star, theta, 100_000),
            "Bo {bond} θ {theta_deg}: should slide"
        );
    }
}

#[test]
fn critical_friction_matches_theory() {
    // §11.5: μ_c(Bo) = 1/√(4Bo² − 1) at θ_max = arccos(−1/(2Bo)); bisect the simulated
    // threshold (1e5 steps each) to 0.3 % and require 2 % agreement.
    for bond in [2.0, 4.0] {
        let mu_c = 1.0 / (4.0 * bond * bond - 1.0f64).sqrt();
        let theta = (-1.0 / (2.0 * bond)).acos();
        let (mut lo, mut hi) = (0.9 * mu_c, 1.1 * mu_c);
        assert!(stays(bond, hi, theta, 100_000) && !stays(bond, lo, theta, 100_000));
        while hi - lo > 3e-3 * mu_c {
            let mid = 0.5 * (lo + hi);
            if stays(bond, mid, theta, 100_000) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let simulated = 0.5 * (lo + hi);
        println!(
            "Bo {bond}: μ_c theory {mu_c:.5} simulated {simulated:.5} ({:+.2} %)",
            100.0 * (simulated / mu_c - 1.0)
        );
        assert!((simulated / mu_c - 1.0).abs() < 0.02);
    }
}

/// Quasi-static JKR pull-off: lower δ in small steps from a compressed contact and return
/// (last overlap with contact, normal force there).
struct PullOff;

impl ContactVisitor for PullOff {
    type Output = (f64, f64);
    fn visit<L: ContactLaw + 'static>(self, law: L) -> (f64, f64) {
        let mut history = L::History::default();
        let mut last = (f64::NAN, f64::NAN);
        let mut overlap = 1e-7;
        let step = 1e-11;
        while law.touching(overlap, true) {
            let k = Kinematics {
                overlap,
                n_full: DVec3::Z,
                n_half: DVec3::Z,
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
                dt: 1e-6,
            };
            last = (overlap, law.compute(&k, &mut history).normal_force);
            overlap -= step;
        }
        last
    }
}

#[test]
fn jkr_pull_off_separates_at_minus_delta_c() {
    let sigma = surface_energy(16.0);
    let s = scene(
        1e7,
        full_contact(16.0, 0.8, 0.3),
        Experiment::Collision { speeds: vec![] },
    );
    let mut s = s;
    s.contact.normal = NormalSpec::Jkr {
        surface_energy: sigma,
    };
    let c = PairConstants::new(&s.large, &s.fine);
    let delta_c = (3.0 * PI * PI * sigma * sigma * c.effective_radius
        / (16.0 * c.effective_modulus.powi(2)))
    .cbrt();
    let (overlap, force) = visit_contact_law(&s, PullOff);
    let pull_off = 3.0 * PI * sigma * c.effective_radius;
    println!(
        "separates at δ = {overlap:.5e} (−δ_c = {:.5e}), F = {force:.6e} (−3πσr = {:.6e})",
        -delta_c, -pull_off
    );
    assert!(overlap > -delta_c && overlap <= -delta_c + 1e-11);
    // dF/dδ = 0 at −δ_c (the force minimum), so a 1e-11 m step changes F by ≪ 1e-6 relative.
    assert!((force / -pull_off - 1.0).abs() < 1e-6);
    assert!((law_reach(&s) - delta_c).abs() < 1e-15);
}

struct Reach;
impl ContactVisitor for Reach {
    type Output = f64;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> f64 {
        law.reach()
    }
}
fn law_reach(s: &Scene) -> f64 {
    visit_contact_law(s, Reach)
}

/// A fine spinning about a horizontal axis, held at its DMT equilibrium overlap on top of the
/// sphere without gravity or friction: only rolling resistance acts on ω.
struct Spin {
    scene: Scene,
    omega0: f64,
    time: f64,
}

impl ContactVisitor for Spin {
    type Output = (f64, f64);
    fn visit<L: ContactLaw + 'static>(self, law: L) -> (f64, f64) {
        let s = &self.scene;
        let c = PairConstants::new(&s.large, &s.fine);
        let p = params(s, 0.1 * s.scales.t_c, false);
        let NormalSpec::Dmt { surface_energy } = s.contact.normal else {
            unreachable!()
        };
        let pull_off = 4.0 * PI * surface_energy * c.effective_radius;
        let overlap = (pull_off / c.hertz_stiffness).powf(2.0 / 3.0);
        let start = DVec3::new(0.0, 0.0, reach(s) - overlap);
        let mut fine = FineState::at_rest(start);
        fine.angular_velocity = DVec3::new(self.omega0, 0.0, 0.0);
        let mut contacts = ActiveContacts::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let steps = (self.time / p.dt).round() as usize;
        for _ in 0..steps {
            step(&law, &mut fine, &mut contacts, target, &p);
        }
        (fine.angular_velocity.x, (fine.position - start).length())
    }
}

#[test]
fn sds_rolling_resistance_decelerates_a_spinning_fine() {
    // At the cap the SDS torque is r_eff μ_r F_n0 with F_n0 = K δ^{3/2} + F_c = 2F_c at the
    // DMT equilibrium (§4, §5), so I ω̇ = −r_eff μ_r 2F_c: ω falls linearly. After half the
    // stopping time ω = ω0/2; 1 % covers the few steps the spring needs to reach its cap.
    let bond = 8.0;
    let mut contact = normal_only(dmt(bond), Some(0.5));
    contact.rolling = Some(RollingSpec::Sds {
        friction: 0.5,
        stiffness: None,
        damping: None,
    });
    let s = scene(1e7, contact, Experiment::Collision { speeds: vec![] });
    let c = PairConstants::new(&s.large, &s.fine);
    let pull_off = 4.0 * PI * surface_energy(bond) * c.effective_radius;
    // Large ω0 so that the stop takes ~350 steps (the cap is reached in the first step).
    let omega0 = 2000.0;
    let stop = c.fine_inertia * omega0 / (c.effective_radius * 0.5 * 2.0 * pull_off);
    let (omega, moved) = visit_contact_law(
        &s,
        Spin {
            scene: s.clone(),
            omega0,
            time: 0.5 * stop,
        },
    );
    println!(
        "stop time {stop:.4e} s; ω(t_stop/2) = {omega:.4} rad/s (ω0/2 = {})",
        omega0 / 2.0
    );
    assert!((omega / (0.5 * omega0) - 1.0).abs() < 0.01);
    assert!(
        moved < 1e-3 * s.scales.d_f,
        "no tangential force: the centre stays"
    );
    // Long after the stop the spring and the (half-critical) dashpot leave it at rest.
    let (omega_late, _) = visit_contact_law(
        &s,
        Spin {
            scene: s.clone(),
            omega0,
            time: 2.0 * stop,
        },
    );
    assert!(omega_late.abs() < 1e-2 * omega0, "{omega_late}");
}

/// Head-on impact that reports adhesion: stuck iff the velocity reverses on the unloading
/// side while still in contact (the 1-D criterion, §12).
struct Sticks {
    scene: Scene,
    v0: f64,
    dt: f64,
    phase: f64,
}

impl ContactVisitor for Sticks {
    type Output = bool;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> bool {
        let p = params(&self.scene, self.dt, false);
        let gap = self.v0 * self.dt * (1.0 + self.phase);
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach(&self.scene) + gap));
        fine.velocity = DVec3::new(0.0, 0.0, -self.v0);
        let mut contacts = ActiveContacts::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let mut touched = false;
        loop {
            let vz = fine.velocity.z;
            let ev = step(&law, &mut fine, &mut contacts, target, &p);
            touched |= ev.contacts_after > 0;
            if touched && ev.contacts_after == 0 {
                return false;
            }
            if ev.contacts_after > 0 && vz > 0.0 && fine.velocity.z <= 0.0 {
                return true;
            }
        }
    }
}

/// Median 3-D sticking threshold over 16 contact phases, by bisection on v0.
fn threshold_3d(s: &Scene, dt: f64, guess: f64) -> f64 {
    let mostly_sticks = |v0: f64| {
        (0..16)
            .filter(|&k| {
                let run = Sticks {
                    scene: s.clone(),
                    v0,
                    dt,
                    phase: k as f64 / 16.0,
                };
                visit_contact_law(s, run)
            })
            .count()
            >= 8
    };
    let (mut lo, mut hi) = (0.5 * guess, 2.0 * guess);
    assert!(mostly_sticks(lo) && !mostly_sticks(hi));
    while hi - lo > 1e-4 * hi {
        let mid = 0.5 * (lo + hi);
        if mostly_sticks(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn sticking_threshold_converges_to_the_1d_critical_velocity() {
    // §8: at Δt ≈ 1e-5 s (≈ 0.1 t_c) the median DEM threshold lies +0.7 % (e_n = 0.8) and
    // +16–19 % (e_n = 0.2) above the 1-D v_cr, halving with each halving of Δt. Bounds: 2 %
    // and 25 % at 0.1 t_c, and a deviation that falls by at least 1.5× per halving.
    for (e_n, bound) in [(0.8, 0.02), (0.2, 0.25)] {
        let s = scene(
            1e7,
            normal_only(dmt(8.0), Some(e_n)),
            Experiment::Collision { speeds: vec![] },
        );
        let v_cr = NormalCollision::with_mass(&s, s.fine.mass())
            .critical_velocity()
            .v_cr;
        let deviations: Vec<f64> = [1.0, 2.0, 4.0]
            .iter()
            .map(|k| threshold_3d(&s, 0.1 * s.scales.t_c / k, v_cr) / v_cr - 1.0)
            .collect();
        println!(
            "e_n {e_n}: v_cr(1-D, m_f) = {v_cr:.5e} m/s; 3-D threshold at dt = 0.1, 0.05, 0.025 t_c: {:+.2?} %",
            deviations.iter().map(|d| 100.0 * d).collect::<Vec<_>>()
        );
        assert!(deviations[0].abs() < bound);
        assert!(
            deviations.windows(2).all(|w| w[1].abs() * 1.5 < w[0].abs()),
            "{deviations:?}"
        );
    }
}

struct HistorySize;
impl ContactVisitor for HistorySize {
    type Output = usize;
    fn visit<L: ContactLaw + 'static>(self, _law: L) -> usize {
        std::mem::size_of::<L::History>()
    }
}

#[test]
fn absent_sub_models_carry_no_history() {
    let bare = scene(
        1e7,
        normal_only(dmt(4.0), Some(0.8)),
        Experiment::Collision { speeds: vec![] },
    );
    assert_eq!(visit_contact_law(&bare, HistorySize), 0);
    let full = scene(
        1e7,
        full_contact(4.0, 0.8, 0.3),
        Experiment::Collision { speeds: vec![] },
    );
    // ξ (3 f64) + ξ_r (3 f64) + ξ_tw (1 f64).
    assert_eq!(visit_contact_law(&full, HistorySize), 7 * 8);
    let mut friction_only = bare.clone();
    friction_only.contact.tangential = full.contact.tangential.clone();
    assert_eq!(visit_contact_law(&friction_only, HistorySize), 3 * 8);
}
