//! The report as a researcher reads it, produced the way a user produces it: the real
//! binary on small scenario files, `--set` overrides and `--threads`, then `report.md` and
//! the figures checked against the tables the same run wrote.

use std::path::{Path, PathBuf};
use std::process::Command;

use percolate::dsl;
use percolate::pipeline::RunOutputs;
use percolate::report::{Provenance, write_report};
use percolate::tables::{Table, read_parquet};

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "percolate-report-reader-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `percolate run FILE --out OUT --cache CACHE -q` plus `extra` in `dir`.
fn run(dir: &Path, file: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join("out");
    let mut args = vec![
        "run".to_string(),
        file.to_string(),
        "--out".into(),
        out.display().to_string(),
        "--cache".into(),
        dir.join("cache").display().to_string(),
        "-q".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let output = Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(&args)
        .current_dir(dir)
        .output()
        .expect("binary runs");
    assert!(
        output.status.success(),
        "percolate {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    out
}

/// A percolation scene small enough for a second: a 6×6×12 d_l bed, 60 fines.
const SMALL: &str = r#"
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
bed { particle = large  box = [6, 6, 12] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 60  release = d_f + d_l  until = 200 t_g  dt = 0.1 t_c }
"#;

fn numbers(table: &Table, name: &str) -> Vec<f64> {
    // Counts are UInt64 columns; the report's reader gives every numeric column as floats.
    percolate::report::context::numbers(table, name)
        .unwrap_or_else(|| panic!("summary column {name}"))
}

/// The first number in `text` after `prefix` (e.g. "d_l/λ = " → 0.296).
fn number_after(text: &str, prefix: &str) -> f64 {
    let start = text
        .find(prefix)
        .unwrap_or_else(|| panic!("`{prefix}` not in {text}"))
        + prefix.len();
    let rest = &text[start..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|_| panic!("no number after `{prefix}` in {text}"))
}

/// Half a unit of the last printed digit of `printed` (e.g. "0.296" → 5e-4).
fn half_unit(printed: f64, digits_text: &str) -> f64 {
    let decimals = digits_text.split_once('.').map_or(0, |(_, d)| {
        d.chars().take_while(|c| c.is_ascii_digit()).count()
    });
    let _ = printed;
    0.5 * 10f64.powi(-(decimals as i32))
}

/// No `NaN`, `inf` or `-inf` printed as a value (words such as "infinite" are fine).
fn assert_no_non_numbers(md: &str) {
    for word in md.split(|c: char| !c.is_ascii_alphanumeric()) {
        assert!(
            !["NaN", "nan", "inf"].contains(&word),
            "`{word}` printed as a value in\n{md}"
        );
    }
}

#[test]
fn percolation_report_reads_top_down_and_agrees_with_its_tables() {
    let dir = temp_dir("percolation");
    std::fs::write(
        dir.join("small.scn"),
        format!(
            "name = \"small\"\nseed = 3\nlet Bo = 8\nlet mu = 0.1\n{SMALL}\
             contact fine large {{ normal = dmt(bond = Bo)  damping = restitution(0.8)\n\
               tangential = mindlin(friction = mu)  rolling = sds(friction = 0.5)  twisting = marshall }}\n\
             sweep Bo = [0, 16]\n\
             measure trap_depth {{ below = -2 d_l  bins = 20 }}\nmeasure collisions\nmeasure contact_fraction\n"
        ),
    )
    .unwrap();
    // μ = 0.01 at Bo = 0: (almost) nothing traps, so that point has no usable λ.
    let out = run(&dir, "small.scn", &["--set", "mu=0.01", "--threads", "1"]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let summary = read_parquet(&out.join("summary.parquet")).unwrap();

    // Top down: headline, caveats, conventions, sweep figures, table, per-point detail,
    // one section per declared measurement, what was run, provenance.
    let pos = |s: &str| {
        md.find(s)
            .unwrap_or_else(|| panic!("missing `{s}` in\n{md}"))
    };
    let order = [
        "# small — percolation through a static bed",
        "**d_l/λ = ",
        "## Caveats",
        "## Conventions",
        "## Over the sweep",
        "## Results",
        "## The bed",
        "## Trap heights",
        "## Measurement `trap_depth`",
        "## Measurement `collisions`",
        "## Measurement `contact_fraction`",
        "## What was run",
        "## Provenance",
    ];
    for w in order.windows(2) {
        assert!(
            pos(w[0]) < pos(w[1]),
            "`{}` must come before `{}`",
            w[0],
            w[1]
        );
    }

    // The headline of Bo = 16 is the summary's value, rounded as printed.
    let inv = numbers(&summary, "inv_lambda");
    let err = numbers(&summary, "inv_lambda_err");
    let trapped = numbers(&summary, "trapped");
    let line = md
        .lines()
        .find(|l| l.starts_with("- Bo = 16: **d_l/λ = "))
        .unwrap_or_else(|| panic!("no headline for Bo = 16:\n{md}"));
    let shown = number_after(line, "d_l/λ = ");
    let shown_text = &line[line.find("d_l/λ = ").unwrap() + "d_l/λ = ".len()..];
    assert!(
        (shown - inv[1]).abs() <= half_unit(shown, shown_text) * 1.0001,
        "{line} against inv_lambda = {}",
        inv[1]
    );
    let shown_err = number_after(line, " ± ");
    assert!(
        (shown_err - err[1]).abs()
            <= half_unit(shown_err, &line[line.find(" ± ").unwrap() + 4..]) * 1.0001,
        "{line} against inv_lambda_err = {}",
        err[1]
    );
    assert!(
        line.contains(&format!(
            "{} below z0",
            numbers(&summary, "trapped_below")[1]
        )),
        "{line}"
    );

    // Counts print as integers in the readable table, whose headers carry symbol and unit.
    assert!(md.contains("| case | d_l/λ ± SE | λ (d_l) | trapped | trapped below z0 | exited | free at end | k d_l | single-contact share |"), "{md}");
    let row = md
        .lines()
        .find(|l| l.starts_with("| Bo = 16 |"))
        .expect("results row of Bo = 16");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[4], format!("{}", trapped[1] as u64), "{row}");
    assert!(
        !cells[4].contains('.'),
        "a count with a decimal point: {row}"
    );
    assert!(
        !md.contains("| bed_spheres |"),
        "the raw summary columns stay in the Parquet file"
    );

    // Bo = 0 at μ = 0.01: a caveat, and no NaN/inf anywhere in the text.
    let caveat = md
        .lines()
        .find(|l| l.starts_with("- Fewer than 100 fines trapped below z0"))
        .expect("caveat on few trapped fines");
    assert!(caveat.contains("Bo = 0 ("), "{caveat}");
    assert_no_non_numbers(&md);
    assert!(md.contains("A \"—\" in a table means no value"), "{md}");

    // The measurements' own sections give their values.
    let k = numbers(&summary, "k_dl");
    assert!(md.contains(&format!(
        "- Bo = 16: k d_l = {};",
        percolate::report::context::fmt_number(k[1], 4)
    )));
    assert!(md.contains("trapped fines on a single sphere."));
    assert!(md.contains("collisions below z0, ") && md.contains("slower than v_cr = "));
    assert!(out.join("impact_speed.svg").exists(), "impact-speed PDF");

    // Provenance: the override, the command line, threads, version, date, the keys folded.
    assert!(md.contains("seed 3, with `--set mu=0.01`"), "{md}");
    assert!(md.contains("- `--set` overrides: `mu=0.01`\n"), "{md}");
    let command = md
        .lines()
        .find(|l| l.starts_with("- command: `percolate run small.scn --out "))
        .unwrap_or_else(|| panic!("no command line:\n{md}"));
    assert!(
        command.ends_with("-q --set mu=0.01 --threads 1`"),
        "{command}"
    );
    assert!(md.contains("- threads: 1 "), "{md}");
    assert!(md.contains(&format!("- tool: percolate {}", env!("CARGO_PKG_VERSION"))));
    if let Some(commit) = percolate::report::provenance::git_commit() {
        assert!(md.contains(&format!("git commit `{commit}`")), "{md}");
    }
    assert!(md.contains("- date: 20") && md.contains(" UTC\n"), "{md}");
    assert!(md.contains("- time per stage: bed "), "{md}");
    assert!(pos("<details>") < pos("| stage | point | key (blake3) |"));
    assert!(pos("| stage | point | key (blake3) |") < pos("</details>"));
    // The parameters table shows the overridden value.
    assert!(md.contains("| 1 | 16 | 0.01 |"), "{md}");

    // The bed slice draws exactly the spheres the plane y = Ly/2 cuts.
    let bed = read_parquet(&out.join("bed.parquet")).unwrap();
    let d_l = 4e-3;
    let cut = numbers(&bed, "y_m")
        .iter()
        .zip(numbers(&bed, "diameter_m"))
        .filter(|(y, d)| (**y - 3.0 * d_l).abs() < 0.5 * d)
        .count();
    assert!(
        md.contains(&format!(
            "Bed: slice through the plane y = 3 d_l ({cut} spheres cut)"
        )),
        "{cut} spheres cut:\n{md}"
    );
}

#[test]
fn a_sweep_over_the_law_draws_one_line_per_law_and_the_pull_off_panel() {
    let dir = temp_dir("law");
    std::fs::write(
        dir.join("laws.scn"),
        format!(
            "name = \"laws\"\nseed = 5\nlet Bo = 8\nlet law = dmt(bond_dmt = Bo)\n{SMALL}\
             contact fine large {{ normal = law  damping = restitution(0.8)  tangential = mindlin(friction = 0.1)\n\
               rolling = sds(friction = 0.5)  twisting = marshall }}\n\
             sweep Bo = [4, 16]\nsweep law = [dmt(bond_dmt = Bo), jkr(bond_dmt = Bo)]\n\
             measure trap_depth {{ below = -2 d_l  bins = 20 }}\n"
        ),
    )
    .unwrap();
    let out = run(&dir, "laws.scn", &[]);
    let svg = std::fs::read_to_string(out.join("inv_lambda_x.svg")).unwrap();
    // Two series, named by the law: not four one-point series named by canonical text.
    let legend: Vec<&str> = svg
        .split("<text")
        .filter_map(|t| t.split('>').nth(1))
        .map(|t| t.split('<').next().unwrap_or("").trim())
        .filter(|t| t.starts_with("law = "))
        .collect();
    assert_eq!(legend, ["law = dmt", "law = jkr"], "{svg}");
    assert!(!svg.contains("bond_dmt"), "labels by canonical text");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("- Bo = 4, law = jkr: **d_l/λ = "), "{md}");
    // The pull-off panel, before the results table; JKR's pull-off is ¾ of DMT's at one σ.
    let panel = std::fs::read_to_string(out.join("inv_lambda_pull_off.svg")).unwrap();
    assert!(
        panel.contains("\nJKR\n") && panel.contains("\nDMT\n"),
        "{panel}"
    );
    assert!(
        md.find("inv_lambda_pull_off.svg").unwrap() < md.find("## Results").unwrap(),
        "{md}"
    );
}

/// The tables every percolation report reads (the bed, its g(r) and φ(z), the fines) and
/// those of `trap_depth`, minimal: one bed sphere, one fine per point trapped at z = −3 d_l.
/// The caveats below come from the summary; these only let the report draw its figures.
fn minimal_percolation_tables(points: u64) -> Vec<(String, Table)> {
    let bed = Table::new()
        .f64("x_m", vec![0.002])
        .f64("y_m", vec![0.002])
        .f64("z_m", vec![0.002])
        .f64("diameter_m", vec![0.004]);
    let rdf = Table::new()
        .f64("r_d", vec![1.0, 2.0])
        .f64("g", vec![1.0, 1.0]);
    let phi = Table::new()
        .f64("z_d", vec![-0.5, -1.5])
        .f64("phi", vec![0.6, 0.6]);
    let n = points as usize;
    let fines = Table::new()
        .u64("point", (0..points).collect())
        .u64("fine", vec![0; n])
        .f64("x_dl", vec![1.0; n])
        .f64("y_dl", vec![1.0; n])
        .f64("z_dl", vec![-3.0; n])
        .string("state", vec!["trapped".to_string(); n]);
    let trap_depth = Table::new()
        .u64("point", (0..points).collect())
        .f64("z_dl", vec![-3.0; n])
        .f64("pdf", vec![1.0; n])
        .f64("fit", vec![1.0; n]);
    vec![
        ("bed".into(), bed),
        ("bed_rdf".into(), rdf),
        ("bed_phi".into(), phi),
        ("fines".into(), fines),
        ("trap_depth".into(), trap_depth),
    ]
}

#[test]
fn caveats_for_a_long_trapping_length_and_a_missing_estimate() {
    // The Bo = 0 case of the issue: λ = 32.8 d_l in a 16 d_l bed, and a point where nothing
    // trapped, whose λ is null in one summary and NaN in another (both must read "—").
    let source = format!(
        "name = \"caveats\"\nlet Bo = 0\nlet mu = 0.1\n{SMALL}\
         contact fine large {{ normal = dmt(bond = Bo)  tangential = mindlin(friction = mu) }}\n\
         sweep Bo = [0, 1, 2]\nmeasure trap_depth {{ below = -2 d_l  bins = 20 }}\n"
    );
    let scenario = dsl::load_source(Path::new("caveats.scn"), &source, &[])
        .unwrap_or_else(|d| panic!("{}", d.render()));
    for (tag, missing) in [("nan", Some(f64::NAN)), ("null", None)] {
        let summary = Table::new()
            .u64("point", vec![0, 1, 2])
            .f64("bed_height_dl", vec![16.0; 3])
            .opt_f64("lambda_dl", vec![Some(32.8), missing, Some(3.0)])
            .opt_f64(
                "inv_lambda",
                vec![Some(1.0 / 32.8), missing, Some(1.0 / 3.0)],
            )
            .opt_f64("inv_lambda_err", vec![Some(0.001), missing, Some(0.01)])
            .f64("trapped", vec![300.0, 0.0, 990.0])
            .f64("exited", vec![700.0, 1000.0, 10.0])
            .f64("free", vec![0.0, 0.0, 0.0])
            .f64("trapped_below", vec![250.0, 0.0, 600.0]);
        let outputs = RunOutputs {
            scenario: &scenario,
            provenance: &Provenance {
                warnings: vec!["cache entry 1234 was corrupt; recomputed".into()],
                ..Provenance::default()
            },
            stages: &[],
            records: &[],
            summary,
            tables: minimal_percolation_tables(3),
        };
        let dir = temp_dir(&format!("caveats-{tag}"));
        write_report(&outputs, &dir).unwrap();
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(
            md.contains("- λ exceeds the 14 d_l of bed below z0 at Bo = 0 (λ = 32.8 d_l)"),
            "{tag}:\n{md}"
        );
        assert!(!md.contains("Bo = 2 (λ"), "{tag}: λ = 3 d_l fits the bed");
        assert!(
            md.contains("- Fewer than 100 fines trapped below z0") && md.contains("Bo = 1 (0)"),
            "{tag}:\n{md}"
        );
        assert!(
            md.contains(
                "- Warning raised during the run: cache entry 1234 was corrupt; recomputed"
            ),
            "{tag}:\n{md}"
        );
        let row = md
            .lines()
            .find(|l| l.starts_with("| Bo = 1 |"))
            .unwrap_or_else(|| panic!("{tag}: no row for Bo = 1:\n{md}"));
        assert!(
            row.starts_with("| Bo = 1 | — | — | 0 | 0 | 1000 | 0 |"),
            "{tag}: {row}"
        );
        assert!(
            md.contains("(λ not estimated: no fine trapped below z0)"),
            "{tag}:\n{md}"
        );
        assert_no_non_numbers(&md);
    }
}
