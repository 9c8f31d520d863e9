//! The percolation report from synthetic tables on a 2 × 2 (Bo, μ) sweep: the bed section,
//! per-point trap-height PDFs and trapped positions, v_hor PDFs, snapshots, the d_l/λ map
//! (hatched where fewer than 100 fines trapped below z0) and curves, k d_l, P_t, the
//! collisional prediction, μ̃ and the single-contact map; and a one-variable sweep with only
//! the trap tables, which must not fail for the missing optional tables.

use std::path::{Path, PathBuf};

use percolate::pipeline::RunOutputs;
use percolate::report::{Provenance, write_report};
use percolate::scene::Scenario;
use percolate::tables::Table;
use rand::{RngExt, SeedableRng};

const HEADER: &str = r#"
material glass { density = 2500 kg/m^3  young = 1e7 Pa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = mu)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [4, 4, 8] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 1000  release = d_f + d_l  until = 50 t_g  dt = 0.1 t_c }
"#;

fn load(source: &str) -> Scenario {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mini.scn");
    percolate::dsl::load_source(&path, source, &[]).unwrap_or_else(|d| panic!("{d:?}"))
}

fn full_scenario() -> Scenario {
    load(&format!(
        "name = \"mini-percolation\"\nseed = 3\nlet Bo = 8\nlet mu = 0.1\n{HEADER}\
         sweep Bo = [4, 16]\nsweep mu = [0.02, 0.2]\n\
         measure trap_depth {{ below = -2 d_l  bins = 10 }}\n\
         measure collisions\nmeasure contact_fraction\n\
         measure horizontal_velocity {{ bins = 20 }}\n\
         measure trapping_probability\n\
         measure positions {{ at = [1, 10] * t_g }}\n"
    ))
}

/// Fines of one point: `trapped_below` trapped at exponential depths (λ) below z0 = −2,
/// the rest exited; a few trapped above z0.
fn fines(point: u64, trapped_below: usize, lambda: f64, rng: &mut rand_pcg::Pcg64Mcg) -> Table {
    let n = 1000;
    let mut x = Vec::new();
    let mut z = Vec::new();
    let mut state = Vec::new();
    for i in 0..n {
        x.push(4.0 * rng.random::<f64>());
        if i < trapped_below {
            let s: f64 = -lambda * (1.0 - rng.random::<f64>()).ln();
            z.push((-2.0 - s).max(-7.9));
            state.push("trapped".to_string());
        } else if i < trapped_below + 20 {
            z.push(-2.0 * rng.random::<f64>());
            state.push("trapped".to_string());
        } else if i < n - 5 {
            z.push(-9.0);
            state.push("exited".to_string());
        } else {
            z.push(-5.0);
            state.push("free".to_string());
        }
    }
    Table::new()
        .u64("point", vec![point; n])
        .u64("fine", (0..n as u64).collect())
        .f64("x_dl", x)
        .f64("y_dl", vec![1.0; n])
        .f64("z_dl", z)
        .string("state", state)
        .f64("t_end_s", vec![1.0; n])
        .u64("collisions", vec![3; n])
        .u64(
            "contacts_at_end",
            (0..n as u64).map(|i| 1 + i % 2).collect(),
        )
        .f64("z_release_dl", vec![1.2; n])
}

fn trap_depth(point: u64, lambda: f64) -> Table {
    let z: Vec<f64> = (0..10).map(|i| -2.0 - 0.6 * (i as f64 + 0.5)).collect();
    let fit: Vec<f64> = z
        .iter()
        .map(|z| (-(-2.0 - z) / lambda).exp() / lambda)
        .collect();
    let pdf: Vec<f64> = fit
        .iter()
        .enumerate()
        .map(|(i, f)| f * (1.0 + 0.1 * (i as f64).sin()))
        .collect();
    Table::new()
        .u64("point", vec![point; 10])
        .f64("z_dl", z)
        .f64("pdf", pdf)
        .f64("fit", fit)
}

fn horizontal_velocity(point: u64) -> Table {
    let v: Vec<f64> = (0..20).map(|i| 0.05 * (i as f64 + 0.5)).collect();
    let pdf: Vec<f64> = v
        .iter()
        .map(|v| 9.0 * v * (-(v / 0.33f64).powi(2) * 0.5).exp())
        .collect();
    Table::new()
        .u64("point", vec![point; 20])
        .f64("v_hor_vg", v)
        .f64("pdf_with_contacts", pdf.iter().map(|p| 0.9 * p).collect())
        .f64("pdf", pdf)
}

fn positions(point: u64, fines: &Table, t_g: f64) -> Table {
    let n = fines.len();
    let mut parts = Vec::new();
    for (k, t) in [1.0, 10.0].into_iter().enumerate() {
        let z_end = fines.column_f64("z_dl").unwrap();
        let z: Vec<f64> = z_end
            .iter()
            .map(|z| if k == 0 { 1.0 - 0.5 * t } else { *z })
            .collect();
        let state: Vec<String> = fines
            .column_string("state")
            .unwrap()
            .iter()
            .map(|s| {
                if k == 0 || s == "free" {
                    "moving".into()
                } else {
                    s.clone()
                }
            })
            .collect();
        parts.push(
            Table::new()
                .u64("point", vec![point; n])
                .f64("time_s", vec![t * t_g; n])
                .f64("time_tg", vec![t; n])
                .u64("fine", (0..n as u64).collect())
                .f64("x_dl", fines.column_f64("x_dl").unwrap().to_vec())
                .f64("y_dl", vec![1.0; n])
                .f64("z_dl", z)
                .string("state", state),
        );
    }
    Table::concat(&parts).unwrap()
}

fn bed() -> (Table, Table, Table) {
    let d = 0.004;
    let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..8 {
                x.push((i as f64 + 0.5 + 0.1 * (k % 2) as f64) * d);
                y.push((j as f64 + 0.5 + 0.3 * ((i + k) % 2) as f64) * d);
                z.push((k as f64 + 0.5) * d);
            }
        }
    }
    let n = x.len();
    let bed = Table::new()
        .f64("x_m", x)
        .f64("y_m", y)
        .f64("z_m", z)
        .f64("diameter_m", vec![d; n]);
    let r: Vec<f64> = (1..200).map(|i| 0.02 * i as f64).collect();
    let g: Vec<f64> = r
        .iter()
        .map(|&r| {
            if r < 1.0 {
                0.0
            } else {
                1.0 + (-(r - 1.0) * 2.0).exp() * (6.0 * r).cos()
            }
        })
        .collect();
    let rdf = Table::new().f64("r_d", r).f64("g", g);
    let zs: Vec<f64> = (0..160).map(|i| -0.05 * (i as f64 + 0.5)).collect();
    let phi: Vec<f64> = zs
        .iter()
        .map(|z| 0.6 + 0.05 * (std::f64::consts::TAU * z).sin())
        .collect();
    (bed, rdf, Table::new().f64("z_d", zs).f64("phi", phi))
}

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn full_percolation_report() {
    let scenario = full_scenario();
    assert_eq!(scenario.points.len(), 4);
    let t_g = scenario.points[0].scales.t_g;
    let bo: Vec<f64> = (0..4)
        .map(|p| percolate::report::context::variable(&scenario, p, "Bo").unwrap())
        .collect();
    let mu: Vec<f64> = (0..4)
        .map(|p| percolate::report::context::variable(&scenario, p, "mu").unwrap())
        .collect();
    // Point 0 (the weakest cohesion and friction) traps only 30 below z0: unreliable.
    let trapped_below = [30usize, 300, 400, 800];
    let lambda = [20.0, 4.0, 3.0, 1.5];
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let fines: Vec<Table> = (0..4)
        .map(|p| fines(p as u64, trapped_below[p], lambda[p], &mut rng))
        .collect();
    let positions: Vec<Table> = (0..4)
        .map(|p| positions(p as u64, &fines[p], t_g))
        .collect();
    let (bed, rdf, phi) = bed();
    let n = 4;
    let inv: Vec<f64> = lambda.iter().map(|l| 1.0 / l).collect();
    let summary = Table::new()
        .u64("point", (0..n as u64).collect())
        .f64("Bo", bo.clone())
        .f64("mu", mu.clone())
        .f64("lambda_dl", lambda.to_vec())
        .f64("inv_lambda", inv.clone())
        .f64(
            "inv_lambda_err",
            inv.iter()
                .zip(trapped_below)
                .map(|(i, t)| i / (t as f64).sqrt())
                .collect(),
        )
        .f64(
            "lambda_truncated_dl",
            lambda.iter().map(|l| l * 1.05).collect(),
        )
        .f64(
            "trapped",
            trapped_below.iter().map(|t| (*t + 20) as f64).collect(),
        )
        .f64(
            "exited",
            trapped_below
                .iter()
                .map(|t| (1000 - 25 - t) as f64)
                .collect(),
        )
        .f64("free", vec![5.0; n])
        .f64(
            "trapped_below",
            trapped_below.iter().map(|t| *t as f64).collect(),
        )
        .f64("k_dl", vec![0.5, 0.6, 0.55, 0.7])
        .f64("k_dl_debounced", vec![0.4, 0.5, 0.45, 0.6])
        .f64("single_contact_fraction", vec![0.9, 0.7, 0.5, 0.2])
        .f64("v_hor_peak_vg", vec![0.33; n])
        .f64("p_t", vec![0.02, 0.2, 0.1, 0.4])
        .f64("collision_prediction", vec![0.01, 0.13, 0.06, 0.36])
        .f64("bed_spheres", vec![128.0; n])
        .f64("bed_solid_fraction_interior", vec![0.55; n])
        .f64("bed_max_overlap_d", vec![3e-7; n])
        .f64("bed_mean_contacts", vec![6.0; n])
        .f64("bed_height_dl", vec![8.0; n]);
    let collisions = Table::new()
        .u64("point", vec![1, 1])
        .u64("fine", vec![0, 1])
        .f64("t_s", vec![0.1, 0.2])
        .f64("z_dl", vec![-3.0, -4.0])
        .u64("bed_sphere", vec![5, 9])
        .f64("v_normal_vg", vec![0.2, 0.3])
        .f64("v_tangential_vg", vec![0.1, 0.2])
        .bool("rebounded", vec![true, false])
        .f64("free_before_s", vec![0.01, 0.02]);
    let tables = vec![
        ("bed".to_string(), bed),
        ("bed_rdf".into(), rdf),
        ("bed_phi".into(), phi),
        ("fines".into(), Table::concat(&fines).unwrap()),
        (
            "trap_depth".into(),
            Table::concat(
                &(0..4)
                    .map(|p| trap_depth(p, lambda[p as usize]))
                    .collect::<Vec<_>>(),
            )
            .unwrap(),
        ),
        ("collisions".into(), collisions),
        (
            "horizontal_velocity".into(),
            Table::concat(&(0..4).map(horizontal_velocity).collect::<Vec<_>>()).unwrap(),
        ),
        ("positions".into(), Table::concat(&positions).unwrap()),
    ];
    let outputs = RunOutputs {
        scenario: &scenario,
        provenance: &Provenance::default(),
        stages: &[],
        records: &[],
        summary,
        tables,
    };
    let dir = out_dir("report_percolation");
    let written = write_report(&outputs, &dir).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();

    for file in [
        "bed_side.svg",
        "bed_top.svg",
        "bed_rdf.svg",
        "bed_phi.svg",
        "inv_lambda_map.svg",
        "inv_lambda_x.svg",
        "inv_lambda_x1.svg",
        "k_dl.svg",
        "p_t.svg",
        "collision_prediction.svg",
        "inv_lambda_mu_tilde.svg",
        "single_contact_map.svg",
        "report.md",
    ] {
        assert!(
            names.iter().any(|n| n == file),
            "{file} not written: {names:?}"
        );
    }
    for p in 0..4 {
        assert!(
            names.contains(&format!("trap_depth_{p}.svg"))
                && names.contains(&format!("trapped_positions_{p}.svg"))
        );
    }
    // 2 v_hor figures (one per μ), snapshots: 2 times × 4 points.
    assert_eq!(
        names.iter().filter(|n| n.starts_with("v_hor")).count(),
        2,
        "{names:?}"
    );
    assert_eq!(
        names.iter().filter(|n| n.starts_with("snapshot_")).count(),
        8,
        "{names:?}"
    );

    let svg = read(&dir, "trap_depth_3.svg");
    for text in [
        "trap height z / d_l",
        "PDF (per d_l)",
        "z0 − λ (λ = 1.5 d_l)",
        "z0 − 3λ",
        "fit e^(−s/λ)/λ",
    ] {
        assert!(svg.contains(text), "trap_depth_3.svg lacks {text}");
    }
    let svg = read(&dir, "v_hor_mu_0.02.svg");
    assert!(
        svg.contains("v_g/3") && svg.contains("v_hor / v_g") && svg.contains("Bo = 16"),
        "v_hor figure"
    );
    // The map: the unreliable point (Bo 4, μ 0.02) is hatched; the others carry their value.
    let svg = read(&dir, "inv_lambda_map.svg");
    assert!(
        svg.contains("0.25") && svg.contains("0.333") && svg.contains("0.667"),
        "cell values"
    );
    assert!(
        !svg.contains(">0.05<"),
        "the unreliable cell must not show its value"
    );
    let svg = read(&dir, "single_contact_map.svg");
    assert!(svg.contains("μ √(4Bo² − 1) = 1"), "static-friction curve");
    // Error bars: the d_l/λ curve has vertical bars with caps (3 paths per reliable point).
    let svg = read(&dir, "inv_lambda_x.svg");
    assert!(svg.contains("± standard error"));
    // 4 points × (bar + 2 caps) + 2 curves, besides the grid.
    assert!(svg.matches("<polyline").count() >= 14, "error bars drawn");
    let svg = read(&dir, "snapshot_3_1.svg");
    assert!(
        svg.contains("moving (5)") && svg.contains("trapped (820)"),
        "snapshot legend counts"
    );

    let md = read(&dir, "report.md");
    for heading in [
        "# mini-percolation — percolation through a static bed",
        "## Results",
        "| case | d_l/λ ± SE | λ (d_l) | trapped | trapped below z0 | exited | free at end |",
        "## Caveats",
        "## Conventions",
        "## Measurement `trap_depth`",
        "## The bed",
        "- spheres: 128",
        "solid fraction in the interior (2 d_l from top and bottom): 0.55",
        "maximum overlap: 3e-7 d_l",
        "## Trap heights",
        "## Final positions of trapped fines",
        "## Horizontal velocity",
        "## Snapshots",
        "## Over the sweep",
        "![d_l/λ over (Bo, mu); hatched: fewer than 100 fines trapped below z0](inv_lambda_map.svg)",
        "## Provenance",
    ] {
        assert!(md.contains(heading), "missing {heading}:\n{md}");
    }
    let caveat = md
        .lines()
        .find(|l| l.starts_with("- Fewer than 100 fines trapped below z0"))
        .unwrap_or_else(|| panic!("no caveat on few trapped fines:\n{md}"));
    assert!(caveat.contains("Bo = 4, mu = 0.02 ("), "{caveat}");
    // The figures the sweep exists for come before the table, the per-point detail after.
    let pos = |s: &str| md.find(s).unwrap_or_else(|| panic!("missing {s}"));
    assert!(pos("## Over the sweep") < pos("## Results"));
    assert!(pos("## Results") < pos("## The bed"));
    assert!(pos("## Results") < pos("## Trap heights"));
    assert_eq!(
        md.matches("## The bed").count(),
        1,
        "bed statistics under the bed figures"
    );
    assert!(
        !caveat.contains("Bo = 16, mu = 0.2 ("),
        "only point 0 is unreliable: {caveat}"
    );
}

#[test]
fn one_variable_sweep_with_only_trap_tables() {
    let scenario = load(&format!(
        "name = \"bo-only\"\nlet Bo = 8\nlet mu = 0.1\n{HEADER}sweep Bo = [0, 8, 16]\n\
         measure trap_depth {{ below = -3 d_l  bins = 10 }}\n"
    ));
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let lambda = [50.0, 5.0, 2.0];
    let fines: Vec<Table> = (0..3)
        .map(|p| fines(p as u64, [10, 200, 500][p], lambda[p], &mut rng))
        .collect();
    let summary = Table::new()
        .u64("point", vec![0, 1, 2])
        .f64("Bo", vec![0.0, 8.0, 16.0])
        .f64("inv_lambda", lambda.iter().map(|l| 1.0 / l).collect())
        .f64("inv_lambda_err", lambda.iter().map(|l| 0.1 / l).collect())
        .f64("trapped_below", vec![10.0, 200.0, 500.0]);
    let (bed, rdf, phi) = bed();
    let tables = vec![
        ("bed".to_string(), bed),
        ("bed_rdf".into(), rdf),
        ("bed_phi".into(), phi),
        ("fines".to_string(), Table::concat(&fines).unwrap()),
        (
            "trap_depth".into(),
            Table::concat(
                &(0..3)
                    .map(|p| trap_depth(p, lambda[p as usize]))
                    .collect::<Vec<_>>(),
            )
            .unwrap(),
        ),
    ];
    let outputs = RunOutputs {
        scenario: &scenario,
        provenance: &Provenance::default(),
        stages: &[],
        records: &[],
        summary,
        tables,
    };
    let dir = out_dir("report_percolation_one");
    let written = write_report(&outputs, &dir).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(names.contains(&"inv_lambda_x.svg".to_string()), "{names:?}");
    assert!(
        !names
            .iter()
            .any(|n| n.contains("map") || n.starts_with("snapshot") || n.starts_with("v_hor")),
        "{names:?}"
    );
    // The bed of a percolation run is always shown.
    assert!(names.contains(&"bed_side.svg".to_string()), "{names:?}");
    // z0 comes from the scene's trap_depth (below = −3 d_l).
    let svg = read(&dir, "trap_depth_1.svg");
    assert!(svg.contains("z0") && svg.contains("λ = 5 d_l"));
    let md = read(&dir, "report.md");
    assert!(md.contains("## The bed"), "{md}");
    assert!(
        md.contains("- Fewer than 100 fines trapped below z0") && md.contains("Bo = 0 ("),
        "{md}"
    );

    // Nothing but the summary: the tables a percolation run always has (the bed, the fines)
    // and those of the declared trap_depth are missing, which is an error naming one of
    // them, not a report with its figures silently left out.
    let bare = RunOutputs {
        scenario: &scenario,
        provenance: &Provenance::default(),
        stages: &[],
        records: &[],
        summary: Table::new().u64("point", vec![0, 1, 2]),
        tables: vec![],
    };
    let err = write_report(&bare, &out_dir("report_percolation_bare")).expect_err("bare");
    assert!(err.contains("the report"), "{err}");
}
