//! The bed's own DEM under Lees–Edwards shear (docs/physics.md §17): energy against the
//! boundary work, a linear mean profile, thread-count determinism, refusal of unstable
//! steps, rest at zero rate, and the contact formulas against `physics::contact`.

use glam::DVec3;
use percolate::bed::Bed;
use percolate::bed::shear::{self, ShearError, ShearSpec, contact, lees_edwards::LeesEdwards};

const D_L: f64 = 4e-3;

/// A 4 × 4 × 4 d_l triply periodic box at φ = 0.6 (73 spheres).
fn small_bed() -> Bed {
    shear::periodic_bed([4.0 * D_L; 3], 0.6, D_L, 1).unwrap()
}

/// An elastic, frictionless bed: `K_c + K_rot + U − W` constant, where W is the trapezoidal
/// integral of `−γ̇ V P_xz` (Evans & Morriss). Without the boundary work the same account
/// is off by the whole heating, so the check can fail.
#[test]
fn elastic_bed_conserves_energy_plus_boundary_work() {
    let spec = ShearSpec {
        rate: 2.0,
        restitution: 1.0,
        friction: 0.0,
        dt_tc: 0.005,
        warmup: 0.0,
        duration: 0.2,
        frame_interval: 0.1,
        ..ShearSpec::default()
    };
    let run = shear::run(&small_bed(), &spec).unwrap();
    let e = run.stats.energy;
    let relative = e.max_imbalance / e.kinetic_mean;
    eprintln!(
        "elastic shear: max |ΔE − W| = {:.3e} J, mean K = {:.3e} J, ratio {relative:.2e}, W = {:.3e} J",
        e.max_imbalance, e.kinetic_mean, e.boundary_work
    );
    assert!(
        relative < 1e-4,
        "energy imbalance {relative:e} of the kinetic energy"
    );
    // The boundary work is what heats the bed: far larger than the imbalance.
    assert!(e.boundary_work > 1e3 * e.max_imbalance, "{e:?}");
    assert!(e.dissipated.abs() <= e.max_imbalance);
}

/// Steady shear of the default (frictional, e_n = 0.8) bed: mean v_x in one-diameter z bins
/// lies within 2 % of γ̇ L_z on its fitted line and on the imposed γ̇ z + b (fitted slope
/// within 5 %: 2.4 % low on this 73-sphere box, 1 % on 587 spheres), and the shear stress of
/// the two halves of the window agrees within three standard errors.
#[test]
fn steady_profile_is_linear() {
    let spec = ShearSpec {
        warmup: 1.0,
        duration: 2.0,
        ..ShearSpec::default()
    };
    let run = shear::run(&small_bed(), &spec).unwrap();
    let s = &run.stats;
    eprintln!(
        "profile {:?}, slope {:.4} 1/s, max deviation {:.2e} γ̇ L_z; σ_xz = {:.1} ± {:.1} Pa, p = {:.1} ± {:.1} Pa",
        s.profile.u,
        s.profile.slope,
        s.profile.max_deviation,
        s.shear_stress.mean,
        s.shear_stress.se,
        s.pressure.mean,
        s.pressure.se
    );
    assert!(s.profile.max_deviation < 0.02, "{:?}", s.profile);
    // Against the imposed line u = γ̇ z + b too (b fitted): this also catches slip
    // concentrated at one z, which a fitted slope would absorb.
    let offset = s
        .profile
        .z
        .iter()
        .zip(&s.profile.u)
        .map(|(z, u)| u - spec.rate * z)
        .sum::<f64>()
        / s.profile.z.len() as f64;
    let imposed = s
        .profile
        .z
        .iter()
        .zip(&s.profile.u)
        .map(|(z, u)| (u - spec.rate * z - offset).abs())
        .fold(0.0, f64::max)
        / (spec.rate * 4.0 * D_L);
    eprintln!("deviation from γ̇ z + b: {imposed:.2e} γ̇ L_z");
    assert!(
        imposed < 0.02,
        "{imposed} of γ̇ L_z from the imposed profile"
    );
    assert!(
        (s.profile.slope / spec.rate - 1.0).abs() < 0.05,
        "{:?}",
        s.profile
    );
    let (a, b) = s.shear_stress_halves;
    assert!(
        (a.mean - b.mean).abs() < 3.0 * (a.se.powi(2) + b.se.powi(2)).sqrt(),
        "not steady: {a:?} then {b:?}"
    );
    assert!(s.shear_stress.mean > 0.0 && s.pressure.mean > 0.0);
    let frames = (spec.duration / spec.frame_interval).round() as usize;
    assert!(
        run.frames.len().abs_diff(frames) <= 1,
        "{} frames",
        run.frames.len()
    );
}

fn frame_bytes(run: &shear::ShearRun) -> Vec<u8> {
    let mut out = Vec::new();
    for f in &run.frames {
        out.extend(f.t.to_le_bytes());
        out.extend(f.shift.to_le_bytes());
        for v in f.positions.iter().chain(&f.velocities).chain(&f.spins) {
            for c in v.to_array() {
                out.extend(c.to_le_bytes());
            }
        }
    }
    for row in run.stats.pressure_tensor {
        for e in row {
            out.extend(e.mean.to_le_bytes());
        }
    }
    out
}

/// 1 and 2 rayon threads give the same bytes, on a bed large enough (about 2000 spheres,
/// 7000 pairs) for the parallel force and gather loops to run.
#[test]
fn same_bytes_with_one_and_two_threads() {
    let bed = shear::periodic_bed([12.0 * D_L; 3], 0.6, D_L, 3).unwrap();
    let dt = shear::time_step(&bed, &ShearSpec::default()).unwrap();
    let spec = ShearSpec {
        rate: 20.0,
        warmup: 150.0 * dt,
        duration: 100.0 * dt,
        frame_interval: 25.0 * dt,
        ..ShearSpec::default()
    };
    let in_pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| shear::run(&bed, &spec).unwrap())
    };
    let (one, two) = (in_pool(1), in_pool(2));
    assert!(one.stats.coordination > 1.0, "the bed must be in contact");
    assert_eq!(
        blake3::hash(&frame_bytes(&one)),
        blake3::hash(&frame_bytes(&two))
    );
    assert_eq!(one.frames, two.frames);
}

/// A step the bed cannot take is refused by `check`, and by `run` before any work, with the
/// cause and a bound to use.
#[test]
fn unstable_rate_or_step_is_refused_before_work() {
    let bed = small_bed();
    let fast = ShearSpec {
        rate: 2000.0,
        ..ShearSpec::default()
    };
    let err = shear::check(&bed, &fast).unwrap_err();
    let message = err.to_string();
    eprintln!("{message}");
    assert!(message.contains("shear rate 2000"), "{message}");
    assert!(message.contains("use rate ≤"), "{message}");
    assert!(
        matches!(
            err,
            ShearError::RateTooFastForHertz { .. } | ShearError::RateTooFastForImages { .. }
        ),
        "{err:?}"
    );
    let started = std::time::Instant::now();
    assert_eq!(shear::run(&bed, &fast).unwrap_err(), err);
    assert!(started.elapsed().as_secs_f64() < 0.05, "refused after work");

    // The largest rate the message names passes.
    let max_rate = match err {
        ShearError::RateTooFastForHertz { max_rate, .. }
        | ShearError::RateTooFastForImages { max_rate, .. } => max_rate,
        _ => unreachable!(),
    };
    let ok = ShearSpec {
        rate: 0.99 * max_rate,
        ..fast
    };
    assert!(
        shear::check(&bed, &ok).is_ok() || 0.99 * max_rate < fast.rate,
        "{:?}",
        shear::check(&bed, &ok)
    );

    // A coarse step resolves slow collisions but not those of a fast shear.
    let coarse = ShearSpec {
        dt_tc: 0.25,
        rate: 5e4,
        reference_speed: 1e-3,
        youngs_modulus: 1e11,
        ..ShearSpec::default()
    };
    let err = shear::check(&bed, &coarse).unwrap_err();
    eprintln!("{err}");
    assert!(err.to_string().contains("unstable"), "{err}");

    let long = ShearSpec {
        dt_tc: 0.5,
        ..ShearSpec::default()
    };
    let err = shear::check(&bed, &long).unwrap_err();
    assert_eq!(err, ShearError::StepTooLong { dt_tc: 0.5 });
    assert!(err.to_string().contains("dt_tc ≤ 0.3"), "{err}");

    let small_box = shear::periodic_bed([2.5 * D_L, 4.0 * D_L, 4.0 * D_L], 0.5, D_L, 1).unwrap();
    let err = shear::check(&small_box, &ShearSpec::default()).unwrap_err();
    assert!(
        matches!(err, ShearError::BoxTooSmall { axis: 'x', .. }),
        "{err:?}"
    );
    let negative = ShearSpec {
        friction: -0.1,
        ..ShearSpec::default()
    };
    assert!(
        shear::check(&bed, &negative)
            .unwrap_err()
            .to_string()
            .contains("friction = -0.1")
    );
}

/// At γ̇ = 0 the overlap-free packing stays exactly where it is: no force, no drift, no stress.
#[test]
fn zero_rate_stays_at_rest() {
    let bed = small_bed();
    let spec = ShearSpec {
        rate: 0.0,
        warmup: 0.0,
        duration: 0.5,
        ..ShearSpec::default()
    };
    let start = shear::initial_packing(&bed, &spec).unwrap();
    let run = shear::run(&bed, &spec).unwrap();
    let last = run.frames.last().unwrap();
    let le = LeesEdwards::new(DVec3::from(bed.box_size), 0.0);
    let moved = start
        .iter()
        .zip(&last.positions)
        .map(|(a, b)| le.separation(*a, *b).0.length())
        .fold(0.0, f64::max);
    let speed = last
        .velocities
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max);
    eprintln!(
        "zero rate: largest displacement {:.2e} d, speed {speed:.2e} m/s",
        moved / D_L
    );
    assert_eq!(moved, 0.0, "drifted {moved:e} m");
    assert_eq!(speed, 0.0, "moving at {speed:e} m/s");
    assert_eq!(run.stats.coordination, 0.0);
    assert_eq!(last.shift, 0.0);
    assert!(
        run.stats.shear_stress.mean.abs() < 1e-3,
        "{:?}",
        run.stats.shear_stress
    );
}

/// The Lees–Edwards arithmetic: the nearest image across z carries the offset, and a sphere
/// wrapped across z keeps its peculiar velocity.
#[test]
fn lees_edwards_images_and_wrap() {
    let mut le = LeesEdwards::new(DVec3::new(4.0, 4.0, 4.0), 0.5);
    le.advance(3.0); // shift = 0.5 · 4 · 3 = 6 → 2 (mod 4)
    assert!((le.shift - 2.0).abs() < 1e-12);
    // b near the bottom, a near the top: a sees b's upper image at x_b + 2.
    let (sep, kz) = le.separation(DVec3::new(3.0, 1.0, 3.9), DVec3::new(0.5, 1.0, 0.1));
    assert_eq!(kz, 1.0);
    assert!((sep - DVec3::new(0.5, 0.0, -0.2)).length() < 1e-12, "{sep}");
    assert_eq!(le.image_velocity(DVec3::ZERO, kz).x, 2.0);
    let (mut x, mut v) = (DVec3::new(1.0, 1.0, 4.1), DVec3::new(0.3, 0.0, 0.1));
    let peculiar = v - le.streaming(x.z);
    le.wrap(&mut x, &mut v);
    assert!((x - DVec3::new(3.0, 1.0, 0.1)).length() < 1e-12, "{x}");
    assert!((v - le.streaming(x.z) - peculiar).length() < 1e-12);
    // Pair search against brute force on a sheared random cloud.
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let cloud: Vec<DVec3> = (0..300)
        .map(|_| DVec3::new(4.0 * next(), 4.0 * next(), 4.0 * next()))
        .collect();
    let listed = le.pairs_within(&cloud, 1.2);
    let mut brute = Vec::new();
    for i in 0..cloud.len() {
        for j in i + 1..cloud.len() {
            if le.separation(cloud[i], cloud[j]).0.length() < 1.2 {
                brute.push((i as u32, j as u32));
            }
        }
    }
    assert_eq!(listed, brute);
}

/// The large–large constants are the fine–large formulas of `physics::contact`.
#[test]
fn contact_formulas_match_physics() {
    use percolate::physics::contact::damping::restitution::restitution_damping_coefficient;
    use percolate::physics::contact::normal::hertz::hertz_force;
    let material = contact::Material {
        youngs_modulus: 1e7,
        poisson_ratio: 0.17,
        restitution: 0.8,
        friction: 0.3,
        tangential_damping: 0.0,
    };
    let m = 2500.0 * std::f64::consts::PI / 6.0 * D_L.powi(3);
    let c = contact::PairConstants::new(&material, 0.5 * D_L, 0.5 * D_L, m, m);
    let e_eff = 1e7 / (2.0 * (1.0 - 0.17f64.powi(2)));
    let r_eff = 0.25 * D_L;
    let overlap = 1e-5;
    let mut xi = DVec3::ZERO;
    let k = contact::Kinematics {
        separation: DVec3::new(0.0, 0.0, D_L - overlap),
        velocity: DVec3::ZERO,
        spin_i: DVec3::ZERO,
        spin_j: DVec3::ZERO,
        radius_i: 0.5 * D_L,
        radius_j: 0.5 * D_L,
        dt: 0.0,
    };
    let f = contact::contact_force(&c, &material, &k, &mut xi).unwrap();
    let expected = hertz_force(4.0 / 3.0 * e_eff * r_eff.sqrt(), overlap);
    assert!(
        (f.force.z / expected - 1.0).abs() < 1e-12,
        "{} {expected}",
        f.force.z
    );
    let expected = restitution_damping_coefficient(0.8, e_eff, r_eff, 0.5 * m);
    assert!((c.damping / expected - 1.0).abs() < 1e-12);
    // §4: k_t = 8 G_eff, G_eff = 1/(2 · 2(2−ν)(1+ν)/E) = 1.167624e6 Pa at E = 1e7.
    assert!((c.tangential / (8.0 * 1.167624e6 * r_eff.sqrt()) - 1.0).abs() < 1e-6);
}
