//! The command line as a user meets it: exit codes, messages, outputs, cache lines.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percolate(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("binary runs")
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn check_accepts_every_reference_scenario() {
    let mut args = vec!["check".to_string()];
    for entry in std::fs::read_dir(repo().join("scenarios")).unwrap() {
        args.push(entry.unwrap().path().display().to_string());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = percolate(&args, &repo());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("experiment  percolation") && stdout.contains("experiment  collision"));
    assert!(
        stdout.contains("points      63 (sweep over Bo, mu)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("bed → percolation → trap_depth"),
        "{stdout}"
    );
}

#[test]
fn bad_input_exits_2_with_file_line_column() {
    let dir = temp_dir("bad");
    let file = dir.join("broken.scn");
    std::fs::write(&file, "name = \"broken\"\nlet e_n = 1.5\nlet e_n = 2\n").unwrap();
    let out = percolate(
        &[
            "run",
            file.to_str().unwrap(),
            "--cache",
            dir.join("c").to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("broken.scn:3:5: error"), "{stderr}");
    assert!(
        !dir.join("reports").exists(),
        "nothing is written for a bad scenario"
    );

    let missing = percolate(&["check", "no-such-file.scn"], &dir);
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        text(&missing.stderr).contains("no-such-file.scn"),
        "{}",
        text(&missing.stderr)
    );

    let usage = percolate(&["run", "--threads"], &dir);
    assert_eq!(usage.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_writes_the_report_and_a_rerun_is_cached() {
    let dir = temp_dir("run");
    let scenario = repo().join("scenarios/critical-velocity.scn");
    let args = [
        "run",
        scenario.to_str().unwrap(),
        "--cache",
        "cache",
        "--out",
        "out",
    ];
    let first = percolate(&args, &dir);
    assert!(first.status.success(), "{}", text(&first.stderr));
    for file in [
        "report.md",
        "summary.parquet",
        "restitution.parquet",
        "run.json",
        "critical_velocity.svg",
    ] {
        assert!(dir.join("out").join(file).exists(), "{file} missing");
    }
    assert!(
        text(&first.stderr).contains(" ran "),
        "{}",
        text(&first.stderr)
    );
    let second = percolate(&args, &dir);
    let stderr = text(&second.stderr);
    assert!(
        stderr.contains("cached") && !stderr.contains(" ran "),
        "{stderr}"
    );
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(report.contains("![") && report.contains("critical_velocity.svg"));

    // --quiet prints nothing on success; --set is checked like the file.
    let quiet = percolate(
        &[
            "run",
            scenario.to_str().unwrap(),
            "--cache",
            "cache",
            "--out",
            "out",
            "--quiet",
        ],
        &dir,
    );
    assert!(quiet.status.success() && quiet.stderr.is_empty() && quiet.stdout.is_empty());
    let bad_set = percolate(
        &["check", scenario.to_str().unwrap(), "--set", "e_n=3 m"],
        &dir,
    );
    assert_eq!(bad_set.status.code(), Some(2), "{}", text(&bad_set.stderr));

    // `plan` shows hits for what is cached.
    let plan = percolate(
        &["plan", scenario.to_str().unwrap(), "--cache", "cache"],
        &dir,
    );
    let stdout = text(&plan.stdout);
    assert!(
        stdout.contains("hit") && !stdout.contains("miss"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
