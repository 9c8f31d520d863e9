//! Coulomb caps and the tangent-plane rule of the history springs (docs/physics.md §4–§7.2).

use crate::physics_support;

use glam::DVec3;
use percolate::engine::fine::{ActiveContacts, FineState};
use percolate::engine::integrator::{StepParams, initial_forces, step};
use percolate::engine::pair::initial_position;
use percolate::physics::contact::damping::Restitution;
use percolate::physics::contact::damping::restitution::restitution_damping_coefficient;
use percolate::physics::contact::normal::{Dmt, NormalModel};
use percolate::physics::contact::rolling::{RollingModel, Sds};
use percolate::physics::contact::slot::SlotInput;
use percolate::physics::contact::tangential::{Mindlin, TangentialModel};
use percolate::physics::contact::twisting::{Marshall, TwistingModel};
use percolate::physics::contact::{ContactHistory, FrozenLaw};
use percolate::physics::params::PairConstants;
use percolate::scene::Integrator;
use physics_support::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn unit(rng: &mut Pcg64Mcg) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.length() > 0.1 && v.length() < 1.0 {
            return v.normalize();
        }
    }
}

/// Random but physical slot inputs: a slowly turning frame, random slip and spin, cap force
/// and contact radius varying from step to step (loading and unloading).
fn random_input(rng: &mut Pcg64Mcg, n: DVec3) -> SlotInput {
    let n_full = (n + 1e-3 * unit(rng)).normalize();
    let a = rng.random_range(1e-6..2e-5);
    let eta = rng.random_range(0.0..1e-4);
    SlotInput {
        dt: 1e-5,
        n_half: n,
        n_full,
        contact_radius: a,
        cap_force: rng.random_range(0.0..1e-4),
        normal_damping: eta,
        slip: rng.random_range(0.0..0.01) * unit(rng),
        rolling_velocity: rng.random_range(0.0..0.01) * unit(rng),
        twist_rate: rng.random_range(-50.0..50.0),
        friction: 0.3,
        tangential_damping: eta,
    }
}

#[test]
fn springs_never_exceed_their_caps() {
    // Every output is capped exactly (round-off only: 1e-12 relative), for random sequences.
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mindlin = Mindlin {
        stiffness: 9.34e6,
        friction: 0.3,
        damping_ratio: 1.0,
    };
    let sds = Sds {
        friction: 0.5,
        stiffness: None,
        damping: None,
        tangential_stiffness: 9.34e6,
        inertia: 7.975e-15,
        effective_radius: 2.5e-4,
    };
    let marshall = Marshall {
        shear_modulus: 1.1676e6,
        lammps_stiffness: false,
    };
    let lammps = Marshall {
        shear_modulus: 1.1676e6,
        lammps_stiffness: true,
    };
    let (mut xi, mut xr, mut xw, mut xl) = (DVec3::ZERO, DVec3::ZERO, 0.0, 0.0);
    let mut n = DVec3::Z;
    let (mut capped_t, mut capped_r) = (0, 0);
    for _ in 0..100_000 {
        let input = random_input(&mut rng, n);
        let f_t = mindlin.force(&input, &mut xi);
        let cap_t = 0.3 * input.cap_force;
        assert!(
            f_t.length() <= cap_t * (1.0 + 1e-12),
            "{} > {cap_t}",
            f_t.length()
        );
        capped_t += (f_t.length() > cap_t * (1.0 - 1e-9)) as usize;
        let f_r = sds.pseudo_force(&input, &mut xr);
        let cap_r = 0.5 * input.cap_force;
        assert!(f_r.length() <= cap_r * (1.0 + 1e-12));
        capped_r += (f_r.length() > cap_r * (1.0 - 1e-9)) as usize;
        let cap_w = 2.0 / 3.0 * input.contact_radius * 0.3 * input.cap_force;
        assert!(marshall.torque(&input, &mut xw).abs() <= cap_w * (1.0 + 1e-12));
        assert!(lammps.torque(&input, &mut xl).abs() <= cap_w * (1.0 + 1e-12));
        // The springs end each step in the tangent plane of n_full (§7.2.4, §7.2.5), up to
        // the 1e-10 threshold of the rotation rule.
        let k = mindlin.stiffness * input.contact_radius;
        assert!(xi.dot(input.n_full).abs() * k <= 1e-10 * cap_t + 1e-12 * k * xi.length());
        n = input.n_full;
    }
    // The sequences exercise both regimes.
    println!("capped: tangential {capped_t}, rolling {capped_r} of 100000");
    assert!(capped_t > 1000 && capped_t < 99_000);
    assert!(capped_r > 1000 && capped_r < 99_000);
}

#[test]
fn tangential_spring_follows_the_tangent_plane_while_sliding_around_the_sphere() {
    // The slide_trap case (Bo 8, e_n 0.2, μ 0.02, drop 0.25 d_f): the fine slides ~110°
    // around the sphere. At every step the Mindlin spring stays ⊥ n_full and its force
    // (x_γt = 0, so F_t = −k_t a ξ) never exceeds μ F_n0 = μ (K δ^{3/2} + F_c).
    let s = pair_scene(8.0, 0.2, 0.02, 0.25);
    let c = PairConstants::new(&s.large, &s.fine);
    let normal = Dmt::new(&c, surface_energy(8.0));
    let mu = 0.02;
    let law = FrozenLaw {
        normal,
        damping: Restitution {
            coefficient: restitution_damping_coefficient(
                0.2,
                c.effective_modulus,
                c.effective_radius,
                c.fine_mass,
            ),
        },
        tangential: Mindlin {
            stiffness: 8.0 * c.effective_shear_modulus,
            friction: mu,
            damping_ratio: 0.0,
        },
        rolling: Sds {
            friction: 0.5,
            stiffness: None,
            damping: None,
            tangential_stiffness: 8.0 * c.effective_shear_modulus,
            inertia: c.fine_inertia,
            effective_radius: c.effective_radius,
        },
        twisting: Marshall {
            shear_modulus: c.effective_shear_modulus,
            lammps_stiffness: false,
        },
        fine_radius: c.fine_radius,
        effective_radius: c.effective_radius,
    };
    let percolate::scene::Experiment::Pair {
        drop, offset, dt, ..
    } = s.experiment
    else {
        unreachable!()
    };
    let p = StepParams {
        dt,
        gravity: DVec3::new(0.0, 0.0, -s.scales.g),
        fine_mass: c.fine_mass,
        fine_inertia: c.fine_inertia,
        fine_radius: c.fine_radius,
        sphere_radius: c.large_radius,
        integrator: Integrator::Synchronized,
        cap_margin: None,
        impact_steps: percolate::engine::integrator::ImpactSteps::uniform(0.0),
    };
    let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
    let mut fine = FineState::at_rest(initial_position(&s, drop, offset).unwrap());
    let mut contacts = ActiveContacts::<ContactHistory<DVec3, DVec3, f64>>::new();
    initial_forces(&law, &mut fine, &mut contacts, target, &p);
    let (mut first, mut last) = (None, DVec3::ZERO);
    let mut worst_plane = 0.0f64;
    let mut worst_cap = 0.0f64;
    for _ in 0..20_000 {
        step(&law, &mut fine, &mut contacts, target, &p);
        let Some((_, h)) = contacts.iter().next() else {
            continue;
        };
        let n_full = fine.position.normalize();
        let overlap = c.large_radius + c.fine_radius - fine.position.length();
        first.get_or_insert(n_full);
        last = n_full;
        if h.tangential.length() > 0.0 {
            worst_plane = worst_plane.max(h.tangential.dot(n_full).abs() / h.tangential.length());
        }
        let k = law.tangential.stiffness * normal.contact_radius(overlap);
        let cap = mu * normal.cap_force(normal.elastic_force(overlap), 0.0);
        worst_cap = worst_cap.max((k * h.tangential).length() / cap);
    }
    let swept = first.unwrap().angle_between(last).to_degrees();
    println!(
        "swept {swept:.1}°, max |ξ·n|/|ξ| = {worst_plane:.2e}, max |F_t|/(μF_n0) = {worst_cap:.12}"
    );
    assert!(swept > 90.0);
    // Rotation threshold 1e-10 μF_n0/(k_t a) relative to a spring near its cap: ≲ 1e-9.
    assert!(worst_plane < 1e-9);
    assert!(worst_cap <= 1.0 + 1e-9);
}
