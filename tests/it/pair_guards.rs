//! The pair engine's guards, driven through the binary with edited copies of
//! `scenarios/two-particle.scn`: a contact the run cannot resolve or an overlap past the
//! Hertz bound stops the run with its cause and fix (exit 1, nothing published); a run that
//! passes has no NaN or ∞ in any table.

use percolate::tables::{ColumnData, read_parquet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TWO_PARTICLE: &str = include_str!("../../scenarios/two-particle.scn");

/// A fresh folder for one test, removed when the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!(
        "percolate-pair-guards-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// The scenario with one case (no sweep) and `edits` applied; each edit must apply.
fn scenario(edits: &[(&str, &str)]) -> String {
    let mut text = TWO_PARTICLE
        .lines()
        .filter(|l| !l.starts_with("sweep"))
        .collect::<Vec<_>>()
        .join("\n");
    for (from, to) in edits {
        assert!(text.contains(from), "`{from}` not in the scenario");
        text = text.replace(from, to);
    }
    text
}

/// `percolate run case.scn` in `dir` with a private cache and output folder.
fn run(dir: &Path, text: &str) -> Output {
    std::fs::write(dir.join("case.scn"), text).unwrap();
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(["run", "-q", "case.scn", "--out", "out", "--cache", "cache"])
        .current_dir(dir)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The run failed with every one of `wanted` in its message and published nothing.
fn refused(dir: &Path, o: &Output, wanted: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    for w in wanted {
        assert!(e.contains(w), "want `{w}` in: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
    assert!(!dir.join("out").exists(), "outputs were written: {e}");
}

/// At dt = 5 t_c the adaptive scheme resolves the whole impact inside one step: the run saw
/// no contact and called it a "rebound" with NaN cells. It is now an error naming the fix.
#[test]
fn a_contact_within_one_step_is_refused_with_the_fix() {
    let dir = scratch("dt");
    let text = scenario(&[("dt         = 0.1 t_c", "dt         = 5 t_c")]);
    let o = run(&dir.0, &text);
    refused(
        &dir.0,
        &o,
        &["within one step", "5.000 t_c", "use dt ≤", "`dt = 0.1 t_c`"],
    );
}

/// Bo = 1e5 and 1e6 stuck at 0.33 and 1.63 d_f of overlap; Bo = 1e9 "rebounded" without
/// touching. The percolation engine's bound (MAX_HERTZ_OVERLAP_DF) and diagnosis apply.
#[test]
fn an_overlap_past_the_hertz_bound_is_refused() {
    let limit = percolate::physics::params::MAX_HERTZ_OVERLAP_DF;
    for bo in ["1e5", "1e6", "1e9"] {
        let dir = scratch(&format!("bo{bo}"));
        let text = scenario(&[("let Bo  = 8", &format!("let Bo  = {bo}"))]);
        let o = run(&dir.0, &text);
        refused(
            &dir.0,
            &o,
            &[&format!("exceeds {limit} d_f"), "stage `pair`"],
        );
    }
    // The bound's cause at Bo = 1e5: the force law itself (a smaller dt would not help).
    let dir = scratch("bo-cause");
    let o = run(&dir.0, &scenario(&[("let Bo  = 8", "let Bo  = 1e5")]));
    refused(
        &dir.0,
        &o,
        &["the overlap is physical", "weaken the cohesion"],
    );
}

/// Every float cell of every pair table is finite (a value that does not exist is a null),
/// here for the four reference cases.
#[test]
fn pair_tables_hold_no_nan() {
    let dir = scratch("finite");
    std::fs::write(dir.0.join("case.scn"), TWO_PARTICLE).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(["run", "-q", "case.scn", "--out", "out", "--cache", "cache"])
        .current_dir(&dir.0)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut seen = 0;
    for entry in std::fs::read_dir(dir.0.join("out")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "parquet") {
            continue;
        }
        let table = read_parquet(&path).unwrap();
        for column in table.columns() {
            let bad = match &column.data {
                ColumnData::F64(v) => v.iter().any(|x| !x.is_finite()),
                ColumnData::OptF64(v) => v.iter().flatten().any(|x| !x.is_finite()),
                _ => false,
            };
            assert!(
                !bad,
                "{}: column `{}` is not finite",
                path.display(),
                column.name
            );
        }
        seen += 1;
    }
    assert!(seen >= 3, "expected the pair tables, found {seen}");
}

/// The pair stage repeats the run from the paper's fall of 2 d_f for comparison. An `until`
/// long enough for the scenario's short `drop` but not for that fall passed `check`, ran the
/// first geometry and then failed ("the fine never touched the target"); `check` now
/// refuses it at `until`, naming the comparison fall, before any work.
#[test]
fn until_too_short_for_the_comparison_fall_is_refused_by_check() {
    let dir = scratch("comparison-fall");
    // drop 0.25 d_f falls in 4.8 ms, the paper's 2 d_f in 15.3 ms; until = 0.5 t_g = 10.1 ms.
    let check = |text: &str| {
        std::fs::write(dir.0.join("case.scn"), text).unwrap();
        Command::new(env!("CARGO_BIN_EXE_percolate"))
            .args(["check", "case.scn"])
            .current_dir(&dir.0)
            .output()
            .unwrap()
    };
    let text = scenario(&[("until      = 40 t_g", "until      = 0.5 t_g")]);
    let o = check(&text);
    let e = stderr(&o);
    let line = text.lines().position(|l| l.contains("until")).unwrap() + 1;
    assert!(!o.status.success(), "accepted: {e}");
    assert!(e.contains(&format!("case.scn:{line}:")), "{e}");
    assert!(
        e.contains("the paper's fall of 2 d_f") && e.contains("use until >"),
        "{e}"
    );
    // Long enough for both falls: accepted.
    let o = check(&scenario(&[(
        "until      = 40 t_g",
        "until      = 0.8 t_g",
    )]));
    assert!(o.status.success(), "{}", stderr(&o));
}
