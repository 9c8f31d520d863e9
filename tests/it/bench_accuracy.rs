//! The scheme table of `percolate bench` (src/bench/schemes.rs): its accuracy numbers agree
//! with direct runs of the engine's kernel against the 1-D reference, the paper's scheme is
//! first order in Δt in the table, and the Parquet/CSV table and the Pareto figure have every
//! (setting, case) row. Nothing here is timed: wall times are only measured.

use glam::DVec3;
use percolate::bench::report::{SCHEMES_CSV, SCHEMES_PARQUET, write_schemes};
use percolate::bench::schemes::{
    ADAPTIVE_TOLERANCES, BASELINE, Case, CaseRow, FIXED_DT_TC, SchemeBench, SchemeSetting,
    case_scene, cases, measure_subset, own_cases, own_scene, scheme_settings,
};
use percolate::bench::{default_scene, pareto::PARETO_FIGURE};
use percolate::engine::fine::{ActiveContacts, FineState};
use percolate::engine::integrator::{StepParams, initial_forces, step};
use percolate::physics::collision::NormalCollision;
use percolate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use percolate::physics::params::PairConstants;
use percolate::scene::{Integrator, NormalSpec, Scene};

fn quiet(_: &str) {}

/// The table over every setting and case, untimed (≈ 1 s).
fn full_table() -> SchemeBench {
    measure_subset(&default_scene(), &scheme_settings(), &cases(), 0.0, &quiet)
}

/// A head-on drop driven here step by step, independently of the bench's harness: the fine
/// starts `(1 + phase)` steps of free fall above touch, falling so that it touches at `v0`;
/// e_eff is the speed when the contact ends, carried back to δ = 0 by the exact free-flight
/// energy (Hertz/DMT separate at δ = 0, so the carry is over less than one step).
struct Drop {
    scene: Scene,
    integrator: Integrator,
    dt: f64,
    v0: f64,
    phase: f64,
}

impl ContactVisitor for Drop {
    type Output = f64;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> f64 {
        let g = self.scene.scales.g;
        let mut p = StepParams::for_scene(&self.scene, self.dt, self.integrator);
        p.cap_margin = None;
        p.impact_steps = percolate::engine::calibrate::impact_steps(&law, &self.scene, &p);
        let reach = p.fine_radius + p.sphere_radius;
        let t = (1.0 + self.phase) * self.dt;
        let u = self.v0 - g * t;
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach + u * t + 0.5 * g * t * t));
        fine.velocity = DVec3::new(0.0, 0.0, -u);
        let mut contacts = ActiveContacts::<L::History>::new();
        let sphere = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
        initial_forces(&law, &mut fine, &mut contacts, sphere, &p);
        let mut touched = false;
        for _ in 0..100_000 {
            let e = step(&law, &mut fine, &mut contacts, sphere, &p);
            touched |= e.new_contacts > 0 || e.contacts_after > 0;
            if touched && e.contacts_after == 0 {
                let v = fine.velocity.z;
                let lift = fine.position.z - reach;
                return (v * v + 2.0 * g * lift).sqrt() / self.v0;
            }
        }
        panic!("the fine did not separate")
    }
}

/// The table's synchronized Δt = 0.1 t_c error at Bo 0, e_n 0.8, v_g is the mean over 16
/// onset phases of direct kernel runs minus the 1-D solution with the weight pressing the
/// fine in (solved here again from `NormalCollision`), and is the size the issue measured.
#[test]
fn synchronized_head_on_error_matches_a_direct_engine_run() {
    let base = default_scene();
    let case = Case::HeadOn {
        bond: 0.0,
        e_n: 0.8,
        v_vg: 1.0,
    };
    let setting = SchemeSetting {
        integrator: Integrator::Synchronized,
        dt_tc: 0.1,
    };
    let table = measure_subset(&base, &[setting], &[case], 0.0, &quiet);
    let row = table.row(0, 0);

    let s = case_scene(&base, 0.0, 0.8);
    assert!(matches!(s.contact.normal, NormalSpec::Hertz));
    let c = PairConstants::new(&s.large, &s.fine);
    let v0 = s.scales.v_g;
    let reference = NormalCollision::with_mass(&s, c.fine_mass)
        .with_external_force(c.fine_mass * s.scales.g)
        .solve(v0)
        .e_eff;
    let e: Vec<f64> = (0..16)
        .map(|k| {
            visit_contact_law(
                &s,
                Drop {
                    scene: s.clone(),
                    integrator: Integrator::Synchronized,
                    dt: 0.1 * s.scales.t_c,
                    v0,
                    phase: k as f64 / 16.0,
                },
            )
        })
        .collect();
    let mean = e.iter().sum::<f64>() / 16.0;
    println!("table {row:?}; direct mean {mean}, reference {reference}");
    // Same kernel, same initial states: only the order of floating-point operations in the
    // two harnesses differs (1e-12 ≫ round-off of ~10 steps, ≪ the error 6e-4).
    assert!((row.reference - reference).abs() < 1e-12, "{row:?}");
    assert!((row.value - mean).abs() < 1e-12, "{row:?} vs {mean}");
    assert!((row.error - (mean - reference)).abs() < 1e-12);
    // The measurement: −1.1e-3 … −6e-4 at Bo 0, e_n 0.8 (over-dissipative).
    assert!(row.error < -3e-4 && row.error > -2e-3, "{row:?}");
    // 16 phases, one contact each; ≈ 10 steps of 0.1 t_c per contact of ≈ 1 t_c.
    assert_eq!(row.contacts, 16);
    let per_contact = row.evaluations_per_contact();
    assert!((8.0..16.0).contains(&per_contact), "{per_contact}");
}

/// The paper's scheme is first order in Δt: along 0.1 → 0.05 → 0.025 t_c the
/// head-on errors at low restitution and with cohesion, and the sticking threshold, halve
/// with Δt. Measured orders 0.99–1.20; [0.8, 1.35] accepts first order and rejects second
/// (2) and zeroth (0). The elastic drift (≈ 2.5 in the issue) and e_n = 0.8 (two error
/// sources of opposite sign) are not first order and are not checked.
#[test]
fn paper_scheme_is_first_order_in_dt_in_the_table() {
    let t = full_table();
    let case = |want: Case| t.cases.iter().position(|&c| c == want).unwrap();
    let setting = |dt: f64| {
        t.settings
            .iter()
            .position(|s| s.integrator == Integrator::Synchronized && s.dt_tc == dt)
            .unwrap()
    };
    for c in [
        case(Case::HeadOn {
            bond: 0.0,
            e_n: 0.2,
            v_vg: 1.0,
        }),
        case(Case::HeadOn {
            bond: 0.0,
            e_n: 0.05,
            v_vg: 1.0,
        }),
        case(Case::HeadOn {
            bond: 8.0,
            e_n: 0.2,
            v_vg: 0.3,
        }),
        case(Case::Threshold {
            bond: 8.0,
            e_n: 0.2,
        }),
    ] {
        let order = t.order_in_dt(Integrator::Synchronized, c).unwrap();
        let e: Vec<f64> = FIXED_DT_TC
            .iter()
            .map(|&dt| t.row(setting(dt), c).error.abs())
            .collect();
        let finer = (e[1] / e[2]).log2();
        println!(
            "{}: errors {e:?}, orders {order:.3} {finer:.3}",
            t.cases[c].key()
        );
        assert!(
            (0.8..1.35).contains(&order),
            "{}: {order}",
            t.cases[c].key()
        );
        assert!(
            (0.8..1.35).contains(&finer),
            "{}: {finer}",
            t.cases[c].key()
        );
    }
    // The adaptive scheme runs the tolerance it names: on the head-on cases its e_eff error
    // is within the tolerance at each tolerance and smaller at the tightest than at the
    // loosest (unless the loosest already meets the tightest tolerance: the tolerance is a
    // bound, not a prediction), on the threshold and the drift it falls at every step, and
    // on every case its cost per contact never falls as the tolerance tightens and is larger
    // at the tightest. Neither need change at every step: where the law's error
    // coefficient is small (Bo 0, e_n 0.2) the impact step's floor of 8 sub-steps per
    // contact time already meets 1e-3, so 1e-2 and 1e-3 run the same steps (measured 19 and
    // 19 evaluations per contact, error 5.0e-7 at both, revision 3), and the calibrated
    // steps of the finer tolerances aim at tol/3 (5.5e-7 at 1e-4, 1.7e-6 at 1e-5). At least
    // one head-on case must show the fall, so a tolerance without effect still fails. The
    // head-on cases meet the 1e-4 at the default tolerance.
    let mut head_on_falls = 0;
    for c in 0..t.cases.len() {
        let rows: Vec<&CaseRow> = ADAPTIVE_TOLERANCES
            .iter()
            .map(|&tol| {
                let s = t
                    .settings
                    .iter()
                    .position(|s| s.integrator == Integrator::Adaptive { tolerance: tol })
                    .unwrap();
                t.row(s, c)
            })
            .collect();
        let adaptive: Vec<f64> = rows.iter().map(|r| r.error.abs()).collect();
        let cost: Vec<f64> = rows.iter().map(|r| r.evaluations_per_contact()).collect();
        let key = t.cases[c].key();
        println!("{key}: adaptive errors {adaptive:?}, evaluations per contact {cost:?}");
        assert!(
            cost.windows(2).all(|w| w[1] >= w[0]) && cost[3] > cost[0],
            "{key}: {cost:?}"
        );
        match t.cases[c] {
            Case::OwnHeadOn { .. } | Case::OwnThreshold => {
                unreachable!("the full table holds the fixed cases only")
            }
            Case::Scatter { .. } => assert!(adaptive.iter().all(|&e| e < 1e-12), "{adaptive:?}"),
            // The tolerance is the e_eff error of one impact.
            Case::HeadOn { .. } => {
                assert!(
                    adaptive
                        .iter()
                        .zip(ADAPTIVE_TOLERANCES)
                        .all(|(&e, tol)| e <= tol),
                    "{key}: {adaptive:?}"
                );
                let tightest = ADAPTIVE_TOLERANCES[ADAPTIVE_TOLERANCES.len() - 1];
                assert!(
                    adaptive[3] < adaptive[0] || adaptive[0] <= tightest,
                    "{key}: {adaptive:?}"
                );
                if adaptive[3] < adaptive[0] && adaptive[0] > tightest {
                    head_on_falls += 1;
                }
            }
            // The threshold's error falls with the tolerance at every step until it reaches a
            // few bisection steps (THRESHOLD_RESOLUTION = 1e-5 of v_cr; below 5 of them the
            // bisection cannot rank two errors), and the default's is within the 0.1 % target.
            Case::Threshold { .. } => {
                let floor = 5.0 * percolate::bench::schemes::THRESHOLD_RESOLUTION;
                assert!(
                    adaptive.windows(2).all(|w| w[1] < w[0] || w[1] < floor),
                    "{key}: {adaptive:?}"
                );
                assert!(adaptive[2] < 1e-3, "{key}: {adaptive:?}");
            }
            // The drift's error is not e_eff's: it falls with the tolerance at every step
            // (nothing of opposite sign competes).
            Case::ElasticDrift => assert!(
                adaptive.windows(2).all(|w| w[1] < w[0]),
                "{key}: {adaptive:?}"
            ),
        }
        if let Case::HeadOn { .. } = t.cases[c] {
            assert!(adaptive[2] < 1e-4, "{key}: {adaptive:?}");
        }
    }
    assert!(
        head_on_falls > 0,
        "no head-on case's error falls with the tolerance"
    );
}

/// `schemes.parquet` and `schemes.csv` hold one row per (setting, case), the baseline's
/// speed ratio is 1, and the Pareto figure names every scheme and point label.
#[test]
fn pareto_table_has_every_row() {
    let t = full_table();
    let settings = scheme_settings();
    let all_cases = cases();
    assert_eq!(
        settings.len(),
        2 * FIXED_DT_TC.len() + ADAPTIVE_TOLERANCES.len()
    );
    assert_eq!(all_cases.len(), 7);
    let dir = std::env::temp_dir().join(format!("percolate-bench-acc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    write_schemes(&t, &dir).unwrap();

    let table = percolate::tables::read_parquet(&dir.join(SCHEMES_PARQUET)).unwrap();
    assert_eq!(table.len(), settings.len() * all_cases.len());
    let labels = table.column_string("setting").unwrap();
    let keys = table.column_string("case").unwrap();
    for s in &settings {
        for c in &all_cases {
            let n = labels
                .iter()
                .zip(keys)
                .filter(|(l, k)| **l == s.label() && **k == c.key())
                .count();
            assert_eq!(n, 1, "{} × {}", s.label(), c.key());
        }
    }
    for name in ["error", "reference", "value", "evaluations_per_contact"] {
        let v = table.column_f64(name).unwrap();
        assert!(v.iter().all(|x| x.is_finite()), "{name}: {v:?}");
    }
    let speed = table.column_f64("speed_vs_synchronized_0_1").unwrap();
    for c in 0..all_cases.len() {
        assert_eq!(speed[BASELINE * all_cases.len() + c], 1.0);
    }
    let csv = std::fs::read_to_string(dir.join(SCHEMES_CSV)).unwrap();
    assert_eq!(csv.lines().count(), 1 + table.len());

    let svg = std::fs::read_to_string(dir.join(PARETO_FIGURE)).unwrap();
    // Point labels are text elements on their own line.
    for needle in [
        "synchronized",
        "standard",
        "adaptive",
        "\n0.025\n",
        "\n0.05\n",
    ] {
        assert!(svg.contains(needle), "{needle} missing from the figure");
    }
    for c in &all_cases {
        assert!(svg.contains(&c.title()), "{} missing", c.title());
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The bench's own-law cases follow the scenario's law: a cohesive law gets head-on drops
/// just above, above and far above its own v_cr and its sticking threshold, each against the
/// 1-D reference of that law; a law without cohesion gets drops at fixed v_g multiples and no
/// threshold. On a hard law off the accuracy grid (DMT Bo 2, e_n 0.95, where e_eff rises
/// steeply above v_cr) the default meets the integrator's targets there: every onset phase's
/// e_eff within 1e-4 of the reference at 1.01, 1.1 and 3 v_cr, and the threshold within
/// 0.1 % of v_cr (tolerances from the targets themselves; the near-threshold test checks
/// the same bound per phase on 51 laws).
#[test]
fn own_law_cases_follow_the_scenario_and_the_default_meets_its_targets() {
    let base = default_scene();
    let law = case_scene(&base, 2.0, 0.95);
    let own = own_cases(&law);
    assert_eq!(own.len(), 4, "{own:?}");
    assert_eq!(own[3], Case::OwnThreshold);
    let default = SchemeSetting {
        integrator: Integrator::Adaptive {
            tolerance: Integrator::DEFAULT_TOLERANCE,
        },
        dt_tc: 0.1,
    };
    let t = measure_subset(&law, &[default], &own, 0.0, &quiet);
    let v_cr = NormalCollision::with_mass(
        &own_scene(&law),
        PairConstants::new(&law.large, &law.fine).fine_mass,
    )
    .with_external_force(PairConstants::new(&law.large, &law.fine).fine_mass * law.scales.g)
    .critical_velocity()
    .v_cr;
    for (c, case) in own.iter().enumerate() {
        let row = t.row(0, c);
        match case {
            Case::OwnHeadOn { .. } => {
                assert!(
                    row.worst_error <= 1e-4,
                    "{}: {}",
                    case.key(),
                    row.worst_error
                )
            }
            _ => {
                assert!(
                    (row.reference / v_cr - 1.0).abs() < 1e-12,
                    "{} vs {v_cr}",
                    row.reference
                );
                assert!(row.worst_error <= 1e-3, "threshold: {}", row.worst_error);
            }
        }
    }
    // Without cohesion: three drops at v_g multiples, no threshold.
    assert_eq!(own_cases(&case_scene(&base, 0.0, 0.8)).len(), 3);
}
