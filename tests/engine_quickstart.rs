//! Timing of the quickstart point (8 × 8 × 16 d_l bed, 1000 fines, 500 t_g) on 1 and 2
//! threads. Ignored by default (tens of seconds); run with
//! `cargo test --release --test engine_quickstart -- --ignored --nocapture`.

mod engine_support;

use engine_support::bed_of;
use percolate::dsl::{QUICKSTART, load_source};
use percolate::engine::percolation::*;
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
    let recording = Recording::of(scene);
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
