//! Random packing by particle growth: frictionless grow-and-relax (docs/physics.md §9).
//!
//! N = round(φ V / (π d³/6)) centres start uniform in the box. Their common diameter grows
//! along `d_k = d (φ_k/φ)^{1/3}`, φ_k = 0.30, 0.31, …, φ, and after each step the harmonic
//! overlap energy
//! `U = Σ_pairs ½ max(0, d_k − r_ij)² + Σ_walls ½ max(0, d_k/2 − gap)²`
//! is minimised with FIRE (Bitzek et al., PRL 97:170201, 2006, with the FIRE 2.0 half-step
//! correction of Guénolé et al., Comput. Mater. Sci. 175:109584, 2020) on a Verlet list,
//! until the largest overlap is below 1e-3 d_k. Hard walls at z = 0 and z = Lz hold the
//! centres in [d/2, Lz − d/2]; x and y are periodic.
//!
//! At d_k = d the relaxation runs with the diameter inflated by [`FINAL_INFLATION`] until no
//! pair overlaps at half of that inflation: every true gap is then ≥ 5e-8 d, so the bed is
//! overlap-free (better than the 1e-9 d of §9.4), and pairs left touching count as contacts
//! (gap < 1e-6 d). If FIRE stalls, random kicks of 1e-3 d shake the overlapping spheres.
//!
//! Everything runs in units of the final diameter and in one thread, in a fixed order, so a
//! seed gives the same bytes on any machine and any thread count.

use super::cells::{CellList, wrap_coordinate};
use super::checks;
pub use super::checks::MAX_SOLID_FRACTION;
use super::{Bed, BedError};
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// φ of the first growth step (docs/physics.md §9.2).
const START_SOLID_FRACTION: f64 = 0.30;
/// Growth increment of φ per step (docs/physics.md §9.2).
const SOLID_FRACTION_STEP: f64 = 0.01;
/// Relative overlap at which a growth step counts as relaxed (docs/physics.md §9.3).
const GROWTH_TOLERANCE: f64 = 1e-3;
/// Relative inflation of the diameter during the final relaxation (see the module doc).
pub const FINAL_INFLATION: f64 = 1e-7;
/// Verlet-list skin in units of d: pairs within `d_k + SKIN` are listed; the list is rebuilt
/// when a centre has moved SKIN/2 since (then no unlisted pair can overlap).
const SKIN: f64 = 0.25;
/// FIRE steps allowed per growth stage before it counts as stalled.
const STAGE_ITERATIONS: usize = 20_000;
/// Kicks allowed in the final stage before giving up.
const MAX_KICKS: usize = 20;
/// Random kick amplitude in units of d (docs/physics.md §9.4).
const KICK: f64 = 1e-3;

/// Generates a bed of monodisperse spheres by particle growth (docs/physics.md §9).
///
/// `box_size` (m): x, y periodic, hard walls at z = 0 and Lz during growth. Reproducible from
/// `seed` (`Pcg64Mcg`). Errors on invalid inputs, on a box narrower than 3 d in x or y or
/// lower than 2 d, and if the packing does not relax (φ too close to jamming for the box).
pub fn generate(
    box_size: [f64; 3],
    solid_fraction: f64,
    diameter: f64,
    seed: u64,
) -> Result<Bed, BedError> {
    // The same checks `percolate check` runs, so the two cannot drift apart.
    super::checks::generate_inputs(box_size, solid_fraction, diameter)?;
    let volume = box_size[0] * box_size[1] * box_size[2];
    let sphere_volume = std::f64::consts::PI / 6.0 * diameter.powi(3);
    let count = (solid_fraction * volume / sphere_volume).round() as usize;
    if count == 0 {
        return Err(BedError::NoSpheres {
            solid_fraction,
            volume,
            diameter,
        });
    }

    // Internal unit: the final diameter.
    let l = DVec3::from(box_size) / diameter;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let centres: Vec<DVec3> = (0..count)
        .map(|_| {
            let x = rng.random::<f64>() * l.x;
            let y = rng.random::<f64>() * l.y;
            let z = 0.5 + rng.random::<f64>() * (l.z - 1.0);
            DVec3::new(x, y, z)
        })
        .collect();
    let mut relax = Relaxation::new(centres, l);

    let mut schedule = Vec::new();
    let mut phi = START_SOLID_FRACTION.min(solid_fraction);
    while phi < solid_fraction - 1e-12 {
        schedule.push(phi);
        // Round to the step's decimals so that φ_k reads 0.51, not 0.5100000000000001.
        phi = ((phi + SOLID_FRACTION_STEP) * 1e9).round() / 1e9;
    }
    for phi_k in schedule {
        let d_k = (phi_k / solid_fraction).cbrt();
        relax.rebuild(d_k);
        if relax.minimise(d_k, GROWTH_TOLERANCE * d_k, STAGE_ITERATIONS) > GROWTH_TOLERANCE * d_k {
            return Err(relax.not_converged(phi_k));
        }
    }

    // Final stage: inflated diameter, stop when no pair overlaps at half the inflation.
    let d_relax = 1.0 + FINAL_INFLATION;
    let tolerance = 0.5 * FINAL_INFLATION;
    relax.rebuild(d_relax);
    let mut kicks = 0;
    while relax.minimise(d_relax, tolerance, STAGE_ITERATIONS) > tolerance {
        if kicks == MAX_KICKS {
            return Err(relax.not_converged(solid_fraction));
        }
        relax.kick(d_relax, &mut rng);
        kicks += 1;
    }

    let bed = Bed {
        centres: relax
            .x
            .iter()
            .map(|c| {
                let c = *c * diameter;
                DVec3::new(
                    wrap_coordinate(c.x, box_size[0]),
                    wrap_coordinate(c.y, box_size[1]),
                    c.z,
                )
            })
            .collect(),
        diameters: vec![diameter; count],
        box_size,
    };
    // Independent of the Verlet list: the cell-list check of the finished bed.
    let (overlap, _) = checks::max_overlap(&bed);
    let inside = bed
        .centres
        .iter()
        .all(|c| c.z >= 0.5 * diameter && c.z <= box_size[2] - 0.5 * diameter);
    if overlap > 0.0 || !inside {
        return Err(relax.not_converged(solid_fraction));
    }
    Ok(bed)
}

/// One listed pair: `x_i − x_j − shift` is the separation of `i` from the image of `j`.
#[derive(Clone, Copy)]
struct NeighbourPair {
    i: u32,
    j: u32,
    shift: [f64; 2],
}

/// FIRE state of the growing packing (units of the final diameter).
struct Relaxation {
    x: Vec<DVec3>,
    v: Vec<DVec3>,
    force: Vec<DVec3>,
    x_at_build: Vec<DVec3>,
    pairs: Vec<NeighbourPair>,
    box_size: DVec3,
    iterations: usize,
    last_overlap: f64,
}

impl Relaxation {
    fn new(x: Vec<DVec3>, box_size: DVec3) -> Self {
        let n = x.len();
        Relaxation {
            x_at_build: x.clone(),
            x,
            v: vec![DVec3::ZERO; n],
            force: vec![DVec3::ZERO; n],
            pairs: Vec::new(),
            box_size,
            iterations: 0,
            last_overlap: f64::INFINITY,
        }
    }

    fn not_converged(&self, solid_fraction: f64) -> BedError {
        BedError::NotConverged {
            solid_fraction,
            max_overlap: self.last_overlap,
            iterations: self.iterations,
        }
    }

    /// Wraps x, y into the box and lists every pair within `d + SKIN`.
    fn rebuild(&mut self, d: f64) {
        for c in &mut self.x {
            c.x = wrap_coordinate(c.x, self.box_size.x);
            c.y = wrap_coordinate(c.y, self.box_size.y);
        }
        self.x_at_build.copy_from_slice(&self.x);
        let cutoff = d + SKIN;
        let cutoff2 = cutoff * cutoff;
        let cells = CellList::new(&self.x, [self.box_size.x, self.box_size.y], cutoff);
        self.pairs.clear();
        let (x, pairs) = (&self.x, &mut self.pairs);
        cells.for_each_pair(|i, j, shift| {
            if (x[i] - x[j] - shift).length_squared() < cutoff2 {
                pairs.push(NeighbourPair {
                    i: i as u32,
                    j: j as u32,
                    shift: [shift.x, shift.y],
                });
            }
        });
    }

    /// Forces −∇U at diameter `d`; returns the largest overlap (pairs and walls).
    fn compute_forces(&mut self, d: f64) -> f64 {
        let d2 = d * d;
        let mut max_overlap: f64 = 0.0;
        self.force.fill(DVec3::ZERO);
        for p in &self.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let sep = self.x[i] - self.x[j] - DVec3::new(p.shift[0], p.shift[1], 0.0);
            let r2 = sep.length_squared();
            if r2 < d2 {
                let r = r2.sqrt();
                let overlap = d - r;
                max_overlap = max_overlap.max(overlap);
                // F_i = (d − r) n for U = ½ (d − r)²; coincident centres push along x.
                let f = if r > 1e-12 {
                    sep * (overlap / r)
                } else {
                    DVec3::new(overlap, 0.0, 0.0)
                };
                self.force[i] += f;
                self.force[j] -= f;
            }
        }
        let (low, high) = (0.5 * d, self.box_size.z - 0.5 * d);
        for (c, f) in self.x.iter().zip(&mut self.force) {
            if c.z < low {
                f.z += low - c.z;
                max_overlap = max_overlap.max(low - c.z);
            } else if c.z > high {
                f.z -= c.z - high;
                max_overlap = max_overlap.max(c.z - high);
            }
        }
        max_overlap
    }

    /// FIRE until the largest overlap is below `tolerance` or `max_iterations` pass;
    /// returns the last largest overlap.
    fn minimise(&mut self, d: f64, tolerance: f64, max_iterations: usize) -> f64 {
        // FIRE parameters of Bitzek et al. (2006); unit mass, unit stiffness, so the fastest
        // vibration has ω ≈ √(2·12) ≈ 5 and dt_max = 0.2 stays stable.
        const DT_START: f64 = 0.05;
        const DT_MAX: f64 = 0.2;
        const N_DELAY: usize = 5;
        const F_INC: f64 = 1.1;
        const F_DEC: f64 = 0.5;
        const ALPHA_START: f64 = 0.1;
        const F_ALPHA: f64 = 0.99;
        let half_skin2 = (0.5 * SKIN) * (0.5 * SKIN);
        let mut dt = DT_START;
        let mut alpha = ALPHA_START;
        let mut positive = 0;
        self.v.fill(DVec3::ZERO);
        let mut max_displacement2: f64 = 0.0;
        for _ in 0..max_iterations {
            if max_displacement2 > half_skin2 {
                self.rebuild(d);
            }
            let overlap = self.compute_forces(d);
            self.last_overlap = overlap;
            if overlap < tolerance {
                return overlap;
            }
            self.iterations += 1;
            let power: f64 = self.force.iter().zip(&self.v).map(|(f, v)| f.dot(*v)).sum();
            if power > 0.0 {
                positive += 1;
                if positive > N_DELAY {
                    dt = (dt * F_INC).min(DT_MAX);
                    alpha *= F_ALPHA;
                }
            } else {
                positive = 0;
                dt *= F_DEC;
                alpha = ALPHA_START;
                // FIRE 2.0: step back half a step before stopping.
                for (x, v) in self.x.iter_mut().zip(&mut self.v) {
                    *x -= 0.5 * dt * *v;
                    *v = DVec3::ZERO;
                }
            }
            let mut v2 = 0.0;
            let mut f2 = 0.0;
            for (v, f) in self.v.iter_mut().zip(&self.force) {
                *v += dt * *f;
                v2 += v.length_squared();
                f2 += f.length_squared();
            }
            let mix = if f2 > 0.0 {
                alpha * (v2 / f2).sqrt()
            } else {
                0.0
            };
            max_displacement2 = 0.0;
            for ((x, v), (f, x0)) in self
                .x
                .iter_mut()
                .zip(&mut self.v)
                .zip(self.force.iter().zip(&self.x_at_build))
            {
                *v = (1.0 - alpha) * *v + mix * *f;
                *x += dt * *v;
                max_displacement2 = max_displacement2.max((*x - *x0).length_squared());
            }
        }
        self.last_overlap
    }

    /// Random displacements of size [`KICK`] for every sphere in an overlap (§9.4).
    fn kick(&mut self, d: f64, rng: &mut Pcg64Mcg) {
        self.compute_forces(d);
        for (x, f) in self.x.iter_mut().zip(&self.force) {
            if *f != DVec3::ZERO {
                let dx = DVec3::new(
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                );
                *x += 2.0 * KICK * dx;
            }
        }
        self.rebuild(d);
    }
}
