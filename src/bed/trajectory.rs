//! A moving bed: every sphere's centre, velocity and spin at frames a fixed interval apart,
//! and the motion between two frames (docs/physics.md §16.4).
//!
//! Between frames k and k+1 a centre follows the cubic Hermite curve through both
//! positions with both velocities, and its velocity is that curve's derivative, so that
//! position and velocity are consistent (the velocity a fine feels is the rate at which
//! the sphere it touches moves). The spin is interpolated linearly. The curve is exact for
//! a uniform translation and for any motion of constant acceleration.
//!
//! Plain data; the engine asks it for one sphere at one time ([`Trajectory::at`]) and for a
//! bound on how far any sphere strays from its frame position over an interval
//! ([`Trajectory::stray`]), which widens the candidate grid and shortens free flight.

use super::Bed;
use glam::DVec3;

/// The spheres at one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryFrame {
    /// Centres, m, continuous in time (not wrapped into the box: a sphere that crosses a
    /// periodic side keeps going), in the bed's x, y origin.
    pub positions: Vec<DVec3>,
    /// m/s.
    pub velocities: Vec<DVec3>,
    /// rad/s.
    pub spins: Vec<DVec3>,
}

/// A bed whose spheres move, frame by frame; frame 0 is at the fines' release, t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// `[Lx, Ly, Lz]`, m, as [`Bed::box_size`].
    pub box_size: [f64; 3],
    /// m, one per sphere.
    pub diameters: Vec<f64>,
    /// Time between frames, s (> 0).
    pub interval: f64,
    /// At least two.
    pub frames: Vec<TrajectoryFrame>,
}

/// One sphere at one time: where it is relative to its frame position, and how it moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereMotion {
    /// `c(t) − c(t_k)`, m.
    pub displacement: DVec3,
    /// `ċ(t)`, m/s.
    pub velocity: DVec3,
    /// Ω(t), rad/s.
    pub spin: DVec3,
}

impl Trajectory {
    /// Time of the last frame, s: a run may not go beyond it.
    pub fn duration(&self) -> f64 {
        (self.frames.len() - 1) as f64 * self.interval
    }

    /// Whether no sphere ever moves: every frame is frame 0, every velocity and spin zero
    /// (then the bed is the static bed of frame 0, and runs as one).
    pub fn is_static(&self) -> bool {
        let first = &self.frames[0];
        self.frames.iter().all(|f| {
            f.positions == first.positions
                && f.velocities.iter().all(|v| *v == DVec3::ZERO)
                && f.spins.iter().all(|w| *w == DVec3::ZERO)
        })
    }

    /// The spheres' mean velocity at frame `k`, m/s (the fines are released at rest
    /// relative to it).
    pub fn mean_velocity(&self, k: usize) -> DVec3 {
        let v = &self.frames[k].velocities;
        v.iter().copied().sum::<DVec3>() / v.len().max(1) as f64
    }

    /// The bed at frame `k`: centres wrapped into `[0, Lx) × [0, Ly)`.
    pub fn bed_at(&self, k: usize) -> Bed {
        let [lx, ly, _] = self.box_size;
        Bed {
            centres: self.frames[k]
                .positions
                .iter()
                .map(|c| {
                    DVec3::new(
                        super::cells::wrap_coordinate(c.x, lx),
                        super::cells::wrap_coordinate(c.y, ly),
                        c.z,
                    )
                })
                .collect(),
            diameters: self.diameters.clone(),
            box_size: self.box_size,
        }
    }

    /// A bound on `|c(t) − c(t_k)|` over `t ∈ [t_k, t_{k+1}]` for every sphere, m. The
    /// Hermite basis gives `c(t) − c(t_k) = h₀₁ Δc + h (h₁₀ v_k + h₁₁ v_{k+1})` with
    /// `|h₀₁| ≤ 1` and `|h₁₀|, |h₁₁| ≤ 4/27` on [0, 1].
    pub fn stray(&self, k: usize) -> f64 {
        let (a, b) = (&self.frames[k], &self.frames[k + 1]);
        let h = self.interval;
        let moves = a.positions.iter().zip(&b.positions);
        let speeds = a.velocities.iter().zip(&b.velocities);
        moves
            .zip(speeds)
            .map(|((x0, x1), (v0, v1))| {
                (*x1 - *x0).length() + 4.0 / 27.0 * h * (v0.length() + v1.length())
            })
            .fold(0.0, f64::max)
    }

    /// Sphere `i` at `t = t_k + s h`, `s ∈ [0, 1]`, on the Hermite curve of interval `k`.
    #[inline]
    pub fn at(&self, k: usize, i: usize, s: f64) -> SphereMotion {
        let (a, b) = (&self.frames[k], &self.frames[k + 1]);
        let h = self.interval;
        let (x0, x1) = (a.positions[i], b.positions[i]);
        let (v0, v1) = (a.velocities[i], b.velocities[i]);
        let delta = x1 - x0;
        let s2 = s * s;
        let s3 = s2 * s;
        // h₀₁ = 3s² − 2s³, h₁₀ = s³ − 2s² + s, h₁₁ = s³ − s², and their derivatives.
        let displacement =
            (3.0 * s2 - 2.0 * s3) * delta + h * ((s3 - 2.0 * s2 + s) * v0 + (s3 - s2) * v1);
        let velocity = (6.0 * (s - s2) / h) * delta
            + (3.0 * s2 - 4.0 * s + 1.0) * v0
            + (3.0 * s2 - 2.0 * s) * v1;
        let spin = a.spins[i] + s * (b.spins[i] - a.spins[i]);
        SphereMotion {
            displacement,
            velocity,
            spin,
        }
    }

    /// Every frame holds one finite entry per sphere, the interval is positive.
    pub fn check(&self) -> Result<(), String> {
        let n = self.diameters.len();
        if self.frames.len() < 2 {
            return Err(format!(
                "a moving bed needs at least two frames, it has {}",
                self.frames.len()
            ));
        }
        if !(self.interval.is_finite() && self.interval > 0.0) {
            return Err(format!(
                "the time between frames must be positive, it is {} s",
                self.interval
            ));
        }
        for (k, f) in self.frames.iter().enumerate() {
            if f.positions.len() != n || f.velocities.len() != n || f.spins.len() != n {
                return Err(format!("frame {} does not hold all {n} spheres", k + 1));
            }
            let finite = |v: &DVec3| v.is_finite();
            if !(f.positions.iter().all(finite)
                && f.velocities.iter().all(finite)
                && f.spins.iter().all(finite))
            {
                return Err(format!("frame {} holds a value that is not finite", k + 1));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_frames(x0: DVec3, v0: DVec3, x1: DVec3, v1: DVec3, h: f64) -> Trajectory {
        Trajectory {
            box_size: [1.0, 1.0, 1.0],
            diameters: vec![0.1],
            interval: h,
            frames: vec![
                TrajectoryFrame {
                    positions: vec![x0],
                    velocities: vec![v0],
                    spins: vec![DVec3::ZERO],
                },
                TrajectoryFrame {
                    positions: vec![x1],
                    velocities: vec![v1],
                    spins: vec![DVec3::new(0.0, 0.0, 4.0)],
                },
            ],
        }
    }

    /// The curve reproduces constant acceleration exactly (a cubic holds a parabola), its
    /// velocity is the parabola's, and the stray bound holds along it.
    #[test]
    fn hermite_is_exact_for_constant_acceleration() {
        let (x0, v0, a, h) = (
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(0.5, -0.2, 0.1),
            DVec3::new(-3.0, 1.0, 2.0),
            0.01,
        );
        let x1 = x0 + v0 * h + 0.5 * a * h * h;
        let t = two_frames(x0, v0, x1, v0 + a * h, h);
        let bound = t.stray(0);
        for j in 0..=20 {
            let s = j as f64 / 20.0;
            let tau = s * h;
            let m = t.at(0, 0, s);
            let want = v0 * tau + 0.5 * a * tau * tau;
            // Round-off of a few operations on values of 1e-2 m: 1e-16 m is 1e-14 relative.
            assert!((m.displacement - want).length() < 1e-16, "{s}");
            assert!((m.velocity - (v0 + a * tau)).length() < 1e-13, "{s}");
            assert!(m.displacement.length() <= bound);
            assert!((m.spin.z - 4.0 * s).abs() < 1e-15);
        }
    }

    #[test]
    fn a_still_trajectory_is_static_and_a_moving_one_is_not() {
        let x = DVec3::splat(0.5);
        // The helper spins the second frame: not static until that is undone.
        assert!(!two_frames(x, DVec3::ZERO, x, DVec3::ZERO, 0.1).is_static());
        let mut still = two_frames(x, DVec3::ZERO, x, DVec3::ZERO, 0.1);
        still.frames[1].spins[0] = DVec3::ZERO;
        assert!(still.is_static());
        assert!(!two_frames(x, DVec3::X, x + 0.1 * DVec3::X, DVec3::X, 0.1).is_static());
        assert!(still.check().is_ok());
        still.interval = 0.0;
        assert!(still.check().is_err());
    }
}
