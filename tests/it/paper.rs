//! The study reproduced as a whole: `percolate run scenarios/paper/` at a small
//! `--scale`, through the real binary, must write every figure of docs/physics.md §15, the
//! supplementary figures and every row of the agreement table; `plan` of the folder must
//! show the shared points as one key; editing one scenario and rerunning must compute only
//! that scenario's new points and leave every other table byte for byte; and a scaled
//! cluster run (`plan --slurm --scale`) must assemble. The numbers at this scale are not the
//! study's (100 fines per point): this checks that the whole set runs and the report is
//! complete, not the physics.

use std::collections::BTreeMap;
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

/// Every regular file below `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    out
}

/// Stage lines of a run's standard error (`  STAGE [point K] ran|cached  S s  KEY`), counted
/// per scenario (the lines follow the `NAME: … experiment, …` line of their scenario):
/// name → (ran, cached).
fn stage_lines(stderr: &str) -> BTreeMap<String, (usize, usize)> {
    let mut counts: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut current = String::new();
    for line in stderr.lines() {
        if !line.starts_with(' ') {
            if let Some((name, rest)) = line.split_once(": ")
                && rest.contains(" experiment, ")
            {
                current = name.to_string();
            }
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        // … STATUS SECONDS s KEY
        if words.len() >= 4 && words[words.len() - 2] == "s" {
            let entry = counts.entry(current.clone()).or_default();
            match words[words.len() - 4] {
                "ran" => entry.0 += 1,
                "cached" => entry.1 += 1,
                other => panic!("stage line with status {other}: {line}"),
            }
        }
    }
    counts
}

#[test]
fn paper_folder_runs_end_to_end_and_an_edit_reruns_only_its_figure() {
    let tmp = temp_dir("run");
    let (cache, out) = (tmp.join("cache"), tmp.join("paper"));
    // A copy of the folder, so that one scenario can be edited below.
    let folder = tmp.join("scenarios");
    std::fs::create_dir_all(&folder).unwrap();
    for entry in std::fs::read_dir(repo().join("scenarios/paper")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, folder.join(path.file_name().unwrap())).unwrap();
    }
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
    for n in 1..=20 {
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
    // The supplementary figures S1–S7 after the 20, each with its SVG and a sentence that
    // states how far the statements move in SE.
    for n in 1..=7 {
        let heading = format!("### Supplementary figure S{n}. ");
        let pos = report[at..]
            .find(&heading)
            .unwrap_or_else(|| panic!("supplementary figure S{n} missing or out of order"));
        at += pos + heading.len();
        let section = &report[at..];
        let end = section.find("### ").unwrap_or(section.len());
        let section = &section[..end];
        let svg = section
            .split("](")
            .nth(1)
            .and_then(|s| s.split(')').next())
            .unwrap_or_else(|| panic!("S{n} has no figure"));
        assert!(
            std::fs::read_to_string(out.join(svg))
                .unwrap()
                .contains("<svg")
        );
        assert!(
            section.contains("Across ") && section.contains("largest change from the default"),
            "S{n} has no sentence on the change:\n{section}"
        );
    }

    // The agreement table: 13 statements, each split into clauses with a verdict computed
    // from the tables (appendix A); a statement's verdict follows from its tested clauses,
    // and the main text's row says the same verdict and names the clauses that disagree.
    let main_at = report
        .find("## Agreement with the study")
        .expect("agreement section");
    let table_at = report
        .find("## Appendix A. The statements clause by clause")
        .expect("the clause table");
    assert!(main_at < table_at, "the clause table is an appendix");
    let main = &report[main_at..table_at];
    let table = &report[table_at..];
    let statements: Vec<&str> = table
        .lines()
        .filter(|l| {
            l.strip_prefix("| **")
                .and_then(|r| r.split("** |").next())
                .is_some_and(|n| n.parse::<u32>().is_ok())
        })
        .collect();
    assert_eq!(
        statements.len(),
        13,
        "statements:\n{}",
        statements.join("\n")
    );
    for (i, row) in statements.iter().enumerate() {
        let n = i + 1;
        assert!(
            row.starts_with(&format!("| **{n}** |")),
            "statement {n}: {row}"
        );
        let clauses: Vec<&str> = table
            .lines()
            .filter(|l| {
                l.strip_prefix(&format!("| {n}"))
                    .and_then(|r| r.chars().next())
                    .is_some_and(|c| c.is_ascii_lowercase())
            })
            .collect();
        assert!(!clauses.is_empty(), "statement {n} has no clauses");
        let verdicts: Vec<&str> = clauses
            .iter()
            .map(|c| c.trim_end_matches(" |").rsplit("| ").next().unwrap())
            .collect();
        assert!(
            verdicts
                .iter()
                .all(|v| ["yes", "no", "untested"].contains(v)),
            "statement {n}: {verdicts:?}"
        );
        let (yes, no) = (
            verdicts.iter().filter(|v| **v == "yes").count(),
            verdicts.iter().filter(|v| **v == "no").count(),
        );
        assert!(yes + no > 0, "statement {n} has no tested clause: {row}");
        let expected = if no == 0 { "| **yes** (" } else { "| **no** (" };
        assert!(
            row.contains(expected) && row.contains(&format!("{yes} of {} tested", yes + no)),
            "statement {n}'s verdict does not follow from its clauses {verdicts:?}: {row}"
        );
        let summary_row = main
            .lines()
            .find(|l| l.starts_with(&format!("| **{n}** |")))
            .unwrap_or_else(|| panic!("statement {n} missing from the main text's table"));
        assert!(
            summary_row.contains(expected),
            "statement {n}: the main text says otherwise: {summary_row}"
        );
        let failing: Vec<String> = clauses
            .iter()
            .filter(|c| c.trim_end_matches(" |").ends_with("| no"))
            .map(|c| c[2..].split(' ').next().unwrap().to_string())
            .collect();
        for f in &failing {
            assert!(
                summary_row.contains(&format!("{f}: ")),
                "statement {n}: clause {f} disagrees but the main text does not name it: {summary_row}"
            );
        }
    }
    // Clauses beyond the grid are untested, not failed (μ > 0.5 and Bo > 24 of statement 4).
    assert!(table.contains("| 4d | above μ = 0.5 constant for Bo ≳ 1 |"));
    assert!(
        table
            .lines()
            .any(|l| l.starts_with("| 4d |") && l.ends_with("| untested |"))
    );
    // Statements 2 and 3 name the unstated parameters as candidates: where they disagree,
    // the measured sensitivity of figures S1–S4 is given.
    for n in [2, 3] {
        if statements[n - 1].contains("| **no** (") {
            let note = main
                .lines()
                .find(|l| l.starts_with(&format!("- **{n}.** ")))
                .unwrap_or_else(|| panic!("statement {n} disagrees without a note"));
            assert!(
                note.contains("measured sensitivity") && note.contains("(figure S1)"),
                "statement {n}: {note}"
            );
        }
    }
    // The comparison with the study's λ carries the realisation spread of the replicated
    // run of the set.
    assert!(
        table.lines().any(|l| l.starts_with("| 2a |")
            && l.contains("realisation")
            && l.contains("(5 beds)")),
        "statement 2a without the realisation spread"
    );
    // The study's λ fit beside ours, the run time and the schemes.
    // The mechanism section's runs are figure 15's engine runs with another recorder: the
    // recorder must not change a trajectory, so every trapped count agrees exactly.
    assert!(report.contains("## The mechanism measured: impacts slower than v_cr"));
    assert!(
        report.contains("trapped below z0 agree at 21 of 21 points"),
        "a recorder changed the engine runs"
    );
    assert!(report.contains("## λ: the study's fit against the censored maximum likelihood"));
    assert!(report.contains("d_l/λ (LS fit)"));
    assert!(
        report.contains("## Appendix C. Run time and versions") && report.contains("synchronized:")
    );
    assert!(report.contains("adaptive:") && report.contains("--scale 0.01"));

    // --scale reached the engine: every fine of a point is trapped, exited or free, and
    // there are 100 of them (10⁴ × 0.01).
    let summary =
        percolate::tables::read_parquet(&out.join("fig08-bond-friction-map/summary.parquet"))
            .unwrap();
    let count = |c: &str| {
        summary
            .column_u64(c)
            .unwrap_or_else(|| panic!("summary column {c}: UInt64"))
    };
    let (t, e, f) = (count("trapped"), count("exited"), count("free"));
    assert_eq!(summary.len(), 63);
    for p in 0..summary.len() {
        assert_eq!(t[p] + e[p] + f[p], 100, "point {p}");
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
    // fig20 asks for exactly fig08's points: every one of its stages is shared (with
    // fig08, or with the replicated anchors, whose replicate 0 is fig08's point).
    assert!(
        stdout
            .lines()
            .filter(|l| l.starts_with("fig20-single-contact-map "))
            .all(|l| l.contains(" =fig") || l.contains(" =anchors-replicated")),
        "fig20 has a stage of its own"
    );
    // The supplementary figures' default points are the study figures' own entries.
    assert!(
        stdout
            .lines()
            .filter(|l| l.starts_with("figS1-rolling-stiffness ") && l.contains("percolation"))
            .filter(|l| {
                l.contains(" =fig06-") || l.contains(" =fig04-") || l.contains(" =anchors-")
            })
            .count()
            == 4,
        "figS1 does not share its four default points"
    );

    // Edit one figure: figure 6 gains Bo = 28 (4 new points, one per μ). The rerun computes
    // exactly those points' stages (engine and the two measurements: 12) and takes
    // everything else from the cache; every other figure's files are unchanged.
    let before = files(&out);
    let fig06 = folder.join("fig06-inverse-lambda-vs-bond.scn");
    let scn = std::fs::read_to_string(&fig06).unwrap();
    let edited = scn.replace(
        "sweep Bo = [0, 2, 4, 6, 8, 12, 16, 20, 24]",
        "sweep Bo = [0, 2, 4, 6, 8, 12, 16, 20, 24, 28]",
    );
    assert_ne!(edited, scn, "fig06's sweep line changed; update this test");
    std::fs::write(&fig06, edited).unwrap();
    let loud: Vec<&str> = args.iter().copied().filter(|a| *a != "--quiet").collect();
    let rerun = percolate(&loud, &tmp);
    assert!(rerun.status.success(), "{}", text(&rerun.stderr));
    let counts = stage_lines(&text(&rerun.stderr));
    let scenarios = std::fs::read_dir(&folder).unwrap().count();
    assert_eq!(
        counts.len(),
        scenarios,
        "stage lines per scenario: {counts:?}"
    );
    for (name, (ran, cached)) in &counts {
        if name == "fig06-inverse-lambda-vs-bond" {
            // 40 points × 3 stages + the bed.
            assert_eq!((*ran, *cached), (12, 109), "{name}");
        } else {
            assert_eq!(*ran, 0, "{name} recomputed {ran} stage(s)");
            assert!(*cached > 0, "{name}");
        }
    }
    let after = files(&out);
    let mut compared = 0;
    for (path, bytes) in &before {
        // The scenarios' own folders; the folder report beside them and the edited figure
        // change.
        let top = path
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        if path.components().count() < 2 || top == "fig06-inverse-lambda-vs-bond" {
            continue;
        }
        // run.json records this run's hits; report.md its provenance (date, time);
        // summary.parquet's wall_s is the one column that is not reproducible (checked
        // below with `percolate diff`, which sets it aside).
        if path.ends_with("run.json")
            || path.ends_with("report.md")
            || path.ends_with("summary.parquet")
        {
            continue;
        }
        assert!(
            after.get(path) == Some(bytes),
            "{} changed after editing fig06",
            path.display()
        );
        compared += 1;
    }
    assert!(compared > 100, "only {compared} files compared");
    // Every other figure's tables, summary included, equal the first run's (`wall_s` aside).
    let saved = tmp.join("before");
    for (path, bytes) in &before {
        let to = saved.join(path);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::write(to, bytes).unwrap();
    }
    for entry in std::fs::read_dir(&folder).unwrap() {
        let file = entry.unwrap().path();
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        if name == "fig06-inverse-lambda-vs-bond" {
            continue;
        }
        let (a, b) = (saved.join(&name), out.join(&name));
        let diff = percolate(&["diff", a.to_str().unwrap(), b.to_str().unwrap()], &tmp);
        assert!(diff.status.success(), "{name}: {}", text(&diff.stdout));
    }
    let fig06_summary =
        percolate::tables::read_parquet(&out.join("fig06-inverse-lambda-vs-bond/summary.parquet"))
            .unwrap();
    assert_eq!(fig06_summary.len(), 40);
    let _ = std::fs::remove_dir_all(&tmp);
}

/// A tiny percolation sweep for the cluster test: 40 fines, a 6 × 6 × 8 d_l bed.
const SMALL: &str = r#"
name = "scaled-cluster"
seed = 7
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
}
bed { particle = large  box = [6, 6, 8] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 40  release = d_f + d_l  until = 100 t_g  dt = 0.1 t_c }
sweep Bo = [0, 8]
measure trap_depth
"#;

/// `sbatch` for the test: runs each job at once, in order (every array task, then the
/// assembly), with the task index and the log file the real one would give; prints a job id.
const FAKE_SBATCH: &str = r#"#!/usr/bin/env bash
array=; out=; wrap=
while [ $# -gt 0 ]; do
  case "$1" in
    --array=*) array=${1#--array=} ;;
    --output=*) out=${1#--output=} ;;
    --wrap) wrap=$2; shift ;;
  esac
  shift
done
if [ -n "$array" ]; then
  for i in $(seq "${array%-*}" "${array#*-}"); do
    log=${out//%a/$i}
    SLURM_ARRAY_TASK_ID=$i bash -c "$wrap" > "$log" 2>&1; echo "exit $?" >> "$log"
  done
  echo 101
else
  bash -c "$wrap" > "$out" 2>&1; echo "exit $?" >> "$out"
  echo 102
fi
"#;

#[test]
fn slurm_script_passes_the_scale_to_tasks_and_assembly() {
    let tmp = temp_dir("slurm-scale");
    std::fs::write(tmp.join("small.scn"), SMALL).unwrap();
    let (cache, assembled) = (tmp.join("cache"), tmp.join("assembled"));
    let plan = percolate(
        &[
            "plan",
            "small.scn",
            "--slurm",
            "--scale",
            "0.25",
            "--scale-bed",
            "--cache",
            cache.to_str().unwrap(),
            "--out",
            assembled.to_str().unwrap(),
        ],
        &tmp,
    );
    assert!(plan.status.success(), "{}", text(&plan.stderr));
    let script = text(&plan.stdout);
    // Both job command lines carry the scale (the scaled counts are in the stage keys).
    let wraps: Vec<&str> = script
        .split("--wrap ")
        .skip(1)
        .map(|w| w.lines().next().unwrap())
        .collect();
    assert_eq!(wraps.len(), 2, "{script}");
    assert!(wraps[0].contains("--point") && wraps[1].contains("--cached-only"));
    for w in &wraps {
        assert!(w.contains(" --scale 0.25 --scale-bed"), "{w}");
    }
    // Run it with the fake sbatch: the two tasks, then the assembly.
    let bin = tmp.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::write(bin.join("sbatch"), FAKE_SBATCH).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(bin.join("sbatch"), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::write(tmp.join("job.sh"), &script).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let job = Command::new("bash")
        .arg("job.sh")
        .current_dir(&tmp)
        .env("PATH", path)
        .env_remove("PERCOLATE_CACHE")
        .output()
        .unwrap();
    assert!(job.status.success(), "{}", text(&job.stderr));
    assert_eq!(text(&job.stdout).trim(), "101 102");
    let logs = tmp.join("slurm-scaled-cluster");
    for log in ["task-0.out", "task-1.out", "assemble.out"] {
        let body = std::fs::read_to_string(logs.join(log)).unwrap();
        assert!(body.trim_end().ends_with("exit 0"), "{log}:\n{body}");
    }
    // The assembly holds both points at the scaled count (40 × 0.25 = 10 fines) and equals
    // a local run at the same scale, table for table.
    let summary = percolate::tables::read_parquet(&assembled.join("summary.parquet")).unwrap();
    assert_eq!(summary.len(), 2);
    // Counts are unsigned integer columns (UInt64), not floats.
    let col = |c: &str| {
        summary
            .column_u64(c)
            .unwrap_or_else(|| panic!("{c}: UInt64"))
    };
    let (t, e, f) = (col("trapped"), col("exited"), col("free"));
    for p in 0..2 {
        assert_eq!(t[p] + e[p] + f[p], 10, "point {p}");
    }
    let cache_arg = cache.to_str().unwrap();
    let local = percolate(
        &[
            "run",
            "small.scn",
            "--scale",
            "0.25",
            "--scale-bed",
            "--quiet",
            "--cache",
            cache_arg,
            "--out",
            "local",
        ],
        &tmp,
    );
    assert!(local.status.success(), "{}", text(&local.stderr));
    let diff = percolate(&["diff", assembled.to_str().unwrap(), "local"], &tmp);
    assert!(diff.status.success(), "{}", text(&diff.stdout));
    // Without the scale the assembly finds none of the scaled points: the pass-through is
    // what makes a scaled cluster run assemble.
    let unscaled = percolate(
        &[
            "run",
            "small.scn",
            "--cached-only",
            "--quiet",
            "--cache",
            cache_arg,
            "--out",
            "unscaled",
        ],
        &tmp,
    );
    assert_eq!(
        unscaled.status.code(),
        Some(1),
        "{}",
        text(&unscaled.stderr)
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn scale_is_checked_and_shrinks_the_bed_on_request() {
    let tmp = temp_dir("scale");
    let file = repo().join("scenarios/paper/fig04-trapped-positions.scn");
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
    let col = |c: &str| {
        summary
            .column_u64(c)
            .unwrap_or_else(|| panic!("{c}: UInt64"))[0]
    };
    assert_eq!(col("trapped") + col("exited") + col("free"), 125);
    let spheres = summary
        .column_u64("bed_spheres")
        .map(|v| v.iter().map(|&x| x as f64).collect::<Vec<f64>>())
        .unwrap()[0];
    // An eighth of the volume at the same solid fraction: 1173/8 ≈ 147 spheres (growth
    // fills a box to φ = 0.6 up to one sphere either way, and walls cut a few more).
    assert!((130.0..=165.0).contains(&spheres), "{spheres} spheres");
    let _ = std::fs::remove_dir_all(&tmp);
}
