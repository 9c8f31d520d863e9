//! `replicates = N`: every sweep point run N times on independent beds and releases, through
//! the real binary; the report's means against the summary rows; replicate 0 is the run
//! without `replicates` and comes from its cache entries; bad values are refused where
//! they are written.

use std::path::{Path, PathBuf};
use std::process::Command;

use percolate::report::context::fmt_number;
use percolate::tables::read_parquet;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("replicates")
        .join(tag);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn percolate(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A small cohesive scene swept over two Bond numbers, three replicates each.
const SCENE: &str = r#"name = "replicated"
seed = 11
replicates = 3
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.3)
}
bed { particle = large  box = [5, 5, 8] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 60  release = d_f + d_l  until = 100 t_g  dt = 0.1 t_c }
sweep Bo = [8, 32]
measure trap_depth
measure collisions
"#;

fn column_f64(t: &percolate::tables::Table, name: &str) -> Vec<f64> {
    percolate::report::context::numbers(t, name).unwrap_or_else(|| panic!("column {name}"))
}

#[test]
fn replicates_run_on_their_own_beds_and_the_report_gives_their_means() {
    let dir = temp_dir("means");
    std::fs::write(dir.join("r.scn"), SCENE).unwrap();
    let run = percolate(
        &dir,
        &["run", "r.scn", "-q", "--out", "out", "--cache", "cache"],
    );
    assert!(run.status.success(), "{}", text(&run.stderr));
    let summary = read_parquet(&dir.join("out/summary.parquet")).unwrap();
    assert_eq!(summary.len(), 6, "2 sweep points × 3 replicates");
    let replicate = column_f64(&summary, "replicate");
    assert_eq!(replicate, [0.0, 1.0, 2.0, 0.0, 1.0, 2.0]);
    let bo = column_f64(&summary, "Bo");
    assert_eq!(bo, [8.0, 8.0, 8.0, 32.0, 32.0, 32.0]);
    // Each replicate its own bed; the two Bond numbers share the bed of a replicate (the bed
    // depends on the seed, not on the contact law).
    let bed = summary.column_u64("bed").expect("bed column");
    assert!(
        bed[0] != bed[1] && bed[1] != bed[2] && bed[0] != bed[2],
        "{bed:?}"
    );
    assert_eq!(bed[..3], bed[3..]);

    // The report's mean ± SE per sweep point, recomputed from the rows: the mean of the
    // three d_l/λ and max(SD, rms of the runs' SEs)/√3.
    let inv = column_f64(&summary, "inv_lambda");
    let err = column_f64(&summary, "inv_lambda_err");
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(report.contains("## Replicates"), "no replicates section");
    // The figure over the sweep draws one point per sweep point: the mean.
    assert!(report.contains("d_l/λ against Bo (mean of 3 replicates ± its standard error)"));
    for (g, label) in [(0, "Bo = 8"), (3, "Bo = 32")] {
        let v = &inv[g..g + 3];
        let mean = v.iter().sum::<f64>() / 3.0;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
        let within = (err[g..g + 3].iter().map(|e| e * e).sum::<f64>() / 3.0).sqrt();
        let se = sd.max(within) / 3f64.sqrt();
        let cell = format!("{} ± {}", fmt_number(mean, 4), fmt_number(se, 4));
        let row = report
            .lines()
            .find(|l| l.starts_with(&format!("| {label} |")))
            .unwrap_or_else(|| panic!("no row for {label} in:\n{report}"));
        assert!(row.contains(&cell), "{row} lacks {cell}");
        assert!(row.contains("| 3 |"), "{row}");
    }

    // Without `replicates`, the file is replicate 0 of each point: served from the same
    // cache, with replicate 0's numbers.
    let plain = SCENE.replace("replicates = 3\n", "");
    std::fs::write(dir.join("plain.scn"), plain.replace("replicated", "plain")).unwrap();
    let again = percolate(
        &dir,
        &["run", "plain.scn", "--out", "plain", "--cache", "cache"],
    );
    assert!(again.status.success(), "{}", text(&again.stderr));
    let plain_summary = read_parquet(&dir.join("plain/summary.parquet")).unwrap();
    assert_eq!(column_f64(&plain_summary, "inv_lambda"), [inv[0], inv[3]]);
    let progress = text(&again.stderr);
    assert!(
        progress.contains("plain: 0 stages ran"),
        "replicate 0 was recomputed: {progress}"
    );
}

#[test]
fn bad_replicates_are_refused_where_they_are_written() {
    let dir = temp_dir("refused");
    for (edit, at, what) in [
        ("replicates = 0", "3:14", "replicates"),
        ("replicates = 2.5", "3:14", "whole number"),
    ] {
        std::fs::write(dir.join("r.scn"), SCENE.replace("replicates = 3", edit)).unwrap();
        let out = percolate(&dir, &["check", "r.scn"]);
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{edit}: accepted");
        assert!(err.contains(&format!("r.scn:{at}: error")), "{edit}: {err}");
        assert!(err.contains(what), "{edit}: {err}");
    }
    // A `let` of the replicate variable's name is taken.
    let taken = SCENE.replace("let Bo = 8", "let Bo = 8\nlet replicate = 1");
    std::fs::write(dir.join("r.scn"), taken).unwrap();
    let out = percolate(&dir, &["check", "r.scn"]);
    let err = text(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("r.scn:5:5: error") && err.contains("`let replicate` is taken"),
        "{err}"
    );
}
