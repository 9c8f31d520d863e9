//! The input boundary of the scenario language: every number a user writes is finite and in
//! its physical range (blamed on that key, not a derived one); derived work and output are
//! bounded before any work, with `--allow-large` to go ahead; `let` names that would be
//! output columns or built-in functions are refused; a bare CR ends a line; the evaluation
//! depth limit does not depend on declaration order. Driven through the real binary
//! (`check`, which does no work) and the library's loader, as a user would.

use percolate::dsl;
use percolate::tables::schema;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const QUICKSTART: &str = include_str!("../../scenarios/quickstart.scn");

/// A fresh folder for one test, removed when the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!(
        "percolate-input-boundary-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// `percolate ARGS` in `dir` with a private cache and a fixed, generous memory limit (the
/// bounds tested here are the work and output bounds, not the machine's memory).
fn percolate(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(args)
        .current_dir(dir)
        .env("PERCOLATE_CACHE", dir.join("cache"))
        .env("PERCOLATE_MEMORY_LIMIT", "1000T")
        .output()
        .unwrap()
}

/// The quickstart with replacements (each must apply).
fn quickstart_with(edits: &[(&str, &str)]) -> String {
    let mut text = QUICKSTART.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "quickstart has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    text
}

/// `check` of `text` written as `t.scn`: exit code and stderr.
fn check(dir: &Scratch, text: &str, extra: &[&str]) -> (Option<i32>, String) {
    std::fs::write(dir.0.join("t.scn"), text).unwrap();
    let mut args = vec!["check", "t.scn"];
    args.extend(extra);
    let o = percolate(&dir.0, &args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn a_number_beyond_its_physical_range_is_blamed_on_its_own_key() {
    // Before: `young = 1e300 Pa` and `density = 1e300` were reported at `dt` (an infinite
    // or zero t_c), the key computed from them.
    let dir = scratch("range");
    let cases = [
        (
            "young   = 10 MPa",
            "young   = 1e300 Pa",
            "`young` must satisfy 1000 Pa ≤ young ≤ 1e13 Pa, found 1e300 Pa",
        ),
        (
            "density = 2500 kg/m^3",
            "density = 1e300 kg/m^3",
            "`density` must satisfy",
        ),
        ("young   = 10 MPa", "young   = 1e30 MPa", "found 1e36 Pa"),
        (
            "poisson = 0.17",
            "poisson = 0.17 * 1e400",
            "beyond the range of 64-bit floats",
        ),
        (
            "diameter = 4 mm }",
            "diameter = 1e-12 m }",
            "`diameter` must satisfy 1e-9 m ≤ diameter ≤ 10 m",
        ),
        (
            "let mu = 0.1",
            "let mu = 0.1 / (Bo - Bo)",
            "division by zero",
        ),
    ];
    for (from, to, message) in cases {
        let text = quickstart_with(&[(from, to)]);
        let (code, e) = check(&dir, &text, &[]);
        assert_eq!(code, Some(2), "{to}: {e}");
        let line = line_of(&text, to);
        assert!(e.starts_with(&format!("t.scn:{line}:")), "{to}: {e}");
        assert!(e.contains(message), "{to}: {e}");
        assert!(!e.contains("`dt`"), "{to} blamed on dt: {e}");
    }
}

#[test]
fn the_adaptive_tolerance_has_a_range() {
    // Before: `tolerance = 1e-300` passed `check`, then the run failed after seconds of
    // work blaming a soft material; 1e-9 ran for hours.
    let dir = scratch("tolerance");
    for tol in ["1e-300", "1e-9", "0.5"] {
        let text = quickstart_with(&[(
            "dt      = 0.1 t_c",
            &format!("dt      = 0.1 t_c  integrator = adaptive(tolerance = {tol})"),
        )]);
        let (code, e) = check(&dir, &text, &[]);
        assert_eq!(code, Some(2), "{tol}: {e}");
        assert!(
            e.contains("`tolerance` must satisfy 1e-8 ≤ tolerance ≤ 0.01"),
            "{tol}: {e}"
        );
        assert!(
            e.starts_with(&format!("t.scn:{}:", line_of(&text, "tolerance"))),
            "{e}"
        );
    }
    let text = quickstart_with(&[(
        "dt      = 0.1 t_c",
        "dt      = 0.1 t_c  integrator = adaptive(tolerance = 1e-8)",
    )]);
    assert_eq!(check(&dir, &text, &[]).0, Some(0));
}

#[test]
fn derived_work_and_output_past_their_bounds_are_refused_with_the_estimate_and_a_flag() {
    let dir = scratch("bounds");
    let cases = [
        // Before: accepted, about 10^17 steps.
        (
            quickstart_with(&[("dt      = 0.1 t_c", "dt      = 1e-12 t_c")]),
            "time steps, more than the bound of 1.00e10",
            "dt ",
        ),
        // The tolerance's effect: the same count passes at the default tolerance.
        (
            quickstart_with(&[
                ("count   = 1000", "count   = 1000000"),
                (
                    "dt      = 0.1 t_c",
                    "dt      = 0.1 t_c  integrator = adaptive(tolerance = 1e-8)",
                ),
            ]),
            "impact sub-steps, more than the bound of 1.00e15",
            "tolerance",
        ),
        (
            quickstart_with(&[("count   = 1000", "count   = 4000000000")]),
            "fine steps (≈",
            "count ",
        ),
        (
            format!(
                "{}\nmeasure positions {{ at = linspace(0 s, 500 t_g, 1000) }}\n",
                quickstart_with(&[("count   = 1000", "count   = 100000")])
            ),
            "of tables, more than the bound of 4.0 GB",
            "positions",
        ),
    ];
    for (text, message, driver) in &cases {
        let (code, e) = check(&dir, text, &[]);
        assert_eq!(code, Some(2), "{message}: {e}");
        // Located at the input that drives the estimate, as any other input error is.
        let at = format!("t.scn:{}:", line_of(text, driver));
        assert!(e.starts_with(&at) && e.contains(": error: "), "{at}: {e}");
        assert!(e.contains(message), "{message}: {e}");
        assert!(e.contains("pass --allow-large to run it anyway"), "{e}");
        // The flag lets it through (`check` does no work).
        let (code, e) = check(&dir, text, &["--allow-large"]);
        assert_eq!(code, Some(0), "{message} with --allow-large: {e}");
    }
    let default_tolerance = quickstart_with(&[("count   = 1000", "count   = 1000000")]);
    let (code, e) = check(&dir, &default_tolerance, &[]);
    assert_eq!(code, Some(0), "{e}");
    // `run` refuses the same way, before any work: no cache, no report folder.
    std::fs::write(dir.0.join("t.scn"), cases[0].0.as_str()).unwrap();
    let o = percolate(&dir.0, &["run", "t.scn", "--out", "out"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--allow-large"));
    assert!(!dir.0.join("cache").exists() && !dir.0.join("out").exists());
}

#[test]
fn let_names_of_output_columns_and_functions_are_refused_at_check() {
    // Before: `check` passed and `run` computed every stage, then panicked with "duplicate
    // column"; `let sqrt = 5` was accepted.
    let dir = scratch("reserved");
    let columns = [
        schema::POINT,
        schema::BED,
        schema::summary::TRAPPED,
        schema::summary::WALL_S,
        schema::summary::INV_LAMBDA,
        schema::summary::V_CR_VG,
        schema::summary::BED_SPHERES,
        // A measurement's own summary column (declared in its file, not in the schema).
        percolate::measure::residence::schema::PASSED,
    ];
    for name in columns {
        let text = quickstart_with(&[(
            "let mu = 0.1",
            &format!("let {name} = 0.1\nlet mu = {name}"),
        )]);
        let (code, e) = check(&dir, &text, &[]);
        assert_eq!(code, Some(2), "{name}: {e}");
        assert!(
            e.starts_with(&format!("t.scn:8:5: error: `{name}` is an output column of summary.parquet; choose another name")),
            "{name}: {e}"
        );
    }
    for name in ["sqrt", "linspace", "logspace"] {
        let text = quickstart_with(&[("let mu = 0.1", &format!("let {name} = 0.1\nlet mu = 0.1"))]);
        let (code, e) = check(&dir, &text, &[]);
        assert_eq!(code, Some(2), "{name}: {e}");
        assert!(
            e.contains(&format!("`{name}` is a built-in name")),
            "{name}: {e}"
        );
    }
}

#[test]
fn a_bare_cr_ends_a_line() {
    // Before: in a CR-only file the first comment ran to the end of the file, and every
    // error was on line 1.
    let dir = scratch("cr");
    let text = quickstart_with(&[("count   = 1000", "count   = 0")]);
    let line = line_of(&text, "count   = 0");
    for (ending, name) in [("\r", "cr"), ("\r\n", "crlf"), ("\n", "lf")] {
        let converted = text.replace('\n', ending);
        let (code, e) = check(&dir, &converted, &[]);
        assert_eq!(code, Some(2), "{name}: {e}");
        assert!(
            e.starts_with(&format!("t.scn:{line}:13: error: `count` must satisfy")),
            "{name}: {e}"
        );
        assert!(
            e.contains(&format!("{line} |   count   = 0\n")),
            "{name}: {e}"
        );
    }
    // And a good CR-only file checks like the original.
    let (code, e) = check(&dir, &QUICKSTART.replace('\n', "\r"), &[]);
    assert_eq!(code, Some(0), "{e}");
}

#[test]
fn the_evaluation_depth_limit_does_not_depend_on_declaration_order() {
    // Before: a chain declared use-before-definition hit the limit at 2000 links, the same
    // chain declared in order was read one memoised link at a time and never did.
    let load = |text: &str| dsl::load_source(Path::new("t.scn"), text, &[]);
    for n in [1990, 3000] {
        let reversed: String = (0..n).map(|i| format!("let a{i} = a{}\n", i + 1)).collect();
        let reversed = format!("{reversed}let a{n} = 0.1\nlet mu = a0");
        let forward: String = (1..=n)
            .map(|i| format!("let a{i} = a{}\n", i - 1))
            .collect();
        let forward = format!("let a0 = 0.1\n{forward}let mu = a{n}");
        let outcomes: Vec<bool> = [reversed, forward]
            .iter()
            .map(
                |chain| match load(&quickstart_with(&[("let mu = 0.1", chain)])) {
                    Ok(_) => true,
                    Err(d) => {
                        let r = d.render();
                        assert!(
                            r.contains("evaluation nested more than 2000 levels deep"),
                            "{r}"
                        );
                        false
                    }
                },
            )
            .collect();
        assert_eq!(outcomes, vec![n < 2000; 2], "chain of {n}");
    }
}

#[test]
fn a_vanishing_cohesion_is_refused_at_its_law_and_a_tiny_one_runs() {
    // Before: `bond = 1e-300` passed `check`, and the run hung in the search for its
    // sticking speed (≈ 1e-250 m/s, whose contact scales underflow).
    let dir = scratch("vanishing-bond");
    for bo in ["1e-300", "1e-12"] {
        let text = quickstart_with(&[("let Bo = 8", &format!("let Bo = {bo}"))]);
        let (code, e) = check(&dir, &text, &[]);
        assert_eq!(code, Some(2), "{bo}: {e}");
        assert!(
            e.starts_with(&format!("t.scn:{}:", line_of(&text, "normal     = dmt"))),
            "{bo}: {e}"
        );
        assert!(e.contains("below 1e-9"), "{bo}: {e}");
    }
    // At the bound the law is accepted, and a collision run finds its tiny threshold.
    let collision = r#"
name = "weak"
material glass { density = 2500 kg/m^3  young = 1e7 Pa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large { normal = dmt(bond = 1e-9)  damping = restitution(0.8) }
collision { target = large  projectile = fine  speeds = [0.1] * v_g }
measure critical_velocity
"#;
    std::fs::write(dir.0.join("weak.scn"), collision).unwrap();
    let o = percolate(
        &dir.0,
        &["run", "-q", "weak.scn", "--out", "out", "--cache", "cache"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = percolate::tables::read_parquet(&dir.0.join("out/summary.parquet")).unwrap();
    let v_cr = summary.floats("v_cr_vg").unwrap()[0];
    // v_cr ∝ Bo^(5/6): 0.029 v_g at Bo 8 (docs/physics.md §12) → ≈ 1.6e-10 v_g at 1e-9
    // (the scaling holds within a factor 2 over these decades).
    assert!(v_cr > 5e-11 && v_cr < 5e-10, "v_cr = {v_cr} v_g");
    // Impact speeds below 1 nm/s are refused at the key.
    let (code, e) = check(
        &dir,
        &collision.replace("speeds = [0.1] * v_g", "speeds = [1e-300] * v_g"),
        &[],
    );
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("`speeds` must satisfy 1e-9 m/s ≤ speeds"), "{e}");
}
