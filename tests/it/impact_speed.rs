//! `measure impact_speed` (docs/physics.md §11.8), the measurement added as one file and one
//! list line: its counts against the collision events that `measure collisions` publishes
//! for the same run, row by row, and its null where v_cr does not exist (no cohesion).

use std::path::{Path, PathBuf};

use super::pipeline_support::{self as support, numbers, read, run};

use percolate::measure::impact_speed::{schema as is, v_cr_fixed};
use percolate::measure::residence::median;
use percolate::scene::Scenario;
use percolate::tables::schema;

fn temp_dir(tag: &str) -> PathBuf {
    support::temp_dir("impact_speed", tag)
}

/// A small cohesive bed, the quickstart's law at Bond number `bo`.
fn scenario(dir: &Path, bo: f64) -> Scenario {
    let source = format!(
        r#"name = "impact-speed"
seed = 5
material glass {{ density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = d_l / 7 }}
contact fine large {{
  normal     = dmt(bond = {bo})
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
}}
bed {{ particle = large  box = [6, 6, 8] * d_l  solid_fraction = 0.6 }}
percolation {{ fines = fine  count = 150  release = d_f + d_l  until = 60 t_g  dt = 0.1 t_c }}
measure collisions
measure impact_speed
"#
    );
    let path = dir.join("impact.scn");
    std::fs::write(&path, &source).unwrap();
    percolate::dsl::load_source(&path, &source, &[]).unwrap_or_else(|d| panic!("{}", d.render()))
}

/// The collision events below z0 (the default −2 d_l): their normal speeds, v_g.
fn event_speeds(out: &Path) -> Vec<f64> {
    let events = read(out, schema::collisions::TABLE);
    let z = numbers(&events, schema::collisions::Z_DL);
    let v = numbers(&events, schema::collisions::V_NORMAL_VG);
    z.iter()
        .zip(v)
        .filter(|(z, _)| **z < percolate::scene::DEFAULT_Z0_DL)
        .map(|(_, v)| v)
        .collect()
}

/// Every count is exact (the same events, the same v_n/v_g), so the comparison is exact; the
/// median is computed in m/s by the measurement and in v_g here, so it may differ by the
/// rounding of one division (1e-12 relative).
#[test]
fn impact_speeds_are_the_collision_events_below_z0() {
    let dir = temp_dir("cohesive");
    let scenario = scenario(&dir, 8.0);
    let scene = &scenario.points[0];
    let v_cr_vg = v_cr_fixed(scene) / scene.scales.v_g;
    assert!(v_cr_vg > 0.0);
    let out = run(&dir, &scenario);
    let speeds = event_speeds(&out);
    assert!(speeds.len() > 500, "only {} impacts below z0", speeds.len());

    let summary = read(&out, schema::summary::TABLE);
    let impacts = summary.column_u64(is::IMPACTS).expect("an unsigned count")[0];
    assert_eq!(impacts, speeds.len() as u64);
    let slow = speeds.iter().filter(|&&v| v < v_cr_vg).count() as f64 / speeds.len() as f64;
    assert_eq!(numbers(&summary, is::SLOW_SHARE)[0], slow);
    assert!(slow > 0.0 && slow < 1.0, "{slow}");
    let median_vg = median(speeds.clone());
    let got = numbers(&summary, is::MEDIAN_VG)[0];
    assert!(
        (got / median_vg - 1.0).abs() < 1e-12,
        "{got} vs {median_vg}"
    );
    let got = numbers(&summary, is::MEDIAN_VCR)[0];
    assert!((got / (median_vg / v_cr_vg) - 1.0).abs() < 1e-12);

    // The histogram: every impact in exactly one bin [lo, hi), the last open.
    let hist = read(&out, is::TABLE);
    let lo = numbers(&hist, is::V_LO_VG);
    let counts = hist.column_u64(is::COUNT).unwrap().to_vec();
    assert_eq!(counts.iter().sum::<u64>(), impacts);
    for (i, &count) in counts.iter().enumerate() {
        let hi = lo.get(i + 1).copied().unwrap_or(f64::INFINITY);
        let expected = speeds.iter().filter(|&&v| v >= lo[i] && v < hi).count() as u64;
        assert_eq!(count, expected, "bin {i}: [{}, {hi})", lo[i]);
    }
    let share = numbers(&hist, is::SHARE);
    assert!((share.iter().sum::<f64>() - 1.0).abs() < 1e-12);

    // Without a report file of its own, the report still gives it a section with its values.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let section = md
        .split("## Measurement `impact_speed`")
        .nth(1)
        .expect("a section for the measurement");
    assert!(
        section.contains(&format!("`{}` = {impacts}", is::IMPACTS)),
        "{section}"
    );
}

/// Without cohesion v_cr = 0: only the touches that do not approach (v_n < 0, a fine sliding
/// into contact) are slower, a small share; the speed over v_cr is null, not ∞.
#[test]
fn without_cohesion_only_grazing_touches_are_slower_than_v_cr() {
    let dir = temp_dir("no_cohesion");
    let scenario = scenario(&dir, 0.0);
    assert_eq!(v_cr_fixed(&scenario.points[0]), 0.0);
    let out = run(&dir, &scenario);
    let speeds = event_speeds(&out);
    let grazing = speeds.iter().filter(|&&v| v < 0.0).count() as f64 / speeds.len() as f64;
    let summary = read(&out, schema::summary::TABLE);
    assert_eq!(numbers(&summary, is::SLOW_SHARE)[0], grazing);
    assert!(grazing < 1e-2, "{grazing}");
    let median_vcr = percolate::report::context::numbers(&summary, is::MEDIAN_VCR);
    assert!(
        median_vcr.as_ref().is_none_or(|v| v[0].is_nan()),
        "{median_vcr:?}: a null is read back as missing"
    );
}
