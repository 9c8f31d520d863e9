//! Oblique impacts of one fine on one fixed sphere with friction, rolling and twisting
//! resistance (Mindlin + SDS + Marshall, docs/physics.md §4–§6): the adaptive integrator's
//! tangential restitution, spin and rebound angle against a converged reference.
//!
//! The reference is independent of the adaptive scheme: the fixed-step LAMMPS velocity
//! Verlet of §7.1 (`standard`) and the synchronized scheme of §7.2, both first order in Δt,
//! at Δt = t_c/`REFERENCE_STEPS` and half of it, extrapolated (Richardson, `2 f(h/2) −
//! f(h)`). The impact starts at δ = 0 on the step grid (no onset phase), and every outcome
//! is read at one grid time T after the fine has left the contact, so that free flight
//! (exact in every scheme under constant g) adds nothing. The two extrapolations
//! cross-check each other: the schemes differ at first order (n_half against n_full), so
//! their agreement after extrapolation measures what is left of the reference's error.

use crate::physics_support::*;

use glam::DVec3;
use percolate::bench::kernel::impact_steps;
use percolate::engine::fine::{ActiveContacts, FineState};
use percolate::engine::integrator::{ImpactSteps, StepParams, initial_forces, step};
use percolate::physics::collision::NormalCollision;
use percolate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use percolate::scene::*;

/// Steps per t_c of the coarser reference run (the finer takes twice as many).
const REFERENCE_STEPS: f64 = 40_000.0;
/// The outcome is read at T = this many t_c after the onset (every case below has left
/// its contact by then; asserted).
const T_TC: f64 = 6.0;

/// What an oblique impact leaves: all read at the grid time T, in the impact's frame
/// (normal ẑ, incidence in the x–z plane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Tangential restitution `v_x(T)/v_x0` (of the centre).
    pub e_t: f64,
    /// Normal restitution `v_z(T)/v_n0` (gravity's pull over T − t_sep included, the same
    /// for every scheme).
    pub e_n: f64,
    /// Spin `R_f ω_y(T)/v_x0` (1 for rolling without slip at the impact's speed).
    pub spin: f64,
    /// Rebound angle from the normal, `atan(v_x/v_z)` at T, rad.
    pub angle: f64,
    /// Force evaluations of the run.
    pub evaluations: u64,
}

impl Outcome {
    /// Largest difference of e_t, spin and angle (rad) from `r`.
    pub fn error(&self, r: &Outcome) -> f64 {
        (self.e_t - r.e_t)
            .abs()
            .max((self.spin - r.spin).abs())
            .max((self.angle - r.angle).abs())
    }
    fn extrapolate(coarse: &Outcome, fine: &Outcome) -> Outcome {
        let r = |a: f64, b: f64| 2.0 * b - a;
        Outcome {
            e_t: r(coarse.e_t, fine.e_t),
            e_n: r(coarse.e_n, fine.e_n),
            spin: r(coarse.spin, fine.spin),
            angle: r(coarse.angle, fine.angle),
            evaluations: coarse.evaluations + fine.evaluations,
        }
    }
}

/// One oblique case: the quickstart's contact model (E 10 MPa, Mindlin μ, SDS μ_r 0.5 with
/// its default spring and dashpot, Marshall twisting) with DMT Bo (Bo 0: Hertz) and e_n.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    pub bond: f64,
    pub e_n: f64,
    pub mu: f64,
    /// Incidence from the normal, degrees.
    pub incidence: f64,
    /// Normal impact speed, m/s.
    pub v_n: f64,
}

impl Case {
    pub fn scene(&self) -> Scene {
        let mut s = scene(
            1e7,
            full_contact(self.bond, self.e_n, self.mu),
            Experiment::Collision { speeds: vec![] },
        );
        s.experiment = Experiment::Pair {
            drop: 0.0,
            offset: 0.0,
            until: 1.0,
            dt: 0.1 * s.scales.t_c,
            integrator: Integrator::default(),
        };
        s
    }
}

/// The cases of the target: incidence 20–60°, DMT Bo 0 and 8, e_n 0.8 and 0.2, μ 0.1 and
/// 0.3; normal speed v_g, or 2 v_cr where the head-on threshold (1-D, with gravity) is
/// faster, so that every case rebounds.
pub fn cases() -> Vec<Case> {
    let mut out = vec![];
    for bond in [0.0, 8.0] {
        for e_n in [0.8, 0.2] {
            for mu in [0.1, 0.3] {
                for incidence in [20.0, 40.0, 60.0] {
                    let mut c = Case {
                        bond,
                        e_n,
                        mu,
                        incidence,
                        v_n: 0.0,
                    };
                    let s = c.scene();
                    let m =
                        percolate::physics::params::PairConstants::new(&s.large, &s.fine).fine_mass;
                    let v_cr = NormalCollision::with_mass(&s, m)
                        .with_external_force(m * s.scales.g)
                        .critical_velocity()
                        .v_cr;
                    c.v_n = s.scales.v_g.max(2.0 * v_cr);
                    out.push(c);
                }
            }
        }
    }
    out
}

struct Run {
    case: Case,
    scene: Scene,
    params: StepParams,
}

impl ContactVisitor for Run {
    type Output = Outcome;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Outcome {
        let p = self.params;
        let target = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
        let reach = self.scene.large.radius() + self.scene.fine.radius();
        let v_x = self.case.v_n * self.case.incidence.to_radians().tan();
        // Touching (δ = 0) at t = 0, on the step grid.
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach));
        fine.velocity = DVec3::new(v_x, 0.0, -self.case.v_n);
        let mut contacts = ActiveContacts::<L::History>::new();
        initial_forces(&law, &mut fine, &mut contacts, target, &p);
        let steps = (T_TC * self.scene.scales.t_c / p.dt).round() as u64;
        let mut evaluations = 0;
        let mut touched = false;
        let mut left = false;
        for _ in 0..steps {
            let ev = step(&law, &mut fine, &mut contacts, target, &p);
            touched |= ev.contacts_after > 0 || ev.new_contacts > 0;
            left |= touched && ev.contacts_after == 0;
            evaluations += u64::from(ev.substeps);
        }
        assert!(
            left && contacts.is_empty() && fine.lead == 0.0,
            "{:?} under {:?}: still in contact at T",
            self.case,
            p.integrator
        );
        Outcome {
            e_t: fine.velocity.x / v_x,
            e_n: fine.velocity.z / self.case.v_n,
            spin: self.scene.fine.radius() * fine.angular_velocity.y / v_x,
            angle: fine.velocity.x.atan2(fine.velocity.z),
            evaluations,
        }
    }
}

/// `case` integrated with `integrator` at Δt = `dt_tc` t_c (the adaptive impact steps
/// measured for the law first, as the pair and percolation engines do).
pub fn run(case: &Case, integrator: Integrator, dt_tc: f64) -> Outcome {
    let scene = case.scene();
    let dt = dt_tc * scene.scales.t_c;
    let params = StepParams {
        cap_margin: None,
        impact_steps: match integrator {
            Integrator::Adaptive { .. } => impact_steps(&scene, dt, integrator),
            _ => ImpactSteps::uniform(0.0),
        },
        ..StepParams::for_scene(&scene, dt, integrator)
    };
    visit_contact_law(
        &scene.clone(),
        Run {
            case: *case,
            scene,
            params,
        },
    )
}

/// The Richardson-extrapolated fixed-step reference of `case` with `integrator` (standard
/// or synchronized).
pub fn reference_with(case: &Case, integrator: Integrator) -> Outcome {
    let coarse = run(case, integrator, 1.0 / REFERENCE_STEPS);
    let fine = run(case, integrator, 0.5 / REFERENCE_STEPS);
    Outcome::extrapolate(&coarse, &fine)
}

/// The reference of `case` (the standard scheme's extrapolation).
pub fn reference(case: &Case) -> Outcome {
    reference_with(case, Integrator::Standard)
}

/// The reference is converged: the standard and synchronized extrapolations agree to
/// 2e-6 in e_t, spin and angle on every target case (a quarter of the smallest error the
/// tests below resolve, 10 × 1e-6 at the tightest tolerance of the ladder, is 2.5e-6).
#[test]
fn reference_extrapolations_agree() {
    let mut worst = (0.0, String::new());
    for case in cases() {
        let a = reference_with(&case, Integrator::Standard);
        let b = reference_with(&case, Integrator::Synchronized);
        let d = a.error(&b);
        println!("{case:?}\n  standard {a:?}\n  synchronized {b:?}\n  difference {d:.2e}");
        if d > worst.0 {
            worst = (d, format!("{case:?}"));
        }
    }
    println!("worst difference {worst:?}");
    assert!(worst.0 < 2e-6, "{worst:?}");
}

/// The adaptive scheme's errors over the tolerance ladder (printed; the measurement of
/// docs/performance.md).
#[test]
#[ignore = "measurement: prints the adaptive errors over the tolerance ladder (≈ 1 min)"]
fn measure_tolerance_ladder() {
    for case in cases() {
        let r = reference(&case);
        println!("{case:?}\n  reference {r:?}");
        for tol in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
            let a = run(&case, Integrator::Adaptive { tolerance: tol }, 0.1);
            println!(
                "  tol {tol:.0e}: e_t {:+.2e} spin {:+.2e} angle {:+.2e} e_n {:+.2e} evals {}",
                a.e_t - r.e_t,
                a.spin - r.spin,
                a.angle - r.angle,
                a.e_n - r.e_n,
                a.evaluations
            );
        }
    }
}

/// `case` under the adaptive scheme with `n` impact sub-steps per contact time at every
/// speed (the order of the scheme itself, without the calibrated table).
pub fn run_uniform(case: &Case, n: f64) -> Outcome {
    let scene = case.scene();
    let integrator = Integrator::Adaptive { tolerance: 1e-6 };
    let dt = 0.1 * scene.scales.t_c;
    let params = StepParams {
        cap_margin: None,
        impact_steps: ImpactSteps {
            graded: false,
            ..ImpactSteps::uniform(n)
        },
        ..StepParams::for_scene(&scene, dt, integrator)
    };
    visit_contact_law(
        &scene.clone(),
        Run {
            case: *case,
            scene,
            params,
        },
    )
}

#[test]
#[ignore = "measurement: the order of the adaptive step at uniform impact sub-steps"]
fn measure_uniform_order() {
    for case in cases() {
        let r = reference(&case);
        println!("{case:?}\n  reference {r:?}");
        for n in [25.0, 50.0, 100.0, 200.0, 400.0] {
            let a = run_uniform(&case, n);
            println!(
                "  n {n}: e_t {:+.2e} spin {:+.2e} angle {:+.2e} e_n {:+.2e} evals {}",
                a.e_t - r.e_t,
                a.spin - r.spin,
                a.angle - r.angle,
                a.e_n - r.e_n,
                a.evaluations
            );
        }
    }
}

/// The tolerances of the ladder the targets are asserted on (1e-2 is below the table's
/// floor of 8 sub-steps per contact time for these laws and is measured only).
const LADDER: [f64; 4] = [1e-3, 1e-4, 1e-5, 1e-6];

/// Worst error (e_t, spin, angle) over the target cases at each tolerance of [`LADDER`],
/// with the case that has it.
fn ladder_worst() -> Vec<(f64, f64, Case)> {
    let cases = cases();
    let references: Vec<Outcome> = cases.iter().map(reference).collect();
    LADDER
        .iter()
        .map(|&tol| {
            let mut worst = (tol, 0.0, cases[0]);
            for (case, r) in cases.iter().zip(&references) {
                let e = run(case, Integrator::Adaptive { tolerance: tol }, 0.1).error(r);
                if e > worst.1 {
                    worst = (tol, e, *case);
                }
            }
            println!("tol {tol:.0e}: worst {:.2e} at {:?}", worst.1, worst.2);
            worst
        })
        .collect()
}

/// Target: at every tolerance of the ladder, the tangential restitution, spin (R_f ω/v_t0)
/// and rebound angle (rad) of every target case are within 10 × tolerance of the reference
/// (whose own error, ≤ 2.4e-8 by `reference_extrapolations_agree`, is 1/400 of the tightest
/// bound), and the worst error falls with the tolerance at the declared order (error ∝
/// tolerance, second order in the sub-step): the slope of log(worst) against log(tol) from
/// 1e-3 to 1e-6 is within [0.75, 1.25] (an order 1.5–2.5 in h; first order, the scheme
/// before the spin's implicit dashpot, is 0.5).
#[test]
fn adaptive_oblique_within_10_tolerances_at_the_declared_order() {
    let worst = ladder_worst();
    for &(tol, e, case) in &worst {
        assert!(e < 10.0 * tol, "tol {tol:e}: error {e:e} at {case:?}");
    }
    let (first, last) = (worst[0], worst[worst.len() - 1]);
    let slope = (first.1 / last.1).ln() / (first.0 / last.0).ln();
    println!("slope {slope:.3}");
    assert!((0.75..=1.25).contains(&slope), "slope {slope}");
}
