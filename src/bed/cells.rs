//! A cell list over sphere centres for pair searches within a cutoff (periodic x, y; open z).
//!
//! Cells are at least `cutoff` wide, so all partners of a centre lie in its cell or the 26
//! around it. The x, y neighbours wrap with an explicit image shift; with fewer than three
//! cells along an axis the same cell appears with different shifts, which are distinct
//! images, so pairs stay complete and unique as long as `cutoff ≤ L`.
//!
//! Both indexes here are bounded by the number of items, never by box / cutoff alone: the
//! dense [`CellList`] widens its cells when the box holds far more cells than centres, and
//! [`SizeBinnedCells`] hashes occupied cells only, one grid per size class, for pair searches
//! whose cutoff is the pair's own contact distance (any mix of diameters).

use glam::DVec3;
use std::collections::HashMap;

/// Most cells the dense [`CellList`] allocates beyond [`CELLS_PER_ITEM`] per centre (4 MiB of
/// offsets): below it the cells are exactly `cutoff` wide, as they always were.
const MIN_CELL_BUDGET: f64 = (1u64 << 20) as f64;
/// Cells per centre past [`MIN_CELL_BUDGET`]: wider cells stay correct (all partners are
/// still in the 27 around), they only hold more centres.
const CELLS_PER_ITEM: f64 = 8.0;
/// Most cells along one axis of a hashed grid: keeps cell indices exact in i64 and f64.
const MAX_CELLS_PER_AXIS: f64 = (1u64 << 40) as f64;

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
        // Memory O(N): cells ≥ `cutoff`, widened (doubling) while the box would hold more
        // than the budget (tiny spheres in a large box, or a cutoff of 1e-12 m).
        let budget = MIN_CELL_BUDGET.max(CELLS_PER_ITEM * centres.len() as f64);
        let count = |len: f64, width: f64| (len / width).floor().clamp(1.0, MAX_CELLS_PER_AXIS);
        let mut width = cutoff;
        while count(box_xy[0], width) * count(box_xy[1], width) * count(zmax - zmin, width) > budget
        {
            width *= 2.0;
        }
        let cutoff = width;
        let count = |len: f64| count(len, width) as usize;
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

/// Spheres binned by size: diameters within a factor of 2 share a class, and each class has
/// a hashed grid of cells as wide as its largest diameter, holding only occupied cells. A pair
/// search for contacts (`r < (d_i + d_j)/2`) looks for each sphere's partners of its own class
/// and of every larger one in the 27 cells around it, so memory is O(N) and time O(N × the
/// number of classes) for any mix of sizes (10⁵ small spheres and one large one included).
pub struct SizeBinnedCells {
    /// Size classes, smallest first.
    classes: Vec<HashedCells>,
    /// Class of each sphere (an index into `classes`).
    class_of: Vec<usize>,
}

/// One size class: occupied cells keyed by their integer coordinates.
struct HashedCells {
    /// Periodic cell counts along x and y.
    n: [i64; 2],
    /// Cell widths along x, y (L / n) and z.
    width: [f64; 3],
    z0: f64,
    box_xy: [f64; 2],
    /// Smallest diameter of the class (at least half its largest, which is the cell width).
    d_lo: f64,
    /// Cell → range of `items`.
    cells: HashMap<[i64; 3], (u32, u32)>,
    /// Sphere indices sorted by cell.
    items: Vec<u32>,
}

impl HashedCells {
    fn new(centres: &[DVec3], members: Vec<u32>, box_xy: [f64; 2], cutoff: f64, d_lo: f64) -> Self {
        let (zmin, zmax) = members
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &i| {
                let z = centres[i as usize].z;
                (a.0.min(z), a.1.max(z))
            });
        let count = |len: f64| (len / cutoff).floor().clamp(1.0, MAX_CELLS_PER_AXIS);
        let n = [count(box_xy[0]), count(box_xy[1])];
        let mut grid = HashedCells {
            n: [n[0] as i64, n[1] as i64],
            width: [
                box_xy[0] / n[0],
                box_xy[1] / n[1],
                cutoff.max((zmax - zmin) / MAX_CELLS_PER_AXIS),
            ],
            z0: zmin,
            box_xy,
            d_lo,
            cells: HashMap::new(),
            items: Vec::with_capacity(members.len()),
        };
        let mut keyed: Vec<([i64; 3], u32)> = members
            .into_iter()
            .map(|i| (grid.key(centres[i as usize]), i))
            .collect();
        keyed.sort_unstable();
        for (k, (key, i)) in keyed.iter().enumerate() {
            let at = k as u32;
            grid.cells
                .entry(*key)
                .and_modify(|r| r.1 = at + 1)
                .or_insert((at, at + 1));
            grid.items.push(*i);
        }
        grid
    }

    fn key(&self, c: DVec3) -> [i64; 3] {
        let axis = |v: f64, width: f64, n: i64| ((v / width).floor().max(0.0) as i64).min(n - 1);
        [
            axis(c.x, self.width[0], self.n[0]),
            axis(c.y, self.width[1], self.n[1]),
            ((c.z - self.z0) / self.width[2]).floor() as i64,
        ]
    }

    /// Most spheres of this class one cell can hold with no pair overlapping by more than
    /// `tolerance` (relative to the pair's mean diameter). Such centres are at least
    /// `s = d_lo (1 − tolerance)` apart, so balls of radius s/2 around them are disjoint and
    /// lie in the cell grown by s/2 on every side: `N π s³/6 ≤ Π (w_k + s)`.
    fn packing_bound(&self, tolerance: f64) -> usize {
        let s = self.d_lo * (1.0 - tolerance);
        // In units of s, so that a 1e-300 m sphere neither underflows s³ nor the room.
        let room: f64 = self.width.iter().map(|w| w / s + 1.0).product();
        let bound = (room / (std::f64::consts::PI / 6.0)).floor();
        if bound >= 0.0 {
            bound as usize // saturates at usize::MAX for an infinite room
        } else {
            usize::MAX // NaN: no bound known, no cell is called crowded
        }
    }

    /// Calls `f(members, shift)` for the cells around `key`, with the image shift of each.
    fn around(&self, key: [i64; 3], mut f: impl FnMut(&[u32], DVec3)) {
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                let (jy, sy) = wrap_cell(key[1] + dy, self.n[1], self.box_xy[1]);
                for dx in -1i64..=1 {
                    let (jx, sx) = wrap_cell(key[0] + dx, self.n[0], self.box_xy[0]);
                    if let Some(&(a, b)) = self.cells.get(&[jx, jy, key[2] + dz]) {
                        f(&self.items[a as usize..b as usize], DVec3::new(sx, sy, 0.0));
                    }
                }
            }
        }
    }
}

impl SizeBinnedCells {
    /// Bins `centres` (x, y in `[0, L)`) with their `diameters` (finite, positive, at most
    /// the box width) for pairs within `reach × (d_i + d_j)/2` (`reach ≥ 1`, and `reach ×
    /// d_max` at most the box width).
    pub fn new(centres: &[DVec3], diameters: &[f64], box_xy: [f64; 2], reach: f64) -> Self {
        let d_min = diameters.iter().copied().fold(f64::INFINITY, f64::min);
        let class = |d: f64| (d / d_min).log2().floor().clamp(0.0, 2047.0) as usize;
        let mut members: Vec<(usize, Vec<u32>, f64, f64)> = Vec::new();
        let mut class_of = vec![0; diameters.len()];
        let mut order: Vec<usize> = diameters.iter().map(|&d| class(d)).collect();
        order.sort_unstable();
        order.dedup();
        for &k in &order {
            members.push((k, Vec::new(), 0.0, f64::INFINITY));
        }
        for (i, &d) in diameters.iter().enumerate() {
            let c = order.binary_search(&class(d)).unwrap_or(0);
            class_of[i] = c;
            members[c].1.push(i as u32);
            members[c].2 = members[c].2.max(d);
            members[c].3 = members[c].3.min(d);
        }
        let classes = members
            .into_iter()
            .map(|(_, m, d_max, d_lo)| HashedCells::new(centres, m, box_xy, reach * d_max, d_lo))
            .collect();
        SizeBinnedCells { classes, class_of }
    }

    /// A cell holding more spheres than its [packing bound](HashedCells::packing_bound) at
    /// `tolerance`, as (its sphere indices, ascending, and the bound): any `bound + 1` of them
    /// hold a pair overlapping by more than `tolerance`. Of all such cells, the one whose
    /// lowest index is lowest. A pair search over a crowded cell is quadratic in its
    /// population (a file of many identical rows), so checks ask this first.
    pub fn crowded_cell(&self, tolerance: f64) -> Option<(Vec<u32>, usize)> {
        let mut best: Option<(Vec<u32>, usize)> = None;
        for grid in &self.classes {
            let bound = grid.packing_bound(tolerance);
            for &(a, b) in grid.cells.values() {
                if (b - a) as usize <= bound {
                    continue;
                }
                let mut members = grid.items[a as usize..b as usize].to_vec();
                members.sort_unstable();
                if best.as_ref().is_none_or(|(m, _)| members[0] < m[0]) {
                    best = Some((members, bound));
                }
            }
        }
        best
    }

    /// Calls `f(i, j, shift)` once for every unordered pair `i < j` and every periodic image
    /// of `j`, at `centres[j] + shift`, that may lie within `reach × (d_i + d_j)/2` of
    /// `centres[i]` (the caller tests the distance).
    pub fn for_each_pair(&self, centres: &[DVec3], mut f: impl FnMut(usize, usize, DVec3)) {
        for (i, c) in centres.iter().enumerate() {
            let own = self.class_of[i];
            for grid in &self.classes[own..] {
                let same = std::ptr::eq(grid, &self.classes[own]);
                grid.around(grid.key(*c), |theirs, shift| {
                    for &j in theirs {
                        let j = j as usize;
                        if j == i || (same && j < i) {
                            continue;
                        }
                        // The image of j near i is centres[j] + shift.
                        if i < j {
                            f(i, j, shift);
                        } else {
                            f(j, i, -shift);
                        }
                    }
                });
            }
        }
    }
}

/// Neighbour cell along a periodic axis of a hashed grid, and the image shift found there.
fn wrap_cell(k: i64, n: i64, length: f64) -> (i64, f64) {
    if k < 0 {
        (k + n, -length)
    } else if k >= n {
        (k - n, length)
    } else {
        (k, 0.0)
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
