//! Cluster runs without a cluster: `run --point` computes only its points into the cache,
//! `run --cached-only` assembles from the cache alone and names the points a failed task
//! left out, and `plan --slurm` writes a script the shell accepts. (`.ci/slurm-test.sh`
//! runs the same on a real one-node Slurm cluster.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use percolate::tables::read_parquet;

const SWEEP: &str = r#"
name = "cluster-sweep"
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
contact fine large {
  normal  = dmt(bond = Bo)
  damping = restitution(0.6)
}
collision { target = large  projectile = fine  speeds = logspace(0.05, 2, 6) * v_g }
sweep Bo = [1, 2, 4, 8]
measure restitution
measure critical_velocity
"#;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("percolate-cluster-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("sweep.scn"), SWEEP).unwrap();
    d
}

fn percolate(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn tasks_then_assembly_equal_a_local_run_and_name_what_is_missing() {
    let d = dir("assemble");
    // Task 0 of two (points 0–1) ran; task 1 did not.
    let task0 = percolate(
        &d,
        &["run", "sweep.scn", "--cache", "c", "--point", "0-1", "-q"],
    );
    assert!(task0.status.success(), "{}", stderr(&task0));
    assert!(!d.join("reports").exists(), "a task writes only the cache");
    let partial = percolate(
        &d,
        &[
            "run",
            "sweep.scn",
            "--cache",
            "c",
            "--out",
            "partial",
            "--cached-only",
            "--points-per-task",
            "2",
            "--task-logs",
            "logs/task-%a.out",
            "-q",
        ],
    );
    assert_eq!(
        partial.status.code(),
        Some(1),
        "missing points fail the assembly"
    );
    let err = stderr(&partial);
    assert!(
        err.contains("2 of 4 sweep point(s) have no results"),
        "{err}"
    );
    assert!(
        err.contains("point 2: array task 1, log logs/task-1.out"),
        "{err}"
    );
    assert!(
        err.contains("point 3: array task 1, log logs/task-1.out"),
        "{err}"
    );
    // What succeeded is still published: rows of points 0 and 1 only, and a report.
    let restitution = read_parquet(&d.join("partial/restitution.parquet")).unwrap();
    let mut points: Vec<u64> = restitution.column_u64("point").unwrap().to_vec();
    points.dedup();
    assert_eq!(points, vec![0, 1]);
    let summary = read_parquet(&d.join("partial/summary.parquet")).unwrap();
    let v_cr = summary.column_opt_f64("v_cr_ms").unwrap();
    assert!(v_cr[0].is_some() && v_cr[1].is_some() && v_cr[2].is_none() && v_cr[3].is_none());
    assert!(d.join("partial/report.md").exists());

    // The resubmitted task computes the rest; the assembly then equals a local run.
    let task1 = percolate(
        &d,
        &["run", "sweep.scn", "--cache", "c", "--point", "2-3", "-q"],
    );
    assert!(task1.status.success(), "{}", stderr(&task1));
    let whole = percolate(
        &d,
        &[
            "run",
            "sweep.scn",
            "--cache",
            "c",
            "--out",
            "assembled",
            "--cached-only",
            "-q",
        ],
    );
    assert!(whole.status.success(), "{}", stderr(&whole));
    let local = percolate(
        &d,
        &[
            "run",
            "sweep.scn",
            "--cache",
            "fresh",
            "--out",
            "local",
            "-q",
        ],
    );
    assert!(local.status.success());
    let diff = percolate(&d, &["diff", "assembled", "local"]);
    assert!(
        diff.status.success(),
        "{}",
        String::from_utf8_lossy(&diff.stdout)
    );
    // And `diff` can fail: the partial assembly differs.
    let differs = percolate(&d, &["diff", "partial", "local"]);
    assert_eq!(differs.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_point_selections_are_usage_errors() {
    let d = dir("points");
    for bad in ["4", "3-1", "x"] {
        let o = percolate(&d, &["run", "sweep.scn", "--cache", "c", "--point", bad]);
        assert_eq!(o.status.code(), Some(2), "--point {bad}: {}", stderr(&o));
        assert!(stderr(&o).contains("--point"), "{}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn slurm_script_is_valid_shell_with_one_task_per_group() {
    let d = dir("script");
    let o = percolate(
        &d,
        &[
            "plan",
            "sweep.scn",
            "--slurm",
            "--points-per-task",
            "3",
            "--cpus",
            "2",
            "--partition",
            "short",
            "--set",
            "Bo = 2 * 2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let script = String::from_utf8(o.stdout).unwrap();
    std::fs::write(d.join("job.sh"), &script).unwrap();
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(d.join("job.sh"))
        .output()
        .unwrap();
    assert!(syntax.status.success(), "bash -n: {}", stderr(&syntax));
    // `--set Bo = …` fixes the swept variable: one point, one task.
    assert!(script.contains("--array=0-0"), "{script}");
    assert!(script.contains("--partition=short"));
    assert!(script.contains("--cpus-per-task=2"));
    assert!(script.contains("--dependency=afterany:"));
    let o = percolate(
        &d,
        &["plan", "sweep.scn", "--slurm", "--points-per-task", "3"],
    );
    let script = String::from_utf8(o.stdout).unwrap();
    assert!(
        script.contains("--array=0-1"),
        "4 points in groups of 3: {script}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
