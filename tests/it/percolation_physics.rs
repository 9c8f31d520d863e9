//! What must come out of the percolation experiment, on a small bed: the trends of
//! d_l/λ with Bo and μ, nearly free passage without cohesion at low friction, and the v_hor
//! PDF peak near v_g/3. Differences are required to exceed 3 combined standard errors, so
//! a statistical fluke fails with probability ~1e-3 while a wrong trend fails for sure.

use std::path::Path;

use percolate::pipeline::{self, Progress, Store};
use percolate::tables::Table;

const SCENARIO: &str = r#"
name = "trends"
seed = 11
let Bo = 8
let mu = 0.1
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = mu)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [8, 8, 16] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 800  release = d_f + d_l  until = 150 t_g  dt = 0.1 t_c }
sweep (Bo, mu) = [(0, 0.01), (4, 0.02), (16, 0.02), (4, 0.3)]
measure trap_depth { below = -2 d_l  bins = 30 }
measure horizontal_velocity { bins = 40 }
"#;

fn summary() -> Table {
    let dir = std::env::temp_dir().join(format!("percolate-trends-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = percolate::dsl::load_source(Path::new("trends.scn"), SCENARIO, &[]).unwrap();
    let store = Store::new(dir.join("cache"));
    let run = pipeline::run_stages(&scenario, &store, &Progress::silent()).unwrap();
    percolate::report::write_outputs(&scenario, &run.outputs, &run.records, &dir.join("out"))
        .unwrap();
    let table = percolate::tables::read_parquet(&dir.join("out/summary.parquet")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    table
}

#[test]
fn inverse_trapping_length_follows_bond_number_and_friction() {
    let t = summary();
    let inv = t.floats("inv_lambda").unwrap();
    let err = t.floats("inv_lambda_err").unwrap();
    let (trapped, exited, free) = (
        t.column_u64("trapped")
            .unwrap()
            .iter()
            .map(|&n| n as f64)
            .collect::<Vec<_>>(),
        t.column_u64("exited")
            .unwrap()
            .iter()
            .map(|&n| n as f64)
            .collect::<Vec<_>>(),
        t.column_u64("free")
            .unwrap()
            .iter()
            .map(|&n| n as f64)
            .collect::<Vec<_>>(),
    );
    let count = trapped[0] + exited[0] + free[0];
    // Bo = 0, μ = 0.01: nearly every fine passes (trapped share below 5 %).
    assert!(
        trapped[0] / count < 0.05,
        "Bo = 0 trapped share {}",
        trapped[0] / count
    );
    let grows = |a: usize, b: usize| {
        let combined = (err[a].powi(2) + err[b].powi(2)).sqrt();
        assert!(
            inv[b] - inv[a] > 3.0 * combined,
            "d_l/λ: point {a} {} ± {} vs point {b} {} ± {}",
            inv[a],
            err[a],
            inv[b],
            err[b]
        );
    };
    grows(1, 2); // with Bo at μ = 0.02
    grows(1, 3); // with μ at Bo = 4
    grows(0, 1);
    // Free fines below z0 move sideways at about a third of v_g (docs/physics.md §11.4); at
    // Bo = 0 there are ~10⁵ samples, so the 40-bin peak is resolved to ±1 bin (~0.05 v_g).
    let peak = t.floats("v_hor_peak_vg").unwrap()[0];
    assert!((0.25..0.42).contains(&peak), "v_hor peak {peak} v_g");
}
