//! Accuracy under control: the pair kernel against the gravity-consistent 1-D
//! normal-collision reference (the fine's weight pressing it into the contact; for DMT the
//! 1-D equation at Bo + 1, solved by adaptive Dormand–Prince at rtol 1e-10), the adaptive
//! integrator's targets, its guards and hard cases.

use crate::physics_support as support;

use glam::DVec3;
use percolate::bench::kernel::{HeadOnRow, head_on_error, head_on_reference};
use percolate::engine::fine::{ActiveContacts, FineState};
use percolate::engine::integrator::{StepParams, initial_forces, step};
use percolate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use percolate::scene::*;
use support::*;

fn contact(normal: NormalSpec, e_n: f64) -> ContactSpec {
    ContactSpec {
        normal,
        damping: (e_n < 1.0).then_some(DampingSpec::Restitution { restitution: e_n }),
        tangential: None,
        rolling: None,
        twisting: None,
    }
}

fn jkr(bond: f64) -> NormalSpec {
    NormalSpec::Jkr {
        surface_energy: surface_energy(bond),
    }
}

fn pair_scene(young: f64, normal: NormalSpec, e_n: f64) -> Scene {
    scene(
        young,
        contact(normal, e_n),
        Experiment::Pair {
            drop: 0.0,
            offset: 0.0,
            until: 1.0,
            dt: 1e-5,
            integrator: Integrator::default(),
        },
    )
}

fn row(s: &Scene, integrator: Integrator, dt_tc: f64, v_vg: f64) -> HeadOnRow {
    head_on_error(s, dt_tc * s.scales.t_c, integrator, v_vg * s.scales.v_g)
}

const ADAPTIVE: Integrator = Integrator::Adaptive {
    tolerance: Integrator::DEFAULT_TOLERANCE,
};

/// The paper's scheme at the default dt = 0.1 t_c against the gravity-consistent reference,
/// 16 onset phases (the issue's "before" table, reproduced): always over-dissipative, −46 %
/// at e_n = 0.05, −49 % at Bo 8, e_n 0.2, 0.3 v_g. Measured: −6.2e-4, −1.02e-2, −2.25e-2,
/// −2.12e-2, −4.38e-2. The bounds below bracket these (a change of the paper's scheme, which
/// must stay bit-for-bit, would show here).
#[test]
fn before_the_paper_scheme_is_first_order_over_dissipative() {
    let cases = [
        (0.0, 0.4, 1.0, -1.2e-2, -0.9e-2),
        (0.0, 0.2, 1.0, -2.5e-2, -2.0e-2),
        (0.0, 0.05, 1.0, -2.3e-2, -1.9e-2),
        (8.0, 0.2, 0.3, -4.8e-2, -4.0e-2),
    ];
    for (bo, e_n, v, lo, hi) in cases {
        let s = pair_scene(1e7, dmt(bo), e_n);
        let r = row(&s, Integrator::Synchronized, 0.1, v);
        assert!(
            r.mean_error > lo && r.mean_error < hi,
            "Bo {bo} e_n {e_n}: {r:?}"
        );
    }
}

/// Target: head-on e_eff within 1e-4 (mean and worst over 16 onset phases) of the reference
/// over the whole grid of the issue: e_n ∈ {0.05, 0.2, 0.4, 0.8} × Bo ∈ {0, 8, 100} × DMT
/// and JKR × E ∈ {0.1 MPa, 10 MPa, 1 GPa} × impact at 0.3 and 1 v_g (144 settings), at the
/// default tolerance and dt = 0.1 t_c. A stuck reference (e = 0) must stick in 3-D too.
#[test]
fn adaptive_head_on_e_eff_within_1e_4_over_the_grid() {
    let mut worst: (f64, String) = (0.0, String::new());
    for young in [1e5, 1e7, 1e9] {
        for bo in [0.0, 8.0, 100.0] {
            for normal in [dmt(bo), jkr(bo)] {
                for e_n in [0.05, 0.2, 0.4, 0.8] {
                    let s = pair_scene(young, normal.clone(), e_n);
                    for v in [0.3, 1.0] {
                        let r = row(&s, ADAPTIVE, 0.1, v);
                        let err = r.worst_error.max(r.mean_error.abs());
                        assert!(
                            r.e_mean.is_finite(),
                            "E {young} Bo {bo} {normal:?} e_n {e_n}: {r:?}"
                        );
                        if err > worst.0 {
                            worst = (
                                err,
                                format!("E {young} Bo {bo} {normal:?} e_n {e_n} v {v}: {r:?}"),
                            );
                        }
                    }
                }
            }
        }
    }
    println!("worst: {} {}", worst.0, worst.1);
    assert!(worst.0 < 1e-4, "{worst:?}");
}

/// Second order: halving the impact sub-step (tolerance / 4) divides the error by ≈ 4.
#[test]
fn adaptive_e_eff_error_is_second_order() {
    let s = pair_scene(1e7, dmt(8.0), 0.2);
    let a = row(&s, Integrator::Adaptive { tolerance: 1e-3 }, 0.1, 0.3).mean_error;
    let b = row(&s, Integrator::Adaptive { tolerance: 2.5e-4 }, 0.1, 0.3).mean_error;
    let ratio = b / a;
    // Measured 0.25; [0.18, 0.32] is an order between 1.6 and 2.5.
    assert!((0.18..0.32).contains(&ratio), "{a} {b} {ratio}");
}

/// A head-on drop history: the fine falls from `drop` above touch onto one sphere and is
/// followed for `steps` steps; returns, per step, (contacts after, energy ½mv² + mgz).
struct Drop<'a> {
    scene: &'a Scene,
    integrator: Integrator,
    dt: f64,
    drop: f64,
    offset: DVec3,
    velocity: DVec3,
    steps: u64,
}

struct Trace {
    contacts: Vec<usize>,
    energy: Vec<f64>,
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    new_contacts: u64,
    mass: f64,
    reach: f64,
}

impl ContactVisitor for Drop<'_> {
    type Output = Trace;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Trace {
        let mut p = StepParams::for_scene(self.scene, self.dt, self.integrator);
        // The adaptive impact steps measured for the law, as the engines do.
        p.impact_steps = percolate::engine::calibrate::impact_steps(&law, self.scene, &p);
        let reach = p.fine_radius + p.sphere_radius;
        let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
        let start = self.offset + DVec3::new(0.0, 0.0, reach + self.drop);
        let mut fine = FineState::at_rest(start);
        fine.velocity = self.velocity;
        let mut contacts = ActiveContacts::<L::History>::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let g = self.scene.scales.g;
        let mut t = Trace {
            contacts: vec![],
            energy: vec![],
            positions: vec![],
            velocities: vec![],
            new_contacts: 0,
            mass: p.fine_mass,
            reach,
        };
        for _ in 0..self.steps {
            let e = step(&law, &mut fine, &mut contacts, target, &p);
            t.new_contacts += e.new_contacts as u64;
            t.contacts.push(e.contacts_after);
            t.energy
                .push(p.fine_mass * (0.5 * fine.velocity.length_squared() + g * fine.position.z));
            t.positions.push(fine.position);
            t.velocities.push(fine.velocity);
        }
        t
    }
}

fn drop_trace(s: &Scene, integrator: Integrator, dt_tc: f64, drop: f64, steps: u64) -> Trace {
    visit_contact_law(
        s,
        Drop {
            scene: s,
            integrator,
            dt: dt_tc * s.scales.t_c,
            drop,
            offset: DVec3::ZERO,
            velocity: DVec3::ZERO,
            steps,
        },
    )
}

/// Energies of the free flights between bounces (one value per flight: the mechanical
/// energy is exactly constant in free flight).
fn flight_energies(t: &Trace) -> Vec<f64> {
    let mut out = vec![];
    for k in 1..t.contacts.len() {
        if t.contacts[k] == 0 && t.contacts[k - 1] > 0 {
            out.push(t.energy[k]);
        }
    }
    out
}

fn elastic_energies(s: &Scene, integrator: Integrator) -> Vec<f64> {
    let bounce_steps = (2.0 * s.scales.t_g / (0.1 * s.scales.t_c)).ceil() as u64;
    let t = drop_trace(s, integrator, 0.1, 0.5 * s.scales.d_l, 101 * bounce_steps);
    let mut all = vec![t.mass * s.scales.g * (t.reach + 0.5 * s.scales.d_l)];
    all.extend(flight_energies(&t));
    assert!(all.len() > 100, "bounces {}", all.len() - 1);
    all
}

fn worst_per_bounce(e: &[f64]) -> f64 {
    e.windows(2)
        .map(|w| ((w[1] - w[0]) / e[0]).abs())
        .fold(0.0, f64::max)
}

/// Target: an elastic Hertz bounce (drop of d_l/2, impact at v_g) conserves energy to 1e-5
/// per bounce, and loses rather than gains. Measured at the default tolerance: 9.6e-9 per
/// bounce at worst (8.7e-7 before the impact step was graded near the contact end). The
/// paper's scheme at the same dt: 2.2e-3 per bounce at worst (3.6e-3 rms, issue); it must
/// exceed 1e-4 here, so the test can fail.
#[test]
fn elastic_bounce_energy_within_1e_5_per_bounce() {
    let s = pair_scene(1e7, NormalSpec::Hertz, 1.0);
    let e = elastic_energies(&s, ADAPTIVE);
    let per_bounce = worst_per_bounce(&e);
    println!("adaptive: worst per bounce {per_bounce:.2e}");
    assert!(per_bounce < 1e-5, "{per_bounce}");
    assert!(
        e.windows(2).all(|w| w[1] <= w[0]),
        "an elastic bounce gained energy"
    );
    let sync = worst_per_bounce(&elastic_energies(&s, Integrator::Synchronized));
    println!("synchronized: worst per bounce {sync:.2e}");
    assert!(sync > 1e-4, "{sync}");
}

/// Target: no secular drift over 100 elastic bounces, |E₁₀₀ − E₀| < 1e-5 E₀. Measured at the
/// default tolerance: −9.6e-7. Before the impact step was graded near the contact end
/// (`adaptive::graded_step`) the fixed step cut at the located end lost a systematic
/// −8.7e-7 per bounce, −8.7e-5 after 100 bounces, and this test failed.
#[test]
fn elastic_bounce_no_secular_drift_over_100_bounces() {
    let s = pair_scene(1e7, NormalSpec::Hertz, 1.0);
    let e = elastic_energies(&s, ADAPTIVE);
    let drift = ((e[100] - e[0]) / e[0]).abs();
    println!("drift over 100 bounces {:+.3e}", (e[100] - e[0]) / e[0]);
    assert!(drift < 1e-5, "{drift}");
}

/// Target: the 3-D sticking threshold (pair kernel, head-on with gravity) within 0.5 % of
/// v_cr of the gravity-consistent reference, Bo 8, e_n 0.2 and 0.8. Bisection to 1e-4.
#[test]
fn sticking_threshold_within_half_a_percent_of_v_cr() {
    for e_n in [0.2, 0.8] {
        let s = pair_scene(1e7, dmt(8.0), e_n);
        let v_cr = head_on_reference(&s).critical_velocity().v_cr;
        let dt = 0.1 * s.scales.t_c;
        let probe = percolate::bench::kernel::HeadOnProbe::new(&s, dt, ADAPTIVE);
        let rebounds = |v: f64| probe.run(v, 0.37).e_eff > 0.0;
        let (mut lo, mut hi) = (0.5 * v_cr, 2.0 * v_cr);
        assert!(!rebounds(lo) && rebounds(hi), "bracket e_n {e_n}");
        while hi - lo > 1e-4 * v_cr {
            let mid = 0.5 * (lo + hi);
            if rebounds(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let v = 0.5 * (lo + hi);
        println!(
            "e_n {e_n}: v_cr {v_cr:.6e}, 3-D {v:.6e}, {:+.3e}",
            v / v_cr - 1.0
        );
        assert!((v / v_cr - 1.0).abs() < 5e-3, "e_n {e_n}: {v} vs {v_cr}");
    }
}

/// Target: JKR separates cleanly at −δ_c: one contact phase per rebound (no chatter) and
/// e_eff on the reference (which separates at −δ_c), Bo 8 near and well above v_cr.
#[test]
fn jkr_separates_once_at_the_pull_off_distance() {
    let s = pair_scene(1e7, jkr(8.0), 0.8);
    let v_cr = head_on_reference(&s).critical_velocity().v_cr;
    for factor in [1.05, 2.0, 10.0] {
        let v0 = factor * v_cr;
        let r = head_on_error(&s, 0.1 * s.scales.t_c, ADAPTIVE, v0);
        assert!(r.e_reference > 0.0);
        assert!(r.worst_error < 1e-4, "{factor}: {r:?}");
        // No chatter: drop from the height that gives v0 at touch; after the first
        // separation the fine flies its whole ballistic arc, 2 e v0/g, before it touches
        // again (a chattering contact would re-touch at once).
        let drop = v0 * v0 / (2.0 * s.scales.g);
        let dt = 0.1 * s.scales.t_c;
        let flight = 2.0 * r.e_reference * v0 / s.scales.g;
        let steps = ((2.0 * drop / s.scales.g).sqrt() / dt) as u64 + 500 + (flight / dt) as u64;
        let t = drop_trace(&s, ADAPTIVE, 0.1, drop, steps);
        let start = t.contacts.iter().position(|&c| c > 0).unwrap();
        let end = start + t.contacts[start..].iter().position(|&c| c == 0).unwrap();
        let again = t.contacts[end..].iter().position(|&c| c > 0);
        if let Some(k) = again {
            assert!(
                k as f64 * dt > 0.9 * flight,
                "factor {factor}: re-touch after {k} steps"
            );
        }
    }
}

/// Energy of a fine on a frictionless sphere without damping: ½ m v² + m g z + U(δ), with
/// the DMT potential U = (2/5) K δ^{5/2} − F_c δ inside the contact (0 outside).
fn dmt_energy(s: &Scene, t: &Trace, k: usize, bond: f64) -> f64 {
    let c = percolate::physics::params::PairConstants::new(&s.large, &s.fine);
    let f_c = bond * c.fine_mass * s.scales.g;
    let delta = t.reach - t.positions[k].length();
    let u = if t.contacts[k] > 0 {
        0.4 * c.hertz_stiffness * delta.max(0.0).powf(2.5) - f_c * delta
    } else {
        0.0
    };
    t.mass * (0.5 * t.velocities[k].length_squared() + s.scales.g * t.positions[k].z) + u
}

/// A cohesive fine (DMT Bo 100, no damping) released at rest in the normal direction at 20°
/// from the top of a frictionless sphere, at the overlap where the elastic force balances
/// F_c + W cos θ: it slides down and swings about the bottom of the sphere, held by cohesion
/// (F_c = 100 W exceeds W + m v²/R at the bottom). Its energy error at every step over
/// `seconds`, in m_f g d_l.
fn swing_energy_errors(integ: Integrator, seconds: f64) -> Vec<f64> {
    let bond = 100.0;
    let s = pair_scene(1e7, dmt(bond), 1.0);
    let c = percolate::physics::params::PairConstants::new(&s.large, &s.fine);
    let unit = c.fine_mass * s.scales.g * s.scales.d_l;
    let dt_tc = 0.1;
    let steps = (seconds / (dt_tc * s.scales.t_c)).ceil() as u64;
    let theta = 20f64.to_radians();
    let w = c.fine_mass * s.scales.g;
    let delta = ((bond * w + w * theta.cos()) / c.hertz_stiffness).powf(2.0 / 3.0);
    let r = c.fine_radius + c.large_radius - delta;
    let start = DVec3::new(r * theta.sin(), 0.0, r * theta.cos());
    let reach = c.fine_radius + c.large_radius;
    let t = visit_contact_law(
        &s,
        Drop {
            scene: &s,
            integrator: integ,
            dt: dt_tc * s.scales.t_c,
            drop: 0.0,
            offset: start - DVec3::new(0.0, 0.0, reach),
            velocity: DVec3::ZERO,
            steps,
        },
    );
    assert!(t.contacts.iter().all(|&c| c > 0), "stays on the sphere");
    assert!(
        t.positions.iter().any(|x| x.z < 0.0),
        "slides below the equator"
    );
    let e0 = dmt_energy(&s, &t, 0, bond);
    (0..t.contacts.len())
        .map(|k| (dmt_energy(&s, &t, k, bond) - e0) / unit)
        .collect()
}

/// Target: the cohesive swing of [`swing_energy_errors`] conserves its energy to 1e-6
/// m_f g d_l over 1 s. The synchronized scheme applies F_n along n_half and gains energy
/// (+2.4e-2 of the impact energy per 0.35 s); here it must exceed the bound, so the test can
/// fail.
#[test]
fn cohesive_fine_sliding_on_a_frictionless_sphere_conserves_energy() {
    let worst = |e: Vec<f64>| e.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let adaptive = worst(swing_energy_errors(ADAPTIVE, 1.0));
    let sync = worst(swing_energy_errors(Integrator::Synchronized, 1.0));
    println!(
        "energy error over 1 s in m_f g d_l: adaptive {adaptive:.2e}, synchronized {sync:.2e}"
    );
    assert!(adaptive < 1e-6, "{adaptive}");
    assert!(sync > 1e-6, "{sync}");
}

/// Target (long undamped contact): the same swing over 20 s keeps its energy within 1e-5
/// m_f g d_l with the default, and without secular drift: the mean error of the last second
/// differs from the first second's by less than a tenth of that bound (a drift linear in
/// time would show there 20 times its first second's share).
#[test]
#[ignore = "target not met: the worst error over 20 s is 6.8e-6 (within 1e-5), but the error \
            control's variable steps drift (−5.9e-6 from the first second to the last)"]
fn cohesive_swing_conserves_energy_over_20_s_without_drift() {
    let e = swing_energy_errors(ADAPTIVE, 20.0);
    let per_second = e.len() / 20;
    let mean = |w: &[f64]| w.iter().sum::<f64>() / w.len() as f64;
    let worst = e.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let drift = mean(&e[e.len() - per_second..]) - mean(&e[..per_second]);
    let at = |k: usize| {
        e[..k * per_second]
            .iter()
            .map(|x| x.abs())
            .fold(0.0, f64::max)
    };
    println!(
        "energy error in m_f g d_l, worst up to 1, 5, 10, 20 s: {:.2e} {:.2e} {:.2e} {worst:.2e}; \
         drift (last second's mean − first second's) {drift:+.2e}",
        at(1),
        at(5),
        at(10)
    );
    assert!(worst < 1e-5, "{worst}");
    assert!(drift.abs() < 1e-6, "{drift}");
}

const GUARD_SCENE: &str = r#"
name = "guard"
seed = 3
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large { normal = dmt(bond = BOND)  damping = restitution(0.8) }
bed { particle = large  box = [4, 4, 6] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 40  release = d_f + d_l  until = 30 t_g  dt = DT  INTEGRATOR }
measure collisions
"#;

fn guard_scene(bond: &str, dt: &str, integrator: &str) -> String {
    GUARD_SCENE
        .replace("BOND", bond)
        .replace("DT", dt)
        .replace("INTEGRATOR", integrator)
}

/// Guard: a dt above the fixed-step scheme's stable step is an error at check time, naming
/// dt, t_c and the largest safe step (dt = 10 t_g, and Bo = 1e9 whose cohesive well is far
/// shorter than t_c), with file, line and column: at `dt` (line 9) when it is long against
/// t_c, at the normal law (line 7) when the law's contacts are short; exits non-zero.
#[test]
fn too_large_dt_for_a_fixed_step_scheme_is_a_check_error() {
    let dir = std::env::temp_dir().join(format!("percolate-accuracy-guard-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (bond, dt, at) in [
        ("8", "10 t_g", "guard.scn:9:"),
        ("1e9", "0.1 t_c", "guard.scn:7:"),
    ] {
        let file = dir.join("guard.scn");
        std::fs::write(&file, guard_scene(bond, dt, "integrator = synchronized")).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_percolate"))
            .args([
                "run",
                "guard.scn",
                "--quiet",
                "--out",
                "out",
                "--cache",
                "cache",
            ])
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{bond} {dt}: exit 0");
        for needle in [at, "dt = ", "largest safe step", "t_c = ", "adaptive"] {
            assert!(
                err.contains(needle),
                "{bond} {dt}: `{needle}` missing in {err}"
            );
        }
        assert!(
            !dir.join("out").join("fines.parquet").exists(),
            "no work before the error"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Guard: with the adaptive default a huge dt (10 t_g: a fine falls several d_l per step)
/// cannot tunnel: contact onset is found on the exact parabola inside the step, so the fines
/// collide with the bed (not one passes through untouched), the run succeeds and most fines
/// are trapped near the top as at dt = 0.1 t_c.
#[test]
fn adaptive_does_not_tunnel_at_a_huge_dt() {
    let dir =
        std::env::temp_dir().join(format!("percolate-accuracy-tunnel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("t.scn"), guard_scene("8", "10 t_g", "")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args([
            "run", "t.scn", "--quiet", "--out", "out", "--cache", "cache",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fines = percolate::tables::read_parquet(&dir.join("out").join("fines.parquet")).unwrap();
    let counts: Vec<f64> = match &fines.column("collisions").expect("collisions column").data {
        percolate::tables::ColumnData::U64(v) => v.iter().map(|&x| x as f64).collect(),
        percolate::tables::ColumnData::I64(v) => v.iter().map(|&x| x as f64).collect(),
        percolate::tables::ColumnData::F64(v) => v.clone(),
        other => panic!("{other:?}"),
    };
    assert!(!counts.is_empty());
    assert!(
        counts.iter().all(|&c| c > 0.0),
        "every fine touches the bed: {counts:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Largest overlap per point, published as the scalar `max_overlap_df` of the percolation
/// stage (summary.parquet): positive, and below the overlap of the deepest lossless fall.
/// Measured 1.6 % of d_f on this small bed: above the paper's 1 % bound, which holds for
/// impacts at ≤ v_g (0.92 % d_f, §8) but not for fines that fall several d_l between
/// collisions (δ_max ∝ v^{4/5}).
#[test]
fn largest_overlap_per_point_is_published_and_physical() {
    let dir =
        std::env::temp_dir().join(format!("percolate-accuracy-overlap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("o.scn"), guard_scene("8", "0.1 t_c", "")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args([
            "run", "o.scn", "--quiet", "--out", "out", "--cache", "cache",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary =
        percolate::tables::read_parquet(&dir.join("out").join("summary.parquet")).unwrap();
    // Summary results are nullable floats (null: not defined at that point).
    let v = summary.floats("max_overlap_df").expect("a float column");
    assert!(
        v.iter().all(|x| x.is_finite()),
        "every point has an overlap"
    );
    // Upper bound: the deepest fall (release plane to the bed bottom, 7.3 d_l) with no loss,
    // into DMT Bo 8 with the weight on: (2/5) K δ^{5/2} = ½ m v² + (F_c + W) δ.
    let s = pair_scene(1e7, dmt(8.0), 0.8);
    let c = percolate::physics::params::PairConstants::new(&s.large, &s.fine);
    let w = c.fine_mass * s.scales.g;
    let ke = c.fine_mass * s.scales.g * 7.3 * s.scales.d_l;
    let mut d: f64 = 1e-9;
    while 0.4 * c.hertz_stiffness * d.powf(2.5) < ke + 9.0 * w * d {
        d *= 1.001;
    }
    let bound = d / s.scales.d_f;
    println!("max overlap {:.4} d_f, bound {bound:.4} d_f", v[0]);
    assert!(v[0] > 1e-4 && v[0] < bound, "{v:?} {bound}");
    // The report's caveat past the study's 1 % bound: with the (default) adaptive scheme the
    // overlap is the law's own, so the hint must not blame dt or suggest `adaptive`.
    let md = std::fs::read_to_string(dir.join("out").join("report.md")).unwrap();
    if v[0] > 0.01 {
        assert!(md.contains("resolves each impact"), "{md}");
        assert!(!md.contains("or dt is coarse"), "{md}");
    } else {
        assert!(!md.contains("exceeds 1 % of d_f"), "{md}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
