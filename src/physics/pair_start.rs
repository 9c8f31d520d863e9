//! Where the two-particle experiment starts (docs/physics.md §10): shared by the checker,
//! which refuses an offset that misses, and the pair engine, which starts there.

use crate::scene::Scene;
use glam::DVec3;

/// The fine would pass beside the target.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("offset {offset} m is not below R_l + R_f = {reach} m: the fine would miss the target")]
pub struct Misses {
    pub offset: f64,
    pub reach: f64,
}

/// Initial centre of the fine: `(offset, 0, z_touch + drop)`, with
/// `z_touch = √((R_l+R_f)² − offset²)` the height at which it would touch the target.
pub fn start(scene: &Scene, drop: f64, offset: f64) -> Result<DVec3, Misses> {
    let reach = scene.large.radius() + scene.fine.radius();
    if offset.abs() >= reach {
        return Err(Misses { offset, reach });
    }
    Ok(DVec3::new(
        offset,
        0.0,
        (reach * reach - offset * offset).sqrt() + drop,
    ))
}
