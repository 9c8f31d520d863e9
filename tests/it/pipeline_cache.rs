//! The pipeline's cache: what reruns when what changes, corrupt entries,
//! `run.json`, and reproducible tables.

use std::path::{Path, PathBuf};

use percolate::dsl;
use percolate::pipeline::{self, Progress, StageRecord, Store};

const SCENARIO: &str = r#"
name = "cache-test"
let Bo  = 8
let e_n = 0.8
material glass { density = 2500 kg/m^3  young = 1e7 Pa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal  = dmt(bond = Bo)
  damping = restitution(e_n)
}
collision { target = large  projectile = fine  speeds = logspace(0.01, 3, 8) * v_g }
sweep Bo = [2, 8]
measure restitution
measure critical_velocity
measure force_curve { overlap = linspace(-0.001, 0.01, OVERLAPS) * d_f }
"#;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-pipeline-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(source: &str, overrides: &[&str], cache: &Path, out: &Path) -> Vec<StageRecord> {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scenario =
        dsl::load_source(Path::new("cache-test.scn"), source, &overrides).expect("valid scenario");
    let store = Store::new(cache);
    let progress = Progress::silent();
    let run = pipeline::run_stages(&scenario, &store, &progress).expect("run succeeds");
    percolate::report::write_outputs(&scenario, &run.outputs, &run.records, out)
        .expect("outputs written");
    run.records
}

fn ran(records: &[StageRecord]) -> Vec<(String, Option<usize>)> {
    records
        .iter()
        .filter(|r| !r.hit)
        .map(|r| (r.stage.clone(), r.point))
        .collect()
}

fn source(overlaps: usize) -> String {
    SCENARIO.replace("OVERLAPS", &overlaps.to_string())
}

#[test]
fn only_what_changed_reruns() {
    let dir = temp_dir("reruns");
    let (cache, out) = (dir.join("cache"), dir.join("out"));
    let first = run(&source(50), &[], &cache, &out);
    assert!(
        first.iter().all(|r| !r.hit),
        "a cold cache computes everything"
    );
    // 2 points × (restitution, critical_velocity, force_curve) + one solver_accuracy shared
    // by both points (it reads only e_n, E and the particles).
    assert_eq!(first.len(), 7, "{first:?}");

    // Unchanged: no stage runs.
    let again = run(&source(50), &[], &cache, &out);
    assert!(ran(&again).is_empty(), "rerun computed {:?}", ran(&again));

    // A measurement parameter: only that measurement reruns, for every point.
    let measure = run(&source(60), &[], &cache, &out);
    assert_eq!(
        ran(&measure),
        vec![
            ("force_curve".into(), Some(0)),
            ("force_curve".into(), Some(1))
        ]
    );

    // A contact parameter (e_n): the collision stages rerun; the force law (no damping) does not.
    let contact = run(&source(60), &["e_n=0.6"], &cache, &out);
    let names: Vec<String> = ran(&contact).into_iter().map(|(s, _)| s).collect();
    assert!(
        names.contains(&"restitution".to_string())
            && names.contains(&"critical_velocity".to_string())
    );
    assert!(!names.contains(&"force_curve".to_string()), "{names:?}");

    // Adding a sweep point computes only that point; its figures appear, and they go again
    // when the point is removed (the folder always matches the report).
    let stale = out.join("stale-by-hand.txt");
    std::fs::write(&stale, "not ours").unwrap();
    let more = source(60).replace("sweep Bo = [2, 8]", "sweep Bo = [2, 8, 16]");
    let added = run(&more, &[], &cache, &out);
    assert!(
        ran(&added).iter().all(|(_, p)| *p == Some(2)),
        "{:?}",
        ran(&added)
    );
    assert_eq!(ran(&added).len(), 3);
    let rows = |dir: &Path| {
        percolate::tables::read_parquet(&dir.join("summary.parquet"))
            .unwrap()
            .len()
    };
    assert_eq!(rows(&out), 3);
    run(&source(60), &[], &cache, &out);
    assert_eq!(rows(&out), 2);
    assert!(
        stale.exists(),
        "a file the tool did not write is never removed"
    );
    assert!(out.join("force_curve.parquet").exists() && out.join("force_curve.svg").exists());
    let without_force_curve: String = source(60)
        .lines()
        .filter(|l| !l.contains("force_curve"))
        .collect::<Vec<_>>()
        .join("\n");
    run(&without_force_curve, &[], &cache, &out);
    assert!(
        !out.join("force_curve.parquet").exists(),
        "stale table left behind"
    );
    assert!(
        !out.join("force_curve.svg").exists(),
        "stale figure left behind"
    );
    assert!(out.join("restitution.parquet").exists() && stale.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_entries_are_recomputed_not_trusted() {
    let dir = temp_dir("corrupt");
    let (cache, out) = (dir.join("cache"), dir.join("out"));
    let first = run(&source(20), &[], &cache, &out);
    let restitution = std::fs::read(out.join("restitution.parquet")).unwrap();
    // Damage every stored Parquet file of the cache.
    let mut damaged = 0;
    for shard in std::fs::read_dir(&cache).unwrap() {
        for entry in std::fs::read_dir(shard.unwrap().path()).unwrap() {
            for file in std::fs::read_dir(entry.unwrap().path()).unwrap() {
                let path = file.unwrap().path();
                if path.extension().is_some_and(|e| e == "parquet") {
                    let mut bytes = std::fs::read(&path).unwrap();
                    let middle = bytes.len() / 2;
                    bytes[middle] ^= 0xff;
                    std::fs::write(&path, bytes).unwrap();
                    damaged += 1;
                }
            }
        }
    }
    assert!(damaged > 0);
    let second = run(&source(20), &[], &cache, &out);
    let recomputed: Vec<_> = second.iter().filter(|r| !r.hit).collect();
    assert!(!recomputed.is_empty(), "damaged entries must not be hits");
    assert_eq!(first.len(), second.len());
    // The recomputed results are the same as before the damage.
    assert!(restitution == std::fs::read(out.join("restitution.parquet")).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_json_lists_every_stage_and_tables_are_reproducible() {
    let dir = temp_dir("runjson");
    let out_a = dir.join("a");
    let out_b = dir.join("b");
    // Two independent caches: both runs compute; the tables must be byte-identical.
    run(&source(30), &[], &dir.join("cache_a"), &out_a);
    let records = run(&source(30), &[], &dir.join("cache_b"), &out_b);
    for table in [
        "restitution.parquet",
        "force_curve.parquet",
        "solver_accuracy.parquet",
    ] {
        let hash = |dir: &Path| blake3::hash(&std::fs::read(dir.join(table)).unwrap());
        assert_eq!(
            hash(&out_a),
            hash(&out_b),
            "{table} differs between two runs"
        );
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_b.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["scenario"], "cache-test");
    let stages = json["stages"].as_array().unwrap();
    assert_eq!(stages.len(), records.len());
    for (stage, record) in stages.iter().zip(&records) {
        assert_eq!(stage["stage"], record.stage.as_str());
        assert_eq!(stage["key"], record.key.as_str());
        assert_eq!(stage["hit"], record.hit);
        assert!(stage["seconds"].as_f64().unwrap() >= 0.0);
        assert!(stage["point"].is_u64());
    }
    let report = std::fs::read_to_string(out_b.join("report.md")).unwrap();
    assert!(
        report.contains(&records[0].key[..12]) || report.contains(&records[0].key),
        "stage keys in provenance"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
