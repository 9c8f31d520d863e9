//! Same scenario + same seed → byte-identical tables, with 1 thread or 2 (STYLE.md habit 13).

use std::path::{Path, PathBuf};
use std::process::Command;

const SCENARIO: &str = r#"
name = "determinism"
seed = 42
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [4, 4, 8] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 60  release = d_f + d_l  until = 40 t_g  dt = 0.1 t_c }
measure trap_depth { below = -2 d_l  bins = 20 }
measure collisions
measure contact_fraction
measure horizontal_velocity { bins = 30 }
measure positions { at = [5, 20] * t_g }
"#;

fn run(dir: &Path, threads: &str, out: &str) -> PathBuf {
    let status = Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args([
            "run",
            "determinism.scn",
            "--quiet",
            "--threads",
            threads,
            "--out",
            out,
            "--cache",
        ])
        .arg(format!("cache-{threads}"))
        .current_dir(dir)
        .status()
        .expect("binary runs");
    assert!(status.success());
    dir.join(out)
}

#[test]
fn tables_are_identical_for_one_and_two_threads() {
    let tables = [
        "fines",
        "collisions",
        "trap_depth",
        "horizontal_velocity",
        "positions",
        "bed",
    ];
    identical_for_one_and_two_threads("static", SCENARIO, &tables);
}

/// A vibrating bed (docs/physics.md §16) integrates resting fines on and releases them: the
/// same holds there, and for the transport measurement's tables.
#[test]
fn tables_of_a_vibrating_bed_are_identical_for_one_and_two_threads() {
    let scenario = SCENARIO
        .replace(
            "solid_fraction = 0.6 }",
            "solid_fraction = 0.6\n  motion = vibration(acceleration = 4 g, frequency = 0.5 / t_g) }",
        )
        .replace(
            "measure contact_fraction",
            "measure contact_fraction\nmeasure transport { interval = 0.5 t_g }",
        );
    assert!(scenario.contains("vibration") && scenario.contains("transport"));
    let tables = [
        "fines",
        "collisions",
        "trap_depth",
        "positions",
        "trap_episodes",
        "transport_msd",
    ];
    identical_for_one_and_two_threads("vibrating", &scenario, &tables);
}

fn identical_for_one_and_two_threads(tag: &str, scenario: &str, tables: &[&str]) {
    let dir = std::env::temp_dir().join(format!(
        "percolate-determinism-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("determinism.scn"), scenario).unwrap();
    let one = run(&dir, "1", "one");
    let two = run(&dir, "2", "two");
    for table in tables {
        let hash =
            |d: &Path| blake3::hash(&std::fs::read(d.join(format!("{table}.parquet"))).unwrap());
        assert_eq!(
            hash(&one),
            hash(&two),
            "{table}.parquet differs between 1 and 2 threads"
        );
    }
    // The summary differs only in wall_s: compare every other column.
    let summary = |d: &Path| percolate::tables::read_parquet(&d.join("summary.parquet")).unwrap();
    let (a, b) = (summary(&one), summary(&two));
    for column in a.columns() {
        if column.name != "wall_s" {
            assert_eq!(
                Some(column),
                b.column(&column.name),
                "summary column {}",
                column.name
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
