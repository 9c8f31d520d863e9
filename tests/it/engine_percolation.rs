//! The percolation engine (docs/physics.md §10, §11, §14.5–§14.7; issues #4, #5) on small scenes:
//! a 4 × 4 × 8 d_l bed (147 spheres) and a few hundred fines.

use crate::engine_support;

use engine_support::*;
use percolate::bed::Bed;
use percolate::engine::percolation::*;
use percolate::measure::recording::{PercolationRun, Recording, run_percolation};
use percolate::scene::{Experiment, Measure, Param, Scene};

/// The collision events and v_hor samples, and the snapshots at `snapshots` (s), as the
/// measurements that record them ask for them.
fn all_records(scene: &Scene, snapshots: &[f64]) -> Recording {
    let mut s = scene.clone();
    s.measures = vec![
        Measure::new("collisions", Vec::new()),
        Measure::new("horizontal_velocity", vec![("bins", Param::Count(60))]),
    ];
    if !snapshots.is_empty() {
        s.measures.push(Measure::new(
            "positions",
            vec![("at", Param::Numbers(snapshots.to_vec()))],
        ));
    }
    Recording::of(&s, &EngineSettings::default())
}

fn count(run: &PercolationRun, state: FinalState) -> usize {
    run.fines.iter().filter(|f| f.state == state).count()
}

fn share(run: &PercolationRun, state: FinalState) -> f64 {
    count(run, state) as f64 / run.fines.len() as f64
}

fn dt_of(scene: &Scene) -> f64 {
    match scene.experiment {
        Experiment::Percolation { dt, .. } => dt,
        _ => unreachable!(),
    }
}

/// Without the wall clock, which is not part of determinism.
fn deterministic(mut run: PercolationRun) -> PercolationRun {
    run.stats.wall_seconds = 0.0;
    run
}

fn in_threads(threads: usize, f: impl FnOnce() -> PercolationRun + Send) -> PercolationRun {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Distance from `p` to the nearest bed-sphere surface minus R_f (periodic in x, y): < 0 in
/// contact. Brute force, independent of the engine's grid.
fn gap(bed: &Bed, p: glam::DVec3, fine_radius: f64) -> f64 {
    let [lx, ly, _] = bed.box_size;
    bed.centres
        .iter()
        .zip(&bed.diameters)
        .map(|(c, d)| {
            let mut s = p - *c;
            s.x -= lx * (s.x / lx).round();
            s.y -= ly * (s.y / ly).round();
            s.length() - 0.5 * d - fine_radius
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn one_and_two_threads_give_identical_records() {
    let mut scene = scene(&Knobs {
        count: 300,
        until_tg: 30.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let t_g = scene.scales.t_g;
    let recording = all_records(&scene, &[0.0, 5.0 * t_g, 12.5 * t_g]);
    let settings = EngineSettings::default();
    let one = in_threads(1, || {
        deterministic(run(&scene, &bed, &recording, &settings))
    });
    let two = in_threads(2, || {
        deterministic(run(&scene, &bed, &recording, &settings))
    });
    assert!(count(&one, FinalState::Trapped) > 0 && one.collisions().len() > 1000);
    assert_eq!(one, two);
    // A different seed gives different release points (the streams really use the seed).
    scene.seed += 1;
    let other = deterministic(run(&scene, &bed, &recording, &settings));
    assert_ne!(other.fines[0].position, one.fines[0].position);
}

#[test]
fn records_are_sorted_and_consistent() {
    let scene = scene(&Knobs {
        count: 200,
        until_tg: 30.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let t_g = scene.scales.t_g;
    let recording = all_records(&scene, &[12.0 * t_g, 0.0, 30.0 * t_g]);
    let settings = EngineSettings::default();
    let r = run(&scene, &bed, &recording, &settings);
    let dt = dt_of(&scene);
    let top = bed.top();
    // Events and samples in (fine, t) order; samples on the global grid, below the top.
    assert!(
        r.collisions()
            .windows(2)
            .all(|w| (w[0].fine, w[0].t) < (w[1].fine, w[1].t))
    );
    assert!(
        r.samples()
            .windows(2)
            .all(|w| (w[0].fine, w[0].t) < (w[1].fine, w[1].t))
    );
    for s in &r.samples() {
        let n = (s.t / dt).round();
        assert!(
            (s.t / dt - n).abs() < 1e-6
                && (n as u64).is_multiple_of(settings.sample_interval_steps)
        );
        assert!(s.z < top && s.v_hor.is_finite());
    }
    // Each fine's collision count equals its events; a first impact comes after the fall
    // from the release plane, with a positive approach speed.
    for f in &r.fines {
        let events: Vec<_> = r
            .collisions()
            .into_iter()
            .filter(|e| e.fine == f.fine)
            .collect();
        assert_eq!(events.len(), f.collisions as usize);
        for e in &events {
            assert!(e.v_normal > 0.0 && e.v_tangential >= 0.0, "{e:?}");
            assert!(e.t <= f.t_end + 1e-12);
        }
        if let Some(first) = events.first() {
            // Free fall from rest: free_before is the time since release, t.
            assert!((first.free_before - first.t).abs() < 1e-12);
        }
        // The last phase is open (no rebound) for trapped fines.
        if f.state == FinalState::Trapped {
            assert!(!events.last().unwrap().rebounded);
        }
        assert!(f.position.x >= 0.0 && f.position.x < bed.box_size[0]);
        assert!(f.position.y >= 0.0 && f.position.y < bed.box_size[1]);
    }
    // Snapshots in time order, one row per fine each; at t = 0 every fine is at release, at
    // `until` the rows are the final records.
    let per = r.fines.len();
    assert_eq!(r.snapshots().len(), 3 * per);
    assert!(
        r.snapshots()[..per]
            .iter()
            .all(|s| s.time == 0.0 && s.state == "moving")
    );
    for (s, f) in r.snapshots()[..per].iter().zip(&r.fines) {
        assert_eq!(s.position.z, f.z_release);
    }
    for (s, f) in r.snapshots()[2 * per..].iter().zip(&r.fines) {
        assert_eq!(s.fine, f.fine);
        assert_eq!(s.position, f.position);
        let want = match f.state {
            FinalState::Trapped => "trapped",
            FinalState::Exited => "exited",
            FinalState::Free => "moving",
        };
        assert_eq!(s.state, want);
    }
    // A fine trapped or exited before 12 t_g shows that state at 12 t_g.
    for (s, f) in r.snapshots()[per..2 * per].iter().zip(&r.fines) {
        if f.state != FinalState::Free && f.t_end <= 12.0 * t_g - dt {
            assert_eq!(s.position, f.position);
        }
    }
}

#[test]
fn recording_nothing_changes_no_final_state() {
    let scene = scene(&Knobs {
        count: 100,
        until_tg: 20.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let settings = EngineSettings::default();
    let bare = run(&scene, &bed, &Recording::default(), &settings);
    let full = run(&scene, &bed, &all_records(&scene, &[]), &settings);
    assert!(
        bare.collisions().is_empty() && bare.samples().is_empty() && bare.snapshots().is_empty()
    );
    assert_eq!(bare.fines, full.fines);
}

#[test]
fn free_fall_above_the_bed_is_the_exact_parabola() {
    // 0.25 t_g of fall covers g t²/2 = d_l/32 < the release gap (d_f above the highest sphere
    // top): no contact, so both modes follow z = z_r − g t²/2. Velocity Verlet is exact for a
    // constant force; the bound 1e-12 d_l is round-off of ~2500 steps at |z| ~ 10 d_l.
    let scene = scene(&Knobs {
        count: 50,
        until_tg: 0.25,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let dt = dt_of(&scene);
    for exact_free_flight in [true, false] {
        let settings = EngineSettings {
            exact_free_flight,
            ..Default::default()
        };
        let r = run(&scene, &bed, &Recording::default(), &settings);
        let t = r.stats.steps_per_fine as f64 * dt;
        for f in &r.fines {
            let z = f.z_release - 0.5 * scene.scales.g * t * t;
            assert!(
                (f.position.z - z).abs() < 1e-12 * scene.scales.d_l,
                "{f:?} vs {z}"
            );
            assert_eq!((f.state, f.collisions), (FinalState::Free, 0));
        }
        if exact_free_flight {
            // One jump per fine, no integrated step.
            assert_eq!(r.stats.contact_steps, 0);
            assert_eq!(r.stats.free_flight_jumps, 50);
        } else {
            assert_eq!(r.stats.contact_steps, 50 * r.stats.steps_per_fine);
        }
    }
}

#[test]
fn exact_free_flight_matches_fixed_stepping_to_round_off() {
    // Over 2 t_g every fine falls into the bed and collides a few times (~2 events each).
    // The jump and the steps differ by round-off (1e-16 relative); each collision with a
    // convex sphere amplifies a perturbation (a dispersing billiard, ~×10–30 per collision
    // here, measured), so only a short horizon can be compared trajectory by trajectory:
    // 1e-8 d_l leaves two decades above the 8e-10 d_l measured. Longer runs agree in
    // distribution (next test).
    let mut scene = scene(&Knobs {
        count: 300,
        until_tg: 2.0,
        ..Default::default()
    });
    // The fixed-step scheme, whose steps the jump replaces (the adaptive default
    // flies the exact parabola in both modes).
    set_synchronized(&mut scene);
    let bed = bed_of(&scene);
    let recording = all_records(&scene, &[]);
    let exact = run(&scene, &bed, &recording, &EngineSettings::default());
    let fixed = run(
        &scene,
        &bed,
        &recording,
        &EngineSettings {
            exact_free_flight: false,
            ..Default::default()
        },
    );
    assert!(exact.stats.steps_skipped > 10 * exact.stats.contact_steps);
    assert!(exact.collisions().len() > 300);
    for (a, b) in exact.fines.iter().zip(&fixed.fines) {
        assert!(
            (a.position - b.position).length() < 1e-8 * scene.scales.d_l,
            "{a:?}\n{b:?}"
        );
        assert_eq!(
            (a.state, a.collisions, a.contacts_at_end),
            (b.state, b.collisions, b.contacts_at_end)
        );
    }
    assert_eq!(exact.collisions().len(), fixed.collisions().len());
    for (a, b) in exact.collisions().iter().zip(&fixed.collisions()) {
        assert_eq!(
            (a.fine, a.t, a.bed_sphere, a.rebounded),
            (b.fine, b.t, b.bed_sphere, b.rebounded)
        );
        assert!(
            (a.v_normal - b.v_normal).abs() < 1e-6 * b.v_normal,
            "{a:?}\n{b:?}"
        );
    }
    // Samples inside a jump are taken on the parabola at the same grid steps.
    assert_eq!(exact.samples().len(), fixed.samples().len());
    for (a, b) in exact.samples().iter().zip(&fixed.samples()) {
        assert_eq!((a.fine, a.t, a.in_contact), (b.fine, b.t, b.in_contact));
        assert!((a.z - b.z).abs() < 1e-8 * scene.scales.d_l && (a.v_hor - b.v_hor).abs() < 1e-8);
    }
}

#[test]
fn exact_free_flight_matches_fixed_stepping_in_distribution() {
    // Beyond the Lyapunov horizon individual fines differ, so compare outcome shares:
    // paired runs (same releases) of n = 400 fines; a share difference of a binomial
    // proportion has SE ≤ √(2 · 0.25/n) = 0.035 (unpaired bound), allow 3 SE = 0.11.
    let scene = scene(&Knobs {
        count: 400,
        until_tg: 40.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let exact = run(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings::default(),
    );
    let fixed = run(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings {
            exact_free_flight: false,
            ..Default::default()
        },
    );
    for state in [FinalState::Trapped, FinalState::Exited, FinalState::Free] {
        let (a, b) = (share(&exact, state), share(&fixed, state));
        println!("{}: exact {a:.3} fixed {b:.3}", state.as_str());
        assert!((a - b).abs() < 0.11, "{state:?}: {a} vs {b}");
    }
    let mean_collisions = |r: &PercolationRun| {
        r.fines.iter().map(|f| f.collisions as f64).sum::<f64>() / r.fines.len() as f64
    };
    let (a, b) = (mean_collisions(&exact), mean_collisions(&fixed));
    println!("collisions per fine: exact {a:.2} fixed {b:.2}");
    assert!((a - b).abs() < 0.15 * b);
    println!(
        "work: exact {} steps + {} jumps, fixed {} steps",
        exact.stats.contact_steps, exact.stats.free_flight_jumps, fixed.stats.contact_steps
    );
    assert!(exact.stats.contact_steps < fixed.stats.contact_steps / 2);
}

#[test]
fn retirement_changes_no_result() {
    // §14.5: a stuck contact below its caps cannot creep, so integrating trapped fines to
    // `until` must give the same states, times, contacts, events and samples; positions may
    // differ only by the residual vibration inside the rest ball (0.01 d_f).
    let scene = scene(&Knobs {
        count: 300,
        until_tg: 40.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let recording = all_records(&scene, &[20.0 * scene.scales.t_g]);
    let retired = run(&scene, &bed, &recording, &EngineSettings::default());
    let kept = run(
        &scene,
        &bed,
        &recording,
        &EngineSettings {
            retire: false,
            ..Default::default()
        },
    );
    assert!(count(&retired, FinalState::Trapped) > 100);
    assert!(
        retired.stats.steps_retired > 0 && kept.stats.steps_retired < retired.stats.steps_retired
    );
    let d_f = scene.scales.d_f;
    for (a, b) in retired.fines.iter().zip(&kept.fines) {
        assert_eq!(
            (a.state, a.t_end, a.collisions, a.contacts_at_end),
            (b.state, b.t_end, b.collisions, b.contacts_at_end),
            "fine {}",
            a.fine
        );
        if a.state == FinalState::Trapped {
            assert!((a.position - b.position).length() < 0.01 * d_f);
        } else {
            assert_eq!(a.position, b.position);
        }
    }
    assert_eq!(retired.collisions(), kept.collisions());
    assert_eq!(retired.samples(), kept.samples());
    for (a, b) in retired.snapshots().iter().zip(&kept.snapshots()) {
        assert_eq!((a.fine, a.state), (b.fine, b.state));
        assert!((a.position - b.position).length() < 0.01 * d_f);
    }
}

#[test]
fn trapped_fines_touch_the_bed_and_are_at_rest() {
    // Every trapped fine overlaps ≥ 1 sphere (checked against the bed by brute force), and
    // integrating it a further T_w from its trapped state would keep it in the rest ball: the
    // run without retirement ends every trapped fine within 0.01 d_f of its trap position.
    let scene = scene(&Knobs {
        bond: 24.0,
        count: 200,
        until_tg: 25.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let retired = run(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings::default(),
    );
    let kept = run(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings {
            retire: false,
            ..Default::default()
        },
    );
    let (rf, d_f, t_g) = (scene.fine.radius(), scene.scales.d_f, scene.scales.t_g);
    let trapped: Vec<_> = retired
        .fines
        .iter()
        .filter(|f| f.state == FinalState::Trapped)
        .collect();
    assert!(trapped.len() > 100);
    for f in trapped {
        assert!(f.contacts_at_end >= 1);
        let g = gap(&bed, f.position, rf);
        // DMT contact: δ > 0; the overlap of a resting cohesive fine is ≪ 5 % d_f.
        assert!(g < 0.0 && g > -0.05 * d_f, "fine {} gap {g}", f.fine);
        // Trapped at least T_w after its first impact.
        assert!(f.t_end >= t_g);
        let later = &kept.fines[f.fine as usize];
        assert!((later.position - f.position).length() < 0.01 * d_f);
    }
    // A fine still free at `until` is not at rest (it moves, or has no contact).
}

fn trapped_share(bond: f64, friction: f64) -> f64 {
    let scene = scene(&Knobs {
        bond,
        friction,
        count: 400,
        until_tg: 60.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let r = run(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings::default(),
    );
    println!(
        "Bo {bond} mu {friction}: trapped {} exited {} free {}",
        count(&r, FinalState::Trapped),
        count(&r, FinalState::Exited),
        count(&r, FinalState::Free)
    );
    share(&r, FinalState::Trapped)
}

#[test]
fn without_cohesion_and_nearly_without_friction_nearly_every_fine_passes() {
    // Bo = 0, μ = 0.01 — trapped share below 5 % (the throats of the bed are wider
    // than d_f, §9, so only friction and rolling resistance could hold a fine).
    let s = trapped_share(0.0, 0.01);
    assert!(s < 0.05, "trapped share {s}");
}

#[test]
fn trapped_share_grows_with_the_bond_number() {
    // μ = 0.1: Bo = 0 vs 8 vs 24, 400 fines each; SE of a share ≤ 0.025, the differences
    // expected are several times larger (cohesion holds fines on contact).
    let shares: Vec<f64> = [0.0, 8.0, 24.0]
        .iter()
        .map(|&b| trapped_share(b, 0.1))
        .collect();
    assert!(
        shares[0] + 0.1 < shares[1] && shares[1] + 0.05 < shares[2],
        "{shares:?}"
    );
}

#[test]
fn absurd_time_step_is_a_blow_up_naming_dt() {
    let mut scene = scene(&Knobs {
        count: 20,
        until_tg: 5.0,
        dt_tc: 8.0,
        ..Default::default()
    });
    // The fixed-step scheme (the adaptive default resolves any dt; the checker
    // rejects such a dt for a fixed-step scheme, this engine-level guard remains).
    set_synchronized(&mut scene);
    let bed = bed_of(&scene);
    let err = run_percolation(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap_err();
    let message = err.to_string();
    println!("{message}");
    assert!(matches!(err, EngineError::BlowUp { .. }));
    assert!(message.contains("dt =") && message.contains("reduce dt") && message.contains("fine "));
}

#[test]
fn progress_counts_every_fine() {
    let scene = scene(&Knobs {
        count: 64,
        until_tg: 3.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let seen = std::sync::Mutex::new(Vec::new());
    run_percolation(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings::default(),
        &|n| seen.lock().unwrap().push(n),
    )
    .unwrap();
    let mut seen = seen.into_inner().unwrap();
    seen.sort();
    assert_eq!(seen, (1..=64).collect::<Vec<u64>>());
}

#[test]
fn exits_inside_a_jump_are_found_at_the_fixed_stepping_step() {
    // A sparse bed (φ = 0.05, 5 spheres in 4 × 4 × 3 d_l): most fines fall through without a
    // contact and cross the bottom inside a free-flight jump. The exit step found on the
    // parabola must be the one fixed stepping finds, with the same samples before it.
    let scene = scene(&Knobs {
        count: 200,
        until_tg: 6.0,
        bed: [4.0, 4.0, 3.0],
        solid_fraction: 0.05,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let exact = run(
        &scene,
        &bed,
        &all_records(&scene, &[]),
        &EngineSettings::default(),
    );
    let fixed = run(
        &scene,
        &bed,
        &all_records(&scene, &[]),
        &EngineSettings {
            exact_free_flight: false,
            ..Default::default()
        },
    );
    let untouched: Vec<_> = exact
        .fines
        .iter()
        .filter(|f| f.collisions == 0 && f.state == FinalState::Exited)
        .collect();
    assert!(
        untouched.len() > 100,
        "{} fines fell freely",
        untouched.len()
    );
    for a in untouched {
        let b = &fixed.fines[a.fine as usize];
        assert_eq!(
            (a.state, a.t_end, a.collisions),
            (b.state, b.t_end, b.collisions)
        );
        assert!(
            a.position.z < bed.bottom()
                && (a.position - b.position).length() < 1e-9 * scene.scales.d_l
        );
        let samples = |r: &PercolationRun| {
            r.samples()
                .iter()
                .filter(|s| s.fine == a.fine)
                .map(|s| s.t)
                .collect::<Vec<_>>()
        };
        assert_eq!(samples(&exact), samples(&fixed));
    }
}

fn set_synchronized(scene: &mut percolate::scene::Scene) {
    if let percolate::scene::Experiment::Percolation { integrator, .. } = &mut scene.experiment {
        *integrator = percolate::scene::Integrator::Synchronized;
    }
}
