//! Measurements of a bed for its report section (docs/physics.md §9.5).

use super::Bed;
use super::checks::{for_each_near_contact, for_each_pair_within, relative_overlap};
use std::f64::consts::PI;

/// Pairs closer than this gap (in units of d) count as contacts (docs/physics.md §9.5).
pub const CONTACT_GAP: f64 = 1e-6;
/// Distance kept from the top and the bottom when measuring the interior solid fraction (d).
pub const INTERIOR_MARGIN: f64 = 2.0;
/// g(r) is measured for r in (0, RDF_RANGE] d.
pub const RDF_RANGE: f64 = 4.0;
/// Bin width of g(r) (d).
pub const RDF_BIN: f64 = 0.02;
/// Bin width of φ(z) (d).
pub const PROFILE_BIN: f64 = 0.05;

/// What the report says about a bed. Lengths are in units of the mean diameter d.
#[derive(Clone, Debug, PartialEq)]
pub struct BedStats {
    /// Number of spheres.
    pub count: usize,
    /// Σ sphere volumes / (Lx Ly Lz).
    pub solid_fraction_box: f64,
    /// Solid fraction of the slab `[bottom + 2d, top − 2d]` (exact sphere–slab volumes),
    /// away from the wall layering; the whole height if the bed is lower than 4 d.
    pub solid_fraction_interior: f64,
    /// Largest pair overlap `(d_ij − r_ij)/d_ij`, 0 if no pair overlaps.
    pub max_overlap: f64,
    /// 2 × (pairs with gap below [`CONTACT_GAP`] d) / count.
    pub mean_contact_number: f64,
    /// Eigenvalues of the contact fabric tensor `F = ⟨n ⊗ n⟩` over those contacts (n the
    /// unit branch vector), largest first; they sum to 1, and an isotropic packing has
    /// 1/3 each (Oda 1982; Satake 1982). Zero without contacts.
    pub fabric_eigenvalues: [f64; 3],
    /// `F_zz`: the vertical share of the contact directions (1/3 if isotropic).
    pub fabric_zz: f64,
    /// Radial distribution function `(r/d, g)` at bin centres, r in (0, 4] d, measured around
    /// spheres at least 4 d from the top and bottom (all spheres if there are none), with the
    /// interior number density `φ_interior / (π d³/6)`.
    pub rdf: Vec<(f64, f64)>,
    /// Solid fraction profile `(z/d, φ)` at bin centres, z = 0 at the top of the bed
    /// (docs/physics.md §0), negative downward; exact sphere–slab volumes in bins of 0.05 d.
    pub phi_profile: Vec<(f64, f64)>,
}

/// Volume of the sphere (centre height `zc`, radius `r`) between the planes `a < b`:
/// `∫ π (r² − (z − zc)²) dz = π [r² t − t³/3]` from `t₁ = max(a − zc, −r)` to `t₂ = min(b − zc, r)`.
pub fn sphere_slab_volume(zc: f64, r: f64, a: f64, b: f64) -> f64 {
    let t1 = (a - zc).max(-r);
    let t2 = (b - zc).min(r);
    if t2 <= t1 {
        return 0.0;
    }
    let primitive = |t: f64| r * r * t - t * t * t / 3.0;
    PI * (primitive(t2) - primitive(t1))
}

/// The unit vector from centre `a` to `b` across the periodic x and y sides (the nearest
/// image).
fn branch(a: glam::DVec3, b: glam::DVec3, lx: f64, ly: f64) -> nalgebra::Vector3<f64> {
    let mut d = b - a;
    d.x -= lx * (d.x / lx).round();
    d.y -= ly * (d.y / ly).round();
    let d = d.normalize_or_zero();
    nalgebra::Vector3::new(d.x, d.y, d.z)
}

fn outer(n: nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
    n * n.transpose()
}

/// Eigenvalues of the mean of `sum` over `count` contacts, largest first (symmetric
/// eigen-decomposition: the tensor is symmetric by construction).
fn eigenvalues(sum: nalgebra::Matrix3<f64>, count: usize) -> [f64; 3] {
    if count == 0 {
        return [0.0; 3];
    }
    let mean = sum / count as f64;
    let mut e: Vec<f64> = nalgebra::SymmetricEigen::new(mean)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    e.sort_by(|a, b| b.total_cmp(a));
    [e[0], e[1], e[2]]
}

/// Measures a bed: counts, solid fractions, overlaps, contacts, g(r) and φ(z).
pub fn stats(bed: &Bed) -> BedStats {
    let count = bed.len();
    let [lx, ly, lz] = bed.box_size;
    let area = lx * ly;
    if count == 0 {
        return BedStats {
            count,
            solid_fraction_box: 0.0,
            solid_fraction_interior: 0.0,
            max_overlap: 0.0,
            mean_contact_number: 0.0,
            fabric_eigenvalues: [0.0; 3],
            fabric_zz: 0.0,
            rdf: Vec::new(),
            phi_profile: Vec::new(),
        };
    }
    let d = bed.mean_diameter();
    let (top, bottom) = (bed.top(), bed.bottom());
    let volumes: f64 = bed.diameters.iter().map(|di| PI / 6.0 * di.powi(3)).sum();

    let (slab_lo, slab_hi) = if top - bottom > 2.0 * INTERIOR_MARGIN * d {
        (bottom + INTERIOR_MARGIN * d, top - INTERIOR_MARGIN * d)
    } else {
        (bottom, top)
    };
    let slab_solid: f64 = bed
        .centres
        .iter()
        .zip(&bed.diameters)
        .map(|(c, di)| sphere_slab_volume(c.z, 0.5 * di, slab_lo, slab_hi))
        .sum();
    let solid_fraction_interior = slab_solid / (area * (slab_hi - slab_lo));

    // Contacts: pairs within their own contact distance plus the gap, by the size-binned
    // search (linear in N for any mix of sizes; a cutoff of d_max over small spheres is not).
    let mut max_overlap: f64 = 0.0;
    let mut contacts = 0usize;
    let mut fabric = nalgebra::Matrix3::<f64>::zeros();
    for_each_near_contact(bed, 2.0 * CONTACT_GAP, |i, j, r| {
        let overlap = relative_overlap(bed.diameters[i], bed.diameters[j], r);
        max_overlap = max_overlap.max(overlap);
        if overlap > -CONTACT_GAP {
            contacts += 1;
            fabric += outer(branch(bed.centres[i], bed.centres[j], lx, ly));
        }
    });
    // g(r): pairs within 4 d (the cell list needs cutoff ≤ Lx, Ly: a narrower box shortens it).
    let rdf_range = (RDF_RANGE * d).min(lx).min(ly);
    let reference: Vec<bool> = bed
        .centres
        .iter()
        .map(|c| {
            // 1e-9 d of slack so that round-off does not drop a layer exactly at the limit.
            let room = RDF_RANGE * d + 0.5 * d - 1e-9 * d;
            c.z - room >= bottom && c.z + room <= top
        })
        .collect();
    let all_reference = !reference.iter().any(|&r| r);
    let is_reference = |i: usize| all_reference || reference[i];
    let bins = (rdf_range / d / RDF_BIN + 1e-9).floor() as usize;
    let mut histogram = vec![0u64; bins];
    for_each_pair_within(&bed.centres, [lx, ly], rdf_range, |i, j, r| {
        let k = (r / d / RDF_BIN) as usize;
        if k < bins {
            histogram[k] += is_reference(i) as u64 + is_reference(j) as u64;
        }
    });
    let references = if all_reference {
        count
    } else {
        reference.iter().filter(|&&r| r).count()
    };
    let density = solid_fraction_interior / (PI / 6.0 * d.powi(3));
    let rdf = histogram
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            let (r0, r1) = (k as f64 * RDF_BIN * d, (k + 1) as f64 * RDF_BIN * d);
            let shell = 4.0 / 3.0 * PI * (r1.powi(3) - r0.powi(3));
            (
                (k as f64 + 0.5) * RDF_BIN,
                n as f64 / (references as f64 * density * shell),
            )
        })
        .collect();

    let profile_bins = ((top - bottom) / (PROFILE_BIN * d)).ceil().max(1.0) as usize;
    let mut solid = vec![0.0; profile_bins];
    for (c, di) in bed.centres.iter().zip(&bed.diameters) {
        let r = 0.5 * di;
        let first = (((c.z - r - bottom) / (PROFILE_BIN * d)).floor().max(0.0)) as usize;
        let last = (((c.z + r - bottom) / (PROFILE_BIN * d)).ceil() as usize).min(profile_bins);
        for (k, s) in solid.iter_mut().enumerate().take(last).skip(first) {
            let a = bottom + k as f64 * PROFILE_BIN * d;
            *s += sphere_slab_volume(c.z, r, a, a + PROFILE_BIN * d);
        }
    }
    let phi_profile = solid
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let z = bottom + (k as f64 + 0.5) * PROFILE_BIN * d;
            ((z - top) / d, s / (area * PROFILE_BIN * d))
        })
        .collect();

    BedStats {
        count,
        solid_fraction_box: volumes / (lx * ly * lz),
        solid_fraction_interior,
        max_overlap,
        mean_contact_number: 2.0 * contacts as f64 / count as f64,
        fabric_eigenvalues: eigenvalues(fabric, contacts),
        fabric_zz: if contacts > 0 {
            fabric[(2, 2)] / contacts as f64
        } else {
            0.0
        },
        rdf,
        phi_profile,
    }
}

#[cfg(test)]
mod fabric_tests {
    use super::*;
    use glam::DVec3;

    /// A simple cubic lattice touches only along x, y and z: F is diagonal. x and y are
    /// periodic (4 bonds per row of 4), z is not (3 bonds per column of 4): 64 + 64 + 48
    /// contacts, so F = diag(4/11, 4/11, 3/11) exactly.
    #[test]
    fn cubic_lattice_counts_its_bond_directions() {
        let n = 4;
        let mut centres = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    centres.push(DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5));
                }
            }
        }
        let bed = Bed {
            diameters: vec![1.0; centres.len()],
            centres,
            box_size: [n as f64, n as f64, n as f64],
        };
        let s = stats(&bed);
        let expected = [4.0 / 11.0, 4.0 / 11.0, 3.0 / 11.0];
        for (e, x) in s.fabric_eigenvalues.iter().zip(expected) {
            assert!((e - x).abs() < 1e-12, "{:?}", s.fabric_eigenvalues);
        }
        assert!((s.fabric_zz - 3.0 / 11.0).abs() < 1e-12, "{}", s.fabric_zz);
    }

    /// A vertical column touches only along z: eigenvalues (1, 0, 0) and F_zz = 1.
    #[test]
    fn a_column_is_all_vertical() {
        let centres: Vec<DVec3> = (0..5)
            .map(|k| DVec3::new(2.0, 2.0, 0.5 + k as f64))
            .collect();
        let bed = Bed {
            diameters: vec![1.0; 5],
            centres,
            box_size: [4.0, 4.0, 5.0],
        };
        let s = stats(&bed);
        assert!((s.fabric_zz - 1.0).abs() < 1e-12);
        assert!((s.fabric_eigenvalues[0] - 1.0).abs() < 1e-12);
        assert!(s.fabric_eigenvalues[1].abs() < 1e-12 && s.fabric_eigenvalues[2].abs() < 1e-12);
    }
}
