//! CPU time of the default integrator against the study's scheme on one scene, in one
//! process, on one thread, alternating the two settings so that a load change on a shared
//! machine affects both alike:
//!
//! ```sh
//! cargo run --release --example paper_point_cpu -- [FINES] [REPEATS] [E_N]
//! ```
//!
//! The scene is `percolate bench`'s (the quickstart law on the paper-size 16×16×32 d_l bed,
//! Bo 8), with FINES fines (default 2000), REPEATS alternations (default 2) and the
//! restitution E_N (default 0.8). Prints, per setting, the CPU seconds of each run, the
//! contact sub-steps, and a digest of the fines' table (equal digests: the same
//! trajectories), then the ratio of the medians.

use percolate::bench::{build_bed, default_scene};
use percolate::engine::percolation::{EngineSettings, run_percolation};
use percolate::scene::{Experiment, Integrator, Scene};

fn with(scene: &Scene, integrator: Integrator, fines: usize) -> Scene {
    let mut s = scene.clone();
    if let Experiment::Percolation {
        integrator: i,
        count,
        ..
    } = &mut s.experiment
    {
        *i = integrator;
        *count = fines;
    }
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let fines: usize = args.get(1).map_or(2000, |a| a.parse().expect("FINES"));
    let repeats: usize = args.get(2).map_or(2, |a| a.parse().expect("REPEATS"));
    let e_n: f64 = args.get(3).map_or(0.8, |a| a.parse().expect("E_N"));
    let mut scene = default_scene();
    if e_n != 0.8 {
        let quickstart = percolate::dsl::QUICKSTART;
        assert!(
            quickstart.contains("restitution(0.8)"),
            "the quickstart's damping is no longer restitution(0.8): update this example"
        );
        let source = quickstart.replace("restitution(0.8)", &format!("restitution({e_n})"));
        let scenario = percolate::dsl::load_source(std::path::Path::new("q.scn"), &source, &[])
            .expect("the edited quickstart checks");
        let mut s = scenario.points.into_iter().next().expect("one point");
        s.bed = scene.bed.clone();
        scene = s;
    }
    let bed = build_bed(&scene).expect("bed");
    let settings = [
        ("synchronized dt 0.1 t_c", Integrator::Synchronized),
        ("default", Integrator::default()),
    ];
    {
        // The default's impact-step table for this law (sub-steps per contact time by speed).
        let s = with(&scene, Integrator::default(), fines);
        if let Experiment::Percolation { dt, integrator, .. } = &s.experiment {
            let table = percolate::bench::kernel::impact_steps(&s, *dt, *integrator);
            let nodes: Vec<String> = table.nodes[..table.len]
                .iter()
                .map(|(v, n)| format!("{:.4} m/s: {n}", v))
                .collect();
            println!("impact sub-steps per contact time: {}", nodes.join(", "));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let mut cpu = vec![Vec::new(); settings.len()];
    for _ in 0..repeats {
        for (k, (label, integrator)) in settings.iter().enumerate() {
            let s = with(&scene, *integrator, fines);
            let t0 = percolate::cpu::process_seconds();
            let run = pool
                .install(|| run_percolation(&s, &bed, &(), &EngineSettings::default(), &|_| {}))
                .expect("run");
            let t = percolate::cpu::process_seconds() - t0;
            let digest = blake3::hash(format!("{:?}", run.fines).as_bytes());
            println!(
                "{label:>24}: {t:7.2} s CPU, {:>11} sub-steps, {:.1} ns per sub-step, fines {}",
                run.stats.contact_steps,
                1e9 * t / run.stats.contact_steps as f64,
                &digest.to_hex()[..16]
            );
            cpu[k].push(t);
        }
    }
    let m: Vec<f64> = cpu.into_iter().map(median).collect();
    println!(
        "ratio default / synchronized (median CPU): {:.3}",
        m[1] / m[0]
    );
}
