//! Geometric checks shared by generated and loaded beds (docs/physics.md §9, acceptance test).

use super::cells::{CellList, SizeBinnedCells};
use super::{Bed, BedError};
use glam::DVec3;

/// Largest accepted solid fraction of a generated bed: random close packing is ≈ 0.64 and
/// walls lower it (here, not in `growth`, because the input checks own it).
pub const MAX_SOLID_FRACTION: f64 = 0.62;

/// Relative overlap tolerance for a loaded bed: pairs with `d_ij − r_ij > 1e-6 d_ij` are
/// rejected. Why strict: the narrowest three-sphere throat leaves a fine only 0.0059 d_l per
/// side (docs/physics.md §9.5), so overlaps far below that must not create geometric traps.
pub const OVERLAP_TOLERANCE: f64 = 1e-6;

/// The inputs a generated bed needs (docs/physics.md §9), checked before any work: a finite,
/// positive box at least 3 d wide in x and y and 2 d high, a finite positive diameter,
/// `0 < φ ≤ MAX_SOLID_FRACTION`, and at least one sphere. `percolate check` calls it, so a
/// scenario that passes `check` does not fail [`super::generate`] on its inputs.
pub fn generate_inputs(
    box_size: [f64; 3],
    solid_fraction: f64,
    diameter: f64,
) -> Result<(), BedError> {
    if box_size.iter().any(|l| !l.is_finite() || *l <= 0.0) {
        return Err(BedError::InvalidBox(box_size));
    }
    if !diameter.is_finite() || diameter <= 0.0 {
        return Err(BedError::InvalidDiameter(diameter));
    }
    if !(solid_fraction > 0.0 && solid_fraction <= MAX_SOLID_FRACTION) {
        return Err(BedError::InvalidSolidFraction {
            value: solid_fraction,
            max: MAX_SOLID_FRACTION,
        });
    }
    for (axis, needed) in [('x', 3.0), ('y', 3.0), ('z', 2.0)] {
        let length = box_size[(axis as u8 - b'x') as usize];
        if length < needed * diameter {
            return Err(BedError::BoxTooSmall {
                axis,
                length,
                ratio: length / diameter,
                needed,
            });
        }
    }
    let volume = box_size[0] * box_size[1] * box_size[2];
    let sphere_volume = std::f64::consts::PI / 6.0 * diameter.powi(3);
    if (solid_fraction * volume / sphere_volume).round() < 1.0 {
        return Err(BedError::NoSpheres {
            solid_fraction,
            volume,
            diameter,
        });
    }
    Ok(())
}

/// Number of spheres [`super::generate`] places: `round(φ V / (π d³/6))`.
pub fn generated_count(box_size: [f64; 3], solid_fraction: f64, diameter: f64) -> f64 {
    let volume = box_size[0] * box_size[1] * box_size[2];
    (solid_fraction * volume / (std::f64::consts::PI / 6.0 * diameter.powi(3))).round()
}

/// Calls `f(i, j, r)` for every pair `i < j` (with every periodic image of `j`) whose centre
/// distance `r` is below `cutoff`. Needs `cutoff ≤ Lx, Ly`.
pub fn for_each_pair_within(
    centres: &[DVec3],
    box_xy: [f64; 2],
    cutoff: f64,
    mut f: impl FnMut(usize, usize, f64),
) {
    let cells = CellList::new(centres, box_xy, cutoff);
    let cutoff2 = cutoff * cutoff;
    cells.for_each_pair(|i, j, shift| {
        let r2 = (centres[i] - centres[j] - shift).length_squared();
        if r2 < cutoff2 {
            f(i, j, r2.sqrt());
        }
    });
}

/// Calls `f(i, j, r)` for every pair `i < j` (with every periodic image of `j`) whose gap is
/// below `gap` of its mean diameter, `r < (1 + gap)(d_i + d_j)/2`: time O(N) for any mix of
/// diameters, as the size-binned search is (the bed's contact statistics).
pub fn for_each_near_contact(bed: &Bed, gap: f64, f: impl FnMut(usize, usize, f64)) {
    if bed.is_empty() {
        return;
    }
    let reach = 1.0 + gap;
    for_each_pair_touching(bed, &contact_cells(bed, reach), reach, f);
}

/// Overlap of one pair in units of its mean diameter: `(R_i + R_j − r) / ((d_i + d_j)/2)`.
#[inline]
pub fn relative_overlap(d_i: f64, d_j: f64, r: f64) -> f64 {
    let d_pair = 0.5 * (d_i + d_j);
    (d_pair - r) / d_pair
}

/// The size-binned cell index of the bed's spheres, for pairs within `reach × (d_i + d_j)/2`.
fn contact_cells(bed: &Bed, reach: f64) -> SizeBinnedCells {
    SizeBinnedCells::new(
        &bed.centres,
        &bed.diameters,
        [bed.box_size[0], bed.box_size[1]],
        reach,
    )
}

/// Calls `f(i, j, r)` for every pair `i < j` (with every periodic image of `j`) of the bed
/// whose spheres touch or overlap, `r < (d_i + d_j)/2`: the size-binned search, O(N) in
/// memory for any mix of diameters.
fn for_each_contact(bed: &Bed, cells: &SizeBinnedCells, f: impl FnMut(usize, usize, f64)) {
    for_each_pair_touching(bed, cells, 1.0, f)
}

/// Calls `f(i, j, r)` for every pair `i < j` (with every periodic image of `j`) with
/// `r < reach × (d_i + d_j)/2`, from `cells` built for that `reach`.
fn for_each_pair_touching(
    bed: &Bed,
    cells: &SizeBinnedCells,
    reach: f64,
    mut f: impl FnMut(usize, usize, f64),
) {
    let (c, d) = (&bed.centres, &bed.diameters);
    cells.for_each_pair(c, |i, j, shift| {
        let reach = reach * 0.5 * (d[i] + d[j]);
        let r2 = (c[i] - c[j] - shift).length_squared();
        if r2 < reach * reach {
            f(i, j, r2.sqrt());
        }
    });
}

/// Largest pair overlap of the bed in units of the pair's mean diameter (0 if none overlap),
/// with the pair that has it (the first in file order among equals).
pub fn max_overlap(bed: &Bed) -> (f64, Option<(usize, usize)>) {
    let mut worst: (f64, Option<(usize, usize)>) = (0.0, None);
    if bed.is_empty() {
        return worst;
    }
    for_each_contact(bed, &contact_cells(bed, 1.0), |i, j, r| {
        let ov = relative_overlap(bed.diameters[i], bed.diameters[j], r);
        if ov > worst.0 || (ov == worst.0 && worst.1.is_some_and(|w| (i, j) < w)) {
            worst = (ov, Some((i, j)));
        }
    });
    worst
}

/// All pairs `(i, j, overlap)` with `i < j` overlapping by more than `tolerance` (relative),
/// sorted by `(i, j)` so that the first is the one a user finds first in the file.
pub fn overlapping_pairs(bed: &Bed, tolerance: f64) -> Vec<(usize, usize, f64)> {
    let mut pairs = Vec::new();
    if bed.is_empty() {
        return pairs;
    }
    for_each_contact(bed, &contact_cells(bed, 1.0), |i, j, r| {
        let ov = relative_overlap(bed.diameters[i], bed.diameters[j], r);
        if ov > tolerance {
            pairs.push((i, j, ov));
        }
    });
    pairs.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
    pairs
}

/// How many pairs overlap besides the one named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoreOverlaps {
    /// Exactly this many.
    Counted(usize),
    /// Not counted: `spheres` centres share one cell where at most `fit` fit without
    /// overlapping, so at least `spheres − fit` more pairs overlap.
    Crowded { spheres: usize, fit: usize },
}

/// The first pair (in file order) overlapping by more than `tolerance`, with its overlap, and
/// how many more pairs do: in constant memory, since a file of many identical rows overlaps
/// in about N² / 2 pairs, which [`overlapping_pairs`] would hold all at once. In time linear
/// in N as well: a cell holding more spheres than fit in it without overlapping (its packing
/// bound B) is found first, and its overlapping pair among its B + 1 first rows is named
/// (the first in file order among those) instead of searching N² / 2 pairs.
pub fn first_overlapping_pair(
    bed: &Bed,
    tolerance: f64,
) -> Option<((usize, usize, f64), MoreOverlaps)> {
    if bed.is_empty() {
        return None;
    }
    let cells = contact_cells(bed, 1.0);
    if let Some((members, fit)) = cells.crowded_cell(tolerance) {
        let rows = &members[..(fit + 1).min(members.len())];
        for (k, &i) in rows.iter().enumerate() {
            for &j in &rows[k + 1..] {
                let (i, j) = (i as usize, j as usize);
                let r = (bed.centres[i] - bed.centres[j]).length();
                let ov = relative_overlap(bed.diameters[i], bed.diameters[j], r);
                if ov > tolerance {
                    let more = MoreOverlaps::Crowded {
                        spheres: members.len(),
                        fit,
                    };
                    return Some(((i, j, ov), more));
                }
            }
        }
        unreachable!("a cell past its packing bound holds an overlapping pair");
    }
    let mut first: Option<(usize, usize, f64)> = None;
    let mut count = 0usize;
    for_each_contact(bed, &cells, |i, j, r| {
        let ov = relative_overlap(bed.diameters[i], bed.diameters[j], r);
        if ov > tolerance {
            count += 1;
            if first.is_none_or(|(a, b, _)| (i, j) < (a, b)) {
                first = Some((i, j, ov));
            }
        }
    });
    first.map(|f| (f, MoreOverlaps::Counted(count - 1)))
}
