//! Static neighbour structure of the bed for fines (only fines move, the bed is
//! never searched pairwise).
//!
//! The box is cut into uniform cells (x, y periodic, z covering the bed plus the reach).
//! Each cell stores, once, the bed-sphere images that a fine centred anywhere in the cell can
//! reach: sphere `j` is listed if the distance from its (periodic image) centre to the cell's
//! box is below `R_j + R_f + margin`. A query is then one cell lookup and a short loop.
//!
//! Each cell also stores a lower bound on the clearance anywhere in it (from all spheres
//! within a wider search radius), which [`BedGrid::clearance`] uses for long free-flight
//! steps through voids.
//!
//! Footprint, 16 × 16 × 32 d_l bed (9387 spheres), d_f = d_l/7, margin 0.05 d_l: cells of
//! d_l/4 (64 × 64 × 129 ≈ 0.53 M cells × 8 B), ≈ 2.5 images per cell (4 B each) and
//! ≈ 1.3 × 10⁴ sphere images (40 B each): 10.1 MB measured ([`BedGrid::memory_bytes`];
//! `tests/it/bed_grid.rs` prints the measured value).

use crate::bed::Bed;
use crate::bed::cells::wrap_coordinate;
use glam::DVec3;

/// One periodic image of a bed sphere.
#[derive(Clone, Copy, Debug)]
struct Image {
    centre: DVec3,
    radius: f64,
    sphere: u32,
}

/// Uniform cell grid over the static bed with per-cell candidate lists for one fine radius.
#[derive(Clone, Debug)]
pub struct BedGrid {
    box_xy: [f64; 2],
    n: [usize; 3],
    cell: [f64; 3],
    inv_cell: [f64; 3],
    /// Lower z edge of the grid: `bottom − R_f − margin`.
    z0: f64,
    /// Upper z edge of the grid: `top + R_f + margin`.
    z1: f64,
    fine_radius: f64,
    margin: f64,
    top: f64,
    bottom: f64,
    /// Absolute round-off guard subtracted from clearances (1e-10 d).
    guard: f64,
    /// `cell_start[c]..cell_start[c + 1]` indexes `cell_items` for cell `c`.
    cell_start: Vec<u32>,
    /// Image ids, cell by cell.
    cell_items: Vec<u32>,
    /// Per cell: a lower bound on `|p − c_j| − R_j − R_f` for every point p of the cell.
    cell_floor: Vec<f32>,
    images: Vec<Image>,
}

impl BedGrid {
    /// Builds the grid for fines of radius `fine_radius` that must see every sphere within
    /// `R_l + R_f + margin` of their centre (`margin ≥ 0`, m). Cells are `max(d_f, d_l/4)`
    /// wide (rounded to divide Lx, Ly). Needs Lx, Ly > 2 (R_l + R_f + margin) + one cell, so
    /// that no two images of one sphere reach the same cell (true for any practical bed).
    pub fn new(bed: &Bed, fine_radius: f64, margin: f64) -> Self {
        assert!(
            fine_radius > 0.0 && margin >= 0.0,
            "BedGrid needs fine_radius > 0 and margin ≥ 0"
        );
        let [lx, ly, _] = bed.box_size;
        let r_max = 0.5 * bed.max_diameter();
        let d_mean = bed.mean_diameter();
        let (top, bottom) = (bed.top(), bed.bottom());
        let guard = 1e-10 * d_mean;
        let target = (2.0 * fine_radius).max(0.5 * r_max);
        let nx = ((lx / target).round() as usize).max(1);
        let ny = ((ly / target).round() as usize).max(1);
        let z0 = bottom - fine_radius - margin;
        let z1 = top + fine_radius + margin;
        let nz = (((z1 - z0) / target).ceil() as usize).max(1);
        let cell = [lx / nx as f64, ly / ny as f64, (z1 - z0) / nz as f64];
        let n = [nx, ny, nz];

        // Search radius of the clearance floor: the reach plus half a diameter, enough to see
        // the spheres bounding any void of a dense packing.
        let search = r_max + fine_radius + margin + r_max;
        let images = periodic_images(bed, search);

        let mut grid = BedGrid {
            box_xy: [lx, ly],
            n,
            cell,
            inv_cell: [1.0 / cell[0], 1.0 / cell[1], 1.0 / cell[2]],
            z0,
            z1,
            fine_radius,
            margin,
            top,
            bottom,
            guard,
            cell_start: Vec::new(),
            cell_items: Vec::new(),
            cell_floor: Vec::new(),
            images,
        };
        grid.fill_lists();
        grid.fill_floors(search, r_max);
        grid
    }

    fn cell_index(&self, ix: usize, iy: usize, iz: usize) -> usize {
        (iz * self.n[1] + iy) * self.n[0] + ix
    }

    /// Index range of cells whose extent along `axis` can lie within `reach` of `value`.
    fn cell_range(&self, value: f64, reach: f64, axis: usize) -> std::ops::Range<usize> {
        let origin = if axis == 2 { self.z0 } else { 0.0 };
        let lo = ((value - reach - origin) * self.inv_cell[axis]).floor();
        let hi = ((value + reach - origin) * self.inv_cell[axis]).floor() + 1.0;
        let clamp = |k: f64| k.clamp(0.0, self.n[axis] as f64) as usize;
        clamp(lo)..clamp(hi)
    }

    /// Squared distance from `p` to the box of cell `(ix, iy, iz)`.
    fn box_distance2(&self, p: DVec3, ix: usize, iy: usize, iz: usize) -> f64 {
        let gap = |v: f64, k: usize, axis: usize, origin: f64| {
            let lo = origin + k as f64 * self.cell[axis];
            let hi = lo + self.cell[axis];
            (lo - v).max(v - hi).max(0.0)
        };
        let g = DVec3::new(
            gap(p.x, ix, 0, 0.0),
            gap(p.y, iy, 1, 0.0),
            gap(p.z, iz, 2, self.z0),
        );
        g.length_squared()
    }

    /// Cell lists: image `j` goes into every cell within `R_j + R_f + margin` of its centre.
    fn fill_lists(&mut self) {
        let cells = self.n[0] * self.n[1] * self.n[2];
        let mut counts = vec![0u32; cells + 1];
        for pass in 0..2 {
            let mut fill = if pass == 1 {
                counts.clone()
            } else {
                Vec::new()
            };
            for (id, image) in self.images.iter().enumerate() {
                let reach = image.radius + self.fine_radius + self.margin + self.guard;
                let reach2 = reach * reach;
                for iz in self.cell_range(image.centre.z, reach, 2) {
                    for iy in self.cell_range(image.centre.y, reach, 1) {
                        for ix in self.cell_range(image.centre.x, reach, 0) {
                            if self.box_distance2(image.centre, ix, iy, iz) < reach2 {
                                let c = self.cell_index(ix, iy, iz);
                                if pass == 0 {
                                    counts[c + 1] += 1;
                                } else {
                                    self.cell_items[fill[c] as usize] = id as u32;
                                    fill[c] += 1;
                                }
                            }
                        }
                    }
                }
            }
            if pass == 0 {
                for c in 0..cells {
                    counts[c + 1] += counts[c];
                }
                self.cell_items = vec![0; counts[cells] as usize];
            }
        }
        self.cell_start = counts;
    }

    /// Clearance floors: `min_j (dist(cell, c_j) − R_j) − R_f` over the images within
    /// `search` of the cell; a cell farther than `search` from every centre keeps
    /// `search − R_max − R_f`, a bound for all spheres there.
    fn fill_floors(&mut self, search: f64, r_max: f64) {
        let cells = self.n[0] * self.n[1] * self.n[2];
        let mut floor = vec![search - r_max - self.fine_radius; cells];
        for image in &self.images {
            for iz in self.cell_range(image.centre.z, search, 2) {
                for iy in self.cell_range(image.centre.y, search, 1) {
                    for ix in self.cell_range(image.centre.x, search, 0) {
                        let c = self.cell_index(ix, iy, iz);
                        let dist = self.box_distance2(image.centre, ix, iy, iz).sqrt();
                        floor[c] = floor[c].min(dist - image.radius - self.fine_radius);
                    }
                }
            }
        }
        // Round down to f32 after the round-off guard, so the stored bound stays conservative.
        self.cell_floor = floor
            .iter()
            .map(|&v| {
                let v = v - self.guard;
                let w = v as f32;
                if (w as f64) > v { w.next_down() } else { w }
            })
            .collect();
    }

    /// Wraps x, y into `[0, Lx) × [0, Ly)`; z unchanged.
    #[inline]
    pub fn wrap(&self, position: DVec3) -> DVec3 {
        DVec3::new(
            wrap_coordinate(position.x, self.box_xy[0]),
            wrap_coordinate(position.y, self.box_xy[1]),
            position.z,
        )
    }

    /// The cell of a wrapped position, or `None` outside the grid's z range.
    #[inline]
    fn cell_of(&self, wrapped: DVec3) -> Option<usize> {
        if !(wrapped.z >= self.z0 && wrapped.z < self.z1) {
            return None;
        }
        let ix = ((wrapped.x * self.inv_cell[0]) as usize).min(self.n[0] - 1);
        let iy = ((wrapped.y * self.inv_cell[1]) as usize).min(self.n[1] - 1);
        let iz = (((wrapped.z - self.z0) * self.inv_cell[2]) as usize).min(self.n[2] - 1);
        Some(self.cell_index(ix, iy, iz))
    }

    #[inline]
    fn items(&self, cell: usize) -> &[u32] {
        &self.cell_items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
    }

    /// Calls `f(sphere, centre)` for every bed sphere within `R_l + R_f + margin` of
    /// `position` (and possibly a few farther ones). `centre` is the periodic image of the
    /// sphere nearest to `position` in the frame of `position` itself (which may lie outside
    /// `[0, L)` in x, y), so `position − centre` is the contact separation. Allocation-free.
    #[inline]
    pub fn candidates(&self, position: DVec3, mut f: impl FnMut(u32, DVec3)) {
        let wrapped = self.wrap(position);
        let Some(cell) = self.cell_of(wrapped) else {
            return;
        };
        let shift = DVec3::new(position.x - wrapped.x, position.y - wrapped.y, 0.0);
        for &id in self.items(cell) {
            let image = &self.images[id as usize];
            f(image.sphere, image.centre + shift);
        }
    }

    /// A lower bound on `min_j (|position − c_j| − R_j) − R_f`, the distance the fine's centre
    /// can move before it can touch any bed sphere (negative in contact). Exact when a sphere
    /// is within the margin; otherwise at least `max(margin, cell floor)`. Above the bed it is
    /// `z − top − R_f`, below it `bottom − z − R_f`. Allocation-free, a few square roots.
    #[inline]
    pub fn clearance(&self, position: DVec3) -> f64 {
        let wrapped = self.wrap(position);
        if wrapped.z >= self.z1 {
            return wrapped.z - self.top - self.fine_radius - self.guard;
        }
        if wrapped.z < self.z0 {
            return self.bottom - wrapped.z - self.fine_radius - self.guard;
        }
        let Some(cell) = self.cell_of(wrapped) else {
            // Only a NaN position gets here: no free flight for it.
            return 0.0;
        };
        // Unlisted spheres are at least R_j + R_f + margin away: their clearance ≥ margin.
        let mut near = self.margin;
        for &id in self.items(cell) {
            let image = &self.images[id as usize];
            let c = (wrapped - image.centre).length() - image.radius - self.fine_radius;
            near = near.min(c);
        }
        if near < self.margin {
            near - self.guard
        } else {
            (self.cell_floor[cell] as f64).max(self.margin - self.guard)
        }
    }

    /// Highest bed-sphere surface (m): z = 0 of the paper's convention.
    pub fn top(&self) -> f64 {
        self.top
    }

    /// Lowest bed-sphere surface (m).
    pub fn bottom(&self) -> f64 {
        self.bottom
    }

    /// Periodic box `[Lx, Ly]` (m).
    pub fn box_xy(&self) -> [f64; 2] {
        self.box_xy
    }

    /// Fine radius the grid was built for (m).
    pub fn fine_radius(&self) -> f64 {
        self.fine_radius
    }

    /// Reach margin beyond contact (m).
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Cells along x, y, z.
    pub fn cells(&self) -> [usize; 3] {
        self.n
    }

    /// Cell edge lengths (m).
    pub fn cell_size(&self) -> [f64; 3] {
        self.cell
    }

    /// Mean number of candidates per cell.
    pub fn mean_candidates(&self) -> f64 {
        self.cell_items.len() as f64 / self.cell_floor.len() as f64
    }

    /// Heap bytes held by the grid.
    pub fn memory_bytes(&self) -> usize {
        self.cell_start.capacity() * 4
            + self.cell_items.capacity() * 4
            + self.cell_floor.capacity() * 4
            + self.images.capacity() * std::mem::size_of::<Image>()
    }
}

/// Every periodic image (shifts of whole box lengths in x, y) of every sphere whose centre
/// lies within `reach` of the box `[0, Lx) × [0, Ly)` in x and y, ordered by z, y, x of
/// their centre (spatial order keeps the candidate loop in cache).
fn periodic_images(bed: &Bed, reach: f64) -> Vec<Image> {
    let [lx, ly, _] = bed.box_size;
    let kx = (reach / lx).ceil() as i64;
    let ky = (reach / ly).ceil() as i64;
    let mut images = Vec::new();
    for (s, (c, d)) in bed.centres.iter().zip(&bed.diameters).enumerate() {
        for sy in -ky..=ky {
            for sx in -kx..=kx {
                let centre = *c + DVec3::new(sx as f64 * lx, sy as f64 * ly, 0.0);
                if centre.x > -reach
                    && centre.x < lx + reach
                    && centre.y > -reach
                    && centre.y < ly + reach
                {
                    images.push(Image {
                        centre,
                        radius: 0.5 * d,
                        sphere: s as u32,
                    });
                }
            }
        }
    }
    let coarse = reach.max(1e-300);
    let key = |c: DVec3| {
        (
            (c.z / coarse).floor() as i64,
            (c.y / coarse).floor() as i64,
            (c.x / coarse).floor() as i64,
        )
    };
    images.sort_by(|a, b| {
        key(a.centre)
            .cmp(&key(b.centre))
            .then(a.sphere.cmp(&b.sphere))
    });
    images
}
