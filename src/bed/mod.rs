//! The static bed: a random packing of large spheres, periodic in x and y, open in z.
//!
//! A bed is plain data ([`Bed`]). It comes either from particle growth ([`generate`],
//! docs/physics.md §9) or from a file written by another code ([`load`], the only I/O here).
//! Both paths go through the same geometric checks ([`checks`]): no two spheres (including
//! periodic images) overlap by more than a tolerance, every sphere fits in the box.
//! [`stats`] measures what the report shows: counts, solid fraction, overlap, contact
//! number, g(r) and φ(z).

pub mod cells;
pub mod checks;
pub mod dump;
pub mod growth;
pub mod import;
pub mod shear;
pub mod stats;
pub mod trajectory;

use glam::DVec3;
use std::path::PathBuf;

pub use growth::generate;
pub use import::{load, load_expecting, load_trajectory_expecting, to_csv};
pub use stats::{BedStats, stats};

/// A static packing of spheres.
///
/// x and y are periodic: every centre lies in `[0, Lx) × [0, Ly)`. z is open; its origin is
/// whatever the source used (a generated bed has its walls at z = 0 and z = Lz), and the
/// paper's z = 0 is [`Bed::top`].
#[derive(Clone, Debug, PartialEq)]
pub struct Bed {
    /// Sphere centres (m); x, y wrapped into the periodic box.
    pub centres: Vec<DVec3>,
    /// Sphere diameters (m), one per centre.
    pub diameters: Vec<f64>,
    /// Box `[Lx, Ly, Lz]` (m): x, y periodic in `[0, Lx) × [0, Ly)`; Lz the height the bed fits in.
    pub box_size: [f64; 3],
}

impl Bed {
    /// Highest sphere surface, max(z + d/2): z = 0 of the paper's convention (docs/physics.md §0).
    pub fn top(&self) -> f64 {
        self.centres
            .iter()
            .zip(&self.diameters)
            .map(|(c, d)| c.z + 0.5 * d)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Lowest sphere surface, min(z − d/2): a fine whose centre passes below it has exited.
    pub fn bottom(&self) -> f64 {
        self.centres
            .iter()
            .zip(&self.diameters)
            .map(|(c, d)| c.z - 0.5 * d)
            .fold(f64::INFINITY, f64::min)
    }

    /// `top − bottom` (m).
    pub fn height(&self) -> f64 {
        self.top() - self.bottom()
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True for a bed without spheres (never produced by [`generate`] or [`load`]).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Mean sphere diameter (m): the length unit `d` of [`BedStats`].
    pub fn mean_diameter(&self) -> f64 {
        self.diameters.iter().sum::<f64>() / self.diameters.len().max(1) as f64
    }

    /// Largest sphere diameter (m).
    pub fn max_diameter(&self) -> f64 {
        self.diameters.iter().copied().fold(0.0, f64::max)
    }
}

/// Why a bed could not be built or loaded; each message says what is wrong and what is valid.
#[derive(Debug, thiserror::Error)]
pub enum BedError {
    #[error("bed box must be finite and positive in x, y and z, got [{}, {}, {}] m", .0[0], .0[1], .0[2])]
    InvalidBox([f64; 3]),
    #[error("bed sphere diameter must be finite and positive, got {0} m")]
    InvalidDiameter(f64),
    #[error(
        "bed solid_fraction must be in (0, {max}] (random close packing is about 0.64), got {value}"
    )]
    InvalidSolidFraction { value: f64, max: f64 },
    #[error(
        "bed box is too small in {axis}: {length} m is {ratio:.3} sphere diameters, at least {needed} are needed"
    )]
    BoxTooSmall {
        axis: char,
        length: f64,
        ratio: f64,
        needed: f64,
    },
    #[error(
        "bed holds no sphere: solid_fraction {solid_fraction:?} of a {volume:.3e} m^3 box is less than half a sphere of diameter {diameter:?} m; use a larger box or solid_fraction"
    )]
    NoSpheres {
        solid_fraction: f64,
        volume: f64,
        diameter: f64,
    },
    #[error(
        "bed growth did not converge at solid_fraction {solid_fraction}: max overlap still {max_overlap:.3e} d after {iterations} relaxation steps; a lower solid_fraction or a taller box packs more easily"
    )]
    NotConverged {
        solid_fraction: f64,
        max_overlap: f64,
        iterations: usize,
    },
    #[error("cannot read bed file {}: {source}", .path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("bed file {} is not readable Parquet: {message}", .path.display())]
    Parquet { path: PathBuf, message: String },
    #[error("bed file {} is empty: it needs a header `x,y,z,diameter` and at least one data row", .path.display())]
    Empty { path: PathBuf },
    #[error(
        "bed file {} has no column `{column}` (found: {}); the columns are x, y, z, diameter (metres; or x_m, y_m, z_m, diameter_m){hint}",
        .path.display(),
        .found.join(", ")
    )]
    MissingColumn {
        path: PathBuf,
        column: String,
        found: Vec<String>,
        hint: String,
    },
    #[error("bed file {}, data row {row}{}: {message}", .path.display(), line_suffix(*.line, *.column))]
    BadRow {
        path: PathBuf,
        /// 1-based data row (the header is not counted).
        row: usize,
        /// 1-based line of the file (CSV only).
        line: Option<usize>,
        /// 1-based character column of the value on its line (CSV only).
        column: Option<usize>,
        message: String,
    },
    #[error(
        "bed file {}{}: column `{name}` appears twice, as `{first}` and `{second}`; give each \
         of x, y, z, diameter once (`x` or `x_m`, …)",
        .path.display(), line_suffix(*.line, *.column)
    )]
    DuplicateColumn {
        path: PathBuf,
        /// The quantity (x, y, z or diameter).
        name: &'static str,
        first: String,
        second: String,
        line: Option<usize>,
        column: Option<usize>,
    },
    #[error(
        "bed file {} is {what}, more than the limit of {limit}: a bed holds at most \
         {max_spheres} spheres (split the packing, or check that `from` names the bed file)",
        .path.display()
    )]
    TooLarge {
        path: PathBuf,
        what: String,
        limit: String,
        max_spheres: usize,
    },
    #[error(
        "bed file {}{}: byte 0x{byte:02x} is not UTF-8: save the CSV as UTF-8 (a Latin-1 `µ` \
         or `é` is the usual cause)",
        .path.display(), line_suffix(Some(*.line), Some(*.column))
    )]
    NotUtf8 {
        path: PathBuf,
        byte: u8,
        line: usize,
        column: usize,
    },
    #[error(
        "bed file {}, data row {row}: sphere of diameter {diameter} m is larger than the box [{}, {}, {}] m",
        .path.display(), .box_size[0], .box_size[1], .box_size[2]
    )]
    SphereLargerThanBox {
        path: PathBuf,
        row: usize,
        diameter: f64,
        box_size: [f64; 3],
    },
    #[error(
        "bed file {}: the spheres span {height} m in z (rows {row_bottom} to {row_top}), more than the box height Lz = {lz} m",
        .path.display()
    )]
    TallerThanBox {
        path: PathBuf,
        height: f64,
        lz: f64,
        row_bottom: usize,
        row_top: usize,
    },
    #[error("bed file {} (a LAMMPS dump), {error}", .path.display())]
    Dump {
        path: PathBuf,
        error: dump::DumpError,
    },
    #[error("{0}")]
    Overlap(Box<OverlapError>),
    #[error(
        "bed file {} changed after the scenario was checked (its content no longer has the hash the cache key was made from): run again, so that the key covers what is read",
        .path.display()
    )]
    Changed { path: PathBuf },
}

/// Two spheres of a loaded bed that overlap (boxed: it is the largest error).
#[derive(Debug, thiserror::Error)]
#[error(
    "bed file {}: data rows {row_a} and {row_b} overlap by {overlap:.3e} d (allowed: {tolerance:.0e} d): \
     row {row_a} at ({:.6e}, {:.6e}, {:.6e}) m with diameter {d_a} m, \
     row {row_b} at ({:.6e}, {:.6e}, {:.6e}) m with diameter {d_b} m (x, y after wrapping){}",
    .path.display(),
    .centre_a.x, .centre_a.y, .centre_a.z,
    .centre_b.x, .centre_b.y, .centre_b.z,
    more_suffix(*.more)
)]
pub struct OverlapError {
    pub path: PathBuf,
    /// 1-based data rows of the first overlapping pair (in row order).
    pub row_a: usize,
    pub row_b: usize,
    pub centre_a: DVec3,
    pub centre_b: DVec3,
    pub d_a: f64,
    pub d_b: f64,
    /// Overlap in units of the pair's mean diameter.
    pub overlap: f64,
    pub tolerance: f64,
    /// Further overlapping pairs not named.
    pub more: checks::MoreOverlaps,
}

fn line_suffix(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(" (line {l}, column {c})"),
        (Some(l), None) => format!(" (line {l})"),
        _ => String::new(),
    }
}

fn more_suffix(more: checks::MoreOverlaps) -> String {
    match more {
        checks::MoreOverlaps::Counted(0) => String::new(),
        checks::MoreOverlaps::Counted(more) => format!("; {more} more overlapping pairs"),
        checks::MoreOverlaps::Crowded { spheres, fit } => format!(
            "; {spheres} sphere centres lie within one cell about a diameter wide, where at most {fit} fit without overlapping (repeated rows?), so many more pairs overlap"
        ),
    }
}
