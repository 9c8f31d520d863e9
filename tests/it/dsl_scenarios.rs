//! Every reference scenario loads without diagnostics, with the right sweep points and
//! resolved values.

use percolate::dsl;
use percolate::scene::*;
use std::path::Path;

fn load(name: &str) -> Scenario {
    let path = Path::new("scenarios").join(format!("{name}.scn"));
    dsl::load_file(&path, &[]).unwrap_or_else(|d| panic!("{name}:\n{d}"))
}

fn var<'a>(s: &'a Scene, name: &str) -> &'a VariableValue {
    &s.variables.iter().find(|v| v.name == name).unwrap().value
}

/// σ per unit DMT Bond number for the baseline, docs/physics.md §2.3: 7.619048e-4 J/m² (7 digits).
const SIGMA_PER_BO: f64 = 7.619048e-4;

fn close(a: f64, b: f64, rel: f64) -> bool {
    ((a - b) / b).abs() <= rel
}

#[test]
fn every_reference_scenario_loads() {
    for entry in std::fs::read_dir("scenarios").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "scn") {
            let s =
                dsl::load_file(&path, &[]).unwrap_or_else(|d| panic!("{}:\n{d}", path.display()));
            assert!(!s.points.is_empty());
        }
    }
}

/// The reference scenarios (which must parse, check and run unchanged) and the reference
/// tables the physics tests read, pinned by blake3: they are copies of the study team's
/// reference set, and an edit to one of them must be deliberate (update the pin and say why).
const PINNED: &[(&str, &str)] = &[
    (
        "scenarios/bond-friction.scn",
        "17dcc111c3a8d99cc3bf0b1c3080f35a09d483db143ff9d97d0f5784e6004dc5",
    ),
    (
        "scenarios/collision-model.scn",
        "b11232bb5dcab1a5365c96c1f0f179c725c46ef91461d3f9548dab855a249a90",
    ),
    (
        "scenarios/contact-laws.scn",
        "d585e7dd0e28106e9cda5070be9f4f73ae624780c1001a8d61397c466ac7ed5d",
    ),
    (
        "scenarios/critical-velocity.scn",
        "302e030186c6ae10db5d85a86a368eb5006969cdb382ba0f44c801eb4f4269c5",
    ),
    (
        "scenarios/dmt-vs-jkr.scn",
        "4fd10e37e5bd5220b6f8d9f0f5a4c2ad22a23b78a06f679ca2ca665e2240edd0",
    ),
    (
        "scenarios/quickstart.scn",
        "45907f751f2a38884807e47daff04aefdf41341461cffeb02ab857a0784eb79b",
    ),
    (
        "scenarios/stiffness.scn",
        "40506f62e0f9dbf75a07dfc4c6f841d173dd276e8747a7c13315d7d508ac7db1",
    ),
    (
        "scenarios/two-particle.scn",
        "82328fea2e7dbbea8b00ec89e0d8e27866e7dddbf8a6f39a2ff62a2c8c61ad2a",
    ),
    (
        "tests/reference/README.md",
        "308ddec3c0659c13193ee7ad08ae6f858fe05a492335fbc9bc21a092968aca6d",
    ),
    (
        "tests/reference/e_eff_vs_v0_en0.8_E1e7.csv",
        "a38d870562e245b298a02caef5522a9feefe7a1b4561ae06a9f03674746d4836",
    ),
    (
        "tests/reference/hertz_collision_duration_v0.15.csv",
        "7d8a3d33577be2fd8d3351f142c82ae6d71872a7f553384ab2663146e413558a",
    ),
    (
        "tests/reference/v_cr_scaling_prefactor.csv",
        "3a63562a8f8d02a4b7edf449151a940e4c6552952d999ae7f7b8583da32ebf86",
    ),
    (
        "tests/reference/v_cr_vs_Bo_E_en0.8.csv",
        "8aeb7bf7ae97912e06d9b49803bf868ac92e2c6ad24ebb46cf13b803e1cb9907",
    ),
    (
        "tests/reference/v_cr_vs_Bo_en_E1e7.csv",
        "b9676b2d164e9f089dd80007a3c8057c7f1f400da990fb00faa40689be3e5bf6",
    ),
];

#[test]
fn reference_files_are_unchanged() {
    for (path, pinned) in PINNED {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(
            blake3::hash(&bytes).to_hex().as_str(),
            *pinned,
            "{path} differs from the reference copy it was taken from"
        );
    }
}

#[test]
fn point_counts() {
    for (name, n) in [
        ("critical-velocity", 21),
        ("two-particle", 4),
        ("bond-friction", 63),
        ("dmt-vs-jkr", 12),
        ("contact-laws", 3),
        ("stiffness", 25),
        ("collision-model", 21),
        ("quickstart", 1),
    ] {
        let s = load(name);
        assert_eq!(s.points.len(), n, "{name}");
        for (i, p) in s.points.iter().enumerate() {
            assert_eq!(p.point, i);
        }
    }
}

#[test]
fn quickstart_resolved_values() {
    let s = load("quickstart");
    assert_eq!(s.name, "quickstart");
    assert_eq!(s.seed, 1);
    assert_eq!(s.lets, ["Bo", "mu"]);
    let p = &s.points[0];
    let Some(BedSpec::Generate {
        box_size,
        solid_fraction,
    }) = &p.bed
    else {
        panic!()
    };
    // [8, 8, 16] * 4 mm: exact up to the rounding of 4e-3 * 8.
    for (a, b) in box_size.iter().zip([0.032, 0.032, 0.064]) {
        assert!(close(*a, b, 1e-15), "{a} vs {b}");
    }
    assert_eq!(*solid_fraction, 0.6);
    assert!((p.scales.d_f - 4e-3 / 7.0).abs() < 1e-18);
    assert_eq!(p.scales.g, 9.8);
    // t_c ≈ 9.6e-5 s for the baseline (docs/physics.md §14.1, a rounded value: 2% here), and
    // exactly 3.2181 (m_f²/(K² v_g))^{1/5} from the §1 table's 7-digit m_f, K and v_g (1e-5).
    assert!(close(p.scales.t_c, 9.6e-5, 0.02), "{}", p.scales.t_c);
    let t_c = 3.218065 * (2.442443e-7f64.powi(2) / (1.085462e5f64.powi(2) * 0.197990)).powf(0.2);
    assert!(close(p.scales.t_c, t_c, 1e-5), "{} vs {t_c}", p.scales.t_c);
    let Experiment::Percolation {
        count,
        dt,
        until,
        release,
        integrator,
    } = p.experiment
    else {
        panic!()
    };
    assert_eq!(count, 1000);
    assert!(close(dt, 0.1 * p.scales.t_c, 1e-15));
    assert!(close(until, 500.0 * (4e-3f64 / 9.8).sqrt(), 1e-15));
    assert!(close(release, 4e-3 + 4e-3 / 7.0, 1e-15));
    assert_eq!(
        integrator,
        Integrator::Adaptive {
            tolerance: Integrator::DEFAULT_TOLERANCE
        }
    );
    let NormalSpec::Dmt { surface_energy } = p.contact.normal else {
        panic!()
    };
    assert!(
        close(surface_energy, 8.0 * SIGMA_PER_BO, 1e-6),
        "{surface_energy}"
    );
    assert_eq!(
        p.contact.damping,
        Some(DampingSpec::Restitution { restitution: 0.8 })
    );
    assert_eq!(
        p.contact.tangential,
        Some(TangentialSpec::Mindlin {
            friction: 0.1,
            damping: 0.0
        })
    );
    assert_eq!(
        p.contact.rolling,
        Some(RollingSpec::Sds {
            friction: 0.5,
            stiffness: None,
            damping: None
        })
    );
    assert_eq!(
        p.contact.twisting,
        Some(TwistingSpec::Marshall {
            lammps_stiffness: false
        })
    );
    assert_eq!(p.large.young, 1e7);
    assert_eq!(
        p.measures,
        [
            Measure::new(
                "trap_depth",
                vec![
                    ("below", Param::Number(-2.0 * 4e-3)),
                    ("bins", Param::Count(40))
                ]
            ),
            Measure::new("collisions", Vec::new()),
            Measure::new("contact_fraction", Vec::new()),
        ]
    );
    assert_eq!(*var(p, "Bo"), VariableValue::Number(8.0));
    // The embedded default is the same text.
    assert_eq!(dsl::QUICKSTART, s.source);
}

#[test]
fn two_particle_is_zipped() {
    let s = load("two-particle");
    assert_eq!(s.swept, ["Bo", "e_n", "mu"]);
    let p = &s.points[3];
    assert_eq!(*var(p, "Bo"), VariableValue::Number(3.0));
    assert_eq!(*var(p, "e_n"), VariableValue::Number(0.2));
    assert_eq!(*var(p, "mu"), VariableValue::Number(0.02));
    assert!(p.variables.iter().all(|v| v.swept));
    assert_eq!(
        p.contact.damping,
        Some(DampingSpec::Restitution { restitution: 0.2 })
    );
    // `diameter = d_l / 7` of the fine is resolved lazily.
    assert!((p.fine.diameter - 4e-3 / 7.0).abs() < 1e-18);
    let Experiment::Pair { drop, offset, .. } = p.experiment else {
        panic!()
    };
    assert!(close(drop, 0.25 * 4e-3 / 7.0, 1e-15));
    assert!(close(offset, 2e-3, 1e-15));
}

#[test]
fn dmt_vs_jkr_law_sees_the_points_bond_number() {
    let s = load("dmt-vs-jkr");
    // Bo = [2, 4, …] outer, law inner: point 3 is Bo = 4, jkr.
    let p = &s.points[3];
    assert_eq!(*var(p, "Bo"), VariableValue::Number(4.0));
    assert_eq!(
        *var(p, "law"),
        VariableValue::Text("jkr(bond_dmt = 4)".into())
    );
    let NormalSpec::Jkr { surface_energy } = p.contact.normal else {
        panic!()
    };
    assert!(
        close(surface_energy, 4.0 * SIGMA_PER_BO, 1e-6),
        "{surface_energy}"
    );
    let NormalSpec::Dmt {
        surface_energy: dmt,
    } = s.points[2].contact.normal
    else {
        panic!()
    };
    assert_eq!(dmt, surface_energy);
}

#[test]
fn critical_velocity_speeds_are_logspaced_in_v_g() {
    let s = load("critical-velocity");
    assert_eq!(s.swept, ["Bo", "e_n"]);
    let p = &s.points[4]; // Bo = 1, e_n = 0.6
    assert_eq!(*var(p, "Bo"), VariableValue::Number(1.0));
    assert_eq!(*var(p, "e_n"), VariableValue::Number(0.6));
    let Experiment::Collision { speeds } = &p.experiment else {
        panic!()
    };
    let v_g = (9.8f64 * 4e-3).sqrt();
    assert_eq!(speeds.len(), 40);
    assert!(close(speeds[0], 0.01 * v_g, 1e-15));
    assert!(close(speeds[39], 3.0 * v_g, 1e-15));
    let ratio = (3.0f64 / 0.01).powf(1.0 / 39.0);
    assert!(close(speeds[1] / speeds[0], ratio, 1e-12));
    let keywords: Vec<&str> = p.measures.iter().map(|m| m.keyword()).collect();
    assert_eq!(keywords, ["restitution", "critical_velocity"]);
}

#[test]
fn contact_laws_models_and_force_curve() {
    let s = load("contact-laws");
    let laws: Vec<_> = s.points.iter().map(|p| var(p, "law").clone()).collect();
    assert_eq!(
        laws,
        [
            "hertz",
            "dmt(surface_energy = 0.003)",
            "jkr(surface_energy = 0.003)"
        ]
        .map(|t| VariableValue::Text(t.into()))
    );
    assert_eq!(
        s.points[1].contact.normal,
        NormalSpec::Dmt {
            surface_energy: 0.003
        }
    );
    let measure = &s.points[0].measures[0];
    assert!(measure.is("force_curve"));
    let overlaps = percolate::measure::force_curve::overlaps(measure);
    assert_eq!(overlaps.len(), 241);
    assert!(close(overlaps[0], -0.002 * 4e-3 / 7.0, 1e-15));
    let Experiment::Collision { speeds } = &s.points[0].experiment else {
        panic!()
    };
    assert_eq!(speeds, &[0.15]);
}

#[test]
fn stiffness_sweeps_young_and_t_c_follows() {
    let s = load("stiffness");
    assert_eq!(s.points[0].large.young, 1e6);
    assert_eq!(s.points[24].large.young, 1e8);
    // t_c ∝ K^{-2/5} ∝ E^{-2/5}.
    let r = s.points[0].scales.t_c / s.points[24].scales.t_c;
    assert!(close(r, 100f64.powf(0.4), 1e-12));
}

#[test]
fn overrides_replace_a_let() {
    let path = Path::new("scenarios/quickstart.scn");
    let s = dsl::load_file(path, &["Bo=4".into(), "mu = 2 * 0.1".into()]).unwrap();
    let p = &s.points[0];
    let NormalSpec::Dmt { surface_energy } = p.contact.normal else {
        panic!()
    };
    assert!(close(surface_energy, 4.0 * SIGMA_PER_BO, 1e-6));
    assert_eq!(
        p.contact.tangential,
        Some(TangentialSpec::Mindlin {
            friction: 0.2,
            damping: 0.0
        })
    );
    // A swept variable set on the command line is fixed: its sweep disappears.
    let s = dsl::load_file(
        Path::new("scenarios/critical-velocity.scn"),
        &["Bo=3".into()],
    )
    .unwrap();
    assert_eq!(s.points.len(), 3);
    assert_eq!(*var(&s.points[0], "Bo"), VariableValue::Number(3.0));
}

#[test]
fn overrides_are_checked_like_the_file() {
    let path = Path::new("scenarios/quickstart.scn");
    let err = dsl::load_file(path, &["Boo=4".into()])
        .unwrap_err()
        .render();
    assert_eq!(
        err,
        "--set #1:1:1: error: `--set` of `Boo`, which no `let` defines\n  |\n1 | Boo=4\n  | ^^^\n  = help: did you mean `Bo`?\n"
    );
    let err = dsl::load_file(path, &["mu=1 m".into()])
        .unwrap_err()
        .render();
    // Reported where the value is used.
    assert!(
        err.contains(
            "quickstart.scn:22:35: error: expected a number for `friction`, found a length (m)"
        ),
        "{err}"
    );
    let err = dsl::load_file(path, &["mu=-1".into()])
        .unwrap_err()
        .render();
    assert!(
        err.contains("`friction` must satisfy 0 ≤ friction ≤ 100, found -1"),
        "{err}"
    );
    let err = dsl::load_file(path, &["mu=(1".into()])
        .unwrap_err()
        .render();
    assert!(err.contains("--set #1:1:"), "{err}");
}

#[test]
fn registry_listing_names_every_model_and_measure() {
    let text = dsl::registry::describe();
    for word in [
        "hertz",
        "dmt",
        "jkr",
        "restitution",
        "mindlin",
        "sds",
        "marshall",
        "trap_depth",
        "positions",
        "bond_dmt",
    ] {
        assert!(text.contains(word), "{word}");
    }
}

#[test]
fn bed_from_file_is_hashed_and_missing_file_is_an_error() {
    let dir = std::env::temp_dir().join(format!("percolate-dsl-bed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bed.csv"), "x,y,z\n0,0,0\n").unwrap();
    let source = std::fs::read_to_string("scenarios/quickstart.scn")
        .unwrap()
        .replace("solid_fraction = 0.6", "from = \"bed.csv\"");
    let s = dsl::load_source(&dir.join("q.scn"), &source, &[]).unwrap_or_else(|d| panic!("{d}"));
    let Some(BedSpec::File {
        path, content_hash, ..
    }) = &s.points[0].bed
    else {
        panic!()
    };
    assert_eq!(path, &dir.join("bed.csv"));
    assert_eq!(
        content_hash,
        &blake3::hash(b"x,y,z\n0,0,0\n").to_hex().to_string()
    );
    let err = dsl::load_source(
        &dir.join("q.scn"),
        &source.replace("bed.csv", "nope.csv"),
        &[],
    )
    .unwrap_err();
    assert!(err.render().contains("cannot read bed file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every scenario of the study's set checks as well (the folder `percolate run
/// scenarios/paper/` runs).
#[test]
fn every_paper_scenario_loads() {
    for entry in std::fs::read_dir("scenarios/paper").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "scn") {
            let s =
                dsl::load_file(&path, &[]).unwrap_or_else(|d| panic!("{}:\n{d}", path.display()));
            assert!(!s.points.is_empty());
        }
    }
}

/// Supplementary figure S7 sweeps the dashpot between `restitution(0.8)` and
/// `restitution_net(0.8)` at the four points of the set; its default points are the set's own
/// scenes (here figure S3's default ones, which are figure 6's and 8's), so they share their
/// cache entries.
#[test]
fn damping_variant_default_points_are_the_set_scenes() {
    let s7 = dsl::load_file(Path::new("scenarios/paper/figS7-damping-variant.scn"), &[])
        .unwrap_or_else(|d| panic!("{d}"));
    let s3 = dsl::load_file(
        Path::new("scenarios/paper/figS3-tangential-damping.scn"),
        &[],
    )
    .unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(s7.points.len(), 8);
    let text = |s: &Scene| match var(s, "dashpot") {
        VariableValue::Text(t) => t.clone(),
        other => panic!("{other:?}"),
    };
    let defaults: Vec<&Scene> = s7
        .points
        .iter()
        .filter(|p| text(p) == "restitution(0.8)")
        .collect();
    let variants: Vec<&Scene> = s7
        .points
        .iter()
        .filter(|p| text(p) == "restitution_net(0.8)")
        .collect();
    let shared: Vec<&Scene> = s3
        .points
        .iter()
        .filter(|p| matches!(var(p, "tangential_damping"), VariableValue::Number(x) if *x == 0.0))
        .collect();
    assert_eq!((defaults.len(), variants.len(), shared.len()), (4, 4, 4));
    for (a, b) in defaults.iter().zip(&shared) {
        assert_eq!(a.contact, b.contact);
        assert_eq!(a.experiment, b.experiment);
        assert_eq!(a.bed, b.bed);
        assert_eq!(a.seed, b.seed);
        assert_eq!(a.measures, b.measures);
    }
    for (v, d) in variants.iter().zip(&defaults) {
        assert_eq!(
            v.contact.damping,
            Some(DampingSpec::RestitutionNet { restitution: 0.8 })
        );
        assert_eq!(v.contact.normal, d.contact.normal);
        assert_eq!(v.experiment.integrator(), Some(Integrator::Synchronized));
    }
}
