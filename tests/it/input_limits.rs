//! Input that used to crash, hang or pass `check` and then fail `run` ("Input that
//! crashes or hangs instead of a diagnostic"): each case runs the way a user meets it (the
//! binary on a real file, or the library's `load_source` on the caller's thread), and must
//! end in a located diagnostic (exit 2) or success, before any work.
//!
//! The last test mutates the reference scenarios (deterministic PRNG, fixed number of cases)
//! and requires a located diagnostic or success for each, never a panic or a hang.

use percolate::dsl;
use percolate::pipeline;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::mpsc;
use std::time::Duration;

const QUICKSTART: &str = include_str!("../../scenarios/quickstart.scn");
const TWO_PARTICLE: &str = include_str!("../../scenarios/two-particle.scn");

/// A fresh folder for one test, removed when the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!(
        "percolate-input-limits-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// `percolate ARGS` in `dir`, with a private cache and, unless given, no memory override.
fn percolate(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percolate"));
    cmd.args(args)
        .current_dir(dir)
        .env("PERCOLATE_CACHE", dir.join("cache"))
        .env_remove("PERCOLATE_MEMORY_LIMIT");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The quickstart with one replacement (which must apply).
fn quickstart_with(from: &str, to: &str) -> String {
    assert!(QUICKSTART.contains(from), "quickstart has no `{from}`");
    QUICKSTART.replacen(from, to, 1)
}

/// Checks `source` in-process on this (test-harness, 2 MiB) thread.
fn load(source: &str) -> Result<percolate::scene::Scenario, percolate::diag::Diagnostics> {
    dsl::load_source(Path::new("t.scn"), source, &[])
}

fn errors(source: &str) -> String {
    match load(source) {
        Ok(_) => panic!("expected diagnostics"),
        Err(d) => {
            assert!(d.has_errors());
            d.render()
        }
    }
}

#[test]
fn a_sum_of_ten_thousand_terms_is_a_located_error_not_a_stack_overflow() {
    // Before: stack overflow, exit 134.
    let terms = vec!["0"; 10_000].join(" + ");
    let dir = scratch("deep-sum");
    let text = quickstart_with("let mu = 0.1", &format!("let mu = {terms} + 0.1"));
    std::fs::write(dir.join("deep.scn"), &text).unwrap();
    let o = percolate(&dir, &["check", "deep.scn"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("deep.scn:8:10: error: expression nested more than 200 levels deep"),
        "{}",
        stderr(&o)
    );
    // Every other way to nest: brackets, right-associative powers, unary minus, `--set`,
    // and `let`s used through each other. Each is bounded with a message at its place.
    for (what, text) in [
        (
            "brackets",
            quickstart_with(
                "let mu = 0.1",
                &format!("let mu = {}0.1{}", "(".repeat(100_000), ")".repeat(100_000)),
            ),
        ),
        (
            "lists",
            quickstart_with(
                "let mu = 0.1",
                &format!("let mu = {}0.1{}", "[".repeat(100_000), "]".repeat(100_000)),
            ),
        ),
        (
            "powers",
            quickstart_with(
                "let mu = 0.1",
                &format!("let mu = 0.1 * {}", vec!["1"; 100_000].join("^")),
            ),
        ),
        (
            "minus",
            quickstart_with(
                "let mu = 0.1",
                &format!("let mu = {}0.1", "- ".repeat(100_000)),
            ),
        ),
        (
            "sum of a million",
            quickstart_with(
                "let mu = 0.1",
                &format!("let mu = {} + 0.1", vec!["0"; 1_000_000].join("+")),
            ),
        ),
    ] {
        let rendered = errors(&text);
        assert!(
            rendered.starts_with("t.scn:8:") && rendered.contains("nested more than"),
            "{what}: {}",
            &rendered[..rendered.len().min(300)]
        );
    }
    // Declared in the order that makes the first evaluation recurse through all of them.
    let mut chain = String::new();
    for i in 0..5000 {
        chain += &format!("let a{i} = a{}\n", i + 1);
    }
    let text = quickstart_with(
        "let mu = 0.1",
        &format!("{chain}let a5000 = 0.1\nlet mu = a0"),
    );
    let rendered = errors(&text);
    assert!(
        rendered.contains("evaluation nested more than 2000 levels deep"),
        "{}",
        &rendered[..rendered.len().min(400)]
    );
    let o = dsl::load_source(
        Path::new("t.scn"),
        QUICKSTART,
        &[format!("mu={}", "(".repeat(10_000))],
    )
    .unwrap_err()
    .render();
    assert!(o.starts_with("--set #1:1:"), "{o}");
    assert!(o.contains("nested more than 64 levels"), "{o}");
}

/// A stream without end (`/dev/zero`) is refused after the size limit instead of being read
/// into memory; a byte that is not UTF-8 is located at its line and column; an error on a
/// line of megabytes shows a window around its caret, not the whole line.
#[test]
fn endless_streams_bad_bytes_and_long_lines_get_bounded_located_errors() {
    let dir = scratch("bytes");
    let o = percolate(&dir, &["check", "/dev/zero"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("more than the limit of 4 MiB"),
        "{}",
        stderr(&o)
    );
    std::fs::write(
        dir.join("latin.scn"),
        b"name = \"x\"\n# caf\xe9\nseed = 1\n",
    )
    .unwrap();
    let o = percolate(&dir, &["check", "latin.scn"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("latin.scn:2:6: error: byte 0xe9 is not UTF-8"),
        "{}",
        stderr(&o)
    );
    let long = format!("name = \"x\"\nlet a = {} ?\n", "1 + ".repeat(200_000));
    std::fs::write(dir.join("long.scn"), long).unwrap();
    let o = percolate(&dir, &["check", "long.scn"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("long.scn:2:800010: error"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).len() < 2000,
        "{} bytes of error",
        stderr(&o).len()
    );
}

#[test]
fn a_file_larger_than_the_limit_is_refused_before_it_is_read() {
    let dir = scratch("big");
    let padding = "# padding\n".repeat(500_000); // 5 MB of comments
    std::fs::write(dir.join("big.scn"), format!("{QUICKSTART}{padding}")).unwrap();
    let o = percolate(&dir, &["check", "big.scn"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("big.scn:1:1: error: the scenario is 5"),
        "{}",
        stderr(&o)
    );
    let e = errors(&format!("{QUICKSTART}{padding}"));
    assert!(e.starts_with("t.scn:1:1: error: the scenario is 5"), "{e}");
}

#[test]
fn nesting_up_to_the_limits_still_checks() {
    // The parser alone, on this 2 MiB test thread, at the deepest nesting it accepts.
    let deepest = format!(
        "{}1{}",
        "(".repeat(dsl::parse::MAX_NESTING),
        ")".repeat(dsl::parse::MAX_NESTING)
    );
    dsl::parse::parse_expr(&deepest).unwrap();
    let powers = vec!["1"; dsl::parse::MAX_NESTING + 1].join("^");
    dsl::parse::parse_expr(&powers).unwrap();
    assert!(dsl::parse::parse_expr(&format!("({deepest})")).is_err());
    // A `let` chain evaluated just inside the evaluation bound.
    let mut chain = String::new();
    for i in 0..1990 {
        chain += &format!("let a{i} = a{}\n", i + 1);
    }
    load(&quickstart_with(
        "let mu = 0.1",
        &format!("{chain}let a1990 = 0.1\nlet mu = a0"),
    ))
    .unwrap();
    // The limits are not off by one.
    let sum = vec!["0"; 199].join(" + ");
    load(&quickstart_with(
        "let mu = 0.1",
        &format!("let mu = {sum} + 0.1"),
    ))
    .unwrap();
    let deep = format!("{}0.1{}", "(".repeat(63), ")".repeat(63));
    load(&quickstart_with(
        "let mu = 0.1",
        &format!("let mu = {deep}"),
    ))
    .unwrap();
    let mut chain = String::from("let a0 = 0.1\n");
    for i in 1..600 {
        chain += &format!("let a{i} = a{} * 1\n", i - 1);
    }
    let s = load(&quickstart_with(
        "let mu = 0.1",
        &format!("{chain}let mu = a599"),
    ))
    .unwrap();
    assert_eq!(s.points.len(), 1);
}

#[test]
fn sizes_that_cannot_fit_are_refused_with_the_estimate_before_any_work() {
    // Before: `check` said ok and `run` aborted on a huge allocation.
    let dir = scratch("memory");
    let cases = [
        (
            "count",
            quickstart_with("count   = 1000", "count   = 1e9"),
            "count = 1000000000 fines",
            "count",
        ),
        (
            "snapshots",
            format!("{QUICKSTART}\nmeasure positions {{ at = linspace(0 s, 500 t_g, 100000) }}\n"),
            "× 100000 snapshots",
            "measure positions",
        ),
    ];
    for (name, text, driver, key) in &cases {
        let file = format!("{name}.scn");
        std::fs::write(dir.join(&file), text).unwrap();
        // Under a fixed limit, so that the test means the same on every machine.
        for args in [
            vec!["check", &file],
            vec!["plan", &file],
            vec!["run", &file],
        ] {
            let o = percolate(&dir, &args, &[("PERCOLATE_MEMORY_LIMIT", "16GiB")]);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {e}");
            // Located at the first written input that drives it.
            let line = text.lines().position(|l| l.contains(key)).unwrap() + 1;
            assert!(
                e.starts_with(&format!("{file}:{line}:"))
                    && e.contains(": error: the run needs about "),
                "{e}"
            );
            assert!(
                e.contains("more than the 17.2 GB available (PERCOLATE_MEMORY_LIMIT)"),
                "{e}"
            );
            assert!(e.contains(driver), "{name}: {e}");
            assert!(e.contains("reduce what drives them"), "{e}");
        }
        // Nothing was computed or written.
        assert!(!dir.join("cache").exists(), "{name}: the cache was touched");
        assert!(
            !dir.join("reports").exists(),
            "{name}: a report folder was made"
        );
    }
    // And with the machine's own memory (/proc/meminfo), the same refusal.
    let o = percolate(&dir, &["check", "count.scn"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/proc/meminfo"), "{}", stderr(&o));
    // A bad override is one clear error.
    let o = percolate(
        &dir,
        &["check", "count.scn"],
        &[("PERCOLATE_MEMORY_LIMIT", "lots")],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("PERCOLATE_MEMORY_LIMIT = `lots` is not a size"));
}

#[test]
fn check_and_plan_show_memory_and_work_per_stage() {
    let dir = scratch("estimate");
    std::fs::write(dir.join("q.scn"), QUICKSTART).unwrap();
    let o = percolate(&dir, &["check", "q.scn"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("  memory      ≈ "), "{out}");
    for stage in [
        "bed",
        "percolation",
        "trap_depth",
        "collisions",
        "contact_fraction",
    ] {
        assert!(
            out.lines()
                .any(|l| l.trim_start().starts_with(stage) && l.contains(" peak, ≤ ")),
            "{stage}: {out}"
        );
    }
    let o = percolate(&dir, &["plan", "q.scn"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.lines().next().unwrap().contains("memory"), "{out}");
    assert!(out.contains("fine steps"), "{out}");
    // A limit below the estimate refuses the quickstart; one above lets it through.
    let o = percolate(
        &dir,
        &["check", "q.scn"],
        &[("PERCOLATE_MEMORY_LIMIT", "1M")],
    );
    assert_eq!(o.status.code(), Some(2));
    let o = percolate(
        &dir,
        &["check", "q.scn"],
        &[("PERCOLATE_MEMORY_LIMIT", "1T")],
    );
    assert_eq!(o.status.code(), Some(0));
    // The estimate grows with what drives it: 10× the fines, ≈ 10× the engine's memory.
    let scenario = load(QUICKSTART).unwrap();
    let bigger = load(&quickstart_with("count   = 1000", "count   = 10000")).unwrap();
    let engine = |s: &percolate::scene::Scenario| {
        let plan = pipeline::plan(s);
        let e = pipeline::estimate::estimate(s, &plan);
        e.stages
            .iter()
            .find(|s| s.stage == "percolation")
            .unwrap()
            .bytes
    };
    let ratio = engine(&bigger) / engine(&scenario);
    assert!((5.0..=10.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn values_that_cannot_be_represented_exactly_are_rejected() {
    // Before: count = 1e22 became 2^32 − 1 fines; seeds above 2^53 collapsed to one bed key.
    let e = errors(&quickstart_with("count   = 1000", "count   = 1e22"));
    assert!(
        e.starts_with("t.scn:35:13: error: `count` must be below 2^53"),
        "{e}"
    );
    let e = errors(&quickstart_with("count   = 1000", "count   = 2^32"));
    assert!(
        e.contains("`count` must satisfy 1 ≤ count ≤ 4294967295, found 4294967296"),
        "{e}"
    );
    // Seeds as integer literals are read exactly, over the whole u64 range.
    let seed =
        |text: &str| load(&quickstart_with("seed = 1", &format!("seed = {text}"))).map(|s| s.seed);
    assert_eq!(seed("9007199254740993").unwrap(), 9_007_199_254_740_993);
    assert_eq!(seed("9007199254740992").unwrap(), 9_007_199_254_740_992);
    assert_eq!(seed("18446744073709551615").unwrap(), u64::MAX);
    let two = load(&quickstart_with("seed = 1", "seed = 9007199254740993")).unwrap();
    let one = load(&quickstart_with("seed = 1", "seed = 9007199254740992")).unwrap();
    let bed_key = |s: &percolate::scene::Scenario| pipeline::plan(s)[0].key;
    assert_ne!(bed_key(&one), bed_key(&two), "two seeds, one bed key");
    assert!(seed("18446744073709551616").is_err());
    // A computed seed (or one written as `1e17`) must stay below 2^53.
    let e = errors(&quickstart_with("seed = 1", "seed = 2^53 + 1"));
    assert!(e.contains("`seed` must be below 2^53"), "{e}");
    assert!(
        e.contains("write the seed as a plain integer literal"),
        "{e}"
    );
    assert!(seed("1e17").is_err());
    assert_eq!(seed("2^52").unwrap(), 1 << 52);
}

#[test]
fn sweep_points_are_bounded_and_checked_in_linear_time() {
    // Before: a 10⁶-point sweep never finished checking; now it is refused at its line.
    let pair = TWO_PARTICLE.replace(
        "sweep (Bo, e_n, mu) = [(8, 0.8, 0.3), (8, 0.2, 0.3), (8, 0.2, 0.02), (3, 0.2, 0.02)]",
        "sweep mu = linspace(0.01, 0.5, 1000000)",
    );
    assert_ne!(pair, TWO_PARTICLE);
    let e = errors(&pair);
    assert!(
        e.contains(
            "error: the sweeps give 1000000 points (1000000), more than the limit of 100000"
        ),
        "{e}"
    );
    let crossed = pair.replace(
        "sweep mu = linspace(0.01, 0.5, 1000000)",
        "sweep mu = linspace(0.01, 0.5, 1000)\nsweep e_n = linspace(0.1, 0.9, 1000)",
    );
    let e = errors(&crossed);
    assert!(e.contains("1000000 points (1000 × 1000)"), "{e}");
    // The limit itself checks: 10⁵ points. Before, each point re-evaluated the whole
    // `linspace` (10¹⁰ list elements, minutes); now the list is evaluated once. The wall-time
    // bound is a hang guard, not a speed target (it is ~100× what a point costs).
    let at_limit = pair.replace("1000000)", "100000)");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(
            load(&at_limit)
                .map(|s| s.points.len())
                .map_err(|d| d.render()),
        );
    });
    let points = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("checking 100 000 sweep points did not finish in 2 minutes");
    assert_eq!(points.unwrap(), 100_000);
}

#[test]
fn sweep_lists_that_use_a_swept_variable_are_evaluated_per_point() {
    // Sharing a list across points must not change it: here `b`'s list depends on `a`.
    let text = TWO_PARTICLE.replace(
        "sweep (Bo, e_n, mu) = [(8, 0.8, 0.3), (8, 0.2, 0.3), (8, 0.2, 0.02), (3, 0.2, 0.02)]",
        "sweep Bo = [2, 4]\nsweep mu = linspace(0.01, 0.01 * Bo, 3)",
    );
    let s = load(&text).unwrap();
    let mu: Vec<f64> = s
        .points
        .iter()
        .map(
            |p| match &p.variables.iter().find(|v| v.name == "mu").unwrap().value {
                percolate::scene::VariableValue::Number(x) => *x,
                other => panic!("{other:?}"),
            },
        )
        .collect();
    assert_eq!(mu, [0.01, 0.015, 0.02, 0.01, 0.025, 0.04]);
}

#[test]
fn threads_are_bounded() {
    // Before: `--threads 10000` hung starting threads.
    let dir = scratch("threads");
    std::fs::write(dir.join("q.scn"), QUICKSTART).unwrap();
    for n in ["10000", "0"] {
        let o = percolate(&dir, &["run", "--threads", n, "q.scn"], &[]);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(
            e.starts_with(&format!("error: --threads {n} is out of range: use 1 to ")),
            "{e}"
        );
        assert!(!dir.join("reports").exists());
    }
}

#[test]
fn a_leading_byte_order_mark_is_accepted() {
    // Before: "syntax error: expected something else".
    let with_bom = format!("\u{feff}{QUICKSTART}");
    let a = load(&with_bom).unwrap();
    let b = load(QUICKSTART).unwrap();
    assert_eq!(a.points, b.points);
    // Diagnostics still point at the right line and column.
    let e = errors(&format!(
        "\u{feff}{}",
        quickstart_with("count   = 1000", "count   = -3")
    ));
    assert!(e.starts_with("t.scn:35:13: error:"), "{e}");
}

/// A percolation scenario around a bed block, for the bed cases.
fn bed_scenario(bed: &str) -> String {
    quickstart_with(
        "  particle       = large\n  box            = [8, 8, 16] * d_l     # x and y are periodic, z is open\n  solid_fraction = 0.6\n",
        bed,
    )
}

#[test]
fn check_finds_what_run_would_reject_with_the_same_message() {
    // Before: `check` said ok, `run` failed with exit 1.
    let dir = scratch("check-equals-run");
    let d_l = 0.004;
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
    // A generated bed: unreachable solid fraction, a box smaller than three spheres.
    let cases: Vec<(&str, String, String)> = vec![
        (
            "phi",
            bed_scenario("  particle = large\n  box = [8, 8, 16] * d_l\n  solid_fraction = 0.64\n"),
            "`solid_fraction` must satisfy 0 < solid_fraction ≤ 0.62, found 0.64".into(),
        ),
        (
            "small",
            bed_scenario(
                "  particle = large\n  box = [2.5, 8, 16] * d_l\n  solid_fraction = 0.6\n",
            ),
            percolate::bed::generate([2.5 * d_l, 8.0 * d_l, 16.0 * d_l], 0.6, d_l, 1)
                .unwrap_err()
                .to_string(),
        ),
    ];
    let mut cases = cases;
    // Bed files: NaN, a missing column, an overlap, no rows.
    for (name, csv) in [
        (
            "nan",
            "x,y,z,diameter\n0.002,0.002,0.002,0.004\n0.006,0.006,NaN,0.004\n",
        ),
        ("columns", "x,y,diameter\n0.002,0.002,0.004\n"),
        (
            "overlap",
            "x,y,z,diameter\n0.002,0.002,0.002,0.004\n0.003,0.002,0.002,0.004\n",
        ),
        ("empty", "x,y,z,diameter\n"),
    ] {
        let csv_name = format!("{name}.csv");
        write(&csv_name, csv);
        let box_size = [3.0 * d_l, 3.0 * d_l, 3.0 * d_l];
        // What the bed stage of `run` said (exit 1) for the same file, path made relative as
        // the scenario names it.
        let message = percolate::bed::load(&dir.join(&csv_name), box_size, Some(d_l))
            .unwrap_err()
            .to_string()
            .replace(&format!("{}/", dir.display()), "");
        cases.push((
            name,
            bed_scenario(&format!(
                "  from = \"{csv_name}\"\n  box = [3, 3, 3] * d_l\n"
            )),
            message,
        ));
    }
    // A box too narrow for the engine's neighbour grid (run computed garbage silently).
    write("one.csv", "x,y,z,diameter\n0.0024,0.0024,0.004,0.004\n");
    cases.push((
        "narrow",
        bed_scenario("  from = \"one.csv\"\n  box = [1.2, 1.2, 2] * d_l\n"),
        "bed box is too narrow in x for the neighbour grid".into(),
    ));
    // A pair whose fine misses the target.
    let misses = TWO_PARTICLE.replace("offset     = 0.5 d_l", "offset     = 2 d_l");
    assert_ne!(misses, TWO_PARTICLE);
    cases.push((
        "misses",
        misses,
        "offset 0.008 m is not below R_l + R_f = 0.002285714285714286 m: the fine would miss the target".into(),
    ));
    for (name, text, message) in &cases {
        let file = format!("{name}.scn");
        write(&file, text);
        for command in ["check", "run"] {
            let o = percolate(&dir, &[command, &file], &[]);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name} {command}: {e}");
            assert!(
                e.starts_with(&format!("{file}:")),
                "{name} {command}: not located: {e}"
            );
            assert!(
                e.contains(message.as_str()),
                "{name} {command}: want `{message}` in {e}"
            );
        }
        assert!(!dir.join("reports").exists(), "{name}: run wrote outputs");
        assert!(!dir.join("cache").exists(), "{name}: run started work");
    }
}

#[test]
fn a_dropped_contact_part_is_a_located_warning_printed_and_kept() {
    // Before: twisting without tangential was silently ignored.
    let text = quickstart_with("  tangential = mindlin(friction = mu)\n", "");
    let s = load(&text).unwrap();
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(
        s.warnings[0]
            .starts_with("t.scn:23:3: warning: `twisting` has no effect without `tangential`"),
        "{}",
        s.warnings[0]
    );
    let dir = scratch("warning");
    std::fs::write(dir.join("w.scn"), &text).unwrap();
    let o = percolate(&dir, &["check", "w.scn"], &[]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        stderr(&o).starts_with("w.scn:23:3: warning: `twisting` has no effect"),
        "{}",
        stderr(&o)
    );
    assert!(load(QUICKSTART).unwrap().warnings.is_empty());
}

#[test]
fn names_that_are_not_plain_file_names_are_refused_at_the_name_line() {
    // Before: reports went to reports/../../escaped and /abs.
    let dir = scratch("names");
    for (name, why) in [
        ("../../escaped", "starts with `.`"),
        ("/abs", "contains '/'"),
        ("a/b", "contains '/'"),
        ("", "it is empty"),
        (".hidden", "starts with `.`"),
        ("a\\\\b", "contains '\\\\'"),
    ] {
        let text = quickstart_with("name = \"quickstart\"", &format!("name = \"{name}\""));
        std::fs::write(dir.join("n.scn"), &text).unwrap();
        let o = percolate(&dir, &["run", "n.scn"], &[]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(
            e.starts_with("n.scn:4:8: error: `name` must be a plain file name"),
            "{name}: {e}"
        );
        assert!(e.contains(why), "{name}: {e}");
        assert!(!dir.join("reports").exists() && !dir.parent().unwrap().join("escaped").exists());
    }
    for ok in ["bond-friction_2", "v1.2", "A"] {
        load(&quickstart_with(
            "name = \"quickstart\"",
            &format!("name = \"{ok}\""),
        ))
        .unwrap();
    }
}

// ---- Fuzz: mutated reference scenarios -------------------------------------------------

/// Values a number token becomes: huge, tiny, negative, infinite, inexact, at the limits.
const NUMBERS: &[&str] = &[
    "1e308",
    "-1e308",
    "1e999",
    "-1e999",
    "0",
    "-0",
    "1e-320",
    "-1",
    "0.64",
    "4294967296",
    "9007199254740993",
    "1e22",
    "18446744073709551616",
    "1e9",
    "1e11",
    "100000",
    "0.5",
    "3",
];

/// Byte ranges of the number tokens of `text`.
fn number_tokens(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len()
                && (b[i] == b'e' || b[i] == b'E')
                && i + 1 < b.len()
                && b[i + 1].is_ascii_digit()
            {
                i += 1;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
            out.push(s..i);
        } else {
            i += 1;
        }
    }
    out
}

/// One random mutation of `text`.
fn mutate(text: &str, rng: &mut rand_pcg::Pcg64Mcg) -> String {
    let pick =
        |rng: &mut rand_pcg::Pcg64Mcg, n: usize| (rng.random::<u64>() % n.max(1) as u64) as usize;
    let lines: Vec<&str> = text.lines().collect();
    match pick(rng, 8) {
        0 | 1 => {
            let tokens = number_tokens(text);
            if tokens.is_empty() {
                return text.to_string();
            }
            let t = &tokens[pick(rng, tokens.len())];
            let v = NUMBERS[pick(rng, NUMBERS.len())];
            format!("{}{v}{}", &text[..t.start], &text[t.end..])
        }
        2 => {
            let mut l = lines.clone();
            l.remove(pick(rng, l.len()));
            l.join("\n")
        }
        3 => {
            let mut l = lines.clone();
            let k = pick(rng, l.len());
            l.insert(k, lines[k]);
            l.join("\n")
        }
        4 | 5 => {
            // Deep nesting or a long chain around the value of a `key = value` line.
            let with_value: Vec<usize> = (0..lines.len())
                .filter(|&k| lines[k].contains(" = ") && !lines[k].trim_start().starts_with('#'))
                .collect();
            if with_value.is_empty() {
                return text.to_string();
            }
            let k = with_value[pick(rng, with_value.len())];
            let (key, value) = lines[k].split_once(" = ").unwrap();
            let value = value.split('#').next().unwrap().trim();
            let depth = [10, 63, 64, 65, 199, 200, 201, 300, 5000][pick(rng, 9)];
            let wrapped = match pick(rng, 4) {
                0 => format!("{}{value}{}", "(".repeat(depth), ")".repeat(depth)),
                1 => format!("{}{value}{}", "[".repeat(depth), "]".repeat(depth)),
                2 => format!("{value}{}", " + 0".repeat(depth)),
                _ => format!("{}{value}", "-".repeat(depth)),
            };
            let mut l = lines.clone();
            let new = format!("{key} = {wrapped}");
            l[k] = &new;
            l.join("\n")
        }
        6 => {
            let punct = [
                "(", ")", "[", "]", "{", "}", "=", ",", "^", "\"", "#", "\u{feff}", "µ", "*", "/",
            ];
            let mut at = pick(rng, text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            format!(
                "{}{}{}",
                &text[..at],
                punct[pick(rng, punct.len())],
                &text[at..]
            )
        }
        _ => {
            let mut at = pick(rng, text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text[..at].to_string()
        }
    }
}

/// Checks one case in-process on a fresh 2 MiB thread (a rayon worker's stack), with a
/// wall-time bound; then estimates its stages. Returns a description of any failure.
fn check_case(label: String, text: String) -> Result<bool, String> {
    let (tx, rx) = mpsc::channel();
    let path = PathBuf::from(format!("fuzz/{label}.scn"));
    let p = path.clone();
    let t = text.clone();
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let outcome = std::panic::catch_unwind(|| match dsl::load_source(&p, &t, &[]) {
                Ok(s) => {
                    let plan = pipeline::plan(&s);
                    let e = pipeline::estimate::estimate(&s, &plan);
                    let _ = e.check_fits(1e9, "test");
                    let _ = e.summary();
                    Ok(())
                }
                Err(d) => Err(d),
            });
            let _ = tx.send(outcome);
        })
        .unwrap();
    match rx.recv_timeout(Duration::from_secs(30)) {
        Err(_) => Err(format!("{label}: no answer within 30 s (hang)")),
        Ok(Err(_)) => Err(format!("{label}: panicked")),
        Ok(Ok(Ok(()))) => Ok(true),
        Ok(Ok(Err(d))) => {
            if !d.has_errors() {
                return Err(format!("{label}: Err without an error"));
            }
            for item in &d.items {
                let located = item.file == path
                    && item.line >= 1
                    && item.column >= 1
                    && item.span.start <= text.len();
                if !located || item.message.is_empty() {
                    return Err(format!("{label}: not located: {item:?}"));
                }
            }
            let _ = d.render();
            Ok(false)
        }
    }
}

#[test]
fn mutated_reference_scenarios_give_a_located_diagnostic_or_success() {
    let mut sources: Vec<(String, String)> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "scn"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    sources.sort();
    assert!(sources.len() >= 8, "reference scenarios missing");
    // Unmutated, every reference scenario checks.
    for (name, text) in &sources {
        load(text).unwrap_or_else(|d| panic!("{name}: {}", d.render()));
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(8);
    let mut failures = Vec::new();
    let (mut ok, mut diagnosed) = (0, 0);
    for case in 0..400 {
        let (name, text) = &sources[case % sources.len()];
        let mut text = text.clone();
        for _ in 0..1 + case % 3 {
            text = mutate(&text, &mut rng);
        }
        let label = format!("{name}-{case}");
        match check_case(label, text) {
            Ok(true) => ok += 1,
            Ok(false) => diagnosed += 1,
            Err(f) => failures.push(f),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The mutations reach both outcomes (a fuzzer that only ever fails parsing tests little).
    assert!(
        ok >= 20 && diagnosed >= 100,
        "ok {ok}, diagnosed {diagnosed}"
    );
}
