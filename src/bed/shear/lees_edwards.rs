//! Lees–Edwards boundaries (Lees & Edwards, J. Phys. C 5:1921, 1972; docs/physics.md §17.1):
//! a triply periodic box whose image one period up in z slides along x.
//!
//! The image of a sphere at `x` one period up is at `x + (s, 0, L_z)` and moves at
//! `v + (γ̇ L_z, 0, 0)`, where the image offset `s = γ̇ L_z t` (mod L_x) is the box's
//! [`shift`](LeesEdwards::shift). y is plainly periodic. A sphere leaving through z = L_z
//! re-enters through z = 0 at `x − s` with `v_x − γ̇ L_z` (and the reverse), so its
//! peculiar velocity `c = v − γ̇ (z − L_z/2) x̂` does not jump.

use glam::DVec3;

/// The sheared box: sizes, shear rate and the current image offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeesEdwards {
    /// `[L_x, L_y, L_z]`, m.
    pub size: DVec3,
    /// γ̇ = ∂u_x/∂z, 1/s.
    pub rate: f64,
    /// Offset of the upper image along x, in `[0, L_x)`, m.
    pub shift: f64,
}

impl LeesEdwards {
    pub fn new(size: DVec3, rate: f64) -> Self {
        LeesEdwards {
            size,
            rate,
            shift: 0.0,
        }
    }

    /// Velocity jump between a sphere and its image one period up, `γ̇ L_z`, m/s.
    #[inline]
    pub fn boundary_speed(&self) -> f64 {
        self.rate * self.size.z
    }

    /// Streaming velocity of the imposed simple shear, `u = γ̇ (z − L_z/2) x̂` (zero mean over
    /// the box), m/s.
    #[inline]
    pub fn streaming(&self, z: f64) -> DVec3 {
        DVec3::new(self.rate * (z - 0.5 * self.size.z), 0.0, 0.0)
    }

    /// Advances the image offset by `γ̇ L_z Δt`, kept in `[0, L_x)`.
    #[inline]
    pub fn advance(&mut self, dt: f64) {
        self.shift = wrap(self.shift + self.boundary_speed() * dt, self.size.x);
    }

    /// Separation of `a` from the nearest image of `b`, and that image's period in z
    /// (`k_z ∈ {−1, 0, 1}` for centres inside the box): `a − b − k_z (s, 0, L_z) − …`.
    /// Unique within `min(L)/2`, which [`super::check`] guarantees for every contact.
    #[inline]
    pub fn separation(&self, a: DVec3, b: DVec3) -> (DVec3, f64) {
        let mut d = a - b;
        let kz = (d.z / self.size.z).round();
        d.z -= kz * self.size.z;
        d.x -= kz * self.shift;
        d.x -= self.size.x * (d.x / self.size.x).round();
        d.y -= self.size.y * (d.y / self.size.y).round();
        (d, kz)
    }

    /// Velocity of the image `k_z` periods up of a sphere moving at `v`.
    #[inline]
    pub fn image_velocity(&self, v: DVec3, kz: f64) -> DVec3 {
        v + DVec3::new(kz * self.boundary_speed(), 0.0, 0.0)
    }

    /// Brings a centre back into the box, applying the Lees–Edwards offset and velocity jump
    /// when it crosses z = 0 or z = L_z.
    #[inline]
    pub fn wrap(&self, x: &mut DVec3, v: &mut DVec3) {
        if x.z >= self.size.z || x.z < 0.0 {
            let kz = (x.z / self.size.z).floor();
            x.z -= kz * self.size.z;
            x.x -= kz * self.shift;
            v.x -= kz * self.boundary_speed();
            // Rounding can leave z = L_z exactly.
            if x.z >= self.size.z {
                x.z -= self.size.z;
            }
        }
        x.x = wrap(x.x, self.size.x);
        x.y = wrap(x.y, self.size.y);
    }

    /// Every unordered pair `i < j` whose nearest-image centre distance is below `cutoff`,
    /// sorted by `(i, j)`. A cell list at least `cutoff` wide: the cells of the layer above
    /// (below) are searched over the x range shifted by −s (+s), so four columns instead of
    /// three. Needs `cutoff < min(L)/2` (the nearest image is then the only one in reach).
    pub fn pairs_within(&self, x: &[DVec3], cutoff: f64) -> Vec<(u32, u32)> {
        let n = [
            cells_along(self.size.x, cutoff),
            cells_along(self.size.y, cutoff),
            cells_along(self.size.z, cutoff),
        ];
        let width = [
            self.size.x / n[0] as f64,
            self.size.y / n[1] as f64,
            self.size.z / n[2] as f64,
        ];
        let cell_of = |c: DVec3| -> [usize; 3] {
            let k = |v: f64, a: usize| ((v / width[a]).floor().max(0.0) as usize).min(n[a] - 1);
            [k(c.x, 0), k(c.y, 1), k(c.z, 2)]
        };
        let index = |k: [usize; 3]| (k[2] * n[1] + k[1]) * n[0] + k[0];
        // Counting sort of the centres into cells.
        let cells: Vec<usize> = x.iter().map(|c| index(cell_of(*c))).collect();
        let mut start = vec![0u32; n[0] * n[1] * n[2] + 1];
        for &c in &cells {
            start[c + 1] += 1;
        }
        for k in 0..start.len() - 1 {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; x.len()];
        for (i, &c) in cells.iter().enumerate() {
            items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        let cutoff2 = cutoff * cutoff;
        let mut pairs = Vec::new();
        let mut around: Vec<usize> = Vec::with_capacity(48);
        for (i, c) in x.iter().enumerate() {
            let [ix, iy, iz] = cell_of(*c);
            around.clear();
            for dz in -1i64..=1 {
                let jz_raw = iz as i64 + dz;
                let kz = jz_raw.div_euclid(n[2] as i64) as f64;
                let jz = jz_raw.rem_euclid(n[2] as i64) as usize;
                // Images of layer jz sit at x + k_z s: search x ∈ [lo − w − k_z s, hi + w − k_z s).
                let lo = (ix as f64 - 1.0) * width[0] + kz * -self.shift;
                let hi = (ix as f64 + 2.0) * width[0] + kz * -self.shift;
                let (jx_lo, jx_hi) = (
                    (lo / width[0]).floor() as i64,
                    (hi / width[0]).ceil() as i64 - 1,
                );
                for dy in -1i64..=1 {
                    let jy = (iy as i64 + dy).rem_euclid(n[1] as i64) as usize;
                    for jx in jx_lo..=jx_hi {
                        let jx = jx.rem_euclid(n[0] as i64) as usize;
                        around.push(index([jx, jy, jz]));
                    }
                }
            }
            // Few cells along an axis make the same cell appear twice: visit it once.
            around.sort_unstable();
            around.dedup();
            for &cell in &around {
                for &j in &items[start[cell] as usize..start[cell + 1] as usize] {
                    if (j as usize) > i
                        && self.separation(*c, x[j as usize]).0.length_squared() < cutoff2
                    {
                        pairs.push((i as u32, j));
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs
    }
}

/// Cells of width ≥ `cutoff` along a period `length` (at least one).
fn cells_along(length: f64, cutoff: f64) -> usize {
    ((length / cutoff).floor() as usize).max(1)
}

/// `value` brought into `[0, length)`.
#[inline]
pub fn wrap(value: f64, length: f64) -> f64 {
    let w = value - length * (value / length).floor();
    // `value` just below 0 can round to `length`.
    if w >= length { w - length } else { w }
}
