//! `percolate bench` end to end on a tiny scene (a 4 × 4 × 8 d_l bed, 30 fines, 15 t_g):
//! one row per setting with finite numbers, the finest's own errors are 0, the report and
//! the figures exist.

use percolate::bench::{self, settings};
use percolate::tables::read_parquet;
use std::path::PathBuf;

const SCENE: &str = r#"name = "bench-test"
seed = 3
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = 8)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [4, 4, 8] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 30  release = d_f + d_l  until = 15 t_g  dt = 0.1 t_c }
measure trap_depth { below = -2 d_l  bins = 20 }
"#;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn bench_of_a_tiny_scene_writes_one_finite_row_per_setting() {
    let dir = temp_dir("bench");
    let scn = dir.join("tiny.scn");
    std::fs::write(&scn, SCENE).unwrap();
    let out = dir.join("out");
    assert_eq!(bench::run(Some(&scn), &out, true), 0);

    let table = read_parquet(&out.join("bench.parquet")).unwrap();
    let expected = settings();
    assert_eq!(table.len(), expected.len());
    let labels = table.column_string("setting").unwrap();
    for (label, s) in labels.iter().zip(&expected) {
        assert_eq!(label, &s.label);
    }
    // Only the coarsest step may fail, and only by the engine's blow-up check (at 0.4 t_c a
    // contact spans ~3 steps and the overlap can exceed 5 % of d_f); it is then reported.
    let status = table.column_string("status").unwrap();
    let ok: Vec<bool> = status.iter().map(|s| s == "ok").collect();
    for (s, (status, setting)) in ok.iter().zip(status.iter().zip(&expected)) {
        assert!(
            *s || (setting.dt_tc == 0.4 && status.contains("blow-up")),
            "{status}"
        );
    }
    for name in [
        "dt_tc",
        "wall_s",
        "fine_steps_per_s",
        "wall_per_fine_ms",
        "trapped_share",
        "trapped_share_se",
        "trapped_share_error",
        "dl_over_lambda",
        "dl_over_lambda_se",
        "dl_over_lambda_error",
        "e_eff_error",
        "e_eff_error_worst_phase",
        "elastic_energy_drift_rel",
    ] {
        let column = table.column_f64(name).unwrap_or_else(|| panic!("{name}"));
        let kernel_only =
            name.starts_with("e_eff") || name.starts_with("elastic") || name == "dt_tc";
        for (x, ok) in column.iter().zip(&ok) {
            assert!(x.is_finite() || (!ok && !kernel_only), "{name}: {column:?}");
        }
    }
    let steps = table.column_u64("steps_taken").unwrap();
    let fines = table.column_u64("fines").unwrap();
    for i in (0..ok.len()).filter(|&i| ok[i]) {
        assert!(steps[i] > 0);
        // Paired: every setting simulates the same fines.
        assert_eq!(fines[i], 30);
    }

    // The reference is the most accurate setting, the adaptive integrator's tightest tolerance.
    let finest = labels.iter().position(|l| l == "adaptive(1e-5)").unwrap();
    assert_eq!(
        table.column_f64("dl_over_lambda_error").unwrap()[finest],
        0.0
    );
    assert_eq!(
        table.column_f64("trapped_share_error").unwrap()[finest],
        0.0
    );
    // Free flight saves contact steps; without it every step of every fine is one.
    let contact = table.column_u64("contact_steps").unwrap();
    let default = labels.iter().position(|l| l == "dt=0.1 t_c").unwrap();
    let no_ff = labels
        .iter()
        .position(|l| l == "dt=0.1 t_c, no free flight")
        .unwrap();
    assert!(contact[default] < contact[no_ff]);
    assert_eq!(contact[no_ff], steps[no_ff]);
    // One recommendation per ladder: the study's time step, and (when one is within the
    // criteria) the adaptive integrator's tolerance.
    let recommended = table.column_bool("recommended").unwrap();
    let integrator = table.column_string("integrator").unwrap();
    let count = |name: &str| {
        (0..recommended.len())
            .filter(|&i| recommended[i] && integrator[i] == name)
            .count()
    };
    assert_eq!(count("synchronized"), 1);
    assert!(count("adaptive") <= 1);
    // The adaptive ladder is measured like the time-step ladder, on the same fines.
    let tolerance = table.floats("tolerance").unwrap();
    let adaptive: Vec<usize> = (0..labels.len())
        .filter(|&i| integrator[i] == "adaptive")
        .collect();
    assert_eq!(adaptive.len(), 3);
    assert!(labels.iter().any(|l| l == "adaptive(1e-4), the default"));
    for &i in &adaptive {
        assert!(ok[i] && tolerance[i] > 0.0, "{}", labels[i]);
    }
    // CPU time of every run, and a paired SE of every difference but the finest's own.
    let cpu = table.column_f64("cpu_s").unwrap();
    let paired = table.column_f64("dl_over_lambda_error_paired_se").unwrap();
    for i in (0..ok.len()).filter(|&i| ok[i]) {
        assert!(cpu[i] > 0.0, "{}: cpu {}", labels[i], cpu[i]);
        assert_eq!(
            paired[i].is_finite(),
            i != finest,
            "{}: {}",
            labels[i],
            paired[i]
        );
    }

    let scaling = read_parquet(&out.join("scaling.parquet")).unwrap();
    assert_eq!(scaling.len(), 4);
    assert!(
        scaling
            .column_f64("wall_ratio")
            .unwrap()
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
    );

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // The ladder's recommendation is of the study's scheme, and says it is not the default.
    assert!(
        report.contains("## Recommended time step of the study's scheme"),
        "{report}"
    );
    let section = &report[report.find("## Recommended time step").unwrap()..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |i| i + 3)];
    let flat = section.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains("not percolate's default") && flat.contains("adaptive(tolerance = 1e-4)"),
        "{section}"
    );
    if let Some(line) = section.lines().find(|l| l.starts_with("**dt=")) {
        assert!(line.contains("(synchronized, not the default)"), "{line}");
    }
    assert!(
        report.contains("## Recommended tolerance of the default integrator"),
        "{report}"
    );
    // The scheme table carries the scenario's own law.
    assert!(report.contains("the scene's law"), "{report}");
    assert!(report.contains("dt=0.4 t_c"));
    for figure in ["speed_vs_error.svg", "speed_vs_e_eff_error.svg"] {
        let svg = std::fs::read_to_string(out.join(figure)).unwrap();
        assert!(svg.starts_with("<svg") || svg.contains("<svg"), "{figure}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_of_a_non_percolation_scenario_is_a_usage_error() {
    let dir = temp_dir("bench-collision");
    let scn = dir.join("c.scn");
    std::fs::write(
        &scn,
        r#"name = "c"
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large { normal = hertz  damping = restitution(0.8) }
collision { target = large  projectile = fine  speeds = [0.1, 1] * v_g }
measure restitution
"#,
    )
    .unwrap();
    assert_eq!(bench::run(Some(&scn), &dir.join("out"), true), 2);
    assert!(!dir.join("out").join("bench.parquet").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `bench --out` publishes its folder as a unit, as `run` does: a folder percolate did not
/// write is refused before any work (the user's file untouched, nothing added), and a
/// second bench into its own folder replaces it whole.
#[test]
fn bench_refuses_a_user_folder_and_replaces_its_own() {
    let dir = temp_dir("bench-out");
    let scn = dir.join("tiny.scn");
    std::fs::write(&scn, SCENE).unwrap();
    let user = dir.join("notes");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("report.md"), "MY NOTES").unwrap();
    let options = bench::Options {
        schemes_only: true,
        percolation: false,
    };
    assert_eq!(bench::run_with(Some(&scn), &user, true, options), 2);
    assert_eq!(
        std::fs::read_to_string(user.join("report.md")).unwrap(),
        "MY NOTES"
    );
    assert_eq!(
        std::fs::read_dir(&user).unwrap().count(),
        1,
        "nothing added"
    );
    let own = dir.join("out");
    assert_eq!(bench::run_with(Some(&scn), &own, true, options), 0);
    assert!(own.join("schemes.parquet").exists() && own.join("report.md").exists());
    assert_eq!(bench::run_with(Some(&scn), &own, true, options), 0, "rerun");
    let _ = std::fs::remove_dir_all(&dir);
}
