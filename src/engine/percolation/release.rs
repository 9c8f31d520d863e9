//! Release points: each fine's randomness comes from the scene seed and its index only, so
//! results do not depend on the thread count.

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Seed of fine `index`'s stream: SplitMix64 finalisers of (seed, index), so streams of
/// neighbouring indices and seeds are unrelated.
fn fine_seed(seed: u64, index: u32) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    mix(mix(seed) ^ u64::from(index))
}

/// Release point of fine `index`: uniform in the periodic box on the release plane.
pub fn release_position(seed: u64, index: u32, box_xy: [f64; 2], z_release: f64) -> DVec3 {
    let mut rng = Pcg64Mcg::seed_from_u64(fine_seed(seed, index));
    let x = rng.random::<f64>() * box_xy[0];
    let y = rng.random::<f64>() * box_xy[1];
    DVec3::new(x, y, z_release)
}
