//! The pair report from synthetic tables: a path figure per case and geometry (x–z, equal
//! aspect, coloured by time), the outcome table of both geometries, and the explanation
//! computed from the numbers (v_n against v_cr), never from hard-coded outcomes. A table the
//! pair stage always writes (`pair_outcomes`, both trajectories when declared) that is
//! missing is an error naming it, not a report with a figure silently left out.

use std::path::{Path, PathBuf};

use percolate::pipeline::RunOutputs;
use percolate::report::{Provenance, write_report};
use percolate::scene::Scenario;
use percolate::tables::Table;

fn scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/two-particle.scn");
    let source = std::fs::read_to_string(&path).unwrap();
    percolate::dsl::load_source(&path, &source, &[]).unwrap_or_else(|d| panic!("{d:?}"))
}

/// A path that falls onto the sphere at θ0, slides to θ1 along the contact circle, then (for
/// a detaching case) leaves tangentially. Centre relative to the target centre, SI.
fn path(point: u64, d_l: f64, d_f: f64, theta1_deg: f64, leaves: bool) -> Table {
    let r = 0.5 * (d_l + d_f);
    let x0 = 0.5 * d_l;
    let theta0 = (x0 / r).asin();
    let z_touch = r * theta0.cos();
    let mut rows: Vec<(f64, f64, f64, bool)> = Vec::new(); // t, x, z, contact
    for i in 0..50 {
        let s = i as f64 / 50.0;
        rows.push((0.01 * s, x0, z_touch + 0.25 * d_f * (1.0 - s * s), false));
    }
    let theta1 = theta1_deg.to_radians();
    for i in 0..=200 {
        let a = theta0 + (theta1 - theta0) * i as f64 / 200.0;
        rows.push((
            0.01 + 0.2 * i as f64 / 200.0,
            r * a.sin(),
            r * a.cos(),
            true,
        ));
    }
    if leaves {
        for i in 1..=50 {
            let s = i as f64 / 50.0;
            let (x1, z1) = (r * theta1.sin(), r * theta1.cos());
            rows.push((
                0.21 + 0.05 * s,
                x1 + 0.5 * d_l * s,
                z1 - 1.5 * d_l * s * s,
                false,
            ));
        }
    }
    let n = rows.len();
    let zeros = vec![0.0; n];
    Table::new()
        .u64("point", vec![point; n])
        .f64("t_s", rows.iter().map(|r| r.0).collect())
        .f64("x_m", rows.iter().map(|r| r.1).collect())
        .f64("y_m", zeros.clone())
        .f64("z_m", rows.iter().map(|r| r.2).collect())
        .f64("vx", zeros.clone())
        .f64("vy", zeros.clone())
        .f64("vz", zeros.clone())
        .f64("wx", zeros.clone())
        .f64("wy", zeros.clone())
        .f64("wz", zeros.clone())
        .f64("overlap_m", zeros)
        .bool("in_contact", rows.iter().map(|r| r.3).collect())
}

/// v_cr of each case as the pair stage computes it (1-D normal-collision equation with the
/// fine's mass, docs/physics.md §14.2), so that the report's explanation is checked against
/// the physics rather than against a number written here.
fn v_cr_ms(scenario: &Scenario, point: usize) -> f64 {
    let scene = &scenario.points[point];
    let m_f = percolate::physics::params::PairConstants::new(&scene.large, &scene.fine).fine_mass;
    percolate::physics::collision::NormalCollision::with_mass(scene, m_f)
        .critical_velocity()
        .v_cr
}

fn outcomes(scenario: &Scenario, d_f: f64, g: f64) -> Table {
    // Free fall onto θ0 = asin(0.5 d_l / (R_l + R_f)) = 61.04° for d_f = d_l/7.
    let cos_theta0 = (1.0f64 - (0.5f64 / (0.5 * (1.0 + 1.0 / 7.0))).powi(2)).sqrt();
    let mut point = Vec::new();
    let mut geometry = Vec::new();
    let mut drop = Vec::new();
    let mut speed = Vec::new();
    let mut normal = Vec::new();
    let mut outcome = Vec::new();
    let mut v_cr = Vec::new();
    let scenario_outcomes = ["rebound", "stick", "slide_trap", "slide_detach"];
    for p in 0..4u64 {
        for (geo, fall) in [("scenario", 0.25), ("paper", 2.0)] {
            let v = (2.0 * g * fall * d_f).sqrt();
            point.push(p);
            geometry.push(geo.to_string());
            drop.push(fall * d_f);
            speed.push(v);
            normal.push(v * cos_theta0);
            v_cr.push(v_cr_ms(scenario, p as usize));
            outcome.push(if geo == "paper" {
                "rebound".to_string()
            } else {
                scenario_outcomes[p as usize].into()
            });
        }
    }
    let n = point.len();
    Table::new()
        .u64("point", point)
        .string("geometry", geometry)
        .f64("drop_m", drop)
        .f64("impact_speed_ms", speed)
        .f64("impact_normal_ms", normal)
        .f64("v_cr_ms", v_cr)
        .string("outcome", outcome)
        .f64("contact_time_s", vec![1e-4; n])
        .opt_f64("slide_angle_deg", vec![Some(12.0); n])
        .opt_f64("rest_angle_deg", vec![None; n])
}

fn summary() -> Table {
    Table::new()
        .u64("point", vec![0, 1, 2, 3])
        .f64("Bo", vec![8.0, 8.0, 8.0, 3.0])
        .f64("e_n", vec![0.8, 0.2, 0.2, 0.2])
        .f64("mu", vec![0.3, 0.3, 0.02, 0.02])
        .string(
            "outcome",
            ["rebound", "stick", "slide_trap", "slide_detach"]
                .map(String::from)
                .to_vec(),
        )
        .f64("contact_time_s", vec![1e-4, 0.2, 0.2, 0.2])
        .f64("slide_angle_deg", vec![1.0, 2.0, 112.0, 80.0])
        .f64("rest_angle_deg", vec![f64::NAN, 62.0, 173.0, f64::NAN])
}

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn trajectories(scenario: &Scenario) -> (Table, Table) {
    let s = &scenario.points[0].scales;
    let cases = [(70.0, true), (62.0, false), (173.0, false), (141.0, true)];
    let scene: Vec<Table> = cases
        .iter()
        .enumerate()
        .map(|(p, (a, l))| path(p as u64, s.d_l, s.d_f, *a, *l))
        .collect();
    let paper: Vec<Table> = (0..4).map(|p| path(p, s.d_l, s.d_f, 64.0, true)).collect();
    (
        Table::concat(&scene).unwrap(),
        Table::concat(&paper).unwrap(),
    )
}

#[test]
fn pair_report_shows_both_geometries_and_explains_them() {
    let scenario = scenario();
    assert_eq!(scenario.points.len(), 4);
    let s = scenario.points[0].scales;
    let (scene, paper) = trajectories(&scenario);
    let outputs = RunOutputs {
        scenario: &scenario,
        provenance: &Provenance::default(),
        stages: &[],
        records: &[],
        summary: summary(),
        tables: vec![
            ("trajectory".into(), scene),
            ("trajectory_paper".into(), paper),
            ("pair_outcomes".into(), outcomes(&scenario, s.d_f, s.g)),
        ],
    };
    let dir = out_dir("report_pair");
    let written = write_report(&outputs, &dir).unwrap();
    // 4 cases × 2 geometries + report.md.
    assert_eq!(written.len(), 9, "{written:?}");
    for p in 0..4 {
        for stem in ["pair_scenario", "pair_paper"] {
            let svg = std::fs::read_to_string(dir.join(format!("{stem}_{p}.svg"))).unwrap();
            assert!(
                svg.contains("x / d_l") && svg.contains("z / d_l"),
                "axis labels"
            );
            assert!(svg.contains("t / t_g"), "colour bar of time");
        }
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.starts_with("# two-particle — one fine onto one fixed sphere"),
        "{md}"
    );
    for heading in [
        "## The cases around the sphere",
        "## Results",
        "| case | geometry | fall (d_f) |",
        "## Why the geometries differ",
    ] {
        assert!(md.contains(heading), "missing {heading}:\n{md}");
    }
    // Side by side: one table row per case with both images.
    assert!(md.contains("scenario geometry, fall 0.25 d_f"), "{md}");
    assert!(md.contains("paper geometry, fall 2 d_f"), "{md}");
    assert!(
        md.contains("](pair_scenario_2.svg) | ![") && md.contains("](pair_paper_2.svg)"),
        "{md}"
    );
    // The explanation is computed: impact 0.1497 m/s at 2 d_f (docs/physics.md §10), normal
    // component 0.0725 m/s (docs/physics.md rounds to 0.0726); v_cr for Bo 8, e_n 0.2 from the 1-D equation ≈ 0.044 m/s.
    assert!(md.contains("0.15 m/s") && md.contains("0.0725 m/s"), "{md}");
    assert!(md.contains("v_n exceeds v_cr in every case"), "{md}");
    assert!(md.contains("Every case ends as `rebound`"), "{md}");
    let v_cr = md
        .split("Bo = 8, e_n = 0.2, mu = 0.3 (v_cr = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .map(|s| s.parse::<f64>().unwrap())
        .expect("v_cr of the stick case quoted");
    // docs/physics.md §10 quotes 0.044 m/s; the bisection is to 1e-4 and printed to 3 digits.
    assert!((v_cr - 0.044).abs() < 0.0015, "v_cr = {v_cr}");
    assert!(md.contains("The geometries differ for"), "{md}");
    assert!(md.contains("`slide_trap` against `rebound`"), "{md}");
}

#[test]
fn a_missing_pair_table_is_an_error_naming_it() {
    let scenario = scenario();
    let s = scenario.points[0].scales;
    let (scene, paper) = trajectories(&scenario);
    let all = [
        ("trajectory", scene),
        ("trajectory_paper", paper),
        ("pair_outcomes", outcomes(&scenario, s.d_f, s.g)),
    ];
    for (left_out, _) in &all {
        let outputs = RunOutputs {
            scenario: &scenario,
            provenance: &Provenance::default(),
            stages: &[],
            records: &[],
            summary: summary(),
            tables: all
                .iter()
                .filter(|(name, _)| name != left_out)
                .map(|(name, t)| (name.to_string(), t.clone()))
                .collect(),
        };
        let dir = out_dir(&format!("report_pair_without_{left_out}"));
        let err = write_report(&outputs, &dir).expect_err(left_out);
        assert!(err.contains(&format!("`{left_out}`")), "{left_out}: {err}");
    }
    // A renamed column is an error too, naming the table and the column the report reads.
    let full = outcomes(&scenario, s.d_f, s.g);
    let mut renamed = Table::new();
    for column in full.columns() {
        let name = if column.name == "v_cr_ms" {
            "v_crit_ms"
        } else {
            &column.name
        };
        renamed.push_column(name, column.data.clone()).unwrap();
    }
    let (scene, paper) = trajectories(&scenario);
    let outputs = RunOutputs {
        scenario: &scenario,
        provenance: &Provenance::default(),
        stages: &[],
        records: &[],
        summary: summary(),
        tables: vec![
            ("trajectory".into(), scene),
            ("trajectory_paper".into(), paper),
            ("pair_outcomes".into(), renamed),
        ],
    };
    let err = write_report(&outputs, &out_dir("report_pair_renamed")).expect_err("renamed");
    assert!(
        err.contains("`v_cr_ms`") && err.contains("`pair_outcomes`"),
        "{err}"
    );
}
