//! Exact free flight: how far a contact-free fine may jump on its parabola, and
//! where the parabola crosses the bed bottom.

use glam::DVec3;

/// Whole steps `k` over which a contact-free fine at distance `clearance` from every sphere
/// provably stays apart: the largest `k` with `|v| kΔt + ½ g (kΔt)² ≤ clearance`.
#[inline]
pub(super) fn free_flight_steps(clearance: f64, speed: f64, g: f64, dt: f64) -> u64 {
    if clearance.is_nan() || clearance <= 0.0 {
        return 0;
    }
    // τ = 2c/(|v| + √(|v|² + 2gc)): the positive root, in the form without cancellation.
    let tau = 2.0 * clearance / (speed + (speed * speed + 2.0 * g * clearance).sqrt());
    // Round-off of τ/Δt is far below the clearance guard; the factor only avoids `k`
    // landing one above the root.
    let k = (tau / dt * (1.0 - 1e-12)).floor();
    if k.is_finite() && k > 0.0 {
        k.min(u64::MAX as f64 / 2.0) as u64
    } else {
        0
    }
}

/// Position of the free parabola after `tau`: `x + v τ + ½ a τ²`.
#[inline]
pub fn parabola(x: DVec3, v: DVec3, a: DVec3, tau: f64) -> DVec3 {
    x + v * tau + 0.5 * a * (tau * tau)
}

/// The first step `j ∈ [1, k]` at which the free parabola from (x, v) is below `bottom`,
/// given that it is above at step 0 and below at step `k` (a parabola opening downward
/// crosses a level once on the way down). Solves `½ g τ² − v_z τ − (z − bottom) = 0` and
/// then checks its neighbours on the same formula as the jump, so rounding cannot move
/// the step.
pub(super) fn first_step_below(
    x: DVec3,
    v: DVec3,
    gravity: DVec3,
    dt: f64,
    k: u64,
    bottom: f64,
) -> u64 {
    let g = -gravity.z;
    let z_at = |j: u64| parabola(x, v, gravity, j as f64 * dt).z;
    let h = x.z - bottom;
    // The positive root, in the form without cancellation for either sign of v_z.
    let root = if v.z < 0.0 {
        2.0 * h / (-v.z + (v.z * v.z + 2.0 * g * h).sqrt())
    } else {
        (v.z + (v.z * v.z + 2.0 * g * h).sqrt()) / g
    };
    let mut j = ((root / dt).ceil() as u64).clamp(1, k);
    while j > 1 && z_at(j - 1) < bottom {
        j -= 1;
    }
    while j < k && z_at(j) >= bottom {
        j += 1;
    }
    j
}
