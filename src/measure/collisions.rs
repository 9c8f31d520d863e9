//! `measure collisions`: k, collisions per d_l of descent below z0 (docs/physics.md §11.3, §14.7).
//!
//! A collision is a free → contact transition of an untrapped fine. Only events below z0
//! count; the descent D is the sum of −Δz over the steps spent below z0, which telescopes
//! to `Σ_fines max(0, z0 − z_end)` (an excursion that leaves the region upward adds zero;
//! an exited fine ends at the bed bottom). The debounced count ignores contacts after a
//! free interval shorter than 10 Δt (≈ t_c), i.e. micro-rebounds.

use super::{MeasureOutput, Scalar};
use crate::tables::schema;

/// `k d_l` and its debounced variant from the event columns (`z_dl`, `free_before_s`) and
/// the fines' final heights (exited fines clamped to the bottom).
pub fn collisions_per_dl(
    event_z_dl: &[f64],
    event_free_before_s: &[f64],
    fine_z_end_dl: &[f64],
    z0_dl: f64,
    z_bottom_dl: f64,
    debounce_s: f64,
) -> (f64, f64) {
    let descent: f64 = fine_z_end_dl
        .iter()
        .map(|&z| (z0_dl - z.max(z_bottom_dl)).max(0.0))
        .sum();
    let below = event_z_dl
        .iter()
        .zip(event_free_before_s)
        .filter(|(z, _)| **z < z0_dl);
    let (mut all, mut debounced) = (0usize, 0usize);
    for (_, &free) in below {
        all += 1;
        if free >= debounce_s {
            debounced += 1;
        }
    }
    if descent > 0.0 {
        (all as f64 / descent, debounced as f64 / descent)
    } else {
        (f64::NAN, f64::NAN)
    }
}

pub fn output(k_dl: f64, k_dl_debounced: f64) -> MeasureOutput {
    MeasureOutput {
        tables: vec![],
        scalars: vec![
            (schema::summary::K_DL.into(), Scalar::Number(k_dl)),
            (
                schema::summary::K_DL_DEBOUNCED.into(),
                Scalar::Number(k_dl_debounced),
            ),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_only_below_z0_over_the_descent() {
        // Two fines: one trapped at −6 (4 d_l below z0), one exited (30 d_l below z0).
        let fines = [-6.0, -40.0];
        // Events: one above z0 (ignored), three below, one of them a micro-rebound.
        let z = [-1.0, -3.0, -5.0, -10.0];
        let free = [1.0, 1.0, 1e-6, 1.0];
        let (k, kd) = collisions_per_dl(&z, &free, &fines, -2.0, -32.0, 1e-4);
        assert!((k - 3.0 / 34.0).abs() < 1e-15);
        assert!((kd - 2.0 / 34.0).abs() < 1e-15);
    }
}
