//! Probe: A = |e_eff error| n² against v/v_cr for a few laws (one onset phase), at the
//! uniform impact step n of the default tolerance (not the calibrated table, which is built
//! from these A): `cargo run --release --example near_threshold`.
#[path = "common/laws.rs"]
mod laws;

use percolate::bench::kernel::{HeadOnProbe, head_on_reference};
use percolate::engine::adaptive::impact_substeps;
use percolate::engine::integrator::ImpactSteps;
use percolate::scene::Integrator;

fn main() {
    let base = percolate::bench::default_scene();
    let tol = 1e-4;
    let n = impact_substeps(tol);
    for young in [1e5, 1e7, 1e9] {
        for (bo, e_n, jkr) in [
            (8.0, 0.8, false),
            (8.0, 0.8, true),
            (8.0, 0.2, false),
            (100.0, 0.8, false),
            (100.0, 0.4, true),
            (0.0, 0.8, false),
        ] {
            let s = laws::law(&base, young, bo, e_n, jkr);
            let reference = head_on_reference(&s);
            let v_cr = reference.critical_velocity().v_cr;
            let mut line = format!(
                "E {young:.0e} Bo {bo} e_n {e_n} jkr {jkr} v_cr/v_g {:.3}:",
                v_cr / s.scales.v_g
            );
            for f in [1.01, 1.02, 1.05, 1.1, 1.3, 2.0, 5.0, 20.0] {
                let v = if v_cr > 0.0 {
                    f * v_cr
                } else {
                    f * 0.1 * s.scales.v_g
                };
                let e_ref = reference.solve(v).e_eff;
                let uniform = ImpactSteps {
                    graded: false,
                    ..ImpactSteps::uniform(n)
                };
                let integrator = Integrator::Adaptive { tolerance: tol };
                let probe = HeadOnProbe::with_table(&s, 0.1 * s.scales.t_c, integrator, uniform);
                let e = probe.run(v, 0.37).e_eff;
                line += &format!(" {f}:{:.2}", (e - e_ref).abs() * n * n);
            }
            println!("{line}");
        }
    }
}
