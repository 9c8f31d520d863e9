//! The worked example of "adding a measurement" (docs/extending.md): `measure residence`, the time a
//! fine spends below z0 until it is trapped, exits or the run ends (docs/physics.md §11.7),
//! run through the real pipeline and report; and a scene without it builds no recorder and
//! keeps its stage keys.

use std::path::{Path, PathBuf};

use super::pipeline_support::{self as support, numbers as f64s, read, run};

use percolate::measure::ObservedRequests;
use percolate::measure::recording::Recording;
use percolate::measure::residence::{self, schema as rt};
use percolate::pipeline::{self, StageKind};
use percolate::report::plot::series_colour;
use percolate::scene::Scenario;
use percolate::tables::{Table, schema};

fn temp_dir(tag: &str) -> PathBuf {
    support::temp_dir("worked_measurement", tag)
}

fn load(dir: &Path, source: &str) -> Scenario {
    let path = dir.join("residence.scn");
    std::fs::write(&path, source).unwrap();
    percolate::dsl::load_source(&path, source, &[]).unwrap_or_else(|d| panic!("{}", d.render()))
}

fn texts(t: &Table, name: &str) -> Vec<String> {
    t.column_string(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .to_vec()
}

fn summary_number(out: &Path, name: &str) -> f64 {
    let summary = read(out, schema::summary::TABLE);
    percolate::report::context::numbers(&summary, name).unwrap_or_else(|| panic!("{name}"))[0]
}

/// The report links `residence_0.svg`, a non-empty chart drawn in a series colour, and
/// names `residence.parquet`.
fn assert_figure_drawn(out: &Path) {
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("](residence_0.svg)"), "figure not linked");
    assert!(md.contains("Measurement `residence`"), "no section");
    assert!(md.contains("residence.parquet"));
    let svg = std::fs::read_to_string(out.join("residence_0.svg")).unwrap();
    let c = series_colour(0);
    let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
    assert!(svg.len() > 500 && svg.contains(&format!("stroke=\"{hex}\"")));
}

/// A bed of two spheres stacked in one corner of an 8 × 8 d_l column (top 11 d_l above the
/// bottom): almost every fine falls past z0 to the bottom without touching anything.
const EMPTY_COLUMN: &str = r#"name = "residence-free-fall"
seed = 3
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
contact fine large {
  normal     = hertz
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
}
bed { particle = large  from = "column.csv"  box = [8, 8, 12] * d_l }
percolation { fines = fine  count = 200  release = d_f + d_l  until = 20 t_g  dt = 0.1 t_c }
measure residence
"#;

/// Bo = 0 free fall through an empty column: a fine released at rest h0 above z0 and h_b
/// above the bed bottom passes z0 at √(2 h0/g) (exact: the free-flight jump is the exact
/// parabola, so only round-off, 1e-9 relative allows for it) and exits at the first step
/// after √(2 h_b/g) (the step grid: late by less than Δt).
#[test]
fn residence_of_a_free_fall_through_an_empty_column_is_analytic() {
    let dir = temp_dir("free_fall");
    let d_l = 4e-3;
    std::fs::write(
        dir.join("column.csv"),
        format!(
            "x,y,z,diameter\n{a},{a},{low},{d_l}\n{a},{a},{high},{d_l}\n",
            a = 0.5 * d_l,
            low = 0.5 * d_l,
            high = 10.5 * d_l
        ),
    )
    .unwrap();
    let scenario = load(&dir, EMPTY_COLUMN);
    let scene = &scenario.points[0];
    let (g, t_g) = (scene.scales.g, scene.scales.t_g);
    let dt = match scene.experiment {
        percolate::scene::Experiment::Percolation { dt, .. } => dt,
        _ => unreachable!(),
    };
    let out = run(&dir, &scenario);
    let fines = read(&out, schema::fines::TABLE);
    let table = read(&out, rt::TABLE);
    let bed_height_dl = summary_number(&out, schema::summary::BED_HEIGHT_DL);
    assert!((bed_height_dl - 11.0).abs() < 1e-12, "{bed_height_dl}");

    let collisions = f64s(&fines, schema::fines::COLLISIONS);
    let z_release_dl = f64s(&fines, schema::fines::Z_RELEASE_DL);
    let (row_fine, t_z0, t_end, res_s, res_tg) = (
        f64s(&table, rt::FINE),
        f64s(&table, rt::T_Z0_S),
        f64s(&table, rt::T_END_S),
        f64s(&table, rt::RESIDENCE_S),
        f64s(&table, rt::RESIDENCE_TG),
    );
    let state = texts(&table, rt::STATE);
    let z0_dl = scene.z0_dl();
    let mut free_fall = 0;
    let mut exited_tg = Vec::new();
    for k in 0..table.len() {
        let i = row_fine[k] as usize;
        if state[k] == schema::fines::EXITED {
            exited_tg.push(res_tg[k]);
        }
        if collisions[i] != 0.0 {
            continue;
        }
        free_fall += 1;
        let h0 = (z_release_dl[i] - z0_dl) * d_l;
        let h_b = (z_release_dl[i] + bed_height_dl) * d_l;
        let (t0, t_b) = ((2.0 * h0 / g).sqrt(), (2.0 * h_b / g).sqrt());
        assert!(
            (t_z0[k] - t0).abs() <= 1e-9 * t0,
            "fine {i}: passage {} s against √(2h0/g) = {t0} s",
            t_z0[k]
        );
        assert_eq!(state[k], schema::fines::EXITED, "fine {i}");
        assert!(
            t_end[k] >= t_b * (1.0 - 1e-12) && t_end[k] < t_b + dt * (1.0 + 1e-9),
            "fine {i}: exit {} s against √(2h_b/g) = {t_b} s",
            t_end[k]
        );
        assert!((res_s[k] - (t_end[k] - t_z0[k])).abs() <= 1e-15 * t_end[k]);
        assert!((res_tg[k] - res_s[k] / t_g).abs() <= 1e-12 * res_tg[k]);
        assert!(res_s[k] >= t_b - t0 - 1e-12 && res_s[k] < t_b - t0 + dt * (1.0 + 1e-9));
    }
    // The corner column covers π(R_l + R_f)²/(8 d_l)² ≈ 1.6 % of the release plane.
    assert!(
        free_fall >= 180,
        "only {free_fall} of 200 fines fell freely"
    );
    // The summary's median is the median of the table's exited rows.
    let median = summary_number(&out, rt::EXITED_MEDIAN_TG);
    assert_eq!(median, residence::median(exited_tg));
    assert_eq!(
        summary_number(&out, rt::PASSED),
        table.len() as f64,
        "residence_passed counts the table's rows"
    );
    assert_figure_drawn(&out);
}

/// A small cohesive bed: the table agrees row by row with `fines.parquet`, every fine that
/// ends below z0 is in it, and the summary's medians are those of its rows.
#[test]
fn residence_table_agrees_with_the_fines_table_on_a_real_bed() {
    let dir = temp_dir("real_bed");
    let source = r#"name = "residence-bed"
seed = 5
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
contact fine large {
  normal     = dmt(bond = 8)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.3)
  rolling    = sds(friction = 0.5)
}
bed { particle = large  box = [4, 4, 6] * d_l  solid_fraction = 0.55 }
percolation { fines = fine  count = 120  release = d_f + d_l  until = 40 t_g  dt = 0.1 t_c }
measure trap_depth { below = -1 d_l }
measure residence
"#;
    let scenario = load(&dir, source);
    let out = run(&dir, &scenario);
    let fines = read(&out, schema::fines::TABLE);
    let table = read(&out, rt::TABLE);
    let f_state = texts(&fines, schema::fines::STATE);
    let f_t_end = f64s(&fines, schema::fines::T_END_S);
    let f_z = f64s(&fines, schema::fines::Z_DL);
    let row_fine = f64s(&table, rt::FINE);
    let (state, t_z0, t_end, res_tg) = (
        texts(&table, rt::STATE),
        f64s(&table, rt::T_Z0_S),
        f64s(&table, rt::T_END_S),
        f64s(&table, rt::RESIDENCE_TG),
    );
    assert!(!table.is_empty());
    for k in 0..table.len() {
        let i = row_fine[k] as usize;
        assert_eq!(state[k], f_state[i], "fine {i}");
        assert_eq!(t_end[k], f_t_end[i], "fine {i}");
        assert!(t_z0[k] > 0.0 && t_z0[k] <= t_end[k] + 1e-12, "fine {i}");
    }
    // z0 = −1 d_l here (the trap_depth's `below`): every fine that ends below it passed it.
    for (i, z) in f_z.iter().enumerate() {
        if *z < -1.0 {
            assert!(row_fine.contains(&(i as f64)), "fine {i} ends at {z} d_l");
        }
    }
    let of = |which: &str| -> Vec<f64> {
        (0..table.len())
            .filter(|&k| state[k] == which)
            .map(|k| res_tg[k])
            .collect()
    };
    let trapped = of(schema::fines::TRAPPED);
    assert!(
        !trapped.is_empty(),
        "Bo = 8: some fines are trapped below z0"
    );
    let median = summary_number(&out, rt::TRAPPED_MEDIAN_TG);
    assert_eq!(median, residence::median(trapped));
    assert_figure_drawn(&out);
}

/// Without `measure residence` nothing is recorded: no recorder per fine, and the engine
/// stage's input (hence its key) has no trace of the measurement; with it, the key changes.
#[test]
fn a_scene_without_residence_builds_no_recorder() {
    let dir = temp_dir("no_recorder");
    let with = EMPTY_COLUMN.replace(
        "bed { particle = large  from = \"column.csv\"  box = [8, 8, 12] * d_l }",
        "bed { particle = large  box = [4, 4, 6] * d_l  solid_fraction = 0.5 }",
    );
    let without = with.replace("measure residence\n", "measure trap_depth\n");
    let (with, without) = (load(&dir, &with), load(&dir, &without));
    let (w, wo) = (&with.points[0], &without.points[0]);
    assert!(w.measures.iter().any(|m| m.is("residence")));
    let settings = percolate::engine::percolation::EngineSettings::default();
    let requests = ObservedRequests::of(wo, &settings);
    assert!(requests.residence.is_none());
    assert!(requests.fine(0).residence.is_none());
    assert!(
        ObservedRequests::of(w, &settings)
            .fine(0)
            .residence
            .is_some()
    );
    // The engine stage's key holds only what is recorded.
    let json = serde_json::to_value(Recording::of(wo, &settings)).unwrap();
    assert!(json.get("residence").is_none(), "{json}");
    let json = serde_json::to_value(Recording::of(w, &settings)).unwrap();
    assert!(json.get("residence").is_some(), "{json}");
    let key = |s: &percolate::scene::Scene, kind: &str| {
        pipeline::plan_scene(s)
            .into_iter()
            .find(|st| st.kind.name() == kind)
            .map(|st| st.key)
            .unwrap()
    };
    assert_eq!(key(w, "bed"), key(wo, "bed"));
    assert_ne!(key(w, "percolation"), key(wo, "percolation"));
    assert!(
        pipeline::plan_scene(w)
            .iter()
            .any(|st| matches!(&st.kind, StageKind::PercolationMeasure(m) if m.is("residence")))
    );
}

/// The passage root against the parabola it solves, for a fine falling, rising and at rest.
#[test]
fn parabola_passage_solves_the_parabola() {
    let g = 9.8;
    for (h, v) in [
        (0.01, 0.0),
        (0.01, -0.3),
        (0.01, 0.3),
        (0.0, -1.0),
        (2.0, 1e-9),
    ] {
        let tau = residence::parabola_passage(h, v, g);
        let z = h + v * tau - 0.5 * g * tau * tau;
        // Round-off of a quadratic root: a few ulps of the largest term.
        assert!(z.abs() <= 1e-14 * (h + 1.0), "h {h}, v {v}: z {z}");
        assert!(tau >= 0.0);
    }
    assert_eq!(residence::median(vec![3.0, 1.0, 2.0]), 2.0);
    assert_eq!(residence::median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
    assert!(residence::median(vec![]).is_nan());
}
