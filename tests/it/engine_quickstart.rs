//! Timing of the quickstart point (8 × 8 × 16 d_l bed, 1000 fines, 500 t_g) on 1 and 2
//! threads. Ignored by default (tens of seconds); run with
//! `cargo test --release --test engine_quickstart -- --ignored --nocapture`.

use crate::engine_support;

use engine_support::bed_of;
use percolate::dsl::{QUICKSTART, load_source};
use percolate::engine::percolation::*;
use percolate::measure::recording::{Recording, run_percolation};
use std::path::Path;

#[test]
#[ignore]
fn quickstart_wall_time() {
    let scenario = load_source(Path::new("quickstart.scn"), QUICKSTART, &[]).unwrap();
    let scene = &scenario.points[0];
    let t0 = std::time::Instant::now();
    let bed = bed_of(scene);
    println!(
        "bed: {} spheres in {:.2} s",
        bed.len(),
        t0.elapsed().as_secs_f64()
    );
    let recording = Recording::of(scene, &EngineSettings::default());
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let run = pool
            .install(|| {
                run_percolation(scene, &bed, &recording, &EngineSettings::default(), &|_| {})
            })
            .unwrap();
        let s = run.stats;
        let count = |st: FinalState| run.fines.iter().filter(|f| f.state == st).count();
        println!(
            "{threads} thread(s): {:.2} s wall; trapped {} exited {} free {}; contact steps {} ({:.1} ns each), \
             jumps {}, steps skipped {}, retired {}, per fine {}",
            s.wall_seconds,
            count(FinalState::Trapped),
            count(FinalState::Exited),
            count(FinalState::Free),
            s.contact_steps,
            1e9 * s.wall_seconds * threads as f64 / s.contact_steps as f64,
            s.free_flight_jumps,
            s.steps_skipped,
            s.steps_retired,
            s.steps_per_fine
        );
    }
}

/// The paper-size bed (16 × 16 × 32 d_l) with `PAPER_FINES` fines (default 1000) at Bo = 8,
/// μ = 0.1, 500 t_g: wall time to extrapolate to 10⁴ fines.
#[test]
#[ignore]
fn paper_bed_wall_time() {
    let fines: usize = std::env::var("PAPER_FINES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let scene = engine_support::scene(&engine_support::Knobs {
        count: fines,
        until_tg: 500.0,
        bed: [16.0, 16.0, 32.0],
        ..Default::default()
    });
    let t0 = std::time::Instant::now();
    let bed = bed_of(&scene);
    println!(
        "bed: {} spheres in {:.2} s",
        bed.len(),
        t0.elapsed().as_secs_f64()
    );
    let run = run_percolation(
        &scene,
        &bed,
        &Recording::default(),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap();
    let s = run.stats;
    let count = |st: FinalState| run.fines.iter().filter(|f| f.state == st).count();
    let free_steps: u64 = run
        .fines
        .iter()
        .filter(|f| f.state == FinalState::Free)
        .map(|_| s.steps_per_fine)
        .sum();
    println!(
        "{fines} fines: {:.2} s wall; trapped {} exited {} free {}; contact steps {}, jumps {}, skipped {}, \
         retired {}; steps of free-at-until fines (upper bound) {free_steps}",
        s.wall_seconds,
        count(FinalState::Trapped),
        count(FinalState::Exited),
        count(FinalState::Free),
        s.contact_steps,
        s.free_flight_jumps,
        s.steps_skipped,
        s.steps_retired
    );
}
