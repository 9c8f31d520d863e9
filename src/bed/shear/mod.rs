//! The bed's own DEM under simple shear with Lees–Edwards boundaries (docs/physics.md §17).
//!
//! [`check`] refuses a spec whose step the bed cannot take (the cause and the fix named)
//! before any work; [`run`] packs the bed's spheres into a triply periodic box at the bed's
//! solid fraction ([`packing`]), starts them on the linear profile `u = γ̇ (z − L_z/2) x̂`,
//! shears them for `warmup`, then records frames and statistics for `duration`.
//!
//! Gravity-free, constant volume, large–large Hertz–Mindlin contacts ([`contact`]), velocity
//! Verlet in the LAMMPS `fix nve/sphere` ordering (§7.1), boundaries of [`lees_edwards`],
//! pressure tensor and profile of [`stress`]. Plain data in and out; the result is the same
//! bytes whatever the rayon thread count (each pair is computed alone, each sphere sums its
//! pairs in list order, global sums run in pair order).

pub mod contact;
pub mod lees_edwards;
pub mod packing;
pub mod stress;

use super::Bed;
use contact::{ContactForce, Kinematics, Material, PairConstants};
use glam::DVec3;
use lees_edwards::LeesEdwards;
use rayon::prelude::*;
use std::time::Instant;
use stress::{Estimate, ProfileSampler, Series, VelocityProfile};

/// Largest step, in Hertz contact times, that velocity Verlet resolves (≥ 3 steps per
/// contact; the same bound as the percolation engine's, `physics::stability`).
pub const MAX_DT_CONTACT_TIMES: f64 = 0.3;
/// Collision speed the step must resolve, in units of γ̇ d: adjacent layers slide past each
/// other at γ̇ d and the velocity fluctuations of dense shear are of the same order
/// (√T ≈ 0.9 γ̇ d measured at φ = 0.6, μ = 0.3, §17.5), so 2 γ̇ d bounds the impacts.
pub const COLLISION_SPEED_FACTOR: f64 = 2.0;
/// Largest Hertz overlap, in diameters, at that speed: beyond 10 % the small-contact theory
/// does not hold (Johnson, Contact Mechanics, §4.2), and the run stops past it too.
pub const MAX_OVERLAP_D: f64 = 0.10;
/// Verlet-list skin, in units of the largest diameter.
pub const SKIN_D: f64 = 0.2;
/// Smallest box side, in largest diameters: the nearest image is then the only one within
/// the list's cutoff `d + skin` (< L/2).
pub const MIN_BOX_D: f64 = 3.0;
/// Pairs below which a step runs in the calling thread (rayon's hand-over costs more than
/// the work); the result does not depend on it.
const PARALLEL_PAIRS: usize = 4096;
/// Pairs (or spheres) per partial sum of the step's global sums: chunks are summed alone
/// and then in chunk order, on one thread or many, so the sums do not depend on the threads.
const SUM_CHUNK: usize = 1024;

/// What to shear and how (SI). `Default` is the study's bed material (docs/physics.md §1).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ShearSpec {
    /// Shear rate γ̇ = ∂u_x/∂z, 1/s; default 5 (γ̇ √(d_l/g) = 0.1 for d_l = 4 mm).
    pub rate: f64,
    /// Young's modulus E, Pa; default 1e7.
    pub youngs_modulus: f64,
    /// Poisson ratio ν; default 0.17.
    pub poisson_ratio: f64,
    /// Density ρ, kg/m³; default 2500.
    pub density: f64,
    /// Normal restitution e_n of a Hertz impact, (0, 1]; default 0.8.
    pub restitution: f64,
    /// Sliding friction μ ≥ 0; default 0.3.
    pub friction: f64,
    /// Tangential dashpot multiplier x_γt ≥ 0 (§4); default 0.
    pub tangential_damping: f64,
    /// Step Δt as a fraction of the Hertz contact time of the smallest spheres at
    /// [`reference_speed`](Self::reference_speed), (0, 0.3]; default 0.05.
    pub dt_tc: f64,
    /// Impact speed of the contact time that sets Δt, m/s; default √(g d_l) = 0.19799
    /// (the percolation runs' velocity unit). [`check`] refuses a rate whose collisions
    /// are too fast for that step.
    pub reference_speed: f64,
    /// Shearing before anything is recorded, s; default 2 (10 strain units at the default rate).
    pub warmup: f64,
    /// Recorded window, s; default 2.
    pub duration: f64,
    /// Time between recorded frames, s; default 0.1.
    pub frame_interval: f64,
    /// Seed of the packing; default 1.
    pub seed: u64,
}

impl Default for ShearSpec {
    fn default() -> Self {
        ShearSpec {
            rate: 5.0,
            youngs_modulus: 1e7,
            poisson_ratio: 0.17,
            density: 2500.0,
            restitution: 0.8,
            friction: 0.3,
            tangential_damping: 0.0,
            dt_tc: 0.05,
            reference_speed: 0.197_989_898_732_233_3,
            warmup: 2.0,
            duration: 2.0,
            frame_interval: 0.1,
            seed: 1,
        }
    }
}

/// The bed at one recorded time.
#[derive(Clone, Debug, PartialEq)]
pub struct ShearFrame {
    /// Time since the shear started, s (frames start at `warmup`).
    pub t: f64,
    /// Lees–Edwards image offset along x, `γ̇ L_z t` mod L_x, m.
    pub shift: f64,
    /// Centres in `[0, L)³`, m.
    pub positions: Vec<DVec3>,
    /// Lab-frame velocities (the streaming profile included), m/s.
    pub velocities: Vec<DVec3>,
    /// Angular velocities, rad/s.
    pub spins: Vec<DVec3>,
}

/// The energy account `E = K_c + K_rot + U` against the boundary work
/// `W = ∫ −γ̇ V P_xz dt` (Evans & Morriss 2008, §6.3; docs/physics.md §17.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EnergyAccount {
    /// Peculiar translational kinetic energy `Σ ½ m |v − u(z)|²` at the end, J.
    pub kinetic: f64,
    /// Its mean over the recorded window, J.
    pub kinetic_mean: f64,
    /// Rotational kinetic energy at the end, J.
    pub rotational: f64,
    /// Hertz elastic energy at the end, J.
    pub elastic: f64,
    /// Boundary work since t = 0 (trapezoidal rule over the steps), J.
    pub boundary_work: f64,
    /// `W − (E(t) − E(0))` at the end: what the dashpots and sliding took out, J.
    pub dissipated: f64,
    /// `max_t |E(t) − E(0) − W(t)|` over the run, J: the integration error of an elastic bed.
    pub max_imbalance: f64,
}

/// Measurements of the recorded window.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ShearStats {
    pub spheres: usize,
    /// φ of the sheared box.
    pub solid_fraction: f64,
    /// Δt, s.
    pub dt: f64,
    /// Steps taken (warm-up included).
    pub steps: u64,
    /// Pressure tensor `P` (positive in compression, kinetic + contact), Pa, mean ± SE.
    pub pressure_tensor: [[Estimate; 3]; 3],
    /// Its contact (virial) part alone, `(1/V) Σ r_ij F_ij`, Pa.
    pub contact_pressure_tensor: [[Estimate; 3]; 3],
    /// `p = tr P / 3`, Pa.
    pub pressure: Estimate,
    /// Shear stress `σ_xz = −P_xz`, Pa: positive when the bed resists γ̇ > 0.
    pub shear_stress: Estimate,
    /// σ_xz over the first and second half of the window (steady: equal within errors).
    pub shear_stress_halves: (Estimate, Estimate),
    /// Effective friction `σ_xz / p`.
    pub stress_ratio: f64,
    /// Inertial number `I = γ̇ d √(ρ/p)`.
    pub inertial_number: f64,
    /// Granular temperature `T = (2/3) K_c / (N m)`, m²/s², mean ± SE.
    pub temperature: Estimate,
    /// Mean contacts per sphere over the window.
    pub coordination: f64,
    pub energy: EnergyAccount,
    pub profile: VelocityProfile,
    /// Wall-clock time of the shearing (the packing excluded), s.
    pub wall_seconds: f64,
    /// CPU time (user + system, every thread of the process) of the shearing, s.
    pub cpu_seconds: f64,
    /// `spheres × steps / cpu_seconds`.
    pub sphere_steps_per_cpu_second: f64,
}

/// Frames and statistics of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct ShearRun {
    pub frames: Vec<ShearFrame>,
    pub stats: ShearStats,
}

/// Why a shear run is refused or stopped; each message names the value and what is valid.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ShearError {
    #[error("shear {field} = {value} is out of range: it must be {valid}")]
    InvalidSpec {
        field: &'static str,
        value: f64,
        valid: &'static str,
    },
    #[error("the bed has {0} spheres; shearing needs at least 2")]
    TooFewSpheres(usize),
    #[error(
        "the sheared box is too small in {axis}: {length:.4e} m is {ratio:.3} sphere diameters, \
         at least {MIN_BOX_D} are needed (each sphere must see a single image of another)"
    )]
    BoxTooSmall { axis: char, length: f64, ratio: f64 },
    #[error(
        "dt_tc = {dt_tc} is above the largest stable step, {MAX_DT_CONTACT_TIMES} Hertz contact \
         times: contacts would not be resolved; use dt_tc ≤ {MAX_DT_CONTACT_TIMES} (0.05 is the default)"
    )]
    StepTooLong { dt_tc: f64 },
    #[error(
        "shear rate {rate} 1/s makes the bed's steps unstable: its collisions at \
         {COLLISION_SPEED_FACTOR} γ̇ d = {speed:.4} m/s last t_c = {contact_time:.4e} s, so the \
         step dt = {dt:.4e} s is {ratio:.3} t_c, above {MAX_DT_CONTACT_TIMES} t_c; use \
         rate ≤ {max_rate:.4e} 1/s, or a smaller dt_tc or a higher reference_speed"
    )]
    RateTooFastForStep {
        rate: f64,
        speed: f64,
        contact_time: f64,
        dt: f64,
        ratio: f64,
        max_rate: f64,
    },
    #[error(
        "shear rate {rate} 1/s is too fast for Hertz contacts: collisions at \
         {COLLISION_SPEED_FACTOR} γ̇ d = {speed:.4} m/s overlap the spheres by {overlap:.3} d, \
         above {MAX_OVERLAP_D} d; use rate ≤ {max_rate:.4e} 1/s (or stiffer spheres)"
    )]
    RateTooFastForHertz {
        rate: f64,
        speed: f64,
        overlap: f64,
        max_rate: f64,
    },
    #[error(
        "shear rate {rate} 1/s moves the Lees–Edwards images by {per_step:.4e} m per step, more \
         than half the neighbour skin ({half_skin:.4e} m): contacts across z would be missed; \
         use rate ≤ {max_rate:.4e} 1/s or a smaller dt_tc"
    )]
    RateTooFastForImages {
        rate: f64,
        per_step: f64,
        half_skin: f64,
        max_rate: f64,
    },
    #[error(
        "the triply periodic packing did not relax at solid fraction {solid_fraction:.4}: \
         too close to jamming (≈ 0.64); use a lower solid fraction"
    )]
    Packing { solid_fraction: f64 },
    #[error(
        "the sheared bed became unstable at t = {t:.4e} s: an overlap of {overlap:.3} d \
         (above {MAX_OVERLAP_D} d); lower the rate or dt_tc"
    )]
    Unstable { t: f64, overlap: f64 },
}

/// The run's derived constants, from the bed and the spec.
struct Setup {
    material: Material,
    radii: Vec<f64>,
    masses: Vec<f64>,
    size: DVec3,
    dt: f64,
    d_max: f64,
}

fn setup(bed: &Bed, spec: &ShearSpec) -> Result<Setup, ShearError> {
    let positive = "finite and > 0";
    let invalid = |field, value, valid| ShearError::InvalidSpec {
        field,
        value,
        valid,
    };
    for (field, value) in [
        ("youngs_modulus", spec.youngs_modulus),
        ("density", spec.density),
        ("dt_tc", spec.dt_tc),
        ("reference_speed", spec.reference_speed),
        ("frame_interval", spec.frame_interval),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(invalid(field, value, positive));
        }
    }
    for (field, value) in [
        ("warmup", spec.warmup),
        ("duration", spec.duration),
        ("friction", spec.friction),
        ("tangential_damping", spec.tangential_damping),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(invalid(field, value, "finite and ≥ 0"));
        }
    }
    if !spec.rate.is_finite() {
        return Err(invalid("rate", spec.rate, "finite (1/s)"));
    }
    if !(spec.poisson_ratio > -1.0 && spec.poisson_ratio < 0.5) {
        return Err(invalid("poisson_ratio", spec.poisson_ratio, "in (−1, 0.5)"));
    }
    if !(spec.restitution > 0.0 && spec.restitution <= 1.0) {
        return Err(invalid("restitution", spec.restitution, "in (0, 1]"));
    }
    if spec.dt_tc > MAX_DT_CONTACT_TIMES {
        return Err(ShearError::StepTooLong { dt_tc: spec.dt_tc });
    }
    if bed.len() < 2 {
        return Err(ShearError::TooFewSpheres(bed.len()));
    }
    let size = DVec3::from(bed.box_size);
    let d_max = bed.max_diameter();
    for (axis, length) in [('x', size.x), ('y', size.y), ('z', size.z)] {
        if length.is_nan() || length < MIN_BOX_D * d_max {
            return Err(ShearError::BoxTooSmall {
                axis,
                length,
                ratio: length / d_max,
            });
        }
    }
    let material = Material {
        youngs_modulus: spec.youngs_modulus,
        poisson_ratio: spec.poisson_ratio,
        restitution: spec.restitution,
        friction: spec.friction,
        tangential_damping: spec.tangential_damping,
    };
    let radii: Vec<f64> = bed.diameters.iter().map(|d| 0.5 * d).collect();
    let masses: Vec<f64> = radii
        .iter()
        .map(|r| spec.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .collect();
    // The shortest contacts are the smallest spheres' (t_c ∝ R at one speed, §8).
    let r_min = radii.iter().copied().fold(f64::INFINITY, f64::min);
    let m_min = spec.density * 4.0 / 3.0 * std::f64::consts::PI * r_min.powi(3);
    let smallest = PairConstants::new(&material, r_min, r_min, m_min, m_min);
    let m_eff = 0.5 * m_min;
    let t_ref = contact::hertz_contact_time(&smallest, m_eff, spec.reference_speed);
    let dt = spec.dt_tc * t_ref;

    let rate = spec.rate.abs();
    if rate > 0.0 {
        let speed = COLLISION_SPEED_FACTOR * rate * d_max;
        let contact_time = contact::hertz_contact_time(&smallest, m_eff, speed);
        let ratio = dt / contact_time;
        if ratio > MAX_DT_CONTACT_TIMES {
            // t_c ∝ v^{-1/5}: dt = 0.3 t_c(v) at v = v_ref (dt_tc/0.3)^{-5}.
            let max_speed = spec.reference_speed * (MAX_DT_CONTACT_TIMES / spec.dt_tc).powi(5);
            return Err(ShearError::RateTooFastForStep {
                rate: spec.rate,
                speed,
                contact_time,
                dt,
                ratio,
                max_rate: max_speed / (COLLISION_SPEED_FACTOR * d_max),
            });
        }
        let overlap = contact::hertz_peak_overlap(&smallest, m_eff, speed) / (2.0 * r_min);
        if overlap > MAX_OVERLAP_D {
            // δ_max ∝ v^{4/5}.
            let max_rate = rate * (MAX_OVERLAP_D / overlap).powf(1.25);
            return Err(ShearError::RateTooFastForHertz {
                rate: spec.rate,
                speed,
                overlap,
                max_rate,
            });
        }
        let per_step = rate * size.z * dt;
        let half_skin = 0.5 * SKIN_D * d_max;
        if per_step > half_skin {
            return Err(ShearError::RateTooFastForImages {
                rate: spec.rate,
                per_step,
                half_skin,
                max_rate: half_skin / (size.z * dt),
            });
        }
    }
    Ok(Setup {
        material,
        radii,
        masses,
        size,
        dt,
        d_max,
    })
}

/// Refuses, before any work, a spec the bed cannot be sheared with: invalid values, a box
/// below [`MIN_BOX_D`] diameters, `dt_tc` above [`MAX_DT_CONTACT_TIMES`], or a rate whose
/// collisions (at [`COLLISION_SPEED_FACTOR`] γ̇ d) the step does not resolve, that overlap
/// the spheres by more than [`MAX_OVERLAP_D`], or that move the images past half the skin.
pub fn check(bed: &Bed, spec: &ShearSpec) -> Result<(), ShearError> {
    setup(bed, spec).map(|_| ())
}

/// Step Δt of a checked spec, s.
pub fn time_step(bed: &Bed, spec: &ShearSpec) -> Result<f64, ShearError> {
    setup(bed, spec).map(|s| s.dt)
}

/// The triply periodic packing the run starts from (before the velocities), m.
pub fn initial_packing(bed: &Bed, spec: &ShearSpec) -> Result<Vec<DVec3>, ShearError> {
    let s = setup(bed, spec)?;
    pack(&s, spec)
}

fn pack(s: &Setup, spec: &ShearSpec) -> Result<Vec<DVec3>, ShearError> {
    packing::periodic_packing(s.size, &s.radii, spec.seed).ok_or(ShearError::Packing {
        solid_fraction: solid_fraction(s),
    })
}

fn solid_fraction(s: &Setup) -> f64 {
    let solid: f64 = s
        .radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    solid / (s.size.x * s.size.y * s.size.z)
}

/// A bed of `round(φ V / (π d³/6))` spheres of diameter `d` (the static generator's count)
/// in a triply periodic box, centred where [`run`] with `seed` starts them: the bed to shear
/// when no static bed is at hand (a walled box a few diameters high does not pack at φ = 0.6).
pub fn periodic_bed(
    box_size: [f64; 3],
    solid_fraction: f64,
    diameter: f64,
    seed: u64,
) -> Result<Bed, ShearError> {
    let volume = box_size[0] * box_size[1] * box_size[2];
    let count = (solid_fraction * volume / (std::f64::consts::PI / 6.0 * diameter.powi(3))).round();
    if !(count >= 2.0 && count < u32::MAX as f64) {
        return Err(ShearError::TooFewSpheres(count.max(0.0) as usize));
    }
    let radii = vec![0.5 * diameter; count as usize];
    let centres = packing::periodic_packing(DVec3::from(box_size), &radii, seed)
        .ok_or(ShearError::Packing { solid_fraction })?;
    Ok(Bed {
        centres,
        diameters: vec![diameter; count as usize],
        box_size,
    })
}

/// Shears the bed's spheres (docs/physics.md §17): [`check`], pack, warm up, record.
pub fn run(bed: &Bed, spec: &ShearSpec) -> Result<ShearRun, ShearError> {
    let s = setup(bed, spec)?;
    let x = pack(&s, spec)?;
    run_from(&s, spec, x, None)
}

/// [`run`] from given centres (in the box) and, optionally, lab-frame velocities and spins;
/// without them the spheres start on `u = γ̇ (z − L_z/2) x̂` spinning at the mean vorticity
/// `ω = (0, γ̇/2, 0)`. The LAMMPS cross-check starts both codes from one state this way.
pub fn run_from_state(
    bed: &Bed,
    spec: &ShearSpec,
    positions: Vec<DVec3>,
    motion: Option<(Vec<DVec3>, Vec<DVec3>)>,
) -> Result<ShearRun, ShearError> {
    let s = setup(bed, spec)?;
    if positions.len() != s.radii.len() {
        return Err(ShearError::InvalidSpec {
            field: "positions",
            value: positions.len() as f64,
            valid: "one centre per bed sphere",
        });
    }
    run_from(&s, spec, positions, motion)
}

/// One listed pair and its spring.
#[derive(Clone, Copy, Debug)]
struct Pair {
    i: u32,
    j: u32,
    constants: PairConstants,
    spring: DVec3,
}

/// The dynamic state and its neighbour list.
struct Dem<'a> {
    s: &'a Setup,
    le: LeesEdwards,
    x: Vec<DVec3>,
    v: Vec<DVec3>,
    w: Vec<DVec3>,
    force: Vec<DVec3>,
    torque: Vec<DVec3>,
    inv_mass: Vec<f64>,
    inv_inertia: Vec<f64>,
    /// Displacement of each sphere since the list was built (unwrapped), m.
    moved: Vec<DVec3>,
    /// Image offset accumulated since the list was built (unwrapped), m.
    shift_moved: f64,
    pairs: Vec<Pair>,
    out: Vec<Option<ContactForce>>,
    /// Separations of this step's contacts, for the virial.
    seps: Vec<DVec3>,
    /// Each sphere's pairs, `2 p + side` (side 0: the sphere is i), in list order.
    incident_start: Vec<u32>,
    incident: Vec<u32>,
}

/// Sums over the pairs at one step.
#[derive(Clone, Copy, Default)]
struct ContactSums {
    /// `Σ r_ij F_ij` (row: r, column: F), N m.
    virial: [[f64; 3]; 3],
    elastic: f64,
    max_overlap: f64,
    contacts: usize,
}

impl ContactSums {
    fn merge(&mut self, other: &ContactSums) {
        for (row, o) in self.virial.iter_mut().zip(&other.virial) {
            for (v, ov) in row.iter_mut().zip(o) {
                *v += ov;
            }
        }
        self.elastic += other.elastic;
        self.max_overlap = self.max_overlap.max(other.max_overlap);
        self.contacts += other.contacts;
    }

    #[inline]
    fn add(&mut self, separation: &DVec3, c: &ContactForce) {
        let (r, f) = (separation.to_array(), c.force.to_array());
        for (row, ra) in self.virial.iter_mut().zip(r) {
            for (v, fb) in row.iter_mut().zip(f) {
                *v += ra * fb;
            }
        }
        self.elastic += c.elastic_energy;
        self.max_overlap = self.max_overlap.max(c.overlap);
        self.contacts += 1;
    }
}

impl<'a> Dem<'a> {
    fn new(s: &'a Setup, rate: f64, x: Vec<DVec3>, v: Vec<DVec3>, w: Vec<DVec3>) -> Self {
        let n = x.len();
        let inv_mass = s.masses.iter().map(|m| 1.0 / m).collect();
        let inv_inertia = s
            .masses
            .iter()
            .zip(&s.radii)
            .map(|(m, r)| 1.0 / (0.4 * m * r * r))
            .collect();
        let mut dem = Dem {
            s,
            le: LeesEdwards::new(s.size, rate),
            x,
            v,
            w,
            force: vec![DVec3::ZERO; n],
            torque: vec![DVec3::ZERO; n],
            inv_mass,
            inv_inertia,
            moved: vec![DVec3::ZERO; n],
            shift_moved: 0.0,
            pairs: Vec::new(),
            out: Vec::new(),
            seps: Vec::new(),
            incident_start: vec![0; n + 1],
            incident: Vec::new(),
        };
        dem.rebuild();
        dem
    }

    /// Lists pairs within `d_max + skin`, carrying the springs of pairs listed before.
    fn rebuild(&mut self) {
        let cutoff = self.s.d_max * (1.0 + SKIN_D);
        let listed = self.le.pairs_within(&self.x, cutoff);
        let old = std::mem::take(&mut self.pairs);
        let mut k = 0;
        let (r, m) = (&self.s.radii, &self.s.masses);
        self.pairs = listed
            .into_iter()
            .map(|(i, j)| {
                // Both lists are sorted by (i, j): a merge finds the old spring.
                while k < old.len() && (old[k].i, old[k].j) < (i, j) {
                    k += 1;
                }
                let spring = if k < old.len() && (old[k].i, old[k].j) == (i, j) {
                    old[k].spring
                } else {
                    DVec3::ZERO
                };
                let (a, b) = (i as usize, j as usize);
                Pair {
                    i,
                    j,
                    constants: PairConstants::new(&self.s.material, r[a], r[b], m[a], m[b]),
                    spring,
                }
            })
            .collect();
        let n = self.x.len();
        let mut count = vec![0u32; n + 1];
        for p in &self.pairs {
            count[p.i as usize + 1] += 1;
            count[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        self.incident_start = count.clone();
        self.incident = vec![0; 2 * self.pairs.len()];
        for (p, pair) in self.pairs.iter().enumerate() {
            for (side, sphere) in [(0, pair.i), (1, pair.j)] {
                let slot = &mut count[sphere as usize];
                self.incident[*slot as usize] = 2 * p as u32 + side;
                *slot += 1;
            }
        }
        self.out = vec![None; self.pairs.len()];
        self.seps = vec![DVec3::ZERO; self.pairs.len()];
        self.moved.fill(DVec3::ZERO);
        self.shift_moved = 0.0;
    }

    /// Contact forces at the current positions with the current (half-step) velocities;
    /// `dt` advances the springs (0: evaluate only).
    fn forces(&mut self, dt: f64) -> ContactSums {
        let (le, x, v, w, radii) = (&self.le, &self.x, &self.v, &self.w, &self.s.radii);
        let material = &self.s.material;
        let kernel = |pair: &mut Pair, out: &mut Option<ContactForce>, sep: &mut DVec3| {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let (separation, kz) = le.separation(x[i], x[j]);
            *sep = separation;
            let k = Kinematics {
                separation,
                velocity: v[i] - le.image_velocity(v[j], kz),
                spin_i: w[i],
                spin_j: w[j],
                radius_i: radii[i],
                radius_j: radii[j],
                dt,
            };
            *out = contact::contact_force(&pair.constants, material, &k, &mut pair.spring);
        };
        // One thread or few pairs: scatter in pair order. Each sphere then sums its pairs in
        // increasing pair index, exactly as the parallel gather over its incident list does,
        // so both paths give the same bytes (and this one streams half the memory).
        if !self.parallel() {
            self.force.fill(DVec3::ZERO);
            self.torque.fill(DVec3::ZERO);
            let mut sums = ContactSums::default();
            let mut chunk = ContactSums::default();
            let mut separation = DVec3::ZERO;
            let mut contact = None;
            for (p, pair) in self.pairs.iter_mut().enumerate() {
                if p > 0 && p % SUM_CHUNK == 0 {
                    sums.merge(&chunk);
                    chunk = ContactSums::default();
                }
                kernel(pair, &mut contact, &mut separation);
                if let Some(c) = &contact {
                    let (i, j) = (pair.i as usize, pair.j as usize);
                    self.force[i] += c.force;
                    self.torque[i] += c.torque_i;
                    self.force[j] -= c.force;
                    self.torque[j] += c.torque_j;
                    chunk.add(&separation, c);
                }
            }
            if !self.pairs.is_empty() {
                sums.merge(&chunk);
            }
            return sums;
        }
        self.pairs
            .par_iter_mut()
            .zip(self.out.par_iter_mut())
            .zip(self.seps.par_iter_mut())
            .with_min_len(512)
            .for_each(|((p, o), s)| kernel(p, o, s));

        let (out, start, incident) = (&self.out, &self.incident_start, &self.incident);
        let gather = |(s, (f, t)): (usize, (&mut DVec3, &mut DVec3))| {
            let (mut fs, mut ts) = (DVec3::ZERO, DVec3::ZERO);
            for &e in &incident[start[s] as usize..start[s + 1] as usize] {
                if let Some(c) = &out[(e >> 1) as usize] {
                    if e & 1 == 0 {
                        fs += c.force;
                        ts += c.torque_i;
                    } else {
                        fs -= c.force;
                        ts += c.torque_j;
                    }
                }
            }
            *f = fs;
            *t = ts;
        };
        self.force
            .par_iter_mut()
            .zip(self.torque.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .for_each(gather);

        let chunks: Vec<ContactSums> = self
            .out
            .par_chunks(SUM_CHUNK)
            .zip(self.seps.par_chunks(SUM_CHUNK))
            .map(|(out, seps)| {
                let mut chunk = ContactSums::default();
                for (c, r) in out.iter().zip(seps) {
                    if let Some(c) = c {
                        chunk.add(r, c);
                    }
                }
                chunk
            })
            .collect();
        let mut sums = ContactSums::default();
        for chunk in &chunks {
            sums.merge(chunk);
        }
        sums
    }

    /// Peculiar kinetic tensor `Σ m c c` with `c = v − u(z)`, and the rotational energy.
    fn kinetic(&self) -> ([[f64; 3]; 3], f64) {
        let n = self.x.len();
        let part = |chunk: usize| {
            let mut k = [[0.0; 3]; 3];
            let mut rotational = 0.0;
            for i in chunk * SUM_CHUNK..((chunk + 1) * SUM_CHUNK).min(n) {
                let m = self.s.masses[i];
                let c = (self.v[i] - self.le.streaming(self.x[i].z)).to_array();
                for (row, ca) in k.iter_mut().zip(c) {
                    for (e, cb) in row.iter_mut().zip(c) {
                        *e += m * ca * cb;
                    }
                }
                rotational += 0.5 * self.w[i].length_squared() / self.inv_inertia[i];
            }
            (k, rotational)
        };
        let chunks = n.div_ceil(SUM_CHUNK);
        let parts: Vec<([[f64; 3]; 3], f64)> = if self.parallel() {
            (0..chunks).into_par_iter().map(part).collect()
        } else {
            (0..chunks).map(part).collect()
        };
        let mut k = [[0.0; 3]; 3];
        let mut rotational = 0.0;
        for (pk, pr) in &parts {
            for (row, prow) in k.iter_mut().zip(pk) {
                for (e, pe) in row.iter_mut().zip(prow) {
                    *e += pe;
                }
            }
            rotational += pr;
        }
        (k, rotational)
    }

    /// Whether this step's loops run on the rayon pool (the result does not depend on it).
    fn parallel(&self) -> bool {
        self.pairs.len() >= PARALLEL_PAIRS && rayon::current_num_threads() > 1
    }

    /// One velocity-Verlet step (§7.1): half kick, drift, wrap with the Lees–Edwards jump,
    /// forces with the half-step velocities, half kick.
    #[allow(clippy::type_complexity)] // the zipped per-sphere arrays of the drift
    fn step(&mut self, dt: f64) -> ContactSums {
        let half = 0.5 * dt;
        let mut le = self.le;
        le.advance(dt);
        // Per sphere only, so the same bytes in parallel.
        let (force, torque, inv_mass, inv_inertia) =
            (&self.force, &self.torque, &self.inv_mass, &self.inv_inertia);
        let drift = |(i, (((x, v), w), moved)): (
            usize,
            (((&mut DVec3, &mut DVec3), &mut DVec3), &mut DVec3),
        )| {
            *v += half * inv_mass[i] * force[i];
            *w += half * inv_inertia[i] * torque[i];
            *x += dt * *v;
            *moved += dt * *v;
            le.wrap(x, v);
        };
        if self.parallel() {
            self.x
                .par_iter_mut()
                .zip(self.v.par_iter_mut())
                .zip(self.w.par_iter_mut())
                .zip(self.moved.par_iter_mut())
                .enumerate()
                .with_min_len(512)
                .for_each(drift);
        } else {
            self.x
                .iter_mut()
                .zip(self.v.iter_mut())
                .zip(self.w.iter_mut())
                .zip(self.moved.iter_mut())
                .enumerate()
                .for_each(drift);
        }
        self.le = le;
        self.shift_moved += (self.le.boundary_speed() * dt).abs();
        // A pair's separation changes by at most the two displacements plus the image
        // offset; rebuild before that can exceed the skin.
        let largest = self
            .moved
            .iter()
            .map(|m| m.length_squared())
            .fold(0.0, f64::max);
        if 2.0 * largest.sqrt() + self.shift_moved > SKIN_D * self.s.d_max {
            self.rebuild();
        }
        let sums = self.forces(dt);
        let (force, torque, inv_mass, inv_inertia) =
            (&self.force, &self.torque, &self.inv_mass, &self.inv_inertia);
        let kick = |(i, (v, w)): (usize, (&mut DVec3, &mut DVec3))| {
            *v += half * inv_mass[i] * force[i];
            *w += half * inv_inertia[i] * torque[i];
        };
        if self.parallel() {
            self.v
                .par_iter_mut()
                .zip(self.w.par_iter_mut())
                .enumerate()
                .with_min_len(512)
                .for_each(kick);
        } else {
            self.v
                .iter_mut()
                .zip(self.w.iter_mut())
                .enumerate()
                .for_each(kick);
        }
        sums
    }
}

fn run_from(
    s: &Setup,
    spec: &ShearSpec,
    x: Vec<DVec3>,
    motion: Option<(Vec<DVec3>, Vec<DVec3>)>,
) -> Result<ShearRun, ShearError> {
    let rate = spec.rate;
    let n = x.len();
    let dt = s.dt;
    let le = LeesEdwards::new(s.size, rate);
    let mut x = x;
    let (mut v, mut w) = match motion {
        Some((v, w)) => (v, w),
        None => (
            x.iter().map(|c| le.streaming(c.z)).collect(),
            vec![DVec3::new(0.0, 0.5 * rate, 0.0); n],
        ),
    };
    for (c, v) in x.iter_mut().zip(&mut v) {
        le.wrap(c, v);
    }
    let start_wall = Instant::now();
    let start_cpu = crate::cpu::process_seconds();
    let mut dem = Dem::new(s, rate, x, v, w.split_off(0));
    let volume = s.size.x * s.size.y * s.size.z;

    let warmup_steps = (spec.warmup / dt).ceil() as u64;
    let record_steps = (spec.duration / dt).ceil() as u64;
    let frame_every = ((spec.frame_interval / dt).round() as u64).max(1);

    let mut sums = dem.forces(0.0);
    let (k0, rot0) = dem.kinetic();
    let trace = |k: &[[f64; 3]; 3]| 0.5 * (k[0][0] + k[1][1] + k[2][2]);
    let energy0 = trace(&k0) + rot0 + sums.elastic;
    let power = |k: &[[f64; 3]; 3], virial: &[[f64; 3]; 3]| -rate * (k[0][2] + virial[0][2]);
    let mut power_prev = power(&k0, &sums.virial);
    let mut work = 0.0;
    let mut max_imbalance: f64 = 0.0;

    let mut pressure: [[Series; 3]; 3] = Default::default();
    let mut contact_pressure: [[Series; 3]; 3] = Default::default();
    let mut pressure_trace = Series::default();
    let mut temperature = Series::default();
    let mut kinetic_sum = 0.0;
    let mut contacts_sum = 0.0;
    let bins = ((s.size.z / s.d_max).round() as usize).max(2);
    let mut profile = ProfileSampler::new(bins, s.size.z);
    let mut frames = Vec::new();
    let total_mass: f64 = s.masses.iter().sum();

    let frame = |dem: &Dem, t: f64| ShearFrame {
        t,
        shift: dem.le.shift,
        positions: dem.x.clone(),
        velocities: dem.v.clone(),
        spins: dem.w.clone(),
    };
    if warmup_steps == 0 {
        frames.push(frame(&dem, 0.0));
    }
    let (mut k, mut rot) = (k0, rot0);
    for step in 1..=warmup_steps + record_steps {
        sums = dem.step(dt);
        let t = step as f64 * dt;
        if sums.max_overlap > MAX_OVERLAP_D * s.d_max || !sums.max_overlap.is_finite() {
            return Err(ShearError::Unstable {
                t,
                overlap: sums.max_overlap / s.d_max,
            });
        }
        (k, rot) = dem.kinetic();
        let p = power(&k, &sums.virial);
        work += 0.5 * dt * (power_prev + p);
        power_prev = p;
        let energy = trace(&k) + rot + sums.elastic;
        max_imbalance = max_imbalance.max((energy - energy0 - work).abs());
        if step > warmup_steps {
            for a in 0..3 {
                for b in 0..3 {
                    pressure[a][b].push((k[a][b] + sums.virial[a][b]) / volume);
                    contact_pressure[a][b].push(sums.virial[a][b] / volume);
                }
            }
            pressure_trace.push(
                (k[0][0]
                    + k[1][1]
                    + k[2][2]
                    + sums.virial[0][0]
                    + sums.virial[1][1]
                    + sums.virial[2][2])
                    / (3.0 * volume),
            );
            temperature.push(2.0 * trace(&k) / (3.0 * total_mass));
            kinetic_sum += trace(&k);
            contacts_sum += 2.0 * sums.contacts as f64 / n as f64;
            for (c, v) in dem.x.iter().zip(&dem.v) {
                profile.add(c.z, v.x);
            }
            if (step - warmup_steps).is_multiple_of(frame_every) {
                frames.push(frame(&dem, t));
            }
        }
    }
    let wall_seconds = start_wall.elapsed().as_secs_f64();
    let cpu = crate::cpu::process_seconds() - start_cpu;
    let steps = warmup_steps + record_steps;

    let tensor = |series: &[[Series; 3]; 3]| {
        let mut out = [[Estimate::default(); 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                out[a][b] = series[a][b].estimate();
            }
        }
        out
    };
    let pressure_tensor = tensor(&pressure);
    let negate = |e: Estimate| Estimate {
        mean: -e.mean,
        se: e.se,
    };
    let (first, second) = pressure[0][2].halves();
    let p_mean = pressure_trace.estimate();
    let shear_stress = negate(pressure_tensor[0][2]);
    let recorded = record_steps.max(1) as f64;
    let energy_now = trace(&k) + rot + sums.elastic;
    let density = s.masses[0] / (4.0 / 3.0 * std::f64::consts::PI * s.radii[0].powi(3));
    Ok(ShearRun {
        frames,
        stats: ShearStats {
            spheres: n,
            solid_fraction: solid_fraction(s),
            dt,
            steps,
            pressure_tensor,
            contact_pressure_tensor: tensor(&contact_pressure),
            pressure: p_mean,
            shear_stress,
            shear_stress_halves: (negate(first), negate(second)),
            stress_ratio: if p_mean.mean != 0.0 {
                shear_stress.mean / p_mean.mean
            } else {
                0.0
            },
            inertial_number: if p_mean.mean > 0.0 {
                rate.abs() * s.d_max * (density / p_mean.mean).sqrt()
            } else {
                0.0
            },
            temperature: temperature.estimate(),
            coordination: contacts_sum / recorded,
            energy: EnergyAccount {
                kinetic: trace(&k),
                kinetic_mean: kinetic_sum / recorded,
                rotational: rot,
                elastic: sums.elastic,
                boundary_work: work,
                dissipated: work - (energy_now - energy0),
                max_imbalance,
            },
            profile: profile.profile(rate * s.size.z),
            wall_seconds,
            cpu_seconds: cpu,
            sphere_steps_per_cpu_second: n as f64 * steps as f64 / cpu,
        },
    })
}
