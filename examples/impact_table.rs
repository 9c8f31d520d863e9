//! Prints the measured impact-step table (sub-steps per contact time at each calibration
//! speed) and the time it took for a few laws of the test grid:
//! `cargo run --release --example impact_table`.
#[path = "common/laws.rs"]
mod laws;

use percolate::bench::kernel::impact_steps;
use percolate::scene::Integrator;

fn main() {
    let base = percolate::bench::default_scene();
    for young in [1e5, 1e7, 1e9] {
        for (bo, e_n, jkr) in [
            (100.0, 0.05, true),
            (100.0, 0.8, false),
            (8.0, 0.2, true),
            (0.0, 0.4, false),
        ] {
            let s = laws::law(&base, young, bo, e_n, jkr);
            println!("E {young:.0e} Bo {bo} e_n {e_n} jkr {jkr}");
            let t = std::time::Instant::now();
            let integrator = Integrator::Adaptive { tolerance: 1e-4 };
            let table = impact_steps(&s, 0.1 * s.scales.t_c, integrator);
            let steps: Vec<f64> = table.nodes[..table.len].iter().map(|n| n.1).collect();
            println!("  {:?}: {steps:?}", t.elapsed());
        }
    }
}
