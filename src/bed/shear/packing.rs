//! A triply periodic random packing by growth: the static bed's grow-and-relax
//! (docs/physics.md §9.2–§9.3, FIRE of Bitzek et al. 2006) without its z walls, so that the
//! sheared box has no layering at a wall (§17.3).
//!
//! The static generator (`growth`) is left as it is: its beds have walls in z by design, and
//! its bytes are pinned by the golden stage outputs.

use super::lees_edwards::LeesEdwards;
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// φ of the first growth step (as §9.2).
const START_SOLID_FRACTION: f64 = 0.30;
/// Growth increment of φ per step (as §9.2).
const SOLID_FRACTION_STEP: f64 = 0.01;
/// Largest overlap, in units of the pair's contact distance, at which a stage is relaxed
/// (§9.3); the final stage relaxes with [`FINAL_INFLATION`].
const GROWTH_TOLERANCE: f64 = 1e-3;
/// Relative inflation of the contact distance in the final relaxation, which stops when no
/// pair overlaps at half of it (as §9.4 and `growth`): the packing is overlap-free, so a bed
/// that is not sheared feels no force at all.
pub const FINAL_INFLATION: f64 = 1e-7;
/// Random kicks, in units of the largest diameter, when the final relaxation stalls (§9.4).
const KICK: f64 = 1e-3;
/// Kicks allowed before giving up.
const MAX_KICKS: usize = 20;
/// Verlet skin of the relaxation, in units of the largest diameter.
const SKIN: f64 = 0.25;
/// FIRE iterations allowed per stage.
const STAGE_ITERATIONS: usize = 50_000;

/// Sphere centres (m) in `[0, L)³` for spheres of `radii` (m) at their own size, with no
/// pair (nearest periodic image) overlapping; `None` if the relaxation does not converge
/// (φ too close to jamming).
/// Deterministic from `seed`, in one thread.
pub fn periodic_packing(size: DVec3, radii: &[f64], seed: u64) -> Option<Vec<DVec3>> {
    let volume = size.x * size.y * size.z;
    let solid: f64 = radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let solid_fraction = solid / volume;
    // Internal unit: the largest diameter.
    let unit = 2.0 * radii.iter().copied().fold(0.0, f64::max);
    let box_ = LeesEdwards::new(size / unit, 0.0);
    let radii: Vec<f64> = radii.iter().map(|r| r / unit).collect();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut x: Vec<DVec3> = radii
        .iter()
        .map(|_| {
            DVec3::new(
                rng.random::<f64>() * box_.size.x,
                rng.random::<f64>() * box_.size.y,
                rng.random::<f64>() * box_.size.z,
            )
        })
        .collect();
    let mut phi = START_SOLID_FRACTION.min(solid_fraction);
    loop {
        let last = phi >= solid_fraction - 1e-12;
        if last {
            let scale = 1.0 + FINAL_INFLATION;
            let mut kicks = 0;
            while !relax(&box_, &mut x, &radii, scale, 0.5 * FINAL_INFLATION) {
                if kicks == MAX_KICKS {
                    return None;
                }
                for c in x.iter_mut() {
                    *c += 2.0
                        * KICK
                        * DVec3::new(
                            rng.random::<f64>() - 0.5,
                            rng.random::<f64>() - 0.5,
                            rng.random::<f64>() - 0.5,
                        );
                }
                kicks += 1;
            }
            break;
        }
        let scale = (phi / solid_fraction).cbrt();
        if !relax(&box_, &mut x, &radii, scale, GROWTH_TOLERANCE) {
            return None;
        }
        phi = (((phi + SOLID_FRACTION_STEP) * 1e9).round() / 1e9).min(solid_fraction);
    }
    Some(x.into_iter().map(|c| c * unit).collect())
}

/// FIRE on `U = Σ ½ max(0, σ_ij − r_ij)²` with σ_ij = scale (R_i + R_j), until the largest
/// relative overlap is below `tolerance`; false if it stalls.
fn relax(box_: &LeesEdwards, x: &mut [DVec3], radii: &[f64], scale: f64, tolerance: f64) -> bool {
    const DT_START: f64 = 0.05;
    const DT_MAX: f64 = 0.2;
    const N_DELAY: usize = 5;
    const F_INC: f64 = 1.1;
    const F_DEC: f64 = 0.5;
    const ALPHA_START: f64 = 0.1;
    const F_ALPHA: f64 = 0.99;
    let n = x.len();
    let mut v = vec![DVec3::ZERO; n];
    let mut f = vec![DVec3::ZERO; n];
    let mut moved = vec![DVec3::ZERO; n];
    let cutoff = 2.0 * scale * radii.iter().copied().fold(0.0, f64::max) + SKIN;
    let mut pairs = box_.pairs_within(x, cutoff);
    let (mut dt, mut alpha, mut positive) = (DT_START, ALPHA_START, 0usize);
    for _ in 0..STAGE_ITERATIONS {
        let largest_move = moved.iter().map(|m| m.length_squared()).fold(0.0, f64::max);
        if 4.0 * largest_move > SKIN * SKIN {
            for c in x.iter_mut() {
                box_.wrap(c, &mut DVec3::default());
            }
            pairs = box_.pairs_within(x, cutoff);
            moved.fill(DVec3::ZERO);
        }
        f.fill(DVec3::ZERO);
        let mut worst: f64 = 0.0;
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (sep, _) = box_.separation(x[i], x[j]);
            let sigma = scale * (radii[i] + radii[j]);
            let r = sep.length();
            if r < sigma {
                worst = worst.max((sigma - r) / sigma);
                let push = if r > 1e-12 {
                    sep * ((sigma - r) / r)
                } else {
                    DVec3::new(sigma, 0.0, 0.0)
                };
                f[i] += push;
                f[j] -= push;
            }
        }
        if worst < tolerance {
            for c in x.iter_mut() {
                box_.wrap(c, &mut DVec3::default());
            }
            return true;
        }
        let power: f64 = f.iter().zip(&v).map(|(f, v)| f.dot(*v)).sum();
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
            // FIRE 2.0 (Guénolé et al. 2020): half a step back before stopping.
            for ((c, v), m) in x.iter_mut().zip(&mut v).zip(&mut moved) {
                *c -= 0.5 * dt * *v;
                *m -= 0.5 * dt * *v;
                *v = DVec3::ZERO;
            }
        }
        let (mut v2, mut f2) = (0.0, 0.0);
        for (v, f) in v.iter_mut().zip(&f) {
            *v += dt * *f;
            v2 += v.length_squared();
            f2 += f.length_squared();
        }
        let mix = if f2 > 0.0 {
            alpha * (v2 / f2).sqrt()
        } else {
            0.0
        };
        for (((c, v), f), m) in x.iter_mut().zip(&mut v).zip(&f).zip(&mut moved) {
            *v = (1.0 - alpha) * *v + mix * *f;
            *c += dt * *v;
            *m += dt * *v;
        }
    }
    false
}
