//! A cell list over sphere centres for pair searches within a cutoff (periodic x, y; open z).
//!
//! Cells are at least `cutoff` wide, so all partners of a centre lie in its cell or the 26
//! around it. The x, y neighbours wrap with an explicit image shift; with fewer than three
//! cells along an axis the same cell appears with different shifts, which are distinct
//! images, so pairs stay complete and unique as long as `cutoff ≤ L`.

use glam::DVec3;

/// Centres binned into cells, stored as one sorted index array (counting sort).
pub struct CellList {
    n: [usize; 3],
    inv_cell: [f64; 3],
    z0: f64,
    box_xy: [f64; 2],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl CellList {
    /// Bins `centres` (x, y expected in `[0, L)`, clamped otherwise) into cells ≥ `cutoff`.
    pub fn new(centres: &[DVec3], box_xy: [f64; 2], cutoff: f64) -> Self {
        let (zmin, zmax) = centres
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c.z), hi.max(c.z))
            });
        let (zmin, zmax) = if centres.is_empty() {
            (0.0, 0.0)
        } else {
            (zmin, zmax)
        };
        let count = |len: f64| ((len / cutoff).floor() as usize).max(1);
        let n = [count(box_xy[0]), count(box_xy[1]), count(zmax - zmin)];
        let cell_z = if zmax > zmin {
            (zmax - zmin) / n[2] as f64
        } else {
            cutoff
        };
        let inv_cell = [
            n[0] as f64 / box_xy[0],
            n[1] as f64 / box_xy[1],
            1.0 / cell_z,
        ];
        let mut list = CellList {
            n,
            inv_cell,
            z0: zmin,
            box_xy,
            start: vec![0; n[0] * n[1] * n[2] + 1],
            items: vec![0; centres.len()],
        };
        let cells: Vec<usize> = centres.iter().map(|c| list.cell_of(*c)).collect();
        for &c in &cells {
            list.start[c + 1] += 1;
        }
        for k in 0..list.start.len() - 1 {
            list.start[k + 1] += list.start[k];
        }
        let mut fill = list.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            list.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        list
    }

    fn axis(&self, value: f64, axis: usize) -> usize {
        let origin = if axis == 2 { self.z0 } else { 0.0 };
        let k = ((value - origin) * self.inv_cell[axis]).floor();
        (k.max(0.0) as usize).min(self.n[axis] - 1)
    }

    fn cell_of(&self, c: DVec3) -> usize {
        let (ix, iy, iz) = (self.axis(c.x, 0), self.axis(c.y, 1), self.axis(c.z, 2));
        (iz * self.n[1] + iy) * self.n[0] + ix
    }

    /// Calls `f(i, j, shift)` once for every unordered pair `i < j` and every periodic image
    /// of `j`, at `centres[j] + shift`, that may lie within `cutoff` of `centres[i]` (the
    /// caller tests the distance against the centres the list was built from).
    pub fn for_each_pair(&self, mut f: impl FnMut(usize, usize, DVec3)) {
        let [nx, ny, nz] = self.n;
        for iz in 0..nz {
            for iy in 0..ny {
                for ix in 0..nx {
                    let cell = (iz * ny + iy) * nx + ix;
                    let own = &self.items[self.start[cell] as usize..self.start[cell + 1] as usize];
                    if own.is_empty() {
                        continue;
                    }
                    for dz in -1i64..=1 {
                        let jz = iz as i64 + dz;
                        if jz < 0 || jz >= nz as i64 {
                            continue;
                        }
                        for dy in -1i64..=1 {
                            let (jy, sy) = wrap_index(iy as i64 + dy, ny, self.box_xy[1]);
                            for dx in -1i64..=1 {
                                let (jx, sx) = wrap_index(ix as i64 + dx, nx, self.box_xy[0]);
                                let other = (jz as usize * ny + jy) * nx + jx;
                                let shift = DVec3::new(sx, sy, 0.0);
                                let theirs = &self.items
                                    [self.start[other] as usize..self.start[other + 1] as usize];
                                for &i in own {
                                    for &j in theirs {
                                        if j > i {
                                            f(i as usize, j as usize, shift);
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Neighbour index along a periodic axis and the image shift of the spheres found there.
fn wrap_index(k: i64, n: usize, length: f64) -> (usize, f64) {
    if k < 0 {
        ((k + n as i64) as usize, -length)
    } else if k >= n as i64 {
        ((k - n as i64) as usize, length)
    } else {
        (k as usize, 0.0)
    }
}

/// Wraps a coordinate into `[0, length)`; `rem_euclid` alone may return `length` by rounding.
#[inline]
pub fn wrap_coordinate(x: f64, length: f64) -> f64 {
    if (0.0..length).contains(&x) {
        return x;
    }
    let w = x.rem_euclid(length);
    if w >= length { 0.0 } else { w }
}
