//! The bed's motion seen from the bed (docs/physics.md §16.1).
//!
//! A rigidly translating bed X(t) is integrated in its own frame, where the spheres stand
//! still and the fine feels, besides the contacts, the gravity of that frame
//! `g − Ẍ(t)`. Contact forces depend only on the relative position and velocity of fine
//! and sphere, so this is exact for translation: no sphere velocity enters the contact law,
//! and the candidate grid of the static bed stays valid.
//!
//! For `vibration`, X(t) = A ê sin(ωt) and the frame's extra acceleration is
//! `A ω² sin(ωt) ê`. It is held constant over pieces of [`PIECES_PER_PERIOD`] per period
//! (whole steps), at its exact mean over the piece, so that every step and every
//! free-flight jump inside a piece sees a constant gravity (the static engine's exact
//! parabola holds there), and the impulse of each piece, hence the fine's velocity
//! relative to the bed at each piece end, is exact. The position error of the staircase
//! does not grow: summed over pieces it is (h²/12)(a(t) − a(0)) to leading order, at most
//! A (ω h)²/6 = (2/3) A (π/N)² ≈ 1.0e-4 A at N = 256 pieces of length h.

use crate::scene::Motion;
use glam::DVec3;

/// Pieces of constant frame gravity per vibration period.
pub use crate::physics::params::VIBRATION_PIECES_PER_PERIOD as PIECES_PER_PERIOD;

/// The frame gravity of the run, piece by piece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forcing {
    /// Gravity of the lab, m/s².
    gravity: DVec3,
    vibration: Option<Vibration>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Vibration {
    /// A ω ê, m/s: the bed's peak velocity.
    peak_velocity: DVec3,
    /// ω = 2π f, 1/s.
    omega: f64,
    /// Steps per piece (≥ 1).
    piece_steps: u64,
    dt: f64,
}

impl Forcing {
    pub fn new(motion: &Motion, gravity: DVec3, dt: f64) -> Self {
        let vibration = match *motion {
            Motion::Static => None,
            Motion::Vibration {
                amplitude,
                frequency,
                direction,
            } => {
                let omega = std::f64::consts::TAU * frequency;
                let period_steps = 1.0 / (frequency * dt);
                Some(Vibration {
                    peak_velocity: DVec3::from_array(direction) * (amplitude * omega),
                    omega,
                    piece_steps: ((period_steps / PIECES_PER_PERIOD).floor() as u64).max(1),
                    dt,
                })
            }
        };
        Forcing { gravity, vibration }
    }

    /// The bed never moves: the static engine, unchanged.
    pub fn is_static(&self) -> bool {
        self.vibration.is_none()
    }

    /// The frame gravity of the piece that holds step `n` (the step from n Δt to (n+1) Δt),
    /// and the step at which that piece ends (`u64::MAX` for a static bed).
    pub fn piece(&self, n: u64) -> (DVec3, u64) {
        let Some(v) = self.vibration else {
            return (self.gravity, u64::MAX);
        };
        let start = n / v.piece_steps * v.piece_steps;
        let end = start + v.piece_steps;
        let h = v.piece_steps as f64 * v.dt;
        let t_mid = (start as f64 + 0.5 * v.piece_steps as f64) * v.dt;
        // Mean of A ω² sin(ωt) over the piece: A ω (cos ωt_a − cos ωt_b)/h, written as
        // 2 A ω sin(ω t_mid) sin(ω h/2)/h to keep its digits when ω h is small.
        let mean = 2.0 * (v.omega * t_mid).sin() * (0.5 * v.omega * h).sin() / h;
        (self.gravity + v.peak_velocity * mean, end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pieces' impulses sum to the exact velocity change of the frame, Aω(cos ωt_a −
    /// cos ωt_b), to round-off (the identity the staircase is built on).
    #[test]
    fn pieces_carry_the_exact_impulse() {
        let motion = Motion::Vibration {
            amplitude: 1e-3,
            frequency: 30.0,
            direction: [0.0, 0.0, 1.0],
        };
        let dt = 1e-5;
        let f = Forcing::new(&motion, DVec3::new(0.0, 0.0, -9.8), dt);
        let (mut n, mut impulse) = (0u64, 0.0);
        while n < 5000 {
            let (g, end) = f.piece(n);
            impulse += (g.z + 9.8) * (end - n) as f64 * dt;
            n = end;
        }
        let omega = std::f64::consts::TAU * 30.0;
        let exact = 1e-3 * omega * (1.0 - (omega * n as f64 * dt).cos());
        assert!(
            (impulse - exact).abs() < 1e-12 * 1e-3 * omega,
            "{impulse} {exact}"
        );
        assert!(Forcing::new(&Motion::Static, DVec3::ZERO, dt).is_static());
    }
}
