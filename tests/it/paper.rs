//! The study reproduced as a whole (issue #10): `percolate run scenarios/paper/` at a small
//! `--scale`, through the real binary, must write every figure of docs/physics.md §15 and
//! every row of the agreement table; `plan` of the folder must show the shared points as one
//! key. The numbers at this scale are not the study's (100 fines per point): this checks
//! that the whole set runs and the report is complete, not the physics.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percolate(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("binary runs")
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-paper-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn paper_folder_runs_end_to_end_at_small_scale() {
    let tmp = temp_dir("run");
    let (cache, out) = (tmp.join("cache"), tmp.join("paper"));
    let folder = repo().join("scenarios/paper");
    let args = [
        "run",
        folder.to_str().unwrap(),
        "--scale",
        "0.01",
        "--threads",
        "2",
        "--quiet",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let run = percolate(&args, &tmp);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();

    // Every figure of §15, in order, with at least one SVG that exists and is an SVG.
    let mut at = 0;
    for n in 1..=18 {
        let heading = format!("### Figure {n}. ");
        let pos = report[at..]
            .find(&heading)
            .unwrap_or_else(|| panic!("figure {n} missing or out of order:\n{report}"));
        at += pos + heading.len();
        let section = &report[at..];
        let end = section.find("### Figure ").unwrap_or(section.len());
        let svgs: Vec<&str> = section[..end]
            .split("](")
            .skip(1)
            .filter_map(|s| s.split(')').next())
            .filter(|s| s.ends_with(".svg"))
            .collect();
        assert!(!svgs.is_empty(), "figure {n} has no SVG");
        for svg in svgs {
            let body = std::fs::read_to_string(out.join(svg))
                .unwrap_or_else(|e| panic!("figure {n}: {svg}: {e}"));
            assert!(body.contains("<svg"), "{svg} is not an SVG");
        }
    }

    // The agreement table: 13 rows, each with a verdict computed from the tables.
    let table_at = report
        .find("## Agreement with the study")
        .expect("agreement table");
    let rows: Vec<&str> = report[table_at..]
        .lines()
        .filter(|l| {
            l.starts_with("| ")
                && l[2..]
                    .split(' ')
                    .next()
                    .is_some_and(|n| n.parse::<u32>().is_ok())
        })
        .collect();
    assert_eq!(rows.len(), 13, "agreement rows:\n{}", rows.join("\n"));
    for (i, row) in rows.iter().enumerate() {
        assert!(
            row.starts_with(&format!("| {} |", i + 1)),
            "row {}: {row}",
            i + 1
        );
        assert!(
            row.contains("| **yes** (") || row.contains("| **no** ("),
            "row {} has no computed verdict: {row}",
            i + 1
        );
    }
    // The study's λ fit beside ours, the run time and the schemes.
    assert!(report.contains("## λ: the study's fit against the censored maximum likelihood"));
    assert!(report.contains("d_l/λ (LS fit)"));
    assert!(report.contains("## Run time and versions") && report.contains("synchronized:"));
    assert!(report.contains("adaptive:") && report.contains("--scale 0.01"));

    // --scale reached the engine: every fine of a point is trapped, exited or free, and
    // there are 100 of them (10⁴ × 0.01).
    let summary =
        percolate::tables::read_parquet(&out.join("fig07-bond-friction-map/summary.parquet"))
            .unwrap();
    let count = |c: &str| {
        summary
            .floats(c)
            .unwrap_or_else(|| panic!("summary column {c}"))
    };
    let (t, e, f) = (count("trapped"), count("exited"), count("free"));
    assert_eq!(summary.len(), 63);
    for p in 0..summary.len() {
        assert_eq!(t[p] + e[p] + f[p], 100.0, "point {p}");
    }

    // `plan` of the folder: shared points are one key, and everything is now cached.
    let plan = percolate(
        &[
            "plan",
            folder.to_str().unwrap(),
            "--scale",
            "0.01",
            "--cache",
            cache.to_str().unwrap(),
        ],
        &tmp,
    );
    assert!(plan.status.success(), "{}", text(&plan.stderr));
    let stdout = text(&plan.stdout);
    let summary_line = stdout
        .lines()
        .find(|l| l.contains("distinct keys"))
        .expect("plan summary line");
    let numbers: Vec<usize> = summary_line
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|w| w.parse().ok())
        .collect();
    // "S scenarios, L stages listed, K distinct keys (H in the cache)"
    let (listed, distinct, hits) = (numbers[1], numbers[2], numbers[3]);
    assert!(distinct < listed / 2, "{summary_line}");
    assert_eq!(hits, distinct, "{summary_line}");
    // fig18 asks for exactly fig07's points: every one of its stages is shared.
    assert!(
        stdout
            .lines()
            .filter(|l| l.starts_with("fig18-single-contact-map "))
            .all(|l| l.contains(" =fig")),
        "fig18 has a stage of its own"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn scale_is_checked_and_shrinks_the_bed_on_request() {
    let tmp = temp_dir("scale");
    let file = repo().join("scenarios/paper/fig03-trapped-positions.scn");
    let file = file.to_str().unwrap();
    for bad in ["0", "1.5", "-0.1", "nan"] {
        let out = percolate(&["check", file, &format!("--scale={bad}")], &tmp);
        assert_eq!(out.status.code(), Some(2), "--scale {bad}");
        assert!(
            text(&out.stderr).contains("--scale"),
            "{}",
            text(&out.stderr)
        );
    }
    // The quickstart (8 × 8 × 16 d_l, 1173 spheres) at --scale 0.125 --scale-bed: a box
    // of half the side in each direction (the floors 4 × 4 × 8 d_l), 125 fines.
    let out_dir = tmp.join("qs");
    let run = percolate(
        &[
            "run",
            "--scale",
            "0.125",
            "--scale-bed",
            "--quiet",
            "--cache",
            tmp.join("cache").to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        &tmp,
    );
    assert!(run.status.success(), "{}", text(&run.stderr));
    let summary = percolate::tables::read_parquet(&out_dir.join("summary.parquet")).unwrap();
    let col = |c: &str| summary.floats(c).unwrap_or_else(|| panic!("{c}"))[0];
    assert_eq!(col("trapped") + col("exited") + col("free"), 125.0);
    let spheres = summary
        .floats("bed_spheres")
        .or_else(|| {
            summary
                .column_u64("bed_spheres")
                .map(|v| v.iter().map(|&x| x as f64).collect())
        })
        .unwrap()[0];
    // An eighth of the volume at the same solid fraction: 1173/8 ≈ 147 spheres (growth
    // fills a box to φ = 0.6 up to one sphere either way, and walls cut a few more).
    assert!((130.0..=165.0).contains(&spheres), "{spheres} spheres");
    let _ = std::fs::remove_dir_all(&tmp);
}
