//! The worked example of "adding a contact model" (docs/extending.md): the constant-torque rolling
//! resistance `rolling = constant(friction = μ_r)` (Ai et al. 2011, model A;
//! docs/physics.md §5.1), reached only through its registry row, and the registry's own
//! contracts (every row builds its own spec and describes itself; defaults exist once).

use glam::DVec3;
use percolate::dsl;
use percolate::dsl::registry::{self, Slot};
use percolate::physics::collision::NormalCollision;
use percolate::physics::contact::normal::{AnyNormal, NormalModel};
use percolate::physics::contact::visit_contact_law;
use percolate::physics::contact::{ContactLaw, ContactOutput, ContactVisitor, Kinematics};
use percolate::physics::params::PairConstants;
use percolate::report::context::{fmt_number, normal_label};
use percolate::scene::{DEFAULT_Z0_DL, RollingSpec, Scene};
use std::path::Path;

/// A pair scene whose contact block is `contact` (one fine of d_l/7 on a 4 mm sphere).
/// (Synchronized: every registry row checks with it, `restitution_net` included, which the
/// adaptive default refuses; nothing here runs the integrator.)
fn scene_with(contact: &str) -> Scene {
    let source = format!(
        r#"name = "worked"
material glass {{ density = 2500 kg/m^3  young = 1e7 Pa  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = d_l / 7 }}
contact fine large {{
{contact}
}}
pair {{ target = large  projectile = fine  drop = 0.25 d_f  offset = 0.1 d_l  until = 1 t_g  dt = 0.1 t_c  integrator = synchronized }}
measure outcome
"#
    );
    let scenario = dsl::load_source(Path::new("worked.scn"), &source, &[])
        .unwrap_or_else(|d| panic!("checks: {}", d.render()));
    scenario.points.into_iter().next().unwrap()
}

/// Runs `steps` of a fine on a flat (normal +z, overlap held at `overlap`) with the scene's
/// frozen law: symplectic Euler on (v, ω) with the law's force and torque, gravity balanced
/// by the normal force. Returns (v, ω) after every step.
struct Flat {
    overlap: f64,
    velocity: DVec3,
    angular_velocity: DVec3,
    dt: f64,
    steps: usize,
    mass: f64,
    inertia: f64,
}

impl ContactVisitor for Flat {
    type Output = Vec<(DVec3, DVec3)>;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Self::Output {
        let mut history = L::History::default();
        let (mut v, mut w) = (self.velocity, self.angular_velocity);
        let mut out = Vec::with_capacity(self.steps);
        for _ in 0..self.steps {
            let k = Kinematics {
                overlap: self.overlap,
                n_full: DVec3::Z,
                n_half: DVec3::Z,
                velocity: v,
                angular_velocity: w,
                dt: self.dt,
            };
            let f = law.compute(&k, &mut history);
            // The flat carries the weight: only the horizontal force moves the fine.
            v += self.dt * DVec3::new(f.force.x, f.force.y, 0.0) / self.mass;
            w += self.dt * f.torque / self.inertia;
            out.push((v, w));
        }
        out
    }
}

/// One contact evaluation of the scene's law.
struct Once(Kinematics);

impl ContactVisitor for Once {
    type Output = ContactOutput;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> ContactOutput {
        law.compute(&self.0, &mut L::History::default())
    }
}

fn kinematics(overlap: f64, n: DVec3, angular_velocity: DVec3, dt: f64) -> Kinematics {
    Kinematics {
        overlap,
        n_full: n,
        n_half: n,
        velocity: DVec3::ZERO,
        angular_velocity,
        dt,
    }
}

/// Overlap at which the scene's normal force equals the fine's weight (bisection to
/// 1e-15 relative: the law is monotonic in δ for Hertz).
fn resting_overlap(scene: &Scene, weight: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 0.1 * scene.fine.diameter);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let f = visit_contact_law(scene, Once(kinematics(mid, DVec3::Z, DVec3::ZERO, 1e-6)));
        if f.normal_force < weight {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

const MU_R: f64 = 0.3;

#[test]
fn constant_rolling_is_built_from_its_registry_row() {
    let scene = scene_with("normal = hertz\n rolling = constant(friction = 0.3)");
    assert_eq!(
        scene.contact.rolling,
        Some(RollingSpec::Constant { friction: 0.3 })
    );
    // The row's range is checked like any key's.
    let source = std::fs::read_to_string("scenarios/two-particle.scn").unwrap();
    let bad = source.replace("sds(friction = 0.5)", "constant(friction = -1)");
    let err = dsl::load_source(Path::new("bad.scn"), &bad, &[])
        .unwrap_err()
        .render();
    assert!(
        err.contains("`friction` must satisfy 0 ≤ friction ≤ 100, found -1"),
        "{err}"
    );
}

/// Torque magnitude and direction against model A, `M_r = −μ_r r_eff F_n0 ω̂_⊥`, at a tilted
/// normal and a spin with a twist part (which the rolling slot must ignore).
#[test]
fn constant_rolling_torque_is_model_a() {
    // No tangential model: the torque is the rolling torque alone; no damping: F_n0 = F_n.
    let scene = scene_with("normal = hertz\n rolling = constant(friction = 0.3)");
    let c = PairConstants::new(&scene.large, &scene.fine);
    let n = DVec3::new(0.3, -0.4, 0.866).normalize();
    let omega = DVec3::new(50.0, 20.0, -10.0); // rad/s, far above the regularisation
    let overlap = 1e-3 * scene.fine.diameter;
    let out = visit_contact_law(&scene, Once(kinematics(overlap, n, omega, 1e-6)));
    let rolling = omega - omega.dot(n) * n;
    let expected = -MU_R * c.effective_radius * out.normal_force * rolling.normalize();
    // Floating-point only: a few operations on O(1) numbers, relative 1e-12.
    assert!(
        (out.torque - expected).length() <= 1e-12 * expected.length(),
        "torque {:?}, model A {:?}",
        out.torque,
        expected
    );
    assert!(
        out.torque.dot(n).abs() <= 1e-12 * expected.length(),
        "no twisting torque"
    );
    assert_eq!(out.force, out.normal_force * n, "rolling adds no force");
}

/// Below one step's worth of spin the torque is the one that stops the rolling in Δt,
/// `I ω_⊥/Δt` (the regularisation, docs/physics.md §5.1), never more than model A.
#[test]
fn constant_rolling_regularisation_stops_in_one_step() {
    let scene = scene_with("normal = hertz\n rolling = constant(friction = 0.3)");
    let c = PairConstants::new(&scene.large, &scene.fine);
    let overlap = 1e-3 * scene.fine.diameter;
    let dt = 1e-6;
    let full = visit_contact_law(&scene, Once(kinematics(overlap, DVec3::Z, DVec3::X, dt)));
    let model_a = MU_R * c.effective_radius * full.normal_force;
    let threshold = model_a * dt / c.fine_inertia; // |ω_⊥| below which the torque is reduced
    let omega = DVec3::new(0.0, 0.25 * threshold, 0.0);
    let out = visit_contact_law(&scene, Once(kinematics(overlap, DVec3::Z, omega, dt)));
    let stopping = -c.fine_inertia * omega / dt;
    assert!(
        (out.torque - stopping).length() <= 1e-9 * stopping.length(),
        "{out:?}"
    );
    let still = visit_contact_law(&scene, Once(kinematics(overlap, DVec3::Z, DVec3::ZERO, dt)));
    assert_eq!(still.torque, DVec3::ZERO);
}

/// A frictionless fine spinning on a flat: the rolling torque alone spins it down at
/// `dω/dt = −μ_r r_eff m g / I_f` and it stops at `t* = I_f ω0/(μ_r r_eff m g)` and stays
/// stopped (no chatter around ω = 0).
#[test]
fn spinning_fine_stops_at_the_analytic_time() {
    let scene = scene_with("normal = hertz\n rolling = constant(friction = 0.3)");
    let c = PairConstants::new(&scene.large, &scene.fine);
    let weight = c.fine_mass * scene.scales.g;
    let overlap = resting_overlap(&scene, weight);
    let alpha = MU_R * c.effective_radius * weight / c.fine_inertia;
    let omega0 = 200.0;
    let t_stop = omega0 / alpha;
    let dt = t_stop / 1000.5; // the stop falls mid-step
    let run = Flat {
        overlap,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::new(0.0, omega0, 0.0),
        dt,
        steps: 2000,
        mass: c.fine_mass,
        inertia: c.fine_inertia,
    };
    let states = visit_contact_law(&scene, run);
    // Constant torque: explicit Euler is exact while rolling, up to the bisected F_n
    // (relative 1e-12) and rounding over 1000 steps.
    for (i, (_, w)) in states.iter().enumerate().take(1000) {
        let exact = omega0 - alpha * dt * (i + 1) as f64;
        assert!(
            (w.y - exact).abs() <= 1e-9 * omega0,
            "step {i}: {} vs {exact}",
            w.y
        );
    }
    // In the step that crosses t* the regularised torque stops the fine exactly.
    for (i, (v, w)) in states.iter().enumerate().skip(1000) {
        assert!(
            w.length() <= 1e-12 * omega0,
            "step {i}: ω = {w:?} after the stop"
        );
        assert_eq!(*v, DVec3::ZERO);
    }
}

/// A fine rolling without slip on a flat (Mindlin friction holding the contact point): the
/// slip of §0 uses R_f (`v = R_f ω`), the friction torque the lever `R = R_f − δ/2`, so
/// `m a = F_t`, `I_f dω/dt = −R F_t − M_r` give `a = R_f M_r/(I_f + m R_f R)`
/// (≈ (5/7) μ_r g r_eff/R_f for a solid sphere).
#[test]
fn rolling_fine_decelerates_at_five_sevenths_of_model_a() {
    let scene = scene_with(
        "normal = hertz\n tangential = mindlin(friction = 0.5)\n rolling = constant(friction = 0.3)",
    );
    let c = PairConstants::new(&scene.large, &scene.fine);
    let weight = c.fine_mass * scene.scales.g;
    let overlap = resting_overlap(&scene, weight);
    let lever = c.fine_radius - 0.5 * overlap;
    let moment = MU_R * c.effective_radius * weight;
    let r_f = c.fine_radius;
    let a = r_f * moment / (c.fine_inertia + c.fine_mass * r_f * lever);
    let v0 = 0.05; // m/s
    let t_stop = v0 / a;
    let dt = scene.scales.t_c / 50.0;
    let steps = (0.8 * t_stop / dt) as usize;
    let run = Flat {
        overlap,
        velocity: DVec3::new(v0, 0.0, 0.0),
        angular_velocity: DVec3::new(0.0, v0 / r_f, 0.0),
        dt,
        steps,
        mass: c.fine_mass,
        inertia: c.fine_inertia,
    };
    let states = visit_contact_law(&scene, run);
    // Least-squares slope of v(t): the Mindlin spring starts unloaded and rings (undamped)
    // about the no-slip force (2/7) M_r/R, a velocity ripple of a few 1e-3 v0 at the spring's
    // period (≈ 1e-4 of the run); the fit over ~1e4 steps averages it out (measured: 4e-6
    // relative), so 1e-4 bounds it while a wrong inertia, lever or F_n0 (≥ 5 %) fails.
    let n = states.len() as f64;
    let (mut st, mut sv, mut stt, mut stv) = (0.0, 0.0, 0.0, 0.0);
    for (i, (v, _)) in states.iter().enumerate() {
        let t = (i + 1) as f64 * dt;
        st += t;
        sv += v.x;
        stt += t * t;
        stv += t * v.x;
    }
    let measured = -(n * stv - st * sv) / (n * stt - st * st);
    eprintln!("rolling deceleration: fitted {measured} m/s², analytic {a} m/s²");
    assert!(
        (measured / a - 1.0).abs() < 2e-3,
        "deceleration {measured} vs {a}"
    );
    // Still rolling without slip: the contact point's speed is the spring's ripple only
    // (measured 5.3e-3 v0).
    let max_slip = states
        .iter()
        .map(|(v, w)| (v.x - w.y * r_f).abs())
        .fold(0.0, f64::max);
    eprintln!("largest slip speed: {:.3e} v0", max_slip / v0);
    assert!(max_slip < 2e-2 * v0, "slip {max_slip} with v0 {v0}");
}

/// The scene of a pair with registry row `m` in its slot, its required parameters (and the
/// first way to set the cohesion) given as 0.5; a Hertz normal law unless `m` is one, and a
/// tangential model under a twisting one (which is frozen only with friction).
fn row_scene(m: &registry::Model) -> Scene {
    let args: Vec<String> = m
        .params
        .iter()
        .filter(|k| k.required || m.one_of.first() == Some(&k.name))
        .map(|k| format!("{} = 0.5", k.name))
        .collect();
    let value = if args.is_empty() {
        m.name.to_string()
    } else {
        format!("{}({})", m.name, args.join(", "))
    };
    let slot = m.slot().keyword();
    let mut contact = format!("{slot} = {value}");
    if slot != "normal" {
        contact.push_str("\n normal = hertz");
    }
    if slot == "twisting" {
        contact.push_str("\n tangential = mindlin(friction = 0.1)");
    }
    scene_with(&contact)
}

/// Every contact model in the registry builds a spec of its own name (a row that built
/// another model's spec, or fell back to Hertz, fails here).
#[test]
fn every_registered_model_builds_its_own_spec() {
    for m in registry::models() {
        let spec = row_scene(m).contact;
        let built = match m.slot() {
            Slot::Normal => serde_json::to_value(&spec.normal),
            Slot::Damping => serde_json::to_value(&spec.damping),
            Slot::Tangential => serde_json::to_value(&spec.tangential),
            Slot::Rolling => serde_json::to_value(&spec.rolling),
            Slot::Twisting => serde_json::to_value(&spec.twisting),
        }
        .unwrap();
        // Unit variants serialise as "Hertz", the others as {"Dmt": {…}}.
        let variant = match &built {
            serde_json::Value::String(s) => s.clone(),
            serde_json::Value::Object(o) => o.keys().next().unwrap().clone(),
            other => panic!("`{}` built {other}", m.name),
        };
        // The variant in snake case is the keyword (`RestitutionNet` → `restitution_net`).
        let snake: String = variant
            .chars()
            .enumerate()
            .flat_map(|(i, ch)| {
                let lower = ch.to_lowercase();
                (i > 0 && ch.is_uppercase())
                    .then_some('_')
                    .into_iter()
                    .chain(lower)
            })
            .collect();
        assert_eq!(snake, m.name, "`{}` built {built}", m.name);
    }
}

/// How the reports print a label's numbers (`report::context::fmt_number(x, 4)`).
fn report_number(x: f64) -> String {
    fmt_number(x, 4)
}

/// What a model says about itself outside the contact law lives in its own file
/// (`DescribeNormal`, `DescribeDamping`), so a new row needs no edit of the reports or the
/// collision solve. For every normal and damping row of the registry: its report label
/// names the row; a normal law's cohesion is the frozen law's own pull-off, and gives back
/// the Bond number the row was given; a damping law's collision C is the frozen 3-D law's
/// dashpot at m = m_f, and its Hertz restitution is what the 1-D solve rebounds at.
/// Tangential, rolling and twisting models have nothing to describe outside the law.
#[test]
fn every_registered_model_describes_itself() {
    let mut names = Vec::new();
    for m in registry::models() {
        let scene = row_scene(m);
        let c = PairConstants::new(&scene.large, &scene.fine);
        match m.slot() {
            Slot::Normal => {
                let normal = &scene.contact.normal;
                let label = normal.label(&report_number);
                assert!(label.starts_with(m.name), "`{}` labelled `{label}`", m.name);
                assert_eq!(
                    normal_label(normal),
                    label,
                    "the report prints the model's label"
                );
                names.push(normal.name());
                // Against the frozen law: pull-off k π σ r_eff, 0 without cohesion.
                let frozen = AnyNormal::new(normal, &c).pull_off_force();
                match normal.cohesion() {
                    None => assert_eq!(frozen, 0.0, "`{}`: no cohesion, but a pull-off", m.name),
                    Some(cohesion) => {
                        // Same k π σ r_eff products: equal to round-off (a few ulp).
                        let f = cohesion.pull_off_force(c.effective_radius);
                        assert!(
                            (f - frozen).abs() <= 1e-14 * frozen,
                            "`{}`: {f} vs {frozen}",
                            m.name
                        );
                        // `bond = 0.5` is the pull-off over the weight (§2.3, §2.4).
                        let bond = f / (c.fine_mass * scene.scales.g);
                        assert!((bond - 0.5).abs() < 1e-13, "`{}`: Bo = {bond}", m.name);
                        assert!(
                            label.contains(&report_number(cohesion.surface_energy)),
                            "{label}"
                        );
                    }
                }
            }
            Slot::Damping => {
                let damping = scene.contact.damping.as_ref().unwrap();
                let label = damping.label(&report_number);
                assert!(label.starts_with(m.name), "`{}` labelled `{label}`", m.name);
                // The 3-D law against a frozen sphere uses m_f (§14.2): its dashpot at two
                // overlaps is C δ^{1/4} with the collision's C at m = m_f (same formula:
                // equal to round-off).
                let coefficient = damping.collision_coefficient(&c, c.fine_mass);
                for overlap in [1e-7, 3e-6] {
                    let mut k = kinematics(overlap, DVec3::Z, DVec3::ZERO, 1e-7);
                    k.velocity = -0.01 * DVec3::Z;
                    let eta = visit_contact_law(&scene, Once(k)).normal_damping;
                    let expected = coefficient * overlap.powf(0.25);
                    assert!(
                        (eta - expected).abs() <= 1e-12 * expected,
                        "`{}` at δ = {overlap:e}: η_n = {eta:e}, C δ^1/4 = {expected:e}",
                        m.name
                    );
                }
                // A Hertz impact (the row's scene is Hertz) rebounds at the stated e at
                // every speed; the solver's default rtol 1e-10 gives |Δe| ~ 1e-9
                // (`solver_accuracy`), 1e-6 leaves margin.
                if let Some(e) = damping.hertz_restitution() {
                    let collision = NormalCollision::from_scene(&scene);
                    for v0 in [0.1, 1.0, 3.0].map(|f| f * scene.scales.v_g) {
                        let e_eff = collision.solve(v0).e_eff;
                        assert!(
                            (e_eff - e).abs() < 1e-6,
                            "`{}` at {v0}: {e_eff} vs {e}",
                            m.name
                        );
                    }
                }
            }
            Slot::Tangential | Slot::Rolling | Slot::Twisting => {}
        }
    }
    // Each normal law has its own line in the per-law figures.
    let mut distinct = names.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), names.len(), "{names:?}");
}

/// The report text of every law is today's, byte for byte (parameter tables, figure titles).
#[test]
fn model_labels_are_the_report_text() {
    let labels = [
        ("normal = hertz", "hertz", "none"),
        (
            "normal = dmt(surface_energy = 0.003 J/m^2)\n damping = restitution(0.8)",
            "dmt, σ = 0.003 J/m²",
            "restitution(0.8)",
        ),
        (
            "normal = jkr(surface_energy = 1.23456e-5 J/m^2)\n damping = restitution(0.123456)",
            "jkr, σ = 1.235e-5 J/m²",
            "restitution(0.1235)",
        ),
    ];
    for (contact, normal, damping) in labels {
        let spec = scene_with(contact).contact;
        assert_eq!(spec.normal.label(&report_number), normal);
        let damping_label = spec
            .damping
            .as_ref()
            .map_or("none".into(), |d| d.label(&report_number));
        assert_eq!(damping_label, damping);
    }
}

/// Every measurement without required parameters builds from its registry defaults alone,
/// as the measurement of its own keyword; `trap_depth`'s default z0 is the scene's constant.
#[test]
fn every_registered_measurement_builds_from_its_defaults() {
    let scene = scene_with("normal = hertz");
    for m in registry::MEASURES {
        if m.params.iter().any(|k| k.required) {
            continue;
        }
        let built = dsl::defaults::measure(m.name, &scene.scales);
        assert_eq!(built.keyword(), m.name);
    }
    let below =
        percolate::measure::trap_depth::below(&dsl::defaults::measure("trap_depth", &scene.scales));
    assert_eq!(below, DEFAULT_Z0_DL * scene.scales.d_l);
}

/// The dashpot from the net force, frozen in the 3-D law with DMT, is
/// `damp √(m_f max(0, K δ^{3/2} − F_c)/δ)` with the law's own pull-off F_c: zero up to the
/// overlap where the Hertz force reaches F_c, the definition beyond it (docs/physics.md §3.2).
#[test]
fn the_net_force_dashpot_uses_the_normal_laws_pull_off() {
    use percolate::physics::contact::damping::restitution_net::net_restitution_damping;
    let scene = scene_with("normal = dmt(bond = 8)\n damping = restitution_net(0.8)");
    let c = PairConstants::new(&scene.large, &scene.fine);
    let f_c = AnyNormal::new(&scene.contact.normal, &c).pull_off_force();
    assert!((f_c / (8.0 * c.fine_mass * scene.scales.g) - 1.0).abs() < 1e-12);
    let onset = (f_c / c.hertz_stiffness).powf(2.0 / 3.0);
    for ratio in [0.5, 0.99, 1.01, 2.0, 10.0] {
        let overlap = ratio * onset;
        let mut k = kinematics(overlap, DVec3::Z, DVec3::ZERO, 1e-7);
        k.velocity = -0.01 * DVec3::Z;
        let eta = visit_contact_law(&scene, Once(k)).normal_damping;
        let expected = net_restitution_damping(0.8, c.fine_mass, c.hertz_stiffness, f_c, overlap);
        if ratio < 1.0 {
            assert_eq!(eta, 0.0, "{ratio}");
        } else {
            assert!(expected > 0.0);
            assert!(
                (eta / expected - 1.0).abs() < 1e-12,
                "{ratio}: {eta} against {expected}"
            );
        }
    }
}
