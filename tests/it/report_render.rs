//! Report templates: the collision report shows every section of its context, a missing
//! field is an error, and the `fmt` filter rounds numbers.

use percolate::report::{ReportError, render, template_names, write_atomic};
use percolate::tables::{Table, markdown};
use serde_json::{Value, json};

fn sample_context() -> Value {
    let params = Table::new()
        .u64("point", vec![0, 1])
        .f64("Bo", vec![0.0, 8.0])
        .f64("e_n", vec![0.8, 0.8])
        .string("law", vec!["dmt(bond = 0)".into(), "dmt(bond = 8)".into()]);
    let results = Table::new()
        .u64("point", vec![0, 1])
        .opt_f64("v_cr_ms", vec![None, Some(0.005_761_2)])
        .opt_f64("v_cr_vg", vec![None, Some(0.029_11)]);
    let accuracy = Table::new()
        .string("solver", vec!["adaptive".into()])
        .f64("steps_per_solve", vec![412.0])
        .f64("seconds_per_solve", vec![3.1e-5])
        .f64("max_abs_err_e_eff", vec![2.2e-9]);
    json!({
        "scenario": {
            "name": "critical-velocity",
            "path": "scenarios/critical-velocity.scn",
            "source": "name = \"critical-velocity\"\nlet Bo = 8\nmeasure critical_velocity\n",
            "hash": "5f0c2a9e",
            "seed": 42,
        },
        "parameters_table": markdown(&params, 50, 4),
        "results_table": markdown(&results, 50, 4),
        "summary": "**v_cr = 0.005761 m/s** at Bo = 8.",
        "caveats": ["Nothing sticks at Bo = 0."],
        "conventions": ["Speeds in units of v_g = √(g d_l)."],
        "main_figures": [{"title": "Figures", "figures": [
            {"title": "e_eff against v0/v_g per Bo", "file": "restitution.svg"},
            {"title": "v_cr against Bo per e_n", "file": "critical_velocity.svg"},
        ]}],
        "results_notes": ["\"—\": no value."],
        "detail_groups": [{"title": "Per point", "text": "Detail text.", "figures": [
            {"title": "e_eff at Bo = 8", "file": "restitution_8.svg"},
        ]}],
        "figures": [
            {"title": "e_eff against v0/v_g per Bo", "file": "restitution.svg"},
            {"title": "v_cr against Bo per e_n", "file": "critical_velocity.svg"},
        ],
        "sections": [
            {"title": "Notes on the damping", "body": "η_n = C δ^{1/4}, independent of cohesion."},
        ],
        "accuracy_table": markdown(&accuracy, 50, 3),
        "net_damping": false,
        "provenance": {
            "version": "0.1.0",
            "commit": "0123abcd",
            "date": "2026-12-15 07:30:00 UTC",
            "command_line": "percolate run cv.scn --set Bo=8",
            "overrides": ["Bo=8"],
            "threads": 2,
            "total_seconds": 1.25,
            "warnings": ["cache entry ab12 was corrupt and was recomputed"],
            "stage_times": [
                {"stage": "collision", "count": 1, "ran": 0, "seconds": 0.0012345},
                {"stage": "report", "count": 1, "ran": 1, "seconds": 0.25},
            ],
            "stages": [
                {"stage": "collision", "point": 0, "key": "ab12", "hit": true, "seconds": 0.0012345},
                {"stage": "report", "point": null, "key": "cd34", "hit": false, "seconds": 0.25},
            ],
        },
    })
}

#[test]
fn collision_report_contains_every_section() {
    let md = render("collision.md.j2", sample_context()).unwrap();
    let path =
        std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report_render/report.md");
    write_atomic(&path, md.as_bytes()).unwrap();

    assert!(
        md.starts_with("# critical-velocity — normal collision\n"),
        "{md}"
    );
    for heading in [
        "## Caveats",
        "## The experiment",
        "## Conventions",
        "## Figures",
        "## Results",
        "## Per point",
        "## Notes on the damping",
        "## Solver cost against error",
        "## What was run",
        "### Resolved parameters per point",
        "## Provenance",
    ] {
        assert!(
            md.lines().any(|l| l == heading),
            "missing heading {heading}\n{md}"
        );
    }
    // Sections come in this order.
    let pos = |s: &str| md.find(s).unwrap_or_else(|| panic!("missing {s}"));
    // Headline first, then caveats, the sweep-level figures, the table, per-point detail,
    // the measurements' sections, what was run and the provenance.
    let order = [
        "**v_cr = 0.005761 m/s** at Bo = 8.",
        "## Caveats",
        "## Conventions",
        "## Figures",
        "## Results",
        "## Per point",
        "## Notes on the damping",
        "## Solver cost",
        "## What was run",
        "### Resolved parameters",
        "## Provenance",
    ];
    for w in order.windows(2) {
        assert!(pos(w[0]) < pos(w[1]), "{} before {}", w[0], w[1]);
    }
    assert!(md.contains("- Nothing sticks at Bo = 0."));
    assert!(md.contains("- Warning raised during the run: cache entry ab12 was corrupt"));
    assert!(md.contains("- Speeds in units of v_g = √(g d_l)."));
    assert!(md.contains("\"—\": no value."));
    assert!(md.contains("Detail text.\n\n![e_eff at Bo = 8](restitution_8.svg)"));
    assert!(md.contains("seed 42, with `--set Bo=8`"), "{md}");
    assert!(md.contains("- date: 2026-12-15 07:30:00 UTC"));
    assert!(md.contains("- command: `percolate run cv.scn --set Bo=8`"));
    assert!(md.contains("- `--set` overrides: `Bo=8`\n"));
    assert!(md.contains("- tool: percolate 0.1.0, git commit `0123abcd`\n"));
    assert!(md.contains("- threads: 2"));
    assert!(md.contains("- time: 1.25 s from the start of the run to this report"));
    assert!(md.contains("collision 0.00123 s (0 of 1 ran); report 0.25 s (1 of 1 ran)"));
    assert!(pos("<details>") < pos("| stage | point |"));
    assert!(pos("| stage | point |") < pos("</details>"));

    assert!(md.contains(
        "```scn\nname = \"critical-velocity\"\nlet Bo = 8\nmeasure critical_velocity\n```"
    ));
    assert!(
        md.contains("| 1 | 8 | 0.8 | dmt(bond = 8) |"),
        "parameters table"
    );
    assert!(md.contains("| 0 | — | — |"), "null results print as —");
    assert!(
        md.contains("| 1 | 0.005761 | 0.02911 |"),
        "results rounded to 4 digits"
    );
    assert!(md.contains("![e_eff against v0/v_g per Bo](restitution.svg)"));
    assert!(md.contains("![v_cr against Bo per e_n](critical_velocity.svg)"));
    assert!(md.contains("*Figure 2. v_cr against Bo per e_n*"));
    assert!(md.contains("η_n = C δ^{1/4}, independent of cohesion."));
    assert!(
        md.contains("| adaptive | 412 | 3.1e-5 | 2.2e-9 |"),
        "accuracy table"
    );
    assert!(md.contains("- tool: percolate 0.1.0"));
    assert!(md.contains("blake3 `5f0c2a9e`"));
    assert!(md.contains("- seed: 42"));
    assert!(
        md.contains("| collision | 0 | `ab12` | hit | 0.00123 |"),
        "{md}"
    );
    assert!(md.contains("| report | — | `cd34` | ran | 0.25 |"));
    assert!(md.contains("1 of 2 stages were cache hits."));
    // The block tags leave no stray blank-line runs or template syntax behind.
    assert!(!md.contains("\n\n\n"), "triple newline in\n{md}");
    assert!(!md.contains("{%") && !md.contains("{{"));
    assert!(md.ends_with('\n'));
}

#[test]
fn a_missing_field_is_an_error_naming_the_template() {
    for pointer in [
        "/accuracy_table",
        "/net_damping",
        "/scenario/hash",
        "/main_figures/0/figures/0/file",
        "/provenance/stages/1/seconds",
        "/provenance/overrides",
        "/summary",
        "/sections",
    ] {
        let mut ctx = sample_context();
        let (parent, key) = pointer.rsplit_once('/').unwrap();
        let target = ctx.pointer_mut(parent).unwrap();
        match target {
            Value::Object(map) => {
                map.remove(key);
            }
            _ => panic!("{parent} is not an object"),
        }
        match render("collision.md.j2", ctx) {
            Err(ReportError::Template { template, message }) => {
                assert_eq!(template, "collision.md.j2");
                assert!(message.contains("undefined"), "{pointer}: {message}");
            }
            other => panic!("{pointer}: expected a template error, got {other:?}"),
        }
    }
}

/// The intro names the net-force dashpot only when a point uses it (`restitution_net`).
#[test]
fn collision_intro_names_the_net_force_dashpot_only_when_used() {
    let plain = render("collision.md.j2", sample_context()).unwrap();
    assert!(plain.contains("C δ^{1/4} δ̇ with constant-restitution damping.\n"));
    assert!(!plain.contains("restitution_net"));
    let mut ctx = sample_context();
    ctx["net_damping"] = json!(true);
    let net = render("collision.md.j2", ctx).unwrap();
    assert!(net.contains(
        "with constant-restitution damping (at the points with `restitution_net`, the dashpot from the net force"
    ));
}

#[test]
fn empty_lists_render_and_unknown_templates_are_rejected() {
    let mut ctx = sample_context();
    ctx["main_figures"][0]["figures"] = json!([]);
    ctx["sections"] = json!([]);
    let md = render("collision.md.j2", ctx).unwrap();
    assert!(md.contains("*No figures for this run.*"));
    assert!(matches!(
        render("no-such-experiment.md.j2", sample_context()),
        Err(ReportError::UnknownTemplate(..))
    ));
    assert!(template_names().contains(&"base.md.j2"));
}

#[test]
fn fmt_filter_rounds_to_significant_digits() {
    // The filter is exercised through a template file: the base layout's stage table uses
    // `fmt(3)`; here every kind of value goes through it.
    let mut ctx = sample_context();
    let seconds = [
        (json!(0.000_123_456), "1.23e-4"),
        (json!(1234.5678), "1235"),
        (json!(7), "7"),
        (json!(null), "—"),
        (json!("n/a"), "n/a"),
        (json!(2.5e-9), "2.5e-9"),
    ];
    for (value, expected) in &seconds {
        ctx["provenance"]["stages"][0]["seconds"] = value.clone();
        let md = render("collision.md.j2", ctx.clone()).unwrap();
        assert!(
            md.contains(&format!("| collision | 0 | `ab12` | hit | {expected} |")),
            "{value} → expected {expected}"
        );
    }
    ctx["provenance"]["stages"][0]["seconds"] = json!([1, 2]);
    assert!(matches!(
        render("collision.md.j2", ctx),
        Err(ReportError::Template { .. })
    ));
}

#[test]
fn base_layout_renders_alone_for_other_experiments() {
    // A later experiment that overrides no block gets the common sections, without the
    // collision-specific intro and accuracy section.
    let mut ctx = sample_context();
    ctx.as_object_mut().unwrap().remove("accuracy_table");
    let md = render("base.md.j2", ctx).unwrap();
    assert!(
        md.starts_with("# critical-velocity\n\n**v_cr = 0.005761 m/s** at Bo = 8.\n\n## Caveats\n"),
        "{md}"
    );
    assert!(!md.contains("Solver cost") && !md.contains("Head-on"));
    assert!(md.contains("## Provenance") && !md.contains("\n\n\n"));
}
