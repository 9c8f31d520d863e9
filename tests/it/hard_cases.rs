//! Hard cases of the integrators through the real percolation engine, watched by engine hooks
//!: each against an analytic result (a static equilibrium, energy
//! conservation, a sticking threshold far above the impact speed) with its tolerance
//! justified where it is asserted.

use glam::DVec3;
use percolate::bed::Bed;
use percolate::dsl::load_source;
use percolate::engine::fine::FineState;
use percolate::engine::hooks::{ContactStart, FineHooks, Frame, Hooks, Step};
use percolate::engine::percolation::{EngineError, EngineSettings, FinalState, run_percolation};
use percolate::measure::energy::{EnergyRecorder, EnergyScales};
use percolate::physics::params::PairConstants;
use percolate::scene::{Experiment, Integrator, Scene};
use std::path::Path;

/// A percolation scene (glass, d_l = 4 mm, d_f = d_l/7) with the given contact block body,
/// Young's modulus, count and `until`; the default adaptive integrator at dt = 0.1 t_c.
fn scene(contact: &str, young: &str, count: u32, until_tg: f64) -> Scene {
    scene_sized(contact, young, 7.0, count, until_tg)
}

/// [`scene`] with d_f = d_l / `size_ratio`.
fn scene_sized(contact: &str, young: &str, size_ratio: f64, count: u32, until_tg: f64) -> Scene {
    let source = format!(
        r#"name = "hard-case"
seed = 7
material glass {{ density = 2500 kg/m^3  young = {young}  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = 4 mm / {size_ratio} }}
contact fine large {{ {contact} }}
bed {{ particle = large  box = [3, 3, 2] * d_l  solid_fraction = 0.3 }}
percolation {{ fines = fine  count = {count}  release = d_f + d_l  until = {until_tg} t_g  dt = 0.1 t_c }}
"#
    );
    let scenario = load_source(Path::new("hard-case.scn"), &source, &[])
        .unwrap_or_else(|d| panic!("hard-case scenario does not check: {d:?}"));
    scenario.points.into_iter().next().unwrap()
}

/// One layer of spheres on a square lattice of spacing `s` (in d_l), `n × n` in a periodic
/// box of side `n s`, centres at (i s, (j + ½) s, d_l/2): the pores sit at ((i + ½) s, j s),
/// so the row of pores at y = 0 straddles the periodic boundary (and a column of spheres
/// the x boundary).
fn lattice(scene: &Scene, n: usize, s: f64) -> Bed {
    let d = scene.large.diameter;
    let mut centres = Vec::new();
    for i in 0..n {
        for j in 0..n {
            centres.push(DVec3::new(
                i as f64 * s * d,
                (j as f64 + 0.5) * s * d,
                0.5 * d,
            ));
        }
    }
    Bed {
        diameters: vec![d; centres.len()],
        centres,
        box_size: [n as f64 * s * d, n as f64 * s * d, 2.0 * d],
    }
}

fn set_until_steps(scene: &mut Scene, steps: f64) {
    if let Experiment::Percolation { until, dt, .. } = &mut scene.experiment {
        *until = steps * *dt;
    }
}

/// Test observer: the energy relative to release at every integrated step (two-sided),
/// contacts per step, crossings of the periodic boundary while in contact.
#[derive(Clone, Debug)]
struct Watch {
    scales: EnergyScales,
    release: f64,
    /// Extremes of E(t) − E_release, J.
    low: f64,
    high: f64,
    /// The energy error at each contact end, J (for the drift test).
    at_separation: Vec<f64>,
    /// Per contact phase ended: (change of E over the phase, largest kinetic energy at an
    /// onset in it, whether two spheres were touched at once), J.
    impacts: Vec<(f64, f64, bool)>,
    /// E − E_release when the current contact phase began, its largest onset kinetic
    /// energy, and whether it had a two-sphere step.
    phase: (f64, f64, bool),
    touching: bool,
    multi_contact_steps: u64,
    /// Periodic cell of the last in-contact step, and crossings seen while in contact.
    cell: Option<(i64, i64)>,
    boundary_crossings: u32,
    steps: u64,
}

impl FineHooks for Watch {
    fn on_release(&mut self, frame: &Frame, fine: &FineState) {
        self.release = self.scales.energy(frame, fine);
    }
    fn on_contact_start(&mut self, _frame: &Frame, start: &ContactStart, _fine: &FineState) {
        let kinetic = 0.5 * self.scales.mass * start.v_before.length_squared();
        self.phase.1 = self.phase.1.max(kinetic);
    }
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        let e = self.scales.energy(frame, fine) - self.release;
        self.low = self.low.min(e);
        self.high = self.high.max(e);
        if step.contacts >= 2 {
            self.multi_contact_steps += 1;
            self.phase.2 = true;
        }
        if self.touching && !step.touching {
            self.at_separation.push(e);
            self.impacts
                .push((e - self.phase.0, self.phase.1, self.phase.2));
        }
        if !step.touching {
            self.phase = (e, 0.0, false);
        }
        self.touching = step.touching;
        self.steps += 1;
        let wrapped = frame.grid.wrap(fine.position);
        let l = fine.position - wrapped;
        let cell = (
            (l.x / frame.grid.box_xy()[0]).round() as i64,
            (l.y / frame.grid.box_xy()[1]).round() as i64,
        );
        if step.touching {
            if self.cell.is_some_and(|c| c != cell) {
                self.boundary_crossings += 1;
            }
            self.cell = Some(cell);
        } else {
            self.cell = None;
        }
    }
}

struct WatchAll(EnergyScales);

impl Hooks for WatchAll {
    type Fine = Watch;
    fn fine(&self, _index: u32) -> Watch {
        Watch {
            scales: self.0,
            release: f64::NAN,
            low: 0.0,
            high: 0.0,
            at_separation: Vec::new(),
            impacts: Vec::new(),
            phase: (0.0, 0.0, false),
            touching: false,
            multi_contact_steps: 0,
            cell: None,
            boundary_crossings: 0,
            steps: 0,
        }
    }
}

struct Energy(EnergyScales);

impl Hooks for Energy {
    type Fine = EnergyRecorder;
    fn fine(&self, _index: u32) -> EnergyRecorder {
        EnergyRecorder::new(self.0)
    }
}

const FRICTIONLESS_ELASTIC: &str = "normal = hertz  damping = restitution(1)";

/// e_n = 1, no friction: every force is conservative, so E(t) = E_release exactly and the
/// account is two-sided. Fines bounce for 100 t_g in the pores of a lattice (pores on the
/// periodic boundaries), cross the boundary while in contact and touch two spheres at once.
/// Bounds, from the adaptive integrator's contract (accuracy.rs): a single-sphere elastic
/// bounce changes E by ≤ 1e-8 of the impact energy (measured 9.6e-9), so each
/// single-sphere contact phase here stays within 2e-7 m_f g d_l (the scheme before the
/// graded impact step lost up to 9.5e-7 per bounce and fails this). A phase touching two
/// spheres at once changes the step in the middle of the other contact, an O(h²) error of
/// either sign: measured up to 5e-6 m_f g d_l (gains up to 2e-6; the earlier scheme lost up
/// to 5e-6), bounded by the tolerance's share of the phase's impact energy (the error
/// the tolerance sets for one impact). At contact ends no fine may be above its release
/// energy by more than that share; inside a contact the sub-step error may transiently
/// reach 1e-4 m_f g d_l (measured: 4.7e-5; it cancels by the contact's end); over the
/// ≲ 100 contacts of a fine E stays within 1e-4 m_f g d_l of E_release.
#[test]
fn elastic_frictionless_fines_conserve_energy_across_the_boundary_and_in_pores() {
    let s = scene(FRICTIONLESS_ELASTIC, "10 MPa", 12, 100.0);
    let bed = lattice(&s, 4, 0.75);
    let scales = EnergyScales::of(&s);
    let run = run_percolation(
        &s,
        &bed,
        &WatchAll(scales),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap();
    let unit = scales.unit;
    let (mut crossings, mut multi) = (0, 0);
    for (w, f) in run.observers.iter().zip(&run.fines) {
        println!(
            "fine {}: E − E0 in [{:.3e}, {:.3e}] m g d_l over {} steps, {} contacts, {} crossings, {} two-sphere steps",
            f.fine,
            w.low / unit,
            w.high / unit,
            w.steps,
            f.collisions,
            w.boundary_crossings,
            w.multi_contact_steps
        );
        let tolerance = Integrator::DEFAULT_TOLERANCE;
        let largest_impact = w.impacts.iter().map(|i| i.1).fold(0.0, f64::max);
        let gain_at_ends = w
            .at_separation
            .iter()
            .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        assert!(
            gain_at_ends < tolerance * largest_impact,
            "fine {} gained energy: {:.3e} m g d_l",
            f.fine,
            gain_at_ends / unit
        );
        for &(change, impact, two_spheres) in &w.impacts {
            if two_spheres {
                assert!(
                    change.abs() < tolerance * impact,
                    "fine {}: a two-sphere contact changed E by {:.3e} of its impact energy",
                    f.fine,
                    change / impact
                );
            } else {
                assert!(
                    change.abs() / unit < 2e-7,
                    "fine {}: a single-sphere bounce changed E by {:.3e} m g d_l",
                    f.fine,
                    change / unit
                );
            }
        }
        let worst_two = w
            .impacts
            .iter()
            .filter(|i| i.2)
            .map(|i| i.0 / unit)
            .fold(0.0, |a: f64, b| if b.abs() > a.abs() { b } else { a });
        println!(
            "  largest onset kinetic energy {:.3e} m g d_l; worst two-sphere change {:.3e}",
            largest_impact / unit,
            worst_two
        );
        assert!(w.high / unit < 1e-4, "fine {}: in-contact excess", f.fine);
        assert!(w.low / unit > -1e-4, "fine {} drifted", f.fine);
        crossings += w.boundary_crossings;
        multi += w.multi_contact_steps;
        assert_ne!(
            f.state,
            FinalState::Trapped,
            "an elastic fine cannot come to rest"
        );
    }
    assert!(
        crossings > 0,
        "no fine crossed the periodic boundary in contact"
    );
    assert!(multi > 0, "no fine touched two spheres at once");
}

/// No secular drift: the energy error at contact ends, over the first and the last third
/// of each fine's contacts, stays within the per-bounce bound times the contacts so far
/// (a drift that grows faster than linearly, or a gain, fails). Measured with the test
/// above's setting; a linear loss of ≈ 8.7e-7 per bounce is the known shortfall (docs/performance.md).
#[test]
fn elastic_energy_error_grows_at_most_linearly_with_the_bounces() {
    let s = scene(FRICTIONLESS_ELASTIC, "10 MPa", 6, 100.0);
    let bed = lattice(&s, 4, 0.75);
    let scales = EnergyScales::of(&s);
    let run = run_percolation(
        &s,
        &bed,
        &WatchAll(scales),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap();
    for w in &run.observers {
        let e = &w.at_separation;
        if e.len() < 30 {
            continue;
        }
        let n = e.len() as f64;
        // Bound per bounce: 2e-6 m_f g d_l, twice the measured loss at v_g (impacts in the
        // lattice reach ≈ 1.5 v_g, energy ∝ v²).
        let per_bounce = 2e-6 * scales.unit;
        let last = e[e.len() - 1].abs();
        println!(
            "{} separations, error at the last {:.3e} m g d_l ({:.3e} per bounce)",
            e.len(),
            last / scales.unit,
            last / scales.unit / n
        );
        assert!(last <= per_bounce * n, "drift beyond linear: {last:e} J");
        for (k, x) in e.iter().enumerate() {
            assert!(x.abs() <= per_bounce * (k + 1) as f64 + 1e-6 * scales.unit);
        }
    }
}

/// A frictionless Hertz fine comes to rest in the pore of four spheres (square lattice,
/// spacing 0.75 d_l: the pore centre is a minimum of the potential) and stays there for 10⁶
/// steps (not retired). Analytic equilibrium: 4 K δ^{3/2} cos θ = m g with
/// D = R_l + R_f − δ, cos θ = √(D² − s²/2)/D, solved by bisection to 1e-15 relative.
/// Bounds: horizontal position within 1e-9 d_l of the pore centre and δ within 1e-6 of
/// δ_eq (the damped rest converges geometrically; 10⁶ steps leave round-off only), energy
/// never above release by more than 1e-6 m_f g d_l.
#[test]
fn a_fine_rests_in_a_pore_throat_for_a_million_steps() {
    let mut s = scene(
        "normal = hertz  damping = restitution(0.5)",
        "10 MPa",
        3,
        1.0,
    );
    set_until_steps(&mut s, 1e6);
    let spacing = 0.75;
    let bed = lattice(&s, 4, spacing);
    let settings = EngineSettings {
        retire: false,
        ..EngineSettings::default()
    };
    let scales = EnergyScales::of(&s);
    let run = run_percolation(&s, &bed, &Energy(scales), &settings, &|_| {}).unwrap();
    let c = PairConstants::new(&s.large, &s.fine);
    let d_l = s.scales.d_l;
    let (reach, half_diag) = (c.fine_radius + c.large_radius, spacing * d_l / 2f64.sqrt());
    let weight = c.fine_mass * s.scales.g;
    let net = |delta: f64| {
        let d = reach - delta;
        4.0 * c.hertz_stiffness * delta.powf(1.5) * (d * d - half_diag * half_diag).sqrt() / d
            - weight
    };
    let (mut lo, mut hi) = (0.0, 1e-3 * d_l);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if net(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    let delta_eq = 0.5 * (lo + hi);
    let z_eq = 0.5 * d_l + ((reach - delta_eq).powi(2) - half_diag * half_diag).sqrt();
    for (f, e) in run.fines.iter().zip(&run.observers) {
        // Pore centres at ((i + ½) s, j s): the offset from the nearest, in s.
        let offset = |x: f64| {
            let u = (x / (spacing * d_l)).fract();
            if u > 0.5 { u - 1.0 } else { u }
        };
        let (px, py) = (
            offset(f.position.x - 0.5 * spacing * d_l),
            offset(f.position.y),
        );
        let dz = f.position.z - z_eq;
        println!(
            "fine {}: {:?}, {} contacts, pore offset ({:.2e}, {:.2e}) s, dz/δ_eq = {:.2e}, excess {:?}",
            f.fine,
            f.state,
            f.contacts_at_end,
            px,
            py,
            dz / delta_eq,
            e.worst_excess_mgdl()
        );
        assert_eq!((f.state, f.contacts_at_end), (FinalState::Trapped, 4));
        assert!(px.abs() * spacing < 1e-9 && py.abs() * spacing < 1e-9);
        assert!(
            dz.abs() < 1e-6 * delta_eq,
            "dz = {dz:e} m, δ_eq = {delta_eq:e} m"
        );
        assert!(e.worst_excess_mgdl().unwrap() < 1e-6);
    }
}

/// Three touching spheres (centres an equilateral triangle of side d_l at z = d_l/2) tiled
/// as a periodic triangular layer, 4 × 4 spheres in a 4 d_l × 2√3 d_l box, shifted so that
/// the centroid of one "up" triangle lies under `above` (x, y): that throat is the one a
/// fine released at `above` falls into. Returns the bed and the throat's circumradius.
fn triangle_throat_under(scene: &Scene, above: DVec3) -> (Bed, f64) {
    let d = scene.large.diameter;
    let (n, m) = (4, 4);
    let row = d * 3f64.sqrt() / 2.0;
    let box_size = [n as f64 * d, m as f64 * row, 2.0 * d];
    // Spheres (0, 0), (d, 0), (d/2, row) form an up triangle; its centroid (d/2, row/3).
    let shift = DVec3::new(above.x - 0.5 * d, above.y - row / 3.0, 0.0);
    let centres: Vec<DVec3> = (0..n)
        .flat_map(|i| (0..m).map(move |j| (i, j)))
        .map(|(i, j)| {
            let x = (i as f64 + 0.5 * (j % 2) as f64) * d + shift.x;
            let y = j as f64 * row + shift.y;
            DVec3::new(
                x.rem_euclid(box_size[0]),
                y.rem_euclid(box_size[1]),
                0.5 * d,
            )
        })
        .collect();
    let bed = Bed {
        diameters: vec![d; centres.len()],
        centres,
        box_size,
    };
    (bed, d / 3f64.sqrt())
}

/// A fine at rest in the throat of three touching spheres (a hard case): for both
/// the adaptive default and the paper's synchronized scheme, and for Hertz and DMT Bo 8
/// (frictionless, e_n = 0.5), one fine released exactly above the throat's centroid falls
/// into it, must rest on all three spheres and stays there for 10⁶ steps (not retired).
///
/// d_f = d_l/6: three touching spheres leave a throat of radius (2/√3 − 1) R_l = d_l/12.9
/// in their plane, which a d_l/7 fine passes through (the geometric filtration limit,
/// d_l/d_f > 6.46); a d_l/6 fine cannot, so its rest is set by the contacts alone.
///
/// Analytic equilibrium (force balance along z, the horizontal components cancel by
/// symmetry): 3 F_n(δ) cos θ = m_f g with D = R_l + R_f − δ, cos θ = √(D² − r_c²)/D
/// (r_c = d_l/√3 the circumradius) and F_n = K δ^{3/2} (Hertz) or K δ^{3/2} − Bo m_f g
/// (DMT, pull-off force F_c = Bo m_f g, docs/physics.md §2.2), K = (4/3) E* √r_eff;
/// F_n cos θ is monotone in δ on [0, 10⁻³ d_l], solved by bisection to round-off. Bounds
/// (as the four-sphere test): centre on the throat axis within 1e-9 d_l, height within
/// 1e-6 δ_eq of the equilibrium (the damped rest converges geometrically; 10⁶ steps leave
/// round-off only), energy never above release by more than 1e-6 m_f g d_l.
#[test]
fn a_fine_rests_on_three_spheres_in_a_triangular_throat() {
    use percolate::scene::Integrator;
    let cases = [
        ("normal = hertz  damping = restitution(0.5)", 0.0),
        ("normal = dmt(bond = 8)  damping = restitution(0.5)", 8.0),
    ];
    for (contact, bond) in cases {
        for integrator in [Integrator::default(), Integrator::Synchronized] {
            let mut s = scene_sized(contact, "10 MPa", 6.0, 1, 1.0);
            set_until_steps(&mut s, 1e6);
            let Experiment::Percolation {
                integrator: i,
                release,
                ..
            } = &mut s.experiment
            else {
                unreachable!()
            };
            *i = integrator;
            let release = *release;
            let d_l = s.scales.d_l;
            // The release point of fine 0 depends only on the seed and the box, not on the
            // bed's content: build the layer around it.
            let probe = triangle_throat_under(&s, DVec3::ZERO).0;
            let z_release = 0.5 * d_l + release;
            let above = percolate::engine::percolation::release_position(
                s.seed,
                0,
                [probe.box_size[0], probe.box_size[1]],
                z_release,
            );
            let (bed, r_c) = triangle_throat_under(&s, above);
            let settings = EngineSettings {
                retire: false,
                ..EngineSettings::default()
            };
            let scales = EnergyScales::of(&s);
            let run = run_percolation(&s, &bed, &Energy(scales), &settings, &|_| {})
                .unwrap_or_else(|e| panic!("{contact}, {integrator:?}: {e}"));
            let c = PairConstants::new(&s.large, &s.fine);
            let reach = c.fine_radius + c.large_radius;
            let weight = c.fine_mass * s.scales.g;
            let net = |delta: f64| {
                let d = reach - delta;
                let cos = (d * d - r_c * r_c).sqrt() / d;
                3.0 * (c.hertz_stiffness * delta.powf(1.5) - bond * weight) * cos - weight
            };
            let (mut lo, mut hi) = (0.0, 1e-3 * d_l);
            assert!(net(lo) < 0.0 && net(hi) > 0.0, "bracket");
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if net(mid) > 0.0 { hi = mid } else { lo = mid }
            }
            let delta_eq = 0.5 * (lo + hi);
            let z_eq = 0.5 * d_l + ((reach - delta_eq).powi(2) - r_c * r_c).sqrt();
            let f = &run.fines[0];
            let e = &run.observers[0];
            // Horizontal offset from the throat axis, wrapped into the periodic box.
            let wrap = |u: f64, l: f64| (u + 0.5 * l).rem_euclid(l) - 0.5 * l;
            let (dx, dy) = (
                wrap(f.position.x - above.x, bed.box_size[0]) / d_l,
                wrap(f.position.y - above.y, bed.box_size[1]) / d_l,
            );
            let dz = f.position.z - z_eq;
            println!(
                "{contact}, {integrator:?}: {:?}, {} contacts, {} collisions, axis offset ({dx:.2e}, {dy:.2e}) d_l, \
                 δ_eq = {:.3e} d_f, dz/δ_eq = {:.2e}, excess {:?} m_f g d_l",
                f.state,
                f.contacts_at_end,
                f.collisions,
                delta_eq / s.scales.d_f,
                dz / delta_eq,
                e.worst_excess_mgdl()
            );
            assert_eq!((f.state, f.contacts_at_end), (FinalState::Trapped, 3));
            assert!(dx.abs() < 1e-9 && dy.abs() < 1e-9, "off the throat axis");
            assert!(
                dz.abs() < 1e-6 * delta_eq,
                "dz = {dz:e} m, δ_eq = {delta_eq:e} m"
            );
            let excess = e.worst_excess_mgdl().unwrap();
            assert!(excess < 1e-6, "energy above release: {excess:e} m_f g d_l");
        }
    }
}

/// Bo = 1000: the sticking speed is far above any impact speed in a 2 d_l fall
/// (v_cr grows with Bo; at Bo 8 it is already ≈ 0.3 v_g), so every fine sticks at its first
/// contact: one collision each, all trapped, and no energy created beyond 1e-6 m_f g d_l
/// (the cohesive well is deep: U reaches −F_c δ ≈ −10³ m g δ).
#[test]
fn bond_1000_every_fine_sticks_at_first_contact_without_energy_gain() {
    let s = scene(
        "normal = dmt(bond = 1000)  damping = restitution(0.8)  tangential = mindlin(friction = 0.1)  rolling = sds(friction = 0.5)",
        "10 MPa",
        24,
        30.0,
    );
    let bed = lattice(&s, 4, 0.75);
    let scales = EnergyScales::of(&s);
    let run = run_percolation(
        &s,
        &bed,
        &Energy(scales),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap();
    for (f, e) in run.fines.iter().zip(&run.observers) {
        assert_eq!((f.state, f.collisions), (FinalState::Trapped, 1), "{f:?}");
        let excess = e.worst_excess_mgdl().unwrap();
        assert!(excess < 1e-6, "fine {}: excess {excess:e}", f.fine);
    }
}

/// e_n = 0.01 and e_n = 1, E = 1 GPa: no NaN, no energy created beyond 1e-6 m_f g d_l
/// (contacts only dissipate; the bound is one adaptive bounce's error), largest overlap
/// below the 5 % blow-up bound. At e_n = 0.01 with Bo 8 the sticking speed is far above
/// the impact speed (v_cr grows as e_n falls), so most fines never leave their first
/// contact (a fine may still slide off a sphere and land again: at least 3/4 with one).
#[test]
fn extreme_restitution_and_stiff_material_create_no_energy() {
    let cases = [
        (
            "normal = dmt(bond = 8)  damping = restitution(0.01)  tangential = mindlin(friction = 0.1)",
            "10 MPa",
            true,
        ),
        (
            "normal = dmt(bond = 8)  damping = restitution(1)  tangential = mindlin(friction = 0.1)",
            "10 MPa",
            false,
        ),
        (
            "normal = dmt(bond = 8)  damping = restitution(0.8)  tangential = mindlin(friction = 0.1)",
            "1 GPa",
            false,
        ),
    ];
    for (contact, young, all_trap) in cases {
        let s = scene(contact, young, 12, 40.0);
        let bed = lattice(&s, 4, 0.75);
        let scales = EnergyScales::of(&s);
        let run = run_percolation(
            &s,
            &bed,
            &Energy(scales),
            &EngineSettings::default(),
            &|_| {},
        )
        .unwrap_or_else(|e| panic!("{contact}, {young}: {e}"));
        let worst = run
            .observers
            .iter()
            .filter_map(EnergyRecorder::worst_excess_mgdl)
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "{contact}, E = {young}: worst excess {worst:.3e} m g d_l, max overlap {:.3e} d_f",
            run.stats.max_overlap / s.scales.d_f
        );
        assert!(worst < 1e-6 && worst.is_finite());
        assert!(run.stats.max_overlap / s.scales.d_f < 0.05);
        assert!(run.fines.iter().all(|f| f.position.is_finite()));
        if all_trap {
            let single = run.fines.iter().filter(|f| f.collisions == 1).count();
            assert!(4 * single >= 3 * run.fines.len(), "{:?}", run.fines);
        }
    }
}

/// E = 0.01 MPa: a fine hitting at ≈ v_g overlaps ≈ 1 % d_f × 1000^{2/5} ≈ 16 % d_f, past
/// the 10 % bound of the small-contact model, and that overlap is what the force law
/// gives: the run stops, and the message names a soft material, not the time step.
#[test]
fn a_soft_material_is_named_as_the_cause_not_dt() {
    let s = scene(
        "normal = dmt(bond = 8)  damping = restitution(0.8)  tangential = mindlin(friction = 0.1)",
        "0.01 MPa",
        12,
        40.0,
    );
    let bed = lattice(&s, 4, 0.75);
    let err = run_percolation(&s, &bed, &(), &EngineSettings::default(), &|_| {}).unwrap_err();
    let message = err.to_string();
    println!("{message}");
    assert!(matches!(err, EngineError::BlowUp { .. }));
    assert!(message.contains("physical") && message.contains("young"));
    assert!(!message.contains("reduce dt"));
}

/// E = 0.1 MPa, the same impacts: ≈ 1 % d_f × 100^{2/5} ≈ 6 % d_f, a physical overlap below
/// the 10 % bound (softer than the study's 1 MPa, which reaches ≈ 5 %): the run completes,
/// every fine ends in a classified state and the overlap is reported, not hidden.
#[test]
fn a_physical_overlap_past_five_percent_runs_and_is_reported() {
    let s = scene(
        "normal = dmt(bond = 8)  damping = restitution(0.8)  tangential = mindlin(friction = 0.1)",
        "0.1 MPa",
        12,
        40.0,
    );
    let bed = lattice(&s, 4, 0.75);
    let run = run_percolation(&s, &bed, &(), &EngineSettings::default(), &|_| {})
        .expect("a physical overlap below 10 % d_f is not a blow-up");
    let worst = run.stats.max_overlap / s.scales.d_f;
    assert!(worst > 0.05 && worst < 0.10, "max overlap {worst} d_f");
}

/// A fine released inside a sphere (release plane 0.2 d_l above the highest centre, below
/// R_l + R_f = 0.57 d_l): a clear error before any step, naming the fine, the sphere and
/// the smallest valid release; through the CLI a check error at `release` (file, line,
/// column, the smallest valid value), exit code 2, before any work.
#[test]
fn a_fine_released_overlapping_a_sphere_is_a_clear_error() {
    let mut s = scene(
        "normal = hertz  damping = restitution(0.8)",
        "10 MPa",
        50,
        5.0,
    );
    if let Experiment::Percolation { release, .. } = &mut s.experiment {
        *release = 0.2 * s.scales.d_l;
    }
    let bed = lattice(&s, 4, 0.75);
    let err = run_percolation(&s, &bed, &(), &EngineSettings::default(), &|_| {}).unwrap_err();
    let message = err.to_string();
    assert!(
        matches!(err, EngineError::ReleaseOverlap { .. }),
        "{message}"
    );
    assert!(message.contains("released inside bed sphere") && message.contains("release ≥"));

    let dir = std::env::temp_dir().join(format!("percolate-hard-release-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("inside.scn");
    std::fs::write(
        &file,
        r#"name = "inside"
seed = 1
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large { normal = hertz  damping = restitution(0.8) }
bed { particle = large  box = [4, 4, 3] * d_l  solid_fraction = 0.5 }
percolation { fines = fine  count = 200  release = 0.1 d_l  until = 5 t_g  dt = 0.1 t_c }
measure trap_depth { below = -2 d_l  bins = 10 }
"#,
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(["run", file.to_str().unwrap(), "--quiet", "--out"])
        .arg(dir.join("out"))
        .arg("--cache")
        .arg(dir.join("cache"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stderr}");
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("inside.scn:8:52: error: `release`")
            && stderr.contains("release ≥ R_l + R_f"),
        "{stderr}"
    );
    assert!(
        !dir.join("out").exists() && !dir.join("cache").exists(),
        "no work"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Cost of the energy account against no observer, on the quickstart's contact model and a
/// generated 8×8×12 d_l bed, 300 fines, same run (timing only, so ignored):
/// `cargo test --release --test it hard_cases::energy_account_cost -- --ignored --nocapture`.
#[test]
#[ignore]
fn energy_account_cost() {
    use crate::engine_support::{Knobs, bed_of, scene as knob_scene};
    let s = knob_scene(&Knobs {
        count: 300,
        bed: [8.0, 8.0, 12.0],
        ..Default::default()
    });
    let bed = bed_of(&s);
    let scales = EnergyScales::of(&s);
    let settings = EngineSettings::default();
    for _ in 0..2 {
        let t = std::time::Instant::now();
        let bare = run_percolation(&s, &bed, &(), &settings, &|_| {}).unwrap();
        let plain = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let with = run_percolation(&s, &bed, &Energy(scales), &settings, &|_| {}).unwrap();
        let energy = t.elapsed().as_secs_f64();
        assert_eq!(bare.fines, with.fines, "observing changes nothing");
        println!(
            "no observer {plain:.3} s, energy account {energy:.3} s (×{:.3}), {} integrated steps",
            energy / plain,
            bare.stats.contact_steps
        );
    }
}

/// The worst |E − W_nc − E_release| over all fines of `s`, in m_f g d_l.
fn worst_imbalance(s: &Scene) -> f64 {
    let bed = crate::engine_support::bed_of(s);
    let run = run_percolation(
        s,
        &bed,
        &Energy(EnergyScales::of(s)),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap();
    run.observers
        .iter()
        .filter_map(EnergyRecorder::worst_imbalance_mgdl)
        .fold(0.0, f64::max)
}

/// `measure energy` closes the account on the quickstart's contact model (DMT Bo 8,
/// e_n 0.8, Mindlin, SDS, Marshall): dissipation and slot springs are tallied as the work
/// W_nc of the non-conservative forces, so the imbalance is the integrator's error on the
/// conservative forces alone. Adaptive default (tolerance 1e-4 per impact): the energy
/// error of one impact is ≲ 0.6 × tolerance of the impact energy (≲ m_f g d_l at the
/// bed's speeds), over the ≲ 100 contacts of a fine in 20 t_g at most 100 × 1e-4 = 1e-2
/// m_f g d_l if every error added up; the bound 1e-2 is that worst case. The synchronized
/// scheme at dt = 0.1 t_c applies the normal force along n_half (first order in dt, the
/// energy jump at contact onset): its imbalance must be larger.
#[test]
fn measure_energy_closes_the_account_adaptive_far_better_than_synchronized() {
    use crate::engine_support::{Knobs, scene as knob_scene};
    let knobs = Knobs {
        count: 40,
        bed: [4.0, 4.0, 6.0],
        measures: "measure energy",
        ..Default::default()
    };
    let adaptive = knob_scene(&knobs);
    assert!(
        percolate::measure::recording::Recording::of(&adaptive, &EngineSettings::default())
            .energy
            .is_some(),
        "`measure energy` turns the account on"
    );
    let mut synchronized = adaptive.clone();
    if let Experiment::Percolation { integrator, .. } = &mut synchronized.experiment {
        *integrator = percolate::scene::Integrator::Synchronized;
    }
    let a = worst_imbalance(&adaptive);
    let s = worst_imbalance(&synchronized);
    println!("worst |imbalance|: adaptive {a:.3e}, synchronized {s:.3e} m_f g d_l");
    assert!(a.is_finite() && a < 1e-2, "adaptive imbalance {a:e}");
    assert!(s > 3.0 * a, "synchronized {s:e} against adaptive {a:e}");
}

/// A grazing impact: a frictionless elastic fine dropped 0.25 d_f onto one sphere at an
/// offset of 0.9999 (R_l + R_f) from its axis (pair experiment, adaptive default). The
/// normal speed at touch is ≈ 1.4 % of the speed, so the contact is a faint, long brush:
/// it must be seen (some sample in contact, no pass through the sphere: |x| never below
/// R_l + R_f by more than the Hertz overlap of a head-on impact at the full speed) and
/// conserve energy. Bound 1e-6 m_f g d_l: every force is conservative (e_n = 1, μ = 0),
/// and the adaptive scheme's error per bounce is ≈ 1e-6 of the impact energy (docs/performance.md),
/// which is ≤ m_f g d_l here.
#[test]
fn a_grazing_impact_is_seen_and_conserves_energy() {
    let source = r#"name = "grazing"
seed = 1
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
contact fine large { normal = hertz  damping = restitution(1) }
pair { target = large  projectile = fine  drop = 0.25 d_f  offset = 0.9999 * (d_l + d_f) / 2  until = 3 t_g  dt = 0.1 t_c }
measure trajectory
"#;
    let scenario = load_source(Path::new("grazing.scn"), source, &[])
        .unwrap_or_else(|d| panic!("grazing scenario does not check: {d:?}"));
    let s = scenario.points.into_iter().next().unwrap();
    let run = percolate::engine::pair::run_pair(&s).unwrap();
    let scales = EnergyScales::of(&s);
    let energy = |r: &percolate::engine::pair::TrajectoryRow| {
        let v = DVec3::from_array(r.velocity);
        let w = DVec3::from_array(r.angular_velocity);
        0.5 * scales.mass * v.length_squared()
            + 0.5 * scales.inertia * w.length_squared()
            + scales.mass * scales.g * r.position[2]
            + if r.overlap_m > 0.0 {
                use percolate::physics::contact::normal::NormalModel;
                scales.law.potential(r.overlap_m)
            } else {
                0.0
            }
    };
    let e0 = energy(&run.trajectory[0]);
    let worst = run
        .trajectory
        .iter()
        .map(|r| (energy(r) - e0).abs() / scales.unit)
        .fold(0.0, f64::max);
    let deepest = run
        .trajectory
        .iter()
        .map(|r| r.overlap_m)
        .fold(f64::NEG_INFINITY, f64::max);
    // Head-on Hertz overlap at the touch speed √(2 g · 0.25 d_f), an upper bound.
    let c = PairConstants::new(&s.large, &s.fine);
    let v_touch = (2.0 * s.scales.g * 0.25 * s.scales.d_f).sqrt();
    let head_on = (1.25 * c.fine_mass * v_touch * v_touch
        / (4.0 / 3.0 * c.effective_modulus * c.effective_radius.sqrt()))
    .powf(0.4);
    println!(
        "grazing: {:?}, worst |ΔE| {worst:.3e} m_f g d_l, deepest overlap {deepest:.3e} m (head-on {head_on:.3e} m)",
        run.outcome
    );
    assert!(
        run.trajectory.iter().any(|r| r.in_contact),
        "the grazing contact was missed"
    );
    assert!(deepest > 0.0 && deepest < head_on, "overlap {deepest:e} m");
    assert!(
        worst < 1e-6,
        "grazing impact energy error {worst:e} m_f g d_l"
    );
}

/// Observers side by side: the test watch and the energy account.
struct WatchAndAccount(EnergyScales);

impl Hooks for WatchAndAccount {
    type Fine = (Watch, EnergyRecorder);
    fn fine(&self, index: u32) -> (Watch, EnergyRecorder) {
        (WatchAll(self.0).fine(index), EnergyRecorder::new(self.0))
    }
}

/// Fines touching two spheres at once while sliding (the quickstart's frictional,
/// cohesive contact: DMT Bo 8, e_n 0.8, Mindlin μ 0.1, SDS, Marshall) in the pores of a
/// lattice, where a fine slides into a throat between two or more spheres: the account
/// E − W_nc − E_release closes. Bound: as for the quickstart (≲ 100 impacts of error
/// ≲ 1e-4 m_f g d_l each), 1e-2 m_f g d_l.
#[test]
fn a_fine_sliding_on_two_spheres_at_once_closes_the_energy_account() {
    let s = scene(
        "normal = dmt(bond = 8)  damping = restitution(0.8)  tangential = mindlin(friction = 0.1)  rolling = sds(friction = 0.5)  twisting = marshall",
        "10 MPa",
        12,
        30.0,
    );
    let bed = lattice(&s, 4, 0.75);
    let scales = EnergyScales::of(&s);
    let run = run_percolation(
        &s,
        &bed,
        &WatchAndAccount(scales),
        &EngineSettings::default(),
        &|_| {},
    )
    .unwrap();
    let mut multi = 0;
    let mut worst: f64 = 0.0;
    for (w, e) in &run.observers {
        multi += w.multi_contact_steps;
        worst = worst.max(e.worst_imbalance_mgdl().unwrap_or(0.0));
    }
    println!("two-sphere steps {multi}, worst |imbalance| {worst:.3e} m_f g d_l");
    assert!(multi > 0, "no fine touched two spheres at once");
    assert!(worst < 1e-2, "imbalance {worst:e} m_f g d_l");
}

// ---------------------------------------------------------------------------------------
// Is the paper's scheme biased? (docs/performance.md, "Is the paper's scheme biased?")
// ---------------------------------------------------------------------------------------

/// Per-fine terms of the three ratio estimators of one run: d_l/λ = Σ n_i / Σ S_i (censored
/// MLE, docs/physics.md §11.2: n_i = 1 for a fine trapped below z0, S_i its exposure),
/// trapped share = mean t_i, k d_l = Σ c_i / Σ D_i (collisions below z0 over the descent
/// below z0, §11.3) — computed as `measure::trap_depth::estimate` and
/// `measure::collisions::collisions_per_dl` do, per fine, so that a paired SE can be formed.
struct PerFine {
    trapped_below: Vec<f64>,
    exposure: Vec<f64>,
    trapped: Vec<f64>,
    collisions_below: Vec<f64>,
    descent: Vec<f64>,
    stats: percolate::engine::percolation::EngineStats,
}

fn per_fine(s: &Scene, bed: &Bed, integrator: percolate::scene::Integrator) -> PerFine {
    use percolate::measure::recording::{Recording, run_percolation as recorded};
    let mut s = s.clone();
    if let Experiment::Percolation {
        integrator: i, dt, ..
    } = &mut s.experiment
    {
        *i = integrator;
        *dt = percolate::bench::DEFAULT_DT_TC * s.scales.t_c;
    }
    s.measures = vec![percolate::scene::Measure::new("collisions", Vec::new())];
    let recording = Recording::of(&s, &EngineSettings::default());
    let run = recorded(&s, bed, &recording, &EngineSettings::default(), &|_| {})
        .unwrap_or_else(|e| panic!("{integrator:?}: {e}"));
    let d_l = s.scales.d_l;
    let top = bed.top();
    let z0 = s.z0_dl();
    let bottom = (bed.bottom() - top) / d_l;
    let length = z0 - bottom;
    let n = run.fines.len();
    let mut p = PerFine {
        trapped_below: vec![0.0; n],
        exposure: vec![0.0; n],
        trapped: vec![0.0; n],
        collisions_below: vec![0.0; n],
        descent: vec![0.0; n],
        stats: run.stats,
    };
    for (i, f) in run.fines.iter().enumerate() {
        assert_eq!(f.fine as usize, i, "fines in order");
        let z = (f.position.z - top) / d_l;
        let depth = z0 - z;
        match f.state {
            FinalState::Trapped if depth > 0.0 => {
                p.trapped_below[i] = 1.0;
                p.exposure[i] = depth;
            }
            FinalState::Exited => p.exposure[i] = length,
            FinalState::Free if depth > 0.0 => p.exposure[i] = depth.min(length),
            _ => {}
        }
        p.trapped[i] = f64::from(u8::from(f.state == FinalState::Trapped));
        p.descent[i] = (z0 - z.max(bottom)).max(0.0);
    }
    for c in &run.collisions() {
        if (c.z - top) / d_l < z0 {
            p.collisions_below[c.fine as usize] += 1.0;
        }
    }
    p
}

/// A ratio estimator R = Σa/Σb and its linearised per-fine influence u_i = (a_i − R b_i)/b̄
/// (so R − R_true ≈ mean u, SE = √(Σu²)/N): the delta method, valid for N ≫ 1.
fn ratio(a: &[f64], b: &[f64]) -> (f64, Vec<f64>) {
    let (sa, sb): (f64, f64) = (a.iter().sum(), b.iter().sum());
    let r = sa / sb;
    let mean_b = sb / b.len() as f64;
    (
        r,
        a.iter().zip(b).map(|(x, y)| (x - r * y) / mean_b).collect(),
    )
}

/// One quantity of the comparison: values, their own SE, the unpaired SE of the difference
/// √(SE₁² + SE₂²) and the paired SE √(Σ(u₁ − u₂)²)/N (same fines, same releases: the
/// correlation between the runs is used, not assumed away).
#[derive(Debug)]
struct Compared {
    name: &'static str,
    paper: f64,
    adaptive: f64,
    se_paper: f64,
    se_adaptive: f64,
    se_unpaired: f64,
    se_paired: f64,
}

fn compared(name: &'static str, a: (f64, Vec<f64>), b: (f64, Vec<f64>)) -> Compared {
    let n = a.1.len() as f64;
    let ss = |u: &[f64]| u.iter().map(|x| x * x).sum::<f64>().sqrt() / n;
    let d: Vec<f64> = a.1.iter().zip(&b.1).map(|(x, y)| x - y).collect();
    let (se_paper, se_adaptive) = (ss(&a.1), ss(&b.1));
    Compared {
        name,
        paper: a.0,
        adaptive: b.0,
        se_paper,
        se_adaptive,
        se_unpaired: (se_paper * se_paper + se_adaptive * se_adaptive).sqrt(),
        se_paired: ss(&d),
    }
}

/// The paper's scheme (synchronized, Δt = 0.1 t_c) against the adaptive default on the
/// first point of `file`: the same bed, the same release positions, the same estimators
/// as `percolate bench --percolation FILE` (whose paper-point table gives the same values
/// and the unpaired SE), plus the paired SE of each difference. A difference is a bias
/// when it exceeds 2 paired SE.
fn scheme_bias(file: &str) -> Vec<Compared> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let scenario = percolate::dsl::load_file(&path, &[]).unwrap_or_else(|d| panic!("{d:?}"));
    let s = scenario.points.into_iter().next().unwrap();
    let bed = percolate::bench::build_bed(&s).unwrap();
    let paper = per_fine(&s, &bed, percolate::scene::Integrator::Synchronized);
    let adaptive = per_fine(&s, &bed, percolate::scene::Integrator::default());
    let all = |p: &PerFine| vec![1.0; p.trapped.len()];
    let rows = vec![
        compared(
            "d_l/λ",
            ratio(&paper.trapped_below, &paper.exposure),
            ratio(&adaptive.trapped_below, &adaptive.exposure),
        ),
        compared(
            "trapped share",
            ratio(&paper.trapped, &all(&paper)),
            ratio(&adaptive.trapped, &all(&adaptive)),
        ),
        compared(
            "k d_l",
            ratio(&paper.collisions_below, &paper.descent),
            ratio(&adaptive.collisions_below, &adaptive.descent),
        ),
    ];
    println!("{file}: {} fines", paper.trapped.len());
    for (label, p) in [("paper", &paper), ("adaptive", &adaptive)] {
        println!(
            "  {label}: wall {:.1} s, integrated steps {:.3e}, trapped below z0 {}, max overlap {:.2e} d_f",
            p.stats.wall_seconds,
            p.stats.contact_steps as f64,
            p.trapped_below.iter().sum::<f64>(),
            p.stats.max_overlap / s.scales.d_f
        );
    }
    for r in &rows {
        let d = r.paper - r.adaptive;
        println!(
            "  {}: paper {:.4} ± {:.4}, adaptive {:.4} ± {:.4}, difference {:+.4} ± {:.4} unpaired ({:.2} SE), ± {:.4} paired ({:.2} SE)",
            r.name,
            r.paper,
            r.se_paper,
            r.adaptive,
            r.se_adaptive,
            d,
            r.se_unpaired,
            d.abs() / r.se_unpaired,
            r.se_paired,
            d.abs() / r.se_paired
        );
    }
    rows
}

/// The measurement behind docs/performance.md's "Is the paper's scheme biased?": the fig. 16 point
/// e_n = 0.4, Bo = 8, μ = 0.05, then e_n = 0.4 at Bo 24 and e_n = 0.2 at Bo 8 (10⁴ fines
/// each, paper-size bed; ≈ 20–40 CPU-s per scheme and point, so ignored):
/// `cargo test --release --test it hard_cases::paper_scheme_bias -- --ignored --nocapture`.
/// It asserts only what holds whatever the answer: finite values and SEs (an SE is 0 when
/// every fine traps in both runs).
#[test]
#[ignore]
fn paper_scheme_bias() {
    for file in [
        "scenarios/bench/bias-en0.4-bo8.scn",
        "scenarios/bench/bias-en0.4-bo24.scn",
        "scenarios/bench/bias-en0.2-bo8.scn",
    ] {
        for r in scheme_bias(file) {
            assert!(r.paper.is_finite() && r.adaptive.is_finite(), "{r:?}");
            assert!(
                r.se_paired.is_finite() && r.se_unpaired.is_finite(),
                "{r:?}"
            );
        }
    }
}

/// The bias scenarios load, run one percolation point each, and come in pairs that
/// differ only in the integrator (`percolate run scenarios/bench/` then compares like
/// for like).
#[test]
fn bench_bias_scenarios_come_in_like_for_like_pairs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/bench");
    let mut pairs = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        if path.extension().is_none_or(|e| e != "scn") || stem.ends_with("-adaptive") {
            continue;
        }
        let one = |p: &Path| {
            let s = percolate::dsl::load_file(p, &[]).unwrap_or_else(|d| panic!("{d:?}"));
            assert_eq!(s.points.len(), 1, "{}", p.display());
            s.points.into_iter().next().unwrap()
        };
        let paper = one(&path);
        let mut adaptive = one(&dir.join(format!("{stem}-adaptive.scn")));
        let Experiment::Percolation { integrator, .. } = &mut adaptive.experiment else {
            panic!("{stem}: not a percolation scenario")
        };
        assert_eq!(*integrator, percolate::scene::Integrator::default());
        *integrator = percolate::scene::Integrator::Synchronized;
        assert_eq!(
            paper, adaptive,
            "{stem}: the pair differs beyond the integrator"
        );
        pairs += 1;
    }
    assert!(pairs >= 3, "{pairs} pairs");
}

/// Every f64 value `percolate run` publishes in `out` (every column of every Parquet table)
/// must be finite: a float column may hold a null where a number is undefined (docs/outputs.md,
/// "Tables"), never a NaN or an infinity; the figures and the report print neither.
/// Returns the number of float values checked.
fn assert_published_finite(out: &Path) -> usize {
    use percolate::tables::{ColumnData, read_parquet};
    let mut checked = 0;
    let mut tables = 0;
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        match path.extension().and_then(|e| e.to_str()) {
            Some("parquet") => {
                tables += 1;
                let table = read_parquet(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
                for column in table.columns() {
                    let values: Vec<f64> = match &column.data {
                        ColumnData::F64(v) => v.clone(),
                        ColumnData::OptF64(v) => v.iter().flatten().copied().collect(),
                        _ => continue,
                    };
                    if let Some((row, x)) = values.iter().enumerate().find(|(_, x)| !x.is_finite())
                    {
                        panic!("{name}: column `{}` holds {x} (value {row})", column.name);
                    }
                    checked += values.len();
                }
            }
            // The report and the figures print no NaN and no bare `inf` (where P_t = 1 the
            // report says the collisional prediction is unbounded, in words).
            Some("svg" | "md") => {
                let text = std::fs::read_to_string(&path).unwrap();
                assert!(!text.contains("NaN"), "{name} prints a NaN");
                let bare_inf = text
                    .split(|c: char| !(c.is_alphanumeric() || c == '.'))
                    .any(|w| w.eq_ignore_ascii_case("inf") || w.eq_ignore_ascii_case("infinity"));
                assert!(!bare_inf, "{name} prints an infinity");
            }
            _ => {}
        }
    }
    assert!(tables > 0, "no table published in {}", out.display());
    checked
}

/// No NaN or infinity in any published table over the hard cases, through the
/// real pipeline (`percolate run`, every percolation measurement): no cohesion with
/// elastic contacts (nothing traps: λ undefined), Bo 1000, e_n 0.01 and 0.05, E = 1 GPa
/// and the study's softest 1 MPa; and the pair experiment on a grazing impact (offset
/// 0.9999 of the contact distance), Bo 1000 and e_n 0.01 with the trajectory and outcome
/// tables; the 1-D collision with fines that stick (no contact time: null, not NaN). A few
/// seconds: small bed, 40 fines.
#[test]
fn no_nan_or_inf_in_any_published_table_over_the_hard_cases() {
    let common = r#"material glass { density = 2500 kg/m^3  young = E  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(e_n)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
"#;
    let percolation = format!(
        r#"name = "hard-nan"
seed = 3
let Bo = 8
let e_n = 0.8
let E = 10 MPa
{common}bed {{ particle = large  box = [4, 4, 4] * d_l  solid_fraction = 0.5 }}
percolation {{ fines = fine  count = 40  release = d_f + d_l  until = 40 t_g  dt = 0.1 t_c }}
sweep (Bo, e_n, E) = [(0, 1, 10 MPa), (1000, 0.8, 10 MPa), (8, 0.01, 10 MPa), (8, 0.8, 1 GPa), (8, 0.8, 1 MPa), (0, 0.05, 10 MPa)]
measure trap_depth {{ below = -1 d_l  bins = 10 }}
measure contact_fraction
measure collisions
measure horizontal_velocity {{ bins = 20 }}
measure trapping_probability
measure energy
measure positions {{ at = [1, 10] * t_g }}
"#
    );
    let pair = format!(
        r#"name = "hard-nan-pair"
seed = 3
let Bo = 0
let e_n = 1
let E = 10 MPa
let offset = 0.9999
{common}pair {{ target = large  projectile = fine  drop = 0.25 d_f  offset = offset * (d_l + d_f) / 2  until = 5 t_g  dt = 0.1 t_c }}
sweep (Bo, e_n, offset) = [(0, 1, 0.9999), (1000, 0.8, 0.5), (8, 0.01, 0.3), (8, 0.8, 0)]
measure trajectory
measure outcome
"#
    );
    // The 1-D collision with speeds below v_cr (the fine sticks: no contact time) and far
    // above, for DMT and JKR at Bo 1000 and e_n 0.01.
    let collision = format!(
        r#"name = "hard-nan-collision"
let Bo = 8
let e_n = 0.2
let E = 10 MPa
{common}collision {{ target = large  projectile = fine  speeds = logspace(0.001, 10, 12) * v_g }}
sweep (Bo, e_n, E) = [(8, 0.2, 10 MPa), (1000, 0.01, 1 MPa), (0, 1, 1 GPa)]
measure restitution
measure critical_velocity
measure force_curve {{ overlap = linspace(-0.002, 0.01, 25) * d_f }}
"#
    );
    let dir = std::env::temp_dir().join(format!("percolate-hard-nan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, source) in [
        ("percolation", percolation),
        ("pair", pair),
        ("collision", collision),
    ] {
        let file = dir.join(format!("{name}.scn"));
        std::fs::write(&file, source).unwrap();
        let out_dir = dir.join(format!("out-{name}"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_percolate"))
            .args([
                "run",
                file.to_str().unwrap(),
                "--quiet",
                "--threads",
                "2",
                "--out",
            ])
            .arg(&out_dir)
            .arg("--cache")
            .arg(dir.join("cache"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{name}: {stderr}");
        let checked = assert_published_finite(&out_dir);
        println!("{name}: {checked} float values, all finite");
        // The 1-D collision's tables are small (3 points × 12 speeds, 25 overlaps).
        let least = if name == "collision" { 300 } else { 1000 };
        assert!(checked > least, "{name}: only {checked} values");
    }
    std::fs::remove_dir_all(&dir).ok();
}
