//! `percolate export lammps`: the deck's text for a pair and a percolation scene, every
//! coefficient checked against a value computed here from the scenario's inputs
//! (docs/physics.md §1–§6, §14; docs/lammps.md), the percolation deck's bed and release points
//! against percolate's own run, and the refusals of what stock LAMMPS cannot run. LAMMPS itself is not
//! needed (the runs against it are `.ci/lammps-check.sh`).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percolate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("binary runs")
}

/// `percolate export lammps SCENARIO --out OUT`.
fn export(scenario: &Path, out: &Path) -> Output {
    percolate(&[
        "export",
        "lammps",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-lammps-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The words of the deck line that starts with `head` (one such line expected).
fn line<'a>(deck: &'a str, head: &str) -> Vec<&'a str> {
    let lines: Vec<&str> = deck.lines().filter(|l| l.starts_with(head)).collect();
    assert_eq!(lines.len(), 1, "one line `{head}` in\n{deck}");
    lines[0].split_whitespace().collect()
}

/// The number after `key` in `words`.
fn after(words: &[&str], key: &str, nth: usize) -> f64 {
    let at = words
        .iter()
        .position(|w| *w == key)
        .unwrap_or_else(|| panic!("{key} in {words:?}"));
    words[at + nth]
        .parse()
        .unwrap_or_else(|_| panic!("number after {key} in {words:?}"))
}

/// Relative agreement: the deck and this test compute the same formula in another order.
#[track_caller]
fn close(deck: f64, expected: f64, what: &str) {
    let rel = ((deck - expected) / expected).abs();
    assert!(
        rel < 1e-12,
        "{what}: deck {deck}, expected {expected} (rel {rel:.1e})"
    );
}

/// `2 ∫₀¹ dx/√(1 − x^{5/2})`, by Simpson's rule after x = 1 − u² (smooth integrand), for the
/// Hertz contact time `t_c = 2 (δ_max/v0) ∫…` (docs/physics.md §8).
fn hertz_time_integral() -> f64 {
    let f = |u: f64| {
        if u == 0.0 {
            // 2u/√(1 − (1 − u²)^{5/2}) → 2/√(5/2) as u → 0.
            2.0 / 2.5f64.sqrt()
        } else {
            2.0 * u / (1.0 - (1.0 - u * u).powf(2.5)).sqrt()
        }
    };
    let n = 20_000;
    let h = 1.0 / n as f64;
    let mut s = f(0.0) + f(1.0);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    2.0 * s * h / 3.0
}

#[test]
fn pair_deck_carries_every_parameter_of_the_scene() {
    let out_dir = temp_dir("pair");
    let out = export(Path::new("tests/lammps/two-particle.scn"), &out_dir);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for p in 0..4 {
        assert!(out_dir.join(format!("p{p}.lammps")).is_file());
        assert!(out_dir.join(format!("p{p}.json")).is_file());
    }

    // Sweep point 2 of tests/lammps/two-particle.scn: (Bo, e_n, mu) = (8, 0.2, 0.02).
    let (bo, e_n, mu): (f64, f64, f64) = (8.0, 0.2, 0.02);
    let (d_l, rho, g): (f64, f64, f64) = (4e-3, 2500.0, 9.8);
    let d_f = d_l / 7.0;
    let exp = Expected::glass(d_l, d_f, bo, e_n);
    let (reach, dt) = (exp.reach, exp.dt);
    // until = 40 t_g.
    let steps = (40.0 * exp.t_g / dt).ceil();
    // §10: released `drop` above the first contact point, `offset` off the axis.
    let (offset, drop) = (0.5 * d_l, 0.25 * d_f);
    let z0 = (reach * reach - offset * offset).sqrt() + drop;

    let deck = std::fs::read_to_string(out_dir.join("p2.lammps")).unwrap();
    assert_eq!(line(&deck, "units")[1], "si");
    assert_eq!(line(&deck, "atom_style")[1], "sphere");
    let target = line(&deck, "create_atoms    2");
    assert_eq!(&target[3..6], ["0", "0", "0"], "{target:?}");
    let fine = line(&deck, "create_atoms    1");
    close(fine[3].parse().unwrap(), offset, "fine x");
    assert_eq!(fine[4].parse::<f64>().unwrap(), 0.0);
    close(fine[5].parse().unwrap(), z0, "fine z");
    close(
        after(
            &line(&deck, "set             type 1 diameter"),
            "diameter",
            1,
        ),
        d_f,
        "d_f",
    );
    close(
        after(
            &line(&deck, "set             type 2 diameter"),
            "diameter",
            1,
        ),
        d_l,
        "d_l",
    );
    close(
        after(&line(&deck, "set             type 1 density"), "density", 1),
        rho,
        "ρ_f",
    );
    close(
        after(&line(&deck, "set             type 2 density"), "density", 1),
        rho,
        "ρ_l",
    );

    assert_dmt_contact(&deck, &exp, mu);

    assert_eq!(
        line(&deck, "fix             freeze")[2..4],
        ["target", "freeze"]
    );
    let gravity = line(&deck, "fix             gravity");
    close(gravity[4].parse().unwrap(), g, "g");
    assert_eq!(&gravity[5..9], ["vector", "0", "0", "-1"]);
    assert_eq!(
        line(&deck, "fix             integrate")[2..4],
        ["fine", "nve/sphere"]
    );
    let timestep: f64 = line(&deck, "timestep")[1].parse().unwrap();
    // The integral by Simpson's rule is good to ~1e-10; the deck takes t_c from the scene.
    assert!(
        ((timestep - dt) / dt).abs() < 1e-8,
        "dt {timestep} against {dt}"
    );
    let run: f64 = line(&deck, "run")[1].parse().unwrap();
    assert!((run - steps).abs() <= 1.0, "run {run} against {steps}");
    assert!(deck.contains("file p2-trajectory.txt"), "{deck}");

    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("p2.json")).unwrap()).unwrap();
    close(meta["reach_m"].as_f64().unwrap(), reach, "reach");
    close(
        meta["separation_m"].as_f64().unwrap(),
        reach,
        "DMT separation",
    );
    assert_eq!(meta["dt_s"].as_f64().unwrap(), timestep);
    assert_eq!(meta["swept"]["mu"], "0.02");
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// A small pair scene with `contact` lines as given.
fn scene(dir: &Path, name: &str, contact: &str, integrator: &str) -> PathBuf {
    let path = dir.join(format!("{name}.scn"));
    std::fs::write(
        &path,
        format!(
            "name = \"{name}\"\n\
             material glass {{ density = 2500 kg/m^3  young = 1e7 Pa  poisson = 0.17 }}\n\
             material steel {{ density = 7800 kg/m^3  young = 2e8 Pa  poisson = 0.3 }}\n\
             particle large {{ material = steel  diameter = 4 mm }}\n\
             particle fine  {{ material = glass  diameter = d_l / 7 }}\n\
             contact fine large {{\n{contact}\n}}\n\
             pair {{ target = large  projectile = fine  drop = 0.25 d_f  offset = 0.5 d_l  until = 2 t_g  dt = 0.1 t_c {integrator} }}\n\
             measure outcome\n"
        ),
    )
    .unwrap();
    path
}

#[test]
fn hertz_uses_lammps_own_restitution_damping_and_mixes_unequal_materials() {
    let dir = temp_dir("hertz");
    let file = scene(
        &dir,
        "hertz",
        "  normal = hertz\n  damping = restitution(0.6)",
        "integrator = standard",
    );
    let out_dir = dir.join("out");
    let out = export(&file, &out_dir);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        !text(&out.stderr).contains("warning"),
        "{}",
        text(&out.stderr)
    );
    let deck = std::fs::read_to_string(out_dir.join("p0.lammps")).unwrap();
    assert_eq!(line(&deck, "pair_style")[1..], ["hybrid", "granular"]);
    let granular = line(&deck, "pair_coeff      1 2");
    // One (E, ν) that LAMMPS mixes, as for two spheres of it, into the pair's E_eff and G_eff.
    let (e, nu) = (
        after(&granular, "hertz/material", 1),
        after(&granular, "hertz/material", 3),
    );
    let e_eff = 1.0 / ((1.0 - 0.17f64.powi(2)) / 1e7 + (1.0 - 0.3f64.powi(2)) / 2e8);
    let g_eff = 1.0 / (2.0 * (2.0 - 0.17) * 1.17 / 1e7 + 2.0 * (2.0 - 0.3) * 1.3 / 2e8);
    close(e / (2.0 * (1.0 - nu * nu)), e_eff, "mixed E_eff");
    close(e / (4.0 * (2.0 - nu) * (1.0 + nu)), g_eff, "mixed G_eff");
    assert_eq!(after(&granular, "hertz/material", 2), 0.6, "e_n");
    assert_eq!(
        granular[granular.iter().position(|w| *w == "damping").unwrap() + 1],
        "coeff_restitution"
    );
    // Frictionless: LAMMPS needs a tangential model; this one has no force.
    assert!(
        granular.ends_with(&["tangential", "linear_nohistory", "0", "0"]),
        "{granular:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The dashpot from the net force is LAMMPS's own `coeff_restitution` with Hertz (the same
/// law as `restitution`, docs/physics.md §3.2); with DMT stock LAMMPS has none, so it is
/// refused at the `damping` key with the valid form.
#[test]
fn the_net_force_dashpot_is_coeff_restitution_with_hertz_and_refused_with_dmt() {
    let dir = temp_dir("net");
    let file = scene(
        &dir,
        "net_hertz",
        "  normal = hertz\n  damping = restitution_net(0.6)",
        "integrator = standard",
    );
    let out_dir = dir.join("out");
    let out = export(&file, &out_dir);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let deck = std::fs::read_to_string(out_dir.join("p0.lammps")).unwrap();
    let granular = line(&deck, "pair_coeff      1 2");
    assert_eq!(after(&granular, "hertz/material", 2), 0.6, "e_n");
    assert_eq!(
        granular[granular.iter().position(|w| *w == "damping").unwrap() + 1],
        "coeff_restitution"
    );
    let file = scene(
        &dir,
        "net_dmt",
        "  normal = dmt(bond = 4)\n  damping = restitution_net(0.8)",
        "integrator = standard",
    );
    let refused = dir.join("refused");
    let out = export(&file, &refused);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains(
            "net_dmt.scn:8:3: error: stock LAMMPS has no dashpot built from the net cohesive force"
        ) && stderr
            .contains("help: valid for LAMMPS: `damping = restitution(0.8)`, or `normal = hertz`"),
        "{stderr}"
    );
    assert!(!refused.exists(), "nothing written for a refused scene");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn another_integrator_is_exported_with_a_warning() {
    let dir = temp_dir("warn");
    let file = scene(
        &dir,
        "adaptive",
        "  normal = dmt(bond = 4)\n  damping = restitution(0.8)",
        "",
    );
    let out = export(&file, &dir.join("out"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("warning: the deck integrates with LAMMPS's velocity Verlet")
            && stderr.contains("this scene uses `adaptive`"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn what_stock_lammps_cannot_run_is_refused_with_place_and_a_valid_form() {
    let dir = temp_dir("refuse");
    let out_dir = dir.join("out");
    let out = export(Path::new("scenarios/two-particle.scn"), &out_dir);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("scenarios/two-particle.scn:19:3: error: stock LAMMPS `rolling sds` takes a constant stiffness and damping")
            && stderr.contains("help: valid for LAMMPS: `rolling = sds(friction = 0.5, stiffness = 100 N/m, damping = 3.5722e-3 N*s/m)`"),
        "{stderr}"
    );
    assert!(
        stderr.contains("scenarios/two-particle.scn:20:3: error: stock LAMMPS `twisting marshall` has the spring 0.5·8G_eff·a²")
            && stderr.contains("help: valid for LAMMPS: `twisting = marshall(lammps_stiffness = true)`"),
        "{stderr}"
    );
    assert!(!out_dir.exists(), "nothing written for a refused scene");

    let out = export(Path::new("scenarios/quickstart.scn"), &out_dir);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("scenarios/quickstart.scn:33:1: error: the LAMMPS deck integrates with LAMMPS's velocity Verlet")
            && stderr.contains("scenarios/quickstart.scn:23:3: error: stock LAMMPS `rolling sds` takes a constant"),
        "{stderr}"
    );
    let out = export(Path::new("scenarios/critical-velocity.scn"), &out_dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr)
            .contains("error: a `collision` experiment is the 1-D normal-collision equation"),
        "{}",
        text(&out.stderr)
    );

    let file = scene(
        &dir,
        "constant",
        "  normal = jkr(bond = 4)\n  damping = restitution(0.8)\n  tangential = mindlin(friction = 0.1, damping = 1)\n  rolling = constant(friction = 0.5)",
        "integrator = standard",
    );
    let out = export(&file, &out_dir);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains(
            "constant.scn:9:3: error: stock LAMMPS cannot give a tangential dashpot (damping = 1)"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains(
            "constant.scn:10:3: error: stock LAMMPS has no constant-torque rolling model"
        ),
        "{stderr}"
    );
    assert!(!out_dir.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_percolate_did_not_write_is_left_alone() {
    let dir = temp_dir("folder");
    let out_dir = dir.join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    std::fs::write(out_dir.join("notes.txt"), "mine").unwrap();
    let args = [
        "export",
        "lammps",
        "tests/lammps/two-particle.scn",
        "--out",
        out_dir.to_str().unwrap(),
    ];
    let out = percolate(&args);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("is a folder that percolate did not write"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(out_dir.join("notes.txt")).unwrap(),
        "mine"
    );
    // Its own earlier export is replaced as a whole.
    std::fs::remove_dir_all(&out_dir).unwrap();
    assert!(percolate(&args).status.success());
    assert!(percolate(&args).status.success());
    assert!(out_dir.join("p3.lammps").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The contact of the anchor points with LAMMPS's constant rolling coefficients and twisting
/// spring (tests/lammps/percolation-tiny.scn), computed here from the file's inputs.
struct Expected {
    young: f64,
    poisson: f64,
    d_f: f64,
    reach: f64,
    /// σ of `dmt` (§2.3).
    sigma: f64,
    /// γ of `dpd/ext/tstat` (§3.1 with m_f, then `γ (δ/r_c)^{1/4} = C δ^{1/4}`).
    gamma: f64,
    /// 0.1 t_c (§14.1).
    dt: f64,
    t_g: f64,
}

impl Expected {
    fn glass(d_l: f64, d_f: f64, bo: f64, e_n: f64) -> Self {
        let (rho, young, poisson, g): (f64, f64, f64, f64) = (2500.0, 1e7, 0.17, 9.8);
        let (r_l, r_f) = (d_l / 2.0, d_f / 2.0);
        let reach = r_l + r_f;
        let r_eff = r_l * r_f / reach;
        let m_f = rho * PI / 6.0 * d_f.powi(3);
        let e_eff = young / (2.0 * (1.0 - poisson * poisson));
        let k_hertz = 4.0 / 3.0 * e_eff * r_eff.sqrt();
        let ln_e = f64::ln(e_n);
        let c = 2.0 * (5.0f64 / 6.0).sqrt() * (-ln_e) / (PI * PI + ln_e * ln_e).sqrt()
            * (2.0 * e_eff * r_eff.sqrt() * m_f).sqrt();
        let v_g = (g * d_l).sqrt();
        let delta_max = (5.0 * m_f * v_g * v_g / (4.0 * k_hertz)).powf(0.4);
        Expected {
            young,
            poisson,
            d_f,
            reach,
            sigma: bo * m_f * g / (4.0 * PI * r_eff),
            gamma: c * reach.powf(0.25),
            dt: 0.1 * hertz_time_integral() * delta_max / v_g,
            t_g: (d_l / g).sqrt(),
        }
    }
}

/// The DMT contact with the overlaid dashpot, Mindlin friction `mu`, LAMMPS's constant rolling
/// coefficients and twisting spring, as `exp` computes it: the pair and percolation decks take
/// them from the same mapping.
fn assert_dmt_contact(deck: &str, exp: &Expected, mu: f64) {
    let style = line(deck, "pair_style");
    assert_eq!(
        &style[1..5],
        ["hybrid/overlay", "granular", "dpd/ext/tstat", "0"],
        "{style:?}"
    );
    assert_eq!(style[5], "0", "zero temperature: no random force");
    close(style[6].parse().unwrap(), exp.reach, "dpd cutoff");
    let granular = line(deck, "pair_coeff      1 2 granular");
    close(after(&granular, "dmt", 1), exp.young, "E");
    assert_eq!(
        after(&granular, "dmt", 2),
        0.0,
        "no granular normal damping"
    );
    close(after(&granular, "dmt", 3), exp.poisson, "ν");
    close(after(&granular, "dmt", 4), exp.sigma, "σ");
    assert_eq!(
        granular[granular.iter().position(|w| *w == "damping").unwrap() + 1],
        "velocity"
    );
    assert_eq!(
        granular[granular.iter().position(|w| *w == "mindlin").unwrap() + 1],
        "NULL"
    );
    assert_eq!(after(&granular, "mindlin", 2), 0.0, "x_γt");
    close(after(&granular, "mindlin", 3), mu, "μ");
    close(after(&granular, "sds", 1), 100.0, "k_r");
    close(after(&granular, "sds", 2), 3.5722e-3, "γ_r");
    close(after(&granular, "sds", 3), 0.5, "μ_r");
    assert!(
        granular.ends_with(&["twisting", "marshall"]),
        "{granular:?}"
    );
    let dashpot = line(deck, "pair_coeff      1 2 dpd/ext/tstat");
    close(dashpot[4].parse().unwrap(), exp.gamma, "γ of the dashpot");
    assert_eq!(
        dashpot[5].parse::<f64>().unwrap(),
        0.0,
        "no perpendicular drag"
    );
    assert_eq!(
        dashpot[6].parse::<f64>().unwrap(),
        0.125,
        "w^{{2s}} = (δ/r_c)^{{1/4}}"
    );
    assert_eq!(dashpot[7].parse::<f64>().unwrap(), 0.0);
    close(dashpot[8].parse().unwrap(), exp.reach, "dashpot cutoff");
    assert_eq!(line(deck, "pair_coeff      1 1")[3], "none");
    assert_eq!(line(deck, "pair_coeff      2 2")[3], "none");
}

/// The bed percolate's own run published (`bed.parquet`): centres and diameters, m.
fn published_bed(run: &Path) -> Vec<[f64; 4]> {
    let t = percolate::tables::read_parquet(&run.join("bed.parquet")).unwrap();
    let col = |name: &str| percolate::report::context::numbers(&t, name).unwrap();
    let (x, y, z, d) = (col("x_m"), col("y_m"), col("z_m"), col("diameter_m"));
    (0..x.len()).map(|i| [x[i], y[i], z[i], d[i]]).collect()
}

#[test]
fn percolation_deck_holds_percolate_bed_release_points_and_coefficients() {
    let dir = temp_dir("percolation");
    let scenario = Path::new("tests/lammps/percolation-tiny.scn");
    let out_dir = dir.join("decks");
    let out = export(scenario, &out_dir);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let run_dir = dir.join("run");
    let run = percolate(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        run_dir.to_str().unwrap(),
        "--cache",
        dir.join("cache").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));

    // The data file's spheres are the bed percolate ran on, to the bit (shortest round-trip
    // text both ways), in its order (LAMMPS id = index + 1).
    let bed = published_bed(&run_dir);
    let data = std::fs::read_to_string(out_dir.join("p0-bed.data")).unwrap();
    let (head, atoms) = data.split_once("Atoms # sphere").unwrap();
    assert!(head.contains(&format!("\n{} atoms\n", bed.len())), "{head}");
    assert!(head.contains("\n2 atom types\n"), "{head}");
    assert!(
        head.contains("\n0 0.016 xlo xhi\n0 0.016 ylo yhi\n"),
        "{head}"
    );
    let rows: Vec<Vec<f64>> = atoms
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), bed.len());
    for (i, (row, sphere)) in rows.iter().zip(&bed).enumerate() {
        assert_eq!(row[0], (i + 1) as f64);
        assert_eq!(row[1], 1.0, "bed spheres are type 1");
        assert_eq!(row[2], sphere[3], "diameter of sphere {i}");
        assert_eq!(row[3], 2500.0, "density of sphere {i}");
        assert_eq!(&row[4..7], &sphere[..3], "centre of sphere {i}");
    }

    // The fines: percolate's release points (the engine's stream of seed 7, on the plane
    // d_f + d_l above the highest centre), at rest, ids after the bed's.
    let d_l = 4e-3;
    let exp = Expected::glass(d_l, d_l / 7.0, 8.0, 0.8);
    let highest = bed.iter().map(|s| s[2]).fold(f64::NEG_INFINITY, f64::max);
    let z_release = highest + exp.d_f + d_l;
    let deck = std::fs::read_to_string(out_dir.join("p0.lammps")).unwrap();
    let fines: Vec<Vec<f64>> = deck
        .lines()
        .filter(|l| l.starts_with("create_atoms    2 single"))
        .map(|l| {
            l.split_whitespace()
                .skip(3)
                .take(3)
                .map(|w| w.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(fines.len(), 16);
    for (i, f) in fines.iter().enumerate() {
        let p = percolate::engine::percolation::release_position(
            7,
            i as u32,
            [0.016, 0.016],
            z_release,
        );
        assert_eq!(f.as_slice(), &[p.x, p.y, p.z], "release point of fine {i}");
    }
    // …and the engine's own record of the release height agrees.
    let fines_table = percolate::tables::read_parquet(&run_dir.join("fines.parquet")).unwrap();
    let top = bed
        .iter()
        .map(|s| s[2] + 0.5 * s[3])
        .fold(f64::NEG_INFINITY, f64::max);
    let bottom = bed
        .iter()
        .map(|s| s[2] - 0.5 * s[3])
        .fold(f64::INFINITY, f64::min);
    for z in percolate::report::context::numbers(&fines_table, "z_release_dl").unwrap() {
        close(z * d_l + top, z_release, "engine's release height");
    }
    assert!(deck.contains("read_data       p0-bed.data\n"));
    assert!(
        !deck.lines().any(|l| l.starts_with("velocity")),
        "fines start at rest: no velocity command"
    );

    // Periodic in x and y, open in z; fines and bed spheres never meet their own kind; the
    // bed is frozen and not integrated; gravity and velocity Verlet on the fines.
    assert_eq!(line(&deck, "boundary")[1..], ["p", "p", "m"]);
    let excluded: Vec<&str> = deck
        .lines()
        .filter(|l| l.starts_with("neigh_modify    exclude"))
        .collect();
    assert_eq!(
        excluded,
        [
            "neigh_modify    exclude type 1 1",
            "neigh_modify    exclude type 2 2"
        ]
    );
    assert_eq!(
        line(&deck, "fix             freeze")[2..4],
        ["bed", "freeze"]
    );
    assert_eq!(
        line(&deck, "fix             integrate")[2..4],
        ["fine", "nve/sphere"]
    );
    let gravity = line(&deck, "fix             gravity");
    assert_eq!(gravity[2], "fine");
    close(gravity[4].parse().unwrap(), 9.8, "g");
    close(
        after(
            &line(&deck, "set             type 2 diameter"),
            "diameter",
            1,
        ),
        exp.d_f,
        "d_f",
    );
    let timestep: f64 = line(&deck, "timestep")[1].parse().unwrap();
    // The integral by Simpson's rule is good to ~1e-10; the deck takes t_c from the scene.
    assert!(
        ((timestep - exp.dt) / exp.dt).abs() < 1e-8,
        "dt {timestep} against {}",
        exp.dt
    );
    let steps = (20.0 * exp.t_g / timestep).ceil();
    let run_line = line(&deck, "run");
    assert_eq!(run_line[2], "upto");
    assert_eq!(run_line[1].parse::<f64>().unwrap(), steps);

    // The same coefficient mapping as the pair deck: DMT with the overlaid dashpot.
    assert_dmt_contact(&deck, &exp, 0.1);

    // Exits: a region below the bed bottom, emptied by fix evaporate; the sidecar has what a
    // reader needs.
    let region = line(&deck, "region          below");
    assert_eq!(region[8].parse::<f64>().unwrap(), bottom);
    assert_eq!(line(&deck, "fix             exits")[3], "evaporate");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("p0.json")).unwrap()).unwrap();
    assert_eq!(meta["bed_bottom_m"].as_f64().unwrap(), bottom);
    assert_eq!(meta["bed_top_m"].as_f64().unwrap(), top);
    assert_eq!(meta["dt_s"].as_f64().unwrap(), timestep);
    assert_eq!(meta["steps"].as_f64().unwrap(), steps);
    assert_eq!(meta["z0_dl"].as_f64().unwrap(), -2.0);
    assert_eq!(
        meta["fine_id_offset"].as_u64().unwrap(),
        bed.len() as u64 + 1
    );
    close(
        meta["rest_radius_m"].as_f64().unwrap(),
        0.01 * exp.d_f,
        "rest radius",
    );
    let window = (exp.t_g / timestep).ceil();
    assert_eq!(meta["window_steps"].as_f64().unwrap(), window);
    assert_eq!(meta["window_start_step"].as_f64().unwrap(), steps - window);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn percolation_scenes_lammps_cannot_run_are_refused_before_any_bed_is_built() {
    let dir = temp_dir("refuse-percolation");
    let out_dir = dir.join("out");
    // The study's anchors: the synchronized scheme, the contact-dependent rolling spring, the
    // Marshall-consistent twisting spring.
    let out = export(
        Path::new("scenarios/paper/anchors-replicated.scn"),
        &out_dir,
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    for expected in [
        "anchors-replicated.scn:18:3: error: stock LAMMPS `rolling sds` takes a constant stiffness and damping",
        "anchors-replicated.scn:19:3: error: stock LAMMPS `twisting marshall` has the spring",
        "anchors-replicated.scn:32:3: error: the LAMMPS deck integrates with LAMMPS's velocity Verlet (`fix nve/sphere`) at the scene's dt, which is percolate's `integrator = standard`; stock LAMMPS has no `synchronized` scheme",
        "help: valid for LAMMPS: `integrator = standard` in the `percolation` block",
    ] {
        assert!(stderr.contains(expected), "{expected}\nin\n{stderr}");
    }
    assert!(!out_dir.exists(), "nothing written for a refused scene");

    // A moving bed, and the default (adaptive) integrator, which the block does not name.
    let source = std::fs::read_to_string(repo().join("tests/lammps/percolation-tiny.scn"))
        .unwrap()
        .replace(
            "  solid_fraction = 0.6\n",
            "  solid_fraction = 0.6\n  motion = vibration(amplitude = 0.1 mm, frequency = 50 Hz, direction = z)\n",
        )
        .replace("  integrator = standard\n", "");
    let file = dir.join("vibrated.scn");
    std::fs::write(&file, source).unwrap();
    let out = export(&file, &out_dir);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("vibrated.scn:30:3: error: the LAMMPS deck holds the bed still (`fix freeze`); a moving bed (§16) is not exported"),
        "{stderr}"
    );
    assert!(
        stderr.contains(
            "vibrated.scn:33:1: error: the LAMMPS deck integrates with LAMMPS's velocity Verlet"
        ) && stderr.contains("no `adaptive` scheme"),
        "{stderr}"
    );
    assert!(!out_dir.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
