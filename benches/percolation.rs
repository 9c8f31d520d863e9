//! Fine-steps per second of the percolation engine on a small scene (4 × 4 × 8 d_l bed,
//! 100 fines, 20 t_g, quickstart contact), with exact free flight on and off. A "fine-step"
//! is one Δt of one fine's simulated time (integrated, jumped over, or retired), so the two
//! settings are compared on the same physical work. Also prints the measured speed-up ratio.
//!
//! Also (group `schemes`) one head-on drop of the scheme table (src/bench/schemes.rs: Bo 8,
//! e_n 0.2 at 0.3 v_g, 16 onset phases) for each scheme and setting, throughput in contacts.
//!
//! `cargo bench --bench percolation` (short measurement time; the machine is shared).

#[path = "../tests/it/engine_support/mod.rs"]
mod engine_support;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use engine_support::{Knobs, bed_of, scene};
use percolate::engine::percolation::EngineSettings;
use percolate::measure::recording::{Recording, run_percolation};
use std::time::{Duration, Instant};

fn percolation(c: &mut Criterion) {
    let scene = scene(&Knobs {
        count: 100,
        until_tg: 20.0,
        ..Default::default()
    });
    let bed = bed_of(&scene);
    let recording = Recording::of(&scene, &EngineSettings::default());
    let settings = |exact_free_flight| EngineSettings {
        exact_free_flight,
        ..Default::default()
    };
    let probe = run_percolation(&scene, &bed, &recording, &settings(true), &|_| {}).unwrap();
    let fine_steps = probe.stats.steps_per_fine * probe.stats.fines;

    let mut group = c.benchmark_group("percolation");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .throughput(Throughput::Elements(fine_steps));
    for (name, exact) in [("free_flight_on", true), ("free_flight_off", false)] {
        group.bench_function(name, |b| {
            b.iter(|| run_percolation(&scene, &bed, &recording, &settings(exact), &|_| {}).unwrap())
        });
    }
    group.finish();

    // The ratio, from a few direct timings of each setting (best of 3).
    let best = |exact: bool| {
        (0..3)
            .map(|_| {
                let t = Instant::now();
                run_percolation(&scene, &bed, &recording, &settings(exact), &|_| {}).unwrap();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (on, off) = (best(true), best(false));
    println!(
        "fine-steps/s: free flight on {:.3e}, off {:.3e}; speed-up {:.2}×",
        fine_steps as f64 / on,
        fine_steps as f64 / off,
        off / on
    );
}

/// The head-on case of the scheme table, per scheme and setting.
fn schemes(c: &mut Criterion) {
    use percolate::bench::schemes::{Case, measure_subset, scheme_settings};
    let base = percolate::bench::default_scene();
    let case = Case::HeadOn {
        bond: 8.0,
        e_n: 0.2,
        v_vg: 0.3,
    };
    let mut group = c.benchmark_group("schemes");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(16));
    for setting in scheme_settings() {
        group.bench_function(setting.label(), |b| {
            b.iter(|| measure_subset(&base, &[setting], &[case], 0.0, &|_| {}))
        });
    }
    group.finish();
}

criterion_group!(benches, percolation, schemes);
criterion_main!(benches);
