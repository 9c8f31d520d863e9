//! Fines among bed spheres that move relative to the fines' frame (docs/physics.md §16.3):
//! the contact kinematics with a sphere's velocity and spin, and a moving bed read from a
//! multi-frame LAMMPS dump, the way a user brings a bed sheared or shaken by another code.
//!
//! - One impact on a sphere in uniform motion is the impact on a sphere at rest, seen from
//!   a moving frame (Galilean invariance), to round-off.
//! - A fine whose surface meshes with a spinning sphere's (no slip at the contact point)
//!   feels no tangential force; without its own spin it is dragged along the surface.
//! - A dump whose frames never move is the static bed: the same tables, bit for bit.
//! - A rigidly vibrated bed given as frames (integrated in the lab, spheres moving) gives
//!   the statistics of `motion = vibration` (integrated in the bed's frame, spheres at
//!   rest, docs/physics.md §16.1): two independent formulations of one physics.
//! - The moving bed's tables do not depend on the thread count.
//! - What the engine cannot do with a moving bed is refused at check, at the `from`.

use crate::physics_support::*;
use glam::DVec3;
use percolate::bed::trajectory::{Trajectory, TrajectoryFrame};
use percolate::engine::fine::{ActiveContacts, FineState};
use percolate::engine::integrator::{
    AtRest, ImpactSteps, SphereMotion, StepParams, initial_forces, step_among,
};
use percolate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use percolate::scene::*;
use std::path::Path;
use std::process::{Command, Output};

/// A sphere in uniform motion with a fixed spin.
struct Uniform {
    velocity: DVec3,
    spin: DVec3,
}

impl SphereMotion for Uniform {
    const MOVES: bool = true;
    fn motion(&self, _: u32) -> (DVec3, DVec3) {
        (self.velocity, self.spin)
    }
}

/// The oblique-impact scene of `oblique.rs`: DMT Bo 8, e_n 0.8, Mindlin μ 0.3, SDS and
/// Marshall, E 10 MPa, at Δt = t_c/50.
fn impact_scene() -> Scene {
    let mut s = scene(
        1e7,
        full_contact(8.0, 0.8, 0.3),
        Experiment::Collision { speeds: vec![] },
    );
    s.experiment = Experiment::Pair {
        drop: 0.0,
        offset: 0.0,
        until: 1.0,
        dt: 0.02 * s.scales.t_c,
        integrator: Integrator::Synchronized,
    };
    s
}

fn params(s: &Scene, integrator: Integrator) -> StepParams {
    StepParams {
        cap_margin: None,
        impact_steps: ImpactSteps::uniform(0.0),
        ..StepParams::for_scene(s, s.experiment.dt().unwrap(), integrator)
    }
}

/// An oblique impact (30°, v_g) on one sphere, integrated for 4 t_c from first touch;
/// `frame` is the velocity of the frame the run is seen from (the sphere moves with it).
struct Impact {
    scene: Scene,
    integrator: Integrator,
    frame: DVec3,
}

/// The fine's position relative to the sphere, its velocity relative to the frame, its
/// spin, after each step.
type Path3 = Vec<(DVec3, DVec3, DVec3)>;

impl ContactVisitor for Impact {
    type Output = Path3;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> Path3 {
        let p = params(&self.scene, self.integrator);
        let reach = self.scene.large.radius() + self.scene.fine.radius();
        let v_g = self.scene.scales.v_g;
        let mut fine = FineState::at_rest(DVec3::new(0.0, 0.0, reach));
        fine.velocity = DVec3::new(v_g * 0.5, 0.0, -v_g * 0.75f64.sqrt()) + self.frame;
        let mut contacts = ActiveContacts::<L::History>::new();
        initial_forces(
            &law,
            &mut fine,
            &mut contacts,
            |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO),
            &p,
        );
        let motion = Uniform {
            velocity: self.frame,
            spin: DVec3::ZERO,
        };
        let steps = (4.0 * self.scene.scales.t_c / p.dt).round() as u64;
        let mut path = Vec::new();
        for n in 0..steps {
            let centre = self.frame * ((n + 1) as f64 * p.dt);
            let sphere = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, centre);
            if self.frame == DVec3::ZERO {
                step_among::<L, false, _>(&law, &mut fine, &mut contacts, sphere, &p, &AtRest);
            } else {
                step_among::<L, false, _>(&law, &mut fine, &mut contacts, sphere, &p, &motion);
            }
            path.push((
                fine.position - centre,
                fine.velocity - self.frame,
                fine.angular_velocity,
            ));
        }
        path
    }
}

/// Galilean invariance: the impact on a sphere moving at 3 v_g (obliquely to the impact
/// plane) is the impact on a sphere at rest, to round-off, for both fixed-step schemes.
/// The positions differ only by the frame's `u t` (≈ 1e-4 m over the run), whose round-off,
/// ≈ 1e-20 m, is 1e-12 of the ≈ 1e-8 m overlaps: a relative 1e-9 on the relative state
/// leaves three orders for its growth over the contact. A sign error in the sphere's
/// velocity would change the impact speed by 6 v_g, a wrong normal time level by O(1).
#[test]
fn an_impact_on_a_sphere_in_uniform_motion_is_the_impact_at_rest_seen_from_a_moving_frame() {
    let s = impact_scene();
    let v_g = s.scales.v_g;
    for integrator in [Integrator::Synchronized, Integrator::Standard] {
        let rest = visit_contact_law(
            &s,
            Impact {
                scene: s.clone(),
                integrator,
                frame: DVec3::ZERO,
            },
        );
        let moving = visit_contact_law(
            &s,
            Impact {
                scene: s.clone(),
                integrator,
                frame: DVec3::new(-2.0, 1.5, 1.0) * v_g,
            },
        );
        assert_eq!(rest.len(), moving.len());
        let r_f = s.fine.radius();
        let mut touched = false;
        for (k, (a, b)) in rest.iter().zip(&moving).enumerate() {
            touched |= a.0.length() < s.large.radius() + r_f;
            assert!(
                (a.0 - b.0).length() < 1e-9 * r_f,
                "{integrator:?} step {k}: separation {:?} against {:?}",
                a.0,
                b.0
            );
            assert!(
                (a.1 - b.1).length() < 1e-9 * v_g,
                "{integrator:?} step {k}: velocity {:?} against {:?}",
                a.1,
                b.1
            );
            assert!(
                (a.2 - b.2).length() * r_f < 1e-9 * v_g,
                "{integrator:?} step {k}: spin {:?} against {:?}",
                a.2,
                b.2
            );
        }
        assert!(touched, "the fine never touched the sphere");
        // The impact did something: the fine left with another velocity than it came with.
        let last = rest.last().unwrap();
        assert!(last.1.z > 0.0, "{integrator:?}: no rebound ({:?})", last.1);
    }
}

/// One step of a fine pressed onto a sphere spinning about y at Ω (contact normal +z),
/// with fine spin `fine_spin`: the tangential force on the fine.
struct Spinning {
    scene: Scene,
    fine_spin: DVec3,
    spin: DVec3,
}

impl ContactVisitor for Spinning {
    type Output = DVec3;
    fn visit<L: ContactLaw + 'static>(self, law: L) -> DVec3 {
        // The fine's spin held (an infinite moment of inertia): the rolling and twisting
        // torques would turn it within the half-kick, and the slip must be the kinematics'.
        let p = StepParams {
            fine_inertia: f64::INFINITY,
            ..params(&self.scene, Integrator::Standard)
        };
        let reach = self.scene.large.radius() + self.scene.fine.radius();
        // Overlapping by 1e-2 R_f (a Hertz force ≈ 30 times the DMT pull-off, far above the
        // sliding cap's reach), at rest in position, the springs unloaded.
        let mut fine = FineState::at_rest(DVec3::new(
            0.0,
            0.0,
            reach - 1e-2 * self.scene.fine.radius(),
        ));
        fine.angular_velocity = self.fine_spin;
        let mut contacts = ActiveContacts::<L::History>::new();
        let sphere = |visit: &mut dyn FnMut(u32, DVec3)| visit(0, DVec3::ZERO);
        initial_forces(&law, &mut fine, &mut contacts, sphere, &p);
        let motion = Uniform {
            velocity: DVec3::ZERO,
            spin: self.spin,
        };
        // One step: the slip of its force evaluation is the kinematics' alone (a second step
        // would add the spin the rolling torque of the first gave the fine).
        step_among::<L, false, _>(&law, &mut fine, &mut contacts, sphere, &p, &motion);
        // The normal part is along z; gravity too. What is along x is the Mindlin force.
        fine.force
    }
}

/// The contact point of a sphere spinning at Ω ŷ moves at R_s Ω x̂. A fine spinning at
/// −(R_s/R_f) Ω meshes with it (its contact point moves with the sphere's): no slip, no
/// tangential force, to round-off of the normal force (1e-12 of it; a lever of R_f alone
/// instead of R_f + R_s would leave a slip of R_s Ω and a force of order k_t Δt R_s Ω).
/// A fine without spin is dragged along the sphere's surface, towards +x.
#[test]
fn a_spinning_sphere_drags_a_fine_unless_their_surfaces_mesh() {
    let s = impact_scene();
    // 1 rad/s: the first step's spring, R_s Ω Δt, stays far below the Coulomb cap.
    let omega = 1.0;
    let spin = DVec3::new(0.0, omega, 0.0);
    let ratio = s.large.radius() / s.fine.radius();
    let force = |fine_spin: DVec3| {
        visit_contact_law(
            &s,
            Spinning {
                scene: s.clone(),
                fine_spin,
                spin,
            },
        )
    };
    let meshing = force(-ratio * spin);
    assert!(
        meshing.x.abs() < 1e-12 * meshing.z.abs() && meshing.y.abs() < 1e-12 * meshing.z.abs(),
        "meshing surfaces slip: {meshing:?}"
    );
    let dragged = force(DVec3::ZERO);
    assert!(
        dragged.x > 1e-6 * dragged.z.abs() && dragged.y.abs() < 1e-12 * dragged.z.abs(),
        "not dragged along the surface: {dragged:?}"
    );
    // The drag is the slip's: the fine's own spin of +R_s Ω / R_f doubles the slip.
    let doubled = force(ratio * spin);
    assert!(
        (doubled.x / dragged.x - 2.0).abs() < 1e-6,
        "{} against {}",
        doubled.x,
        dragged.x
    );
}

// Moving beds from dumps, the way a user runs them.

fn percolate(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(args)
        .current_dir(dir)
        .env("PERCOLATE_CACHE", dir.join("cache"))
        .output()
        .unwrap()
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("moving_spheres")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const D_L: f64 = 4e-3;
/// The vibration of the comparison: 25 Hz at Γ = 1, vertical.
const FREQUENCY: f64 = 25.0;

fn amplitude() -> f64 {
    9.8 / (std::f64::consts::TAU * FREQUENCY).powi(2)
}

/// A small scene, synchronized steps, `count` fines for `until` s; `bed` is the bed block's
/// body.
fn small_scene(bed: &str, count: usize, until: f64) -> String {
    format!(
        r#"
name = "moving-spheres"
seed = 5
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
bed {{
  particle = large
  box      = [4, 4, 6] * d_l
  {bed}
}}
percolation {{
  fines      = fine
  count      = {count}
  release    = d_f + d_l
  until      = {until} s
  dt         = 0.1 t_c
  integrator = synchronized
}}
"#
    )
}

/// A generated 4 × 4 × 6 d_l bed, as the project writes it.
fn generated_bed(dir: &Path) -> percolate::bed::Bed {
    std::fs::write(
        dir.join("gen.scn"),
        small_scene("solid_fraction = 0.6", 1, 0.01),
    )
    .unwrap();
    let o = percolate(dir, &["run", "-q", "gen.scn", "--out", "gen"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    percolate::bed::load(
        &dir.join("gen/bed.parquet"),
        [4.0 * D_L, 4.0 * D_L, 6.0 * D_L],
        None,
    )
    .unwrap()
}

/// `bed` moved rigidly by `X(t)`, `Ẋ(t)`, sampled every `interval` s over `duration`.
fn rigid(
    bed: &percolate::bed::Bed,
    interval: f64,
    duration: f64,
    motion: impl Fn(f64) -> (DVec3, DVec3),
) -> Trajectory {
    let frames = (duration / interval).round() as usize + 1;
    Trajectory {
        box_size: bed.box_size,
        diameters: bed.diameters.clone(),
        interval,
        frames: (0..frames)
            .map(|k| {
                let (x, v) = motion(k as f64 * interval);
                TrajectoryFrame {
                    positions: bed.centres.iter().map(|c| *c + x).collect(),
                    velocities: vec![v; bed.centres.len()],
                    spins: vec![DVec3::ZERO; bed.centres.len()],
                }
            })
            .collect(),
    }
}

fn fines_table(dir: &Path, out: &str) -> percolate::tables::Table {
    percolate::tables::read_parquet(&dir.join(out).join("fines.parquet")).unwrap()
}

/// A dump whose frames never move is the static bed of its first frame: the same tables as
/// the one-frame dump, bit for bit (and the default integrator is accepted for it).
#[test]
fn a_dump_whose_frames_never_move_is_the_static_bed() {
    let dir = scratch("still");
    let bed = generated_bed(&dir);
    let still = rigid(&bed, 0.01, 0.05, |_| (DVec3::ZERO, DVec3::ZERO));
    std::fs::write(
        dir.join("still.lammpstrj"),
        percolate::bed::dump::to_dump_trajectory(&still, 1000),
    )
    .unwrap();
    std::fs::write(
        dir.join("one.lammpstrj"),
        percolate::bed::dump::to_dump(&bed, 0),
    )
    .unwrap();
    for (name, file) in [("still", "still.lammpstrj"), ("one", "one.lammpstrj")] {
        let text = small_scene(&format!("from = \"{file}\""), 24, 0.05)
            .replace("  integrator = synchronized\n", "");
        std::fs::write(dir.join(format!("{name}.scn")), text).unwrap();
        let o = percolate(&dir, &["run", "-q", &format!("{name}.scn"), "--out", name]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(fines_table(&dir, "still"), fines_table(&dir, "one"));
}

/// The state counts, mean collisions and mean final depth of a run's fines, with SEs.
struct Summary {
    counts: [f64; 3],
    n: f64,
    collisions: (f64, f64),
    depth: (f64, f64),
}

fn summary(t: &percolate::tables::Table) -> Summary {
    let states: Vec<String> = match &t.column("state").unwrap().data {
        percolate::tables::ColumnData::Str(v) => v.clone(),
        other => panic!("state is {other:?}"),
    };
    let states = &states;
    let collisions = percolate::report::context::numbers(t, "collisions").unwrap();
    let z = percolate::report::context::numbers(t, "z_dl").unwrap();
    let n = states.len() as f64;
    let mut counts = [0.0; 3];
    for s in states {
        let k = ["trapped", "exited", "free"]
            .iter()
            .position(|w| w == s)
            .unwrap();
        counts[k] += 1.0;
    }
    let mean_se = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0);
        (m, (var / v.len() as f64).sqrt())
    };
    let inside: Vec<f64> = z
        .iter()
        .zip(states)
        .filter(|(_, s)| s.as_str() != "exited")
        .map(|(z, _)| *z)
        .collect();
    Summary {
        counts,
        n,
        collisions: mean_se(&collisions),
        depth: mean_se(&inside),
    }
}

/// A vertically vibrated bed (Γ = 1, 25 Hz) given as frames every 1/64 period, run in the
/// lab with the spheres moving, against `motion = vibration` of the same bed, run in the
/// bed's frame with the spheres at rest and the frame's gravity. Both release the fines
/// at rest relative to the bed, and the runs end after 10 whole periods, where the two
/// frames coincide. The fractions trapped, exited and free, the mean collisions per fine
/// and the mean final depth agree within 4 combined SEs (a false alarm once in 16 000
/// runs per quantity); the two runs share no code between the bed's motion and the
/// contact law, so a wrong sphere velocity, spin lever, stray bound or rest frame shows.
#[test]
fn a_vibrated_bed_given_as_frames_gives_the_statistics_of_the_vibration_in_the_beds_frame() {
    let dir = scratch("vibrated");
    let bed = generated_bed(&dir);
    let (a, omega) = (amplitude(), std::f64::consts::TAU * FREQUENCY);
    let periods = 10.0;
    let until = periods / FREQUENCY;
    let frames = rigid(&bed, 1.0 / (64.0 * FREQUENCY), until, |t| {
        (
            DVec3::Z * (a * (omega * t).sin()),
            DVec3::Z * (a * omega * (omega * t).cos()),
        )
    });
    std::fs::write(
        dir.join("shaken.lammpstrj"),
        percolate::bed::dump::to_dump_trajectory(&frames, 64),
    )
    .unwrap();
    std::fs::write(
        dir.join("bed.lammpstrj"),
        percolate::bed::dump::to_dump(&bed, 0),
    )
    .unwrap();
    let count = 240;
    let lab = small_scene("from = \"shaken.lammpstrj\"", count, until);
    let frame = small_scene(
        &format!(
            "from = \"bed.lammpstrj\"\n  motion = vibration(amplitude = {a} m, frequency = {FREQUENCY} Hz, direction = z)"
        ),
        count,
        until,
    );
    for (name, text) in [("lab", lab), ("frame", frame)] {
        std::fs::write(dir.join(format!("{name}.scn")), text).unwrap();
        let o = percolate(&dir, &["run", "-q", &format!("{name}.scn"), "--out", name]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let (l, f) = (
        summary(&fines_table(&dir, "lab")),
        summary(&fines_table(&dir, "frame")),
    );
    let agree = |what: &str, (x, sx): (f64, f64), (y, sy): (f64, f64)| {
        let combined = (sx * sx + sy * sy).sqrt();
        eprintln!("{what}: lab {x:.4} ± {sx:.4}, frame {y:.4} ± {sy:.4}");
        assert!(
            (x - y).abs() <= 4.0 * combined.max(1e-12),
            "{what}: lab {x} ± {sx}, bed frame {y} ± {sy}"
        );
    };
    for (k, what) in ["trapped", "exited", "free"].iter().enumerate() {
        let p = |s: &Summary| {
            let p = s.counts[k] / s.n;
            // Binomial SE, floored at one fine so that a state neither run reaches agrees.
            (p, (p * (1.0 - p) / s.n).sqrt().max(1.0 / s.n))
        };
        agree(what, p(&l), p(&f));
    }
    agree("collisions per fine", l.collisions, f.collisions);
    agree("final depth (d_l)", l.depth, f.depth);
    // Not a trivial agreement: the fines met the bed many times.
    assert!(l.collisions.0 > 3.0, "{}", l.collisions.0);
}

/// A moving bed's tables are the same bytes on one thread and on two.
#[test]
fn a_moving_bed_gives_the_same_tables_on_one_and_two_threads() {
    let dir = scratch("threads");
    let bed = generated_bed(&dir);
    // A bed drifting sideways and sinking slowly, its spheres spinning.
    let mut t = rigid(&bed, 2e-3, 0.1, |t| {
        (
            DVec3::new(0.02 * t, 0.0, -0.001 * t),
            DVec3::new(0.02, 0.0, -0.001),
        )
    });
    for f in &mut t.frames {
        for (i, w) in f.spins.iter_mut().enumerate() {
            *w = DVec3::new(0.0, (i % 7) as f64 - 3.0, 0.0);
        }
    }
    std::fs::write(
        dir.join("drift.lammpstrj"),
        percolate::bed::dump::to_dump_trajectory(&t, 10),
    )
    .unwrap();
    std::fs::write(
        dir.join("drift.scn"),
        small_scene("from = \"drift.lammpstrj\"", 40, 0.1),
    )
    .unwrap();
    for threads in ["1", "2"] {
        let o = percolate(
            &dir,
            &[
                "run",
                "-q",
                "drift.scn",
                "--out",
                threads,
                "--threads",
                threads,
                "--cache",
                &format!("cache-{threads}"),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(fines_table(&dir, "1"), fines_table(&dir, "2"));
}

/// What the engine cannot do with a moving bed, refused at check at the scenario's `from`
/// (file:line:col) with the cause and the valid form; a dump of several frames without
/// times or spins is refused with the dump's line and what to write.
#[test]
fn what_a_moving_bed_cannot_do_is_refused_at_check() {
    let dir = scratch("refused");
    let bed = generated_bed(&dir);
    let t = rigid(&bed, 0.01, 0.05, |t| {
        (DVec3::X * (0.01 * t), DVec3::X * 0.01)
    });
    let dump = percolate::bed::dump::to_dump_trajectory(&t, 100);
    std::fs::write(dir.join("moving.lammpstrj"), &dump).unwrap();
    // The same frames without their `ITEM: TIME` and its value.
    let mut no_time = String::new();
    let mut lines = dump.lines();
    while let Some(line) = lines.next() {
        if line == "ITEM: TIME" {
            lines.next();
        } else {
            no_time.push_str(line);
            no_time.push('\n');
        }
    }
    assert_ne!(no_time, dump);
    std::fs::write(dir.join("no-time.lammpstrj"), no_time).unwrap();
    let moving = small_scene("from = \"moving.lammpstrj\"", 8, 0.05);
    let from_line = moving.lines().position(|l| l.contains("from =")).unwrap() + 1;
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "the default integrator",
            moving.replace("  integrator = synchronized\n", ""),
            vec!["moving bed (6 frames", "integrator = synchronized"],
        ),
        (
            "a run past the last frame",
            moving.replace("until      = 0.05 s", "until      = 0.2 s"),
            vec!["past its last frame", "until ≤ 5.0000e-2 s"],
        ),
        (
            "a motion besides the frames",
            moving.replace(
                "from = \"moving.lammpstrj\"",
                "from = \"moving.lammpstrj\"\n  motion = vibration(amplitude = 0.1 mm, frequency = 25 Hz)",
            ),
            vec!["remove the `motion`"],
        ),
        (
            "frames without times",
            moving.replace("moving.lammpstrj", "no-time.lammpstrj"),
            vec!["frame 1", "time yes"],
        ),
    ];
    for (what, text, wanted) in cases {
        std::fs::write(dir.join("s.scn"), &text).unwrap();
        let o = percolate(&dir, &["check", "s.scn"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{what}: accepted");
        assert!(
            err.contains(&format!("s.scn:{from_line}:")),
            "{what}: not at the `from`: {err}"
        );
        for w in wanted {
            assert!(err.contains(w), "{what}: `{w}` missing from: {err}");
        }
    }
    // The good one checks, and `check` says how the bed moves.
    std::fs::write(dir.join("s.scn"), &moving).unwrap();
    let o = percolate(&dir, &["check", "s.scn"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("moving.lammpstrj: 6 frames 1.0000e-2 s apart"),
        "{out}"
    );
}
