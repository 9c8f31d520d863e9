//! Moving beds (docs/physics.md §16): a vibration of zero amplitude is the static bed; a
//! fine in free flight above a vibrating bed follows, in the bed's frame, the analytic path
//! of a projectile seen from a sinusoidally moving frame; and the transport measurement
//! sees trapping turn from permanent into a balance of trapping and release as the bed
//! shakes harder.

use super::pipeline_support::{numbers, read, run, temp_dir};
use percolate::pipeline::{self, Progress, Store};
use percolate::scene::{Motion, Scenario};
use std::path::Path;

fn scenario(motion: &str, body: &str) -> Scenario {
    let text = format!(
        r#"
name = "moving"
seed = 3
material glass {{ density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = 4 mm / 7 }}
contact fine large {{
  normal     = dmt(bond = 8)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}}
bed {{ particle = large  box = [4, 4, 6] * d_l  solid_fraction = 0.6  {motion} }}
{body}
"#
    );
    percolate::dsl::load_source(Path::new("moving.scn"), &text, &[])
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `amplitude = 0` is the static bed: the same stage keys, so the second run of the pair
/// computes nothing and reads every table the static run wrote.
#[test]
fn a_vibration_of_zero_amplitude_is_the_static_bed() {
    let body = "percolation { fines = fine  count = 20  release = d_f + d_l  until = 20 t_g  dt = 0.1 t_c }\n\
                measure trap_depth\nmeasure transport";
    let dir = temp_dir("moving_bed", "zero");
    let store = Store::new(dir.join("cache"));
    let stat = pipeline::run_stages(&scenario("", body), &store, &Progress::silent()).unwrap();
    assert!(stat.records.iter().all(|r| !r.hit));
    let zero = scenario(
        "motion = vibration(amplitude = 0 m, frequency = 25 Hz)",
        body,
    );
    assert_eq!(zero.points[0].motion, Motion::Static);
    let again = pipeline::run_stages(&zero, &store, &Progress::silent()).unwrap();
    assert!(
        again.records.iter().all(|r| r.hit),
        "a zero amplitude recomputed {:?}",
        again
            .records
            .iter()
            .filter(|r| !r.hit)
            .map(|r| &r.stage)
            .collect::<Vec<_>>()
    );
    // And a real vibration is not served from the static bed's entries.
    let moving = scenario(
        "motion = vibration(amplitude = 0.1 mm, frequency = 25 Hz)",
        body,
    );
    let third = pipeline::run_stages(&moving, &store, &Progress::silent()).unwrap();
    let recomputed: Vec<&str> = third
        .records
        .iter()
        .filter(|r| !r.hit)
        .map(|r| r.stage.as_str())
        .collect();
    assert!(recomputed.contains(&"percolation"), "{recomputed:?}");
    assert!(
        !recomputed.contains(&"bed"),
        "the bed's geometry does not move: {recomputed:?}"
    );
}

/// Released at rest relative to a bed moving as X(t) = A ê sin ωt, a fine that touches
/// nothing moves, in the bed's frame, as r(t) = r₀ − ½ g t² ẑ + A (ωt − sin ωt) ê with
/// velocity −g t ẑ + A ω (1 − cos ωt) ê (its lab velocity stays that of the bed at t = 0,
/// A ω ê). The engine holds the frame's acceleration over 256 pieces per period at each
/// piece's exact mean; its error is bounded at leading order by (2/3) A (π/256)² ≈ 1.0e-4 A
/// in position and A ω (ωh)²/8 ≈ 7.5e-5 A ω in velocity (docs/physics.md §16.1), so the
/// tolerances are twice those. A wrong sign or phase of the frame's acceleration is off by
/// ≈ A.
#[test]
fn free_flight_above_a_vibrating_bed_follows_the_analytic_path() {
    // Released 40 d_l above the bed: over 7.5 t_g it falls ≈ 28 d_l and touches nothing.
    let body = "percolation { fines = fine  count = 8  release = 40 d_l  until = 7.5 t_g  dt = 0.1 t_c }\n\
                measure positions { at = [0, 1, 2, 3, 4, 5, 6, 7] * t_g }";
    for axis in ["z", "x"] {
        let s = scenario(
            &format!(
                "motion = vibration(acceleration = 3 g, frequency = 0.7 / t_g, direction = {axis})"
            ),
            body,
        );
        let scene = &s.points[0];
        let Motion::Vibration {
            amplitude,
            frequency,
            ..
        } = scene.motion
        else {
            panic!("a vibration")
        };
        let (d_l, v_g, g) = (scene.scales.d_l, scene.scales.v_g, scene.scales.g);
        let omega = std::f64::consts::TAU * frequency;
        let dir = temp_dir("moving_bed", &format!("fall-{axis}"));
        let out = run(&dir, &s);
        let p = read(&out, "positions");
        let (fine, t) = (numbers(&p, "fine"), numbers(&p, "time_s"));
        let (z, vx, vz) = (
            numbers(&p, "z_dl"),
            numbers(&p, "vx_vg"),
            numbers(&p, "vz_vg"),
        );
        let mut checked = 0;
        for i in 0..fine.len() {
            // The fine's release row (t = 0) is the reference of its path.
            let r0 = (0..fine.len())
                .find(|&j| fine[j] == fine[i] && t[j] == 0.0)
                .expect("a snapshot at release");
            // The snapshot is taken at the step nearest the requested time (its `time_s`).
            let dt = scene.experiment.dt().unwrap();
            let t = (t[i] / dt).round() * dt;
            let shift = amplitude * (omega * t - (omega * t).sin());
            let lift = amplitude * omega * (1.0 - (omega * t).cos());
            let (dz_exact, vz_exact, vx_exact) = match axis {
                "z" => (shift - 0.5 * g * t * t, lift - g * t, 0.0),
                _ => (-0.5 * g * t * t, -g * t, lift),
            };
            let dz = (z[i] - z[r0]) * d_l;
            let position_tol = 2.0e-4 * amplitude + 1e-9 * d_l;
            let velocity_tol = 1.5e-4 * amplitude * omega + 1e-9 * v_g;
            assert!(
                (dz - dz_exact).abs() <= position_tol,
                "{axis}: fine {} at t = {t:.4} s: Δz = {dz:.9e} m, exact {dz_exact:.9e} m",
                fine[i]
            );
            assert!(
                (vz[i] * v_g - vz_exact).abs() <= velocity_tol,
                "{axis}: v_z {:.9e} against {vz_exact:.9e} m/s",
                vz[i] * v_g
            );
            assert!(
                (vx[i] * v_g - vx_exact).abs() <= velocity_tol,
                "{axis}: v_x {:.9e} against {vx_exact:.9e} m/s",
                vx[i] * v_g
            );
            checked += 1;
        }
        assert_eq!(
            checked,
            8 * 8,
            "every fine at every snapshot, none in contact"
        );
    }
}
