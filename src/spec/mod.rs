//! What the language accepts, as plain data: the kind and range of a key's value and the
//! rows that declare keys. The checker (`dsl`) reads these rows; the measurements and models
//! that own a row declare it in their own file with these types, so this module sits below
//! both and knows neither.

pub mod args;

use crate::scene::{
    DampingSpec, Experiment, Integrator, NormalSpec, RollingSpec, Scene, TangentialSpec,
    TwistingSpec,
};
use crate::units::*;
use args::Args;

/// What a key's value must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// One quantity of this dimension.
    Quantity(Dim),
    /// A list of quantities of this dimension (one quantity is a list of one).
    Quantities(Dim),
    /// A list of exactly three quantities of this dimension.
    Vector3(Dim),
    /// A whole number.
    Integer,
    /// A string.
    Text,
    /// The name of a `particle` block.
    Particle,
    /// The name of a `material` block.
    Material,
    /// One of these bare words.
    Choice(&'static [&'static str]),
    /// A list of these bare words (one word is a list of one).
    Words(&'static [&'static str]),
    /// A model value of this contact slot.
    Model(Slot),
    /// `true` or `false`.
    Bool,
}

/// The slots of a contact model (LAMMPS `pair_style granular`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    Normal,
    Damping,
    Tangential,
    Rolling,
    Twisting,
}

impl Slot {
    pub fn keyword(self) -> &'static str {
        match self {
            Slot::Normal => "normal",
            Slot::Damping => "damping",
            Slot::Tangential => "tangential",
            Slot::Rolling => "rolling",
            Slot::Twisting => "twisting",
        }
    }
}

/// An interval a value must lie in; `None` ends are open to infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower bound and whether it is included.
    pub lo: Option<(f64, bool)>,
    /// Upper bound and whether it is included.
    pub hi: Option<(f64, bool)>,
}

impl Range {
    /// For keys that are no number (texts, names, models, words).
    pub const ANY: Range = Range { lo: None, hi: None };

    /// `lo ≤ x ≤ hi`.
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range {
            lo: Some((lo, true)),
            hi: Some((hi, true)),
        }
    }
    /// `lo < x ≤ hi`.
    pub const fn above(lo: f64, hi: f64) -> Range {
        Range {
            lo: Some((lo, false)),
            hi: Some((hi, true)),
        }
    }
    /// Whether both ends are finite numbers (what every numeric key must have).
    pub fn is_bounded(&self) -> bool {
        matches!((self.lo, self.hi), (Some((l, _)), Some((h, _))) if l.is_finite() && h.is_finite() && l <= h)
    }

    pub fn contains(&self, x: f64) -> bool {
        let lo_ok = self
            .lo
            .is_none_or(|(l, inc)| if inc { x >= l } else { x > l });
        let hi_ok = self
            .hi
            .is_none_or(|(h, inc)| if inc { x <= h } else { x < h });
        lo_ok && hi_ok && x.is_finite()
    }

    /// `0 < e ≤ 1`, `1e-9 m ≤ diameter ≤ 10 m`: bounds in SI, each followed by `unit`
    /// (empty for plain numbers).
    pub fn describe(&self, symbol: &str, unit: &str) -> String {
        let op = |inc: bool| if inc { "≤" } else { "<" };
        let at = |x: f64| {
            if unit.is_empty() {
                number_text(x)
            } else {
                format!("{} {unit}", number_text(x))
            }
        };
        match (self.lo, self.hi) {
            (Some((l, li)), Some((h, hi))) => {
                format!("{} {} {symbol} {} {}", at(l), op(li), op(hi), at(h))
            }
            (Some((l, li)), None) => format!("{symbol} {} {}", if li { "≥" } else { ">" }, at(l)),
            (None, Some((h, hi))) => format!("{symbol} {} {}", op(hi), at(h)),
            (None, None) => format!("{symbol} finite"),
        }
    }
}

/// A number for messages: whole numbers below 10^11 in full (`4294967295`), very large or
/// small ones in exponent form (`1e300`, `1e-9`), others as written (`0.17`).
pub fn number_text(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (x.fract() == 0.0 && a < 1e11) {
        format!("{x}")
    } else if !(1e-3..1e5).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A key of a block, a model parameter or a measurement parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    pub name: &'static str,
    pub kind: Kind,
    pub required: bool,
    /// Default, as text in the language (evaluated at each sweep point).
    pub default: Option<&'static str>,
    pub range: Range,
    pub doc: &'static str,
}

impl Key {
    /// The SI unit of the key's numbers (empty for plain numbers and non-numeric keys).
    pub fn unit(&self) -> String {
        match self.kind {
            Kind::Quantity(d) | Kind::Quantities(d) | Kind::Vector3(d) if !d.is_dimensionless() => {
                d.si_unit()
            }
            _ => String::new(),
        }
    }
    /// Whether the key holds numbers, which must then have a bounded [`Range`].
    pub fn is_numeric(&self) -> bool {
        matches!(
            self.kind,
            Kind::Quantity(_) | Kind::Quantities(_) | Kind::Vector3(_) | Kind::Integer
        )
    }
    /// `1e-9 m ≤ diameter ≤ 10 m`.
    pub fn range_text(&self) -> String {
        self.range.describe(self.name, &self.unit())
    }
}

pub const fn key(name: &'static str, kind: Kind, range: Range, doc: &'static str) -> Key {
    Key {
        name,
        kind,
        required: true,
        default: None,
        range,
        doc,
    }
}
pub const fn optional(name: &'static str, kind: Kind, range: Range, doc: &'static str) -> Key {
    Key {
        name,
        kind,
        required: false,
        default: None,
        range,
        doc,
    }
}
pub const fn with_default(
    name: &'static str,
    kind: Kind,
    default: &'static str,
    range: Range,
    doc: &'static str,
) -> Key {
    Key {
        name,
        kind,
        required: false,
        default: Some(default),
        range,
        doc,
    }
}

// Ranges that measurement and model rows share (the physical range of every number a user writes, in
// SI; the language's other ranges are in `dsl::registry`).

/// Snapshot times, up to ~4 months simulated.
pub const SNAPSHOT_TIME: Range = Range::closed(0.0, 1e7);
/// Heights of the experiments, up to 10 km either way.
pub const HEIGHT: Range = Range::closed(-1e4, 1e4);
/// Sampled overlaps of a force curve, up to 10 m either way.
pub const OVERLAP: Range = Range::closed(-10.0, 10.0);

// Ranges of the contact models' parameters.

/// Bond numbers F_c/W: fine powders reach 10⁶–10⁸; 10¹² leaves room.
pub const BOND_NUMBER: Range = Range::closed(0.0, 1e12);
/// Surface energies of solids are 10⁻³–10 J/m².
pub const SURFACE_ENERGY_RANGE: Range = Range::closed(0.0, 1e3);
/// Friction coefficients (sliding, rolling) are below ~2 for real surfaces.
pub const FRICTION: Range = Range::closed(0.0, 100.0);
/// Multiplier of the critical tangential damping.
pub const DAMPING_MULTIPLIER: Range = Range::closed(0.0, 1e3);
/// k_r, N/m, and γ_r, N s/m, of the rolling spring–dashpot.
pub const ROLLING_STIFFNESS: Range = Range::above(0.0, 1e12);
pub const ROLLING_DAMPING: Range = Range::closed(0.0, 1e6);

/// Histogram bins: more than a million bins would be emptier than any sampled PDF and
/// write tens of megabytes per table.
pub const BINS: Range = Range::closed(1.0, 1e6);

/// Particle files written beside the Parquet tables: `vtk` (ParaView: one `.vtp` per frame
/// and a `.pvd` collection, the bed as its own `.vtp`), `xyz` (OVITO, ASE: extended XYZ).
pub const EXPORT: Key = with_default(
    "export",
    Kind::Words(&["vtk", "xyz"]),
    "[]",
    Range::ANY,
    "particle files for ParaView (`vtk`) and OVITO (`xyz`)",
);

/// A measurement's row: `measure NAME { PARAMS }` inside its experiment's block. The
/// measurement's file declares it; the checker builds the scene's
/// [`crate::scene::Measure`] from the checked parameters, by name.
#[derive(Clone, Copy, Debug)]
pub struct MeasureRow {
    pub name: &'static str,
    /// The experiment block it belongs to.
    pub experiment: &'static str,
    pub params: &'static [Key],
    pub doc: &'static str,
}

impl MeasureRow {
    pub fn param(&self, name: &str) -> Option<&'static Key> {
        self.params.iter().find(|k| k.name == name)
    }
}

/// The constructor of a contact sub-model: checked arguments → the scene's spec of its slot.
/// The variant is the model's slot, so a row cannot build a spec of another slot, and a row
/// without a constructor does not compile.
#[derive(Clone, Copy, Debug)]
pub enum Build {
    Normal(fn(&Args) -> NormalSpec),
    Damping(fn(&Args) -> DampingSpec),
    Tangential(fn(&Args) -> TangentialSpec),
    Rolling(fn(&Args) -> RollingSpec),
    Twisting(fn(&Args) -> TwistingSpec),
}

/// A contact sub-model's row: the model's file declares it (`ROW`), its slot's list collects it.
#[derive(Clone, Copy, Debug)]
pub struct ModelRow {
    pub name: &'static str,
    /// Its constructor, which also fixes its slot.
    pub build: Build,
    pub params: &'static [Key],
    /// Parameters of which exactly one must be given (the ways to set the cohesion).
    pub one_of: &'static [&'static str],
    /// Whether the first parameter may be given without its name (`restitution(0.8)`).
    pub positional: bool,
    pub doc: &'static str,
}

impl ModelRow {
    pub fn slot(&self) -> Slot {
        match self.build {
            Build::Normal(_) => Slot::Normal,
            Build::Damping(_) => Slot::Damping,
            Build::Tangential(_) => Slot::Tangential,
            Build::Rolling(_) => Slot::Rolling,
            Build::Twisting(_) => Slot::Twisting,
        }
    }
    pub fn param(&self, name: &str) -> Option<&'static Key> {
        self.params.iter().find(|k| k.name == name)
    }
}

/// A block of the file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    pub keyword: &'static str,
    /// How many names follow the keyword (`material glass` 1, `contact a b` 2, `bed` 0).
    pub names: usize,
    pub keys: &'static [Key],
    /// True for the experiment blocks, of which a file has exactly one.
    pub experiment: bool,
    pub doc: &'static str,
}

impl Block {
    pub fn key(&self, name: &str) -> Option<&'static Key> {
        self.keys.iter().find(|k| k.name == name)
    }
}

/// An experiment's row: its block in the language, which of its keys name the particles,
/// whether it runs in a bed, its constructor and its checks. The experiment's file
/// (`src/experiment/<kind>.rs`) declares it and `crate::experiment::ROWS` lists it; the
/// checker knows experiments only through these rows.
#[derive(Clone, Copy, Debug)]
pub struct ExperimentRow {
    /// The block (`experiment: true`).
    pub block: Block,
    /// The key naming the fine particle.
    pub fine: &'static str,
    /// The key naming the large particle; `None`: the bed's particle (`bed { particle }`, or
    /// the one particle that is not the fine).
    pub large: Option<&'static str>,
    /// Whether it needs a `bed` block (a scene with another experiment may not have one).
    pub bed: bool,
    /// The scene's experiment from the block's checked numbers (its `Kind::Particle` keys are
    /// the scene's particles, not arguments) and the integrator the checker read (a row
    /// without an `integrator` key receives the default and ignores it).
    pub build: fn(&Args, Integrator) -> Experiment,
    /// What is wrong with the experiment in its scene that its keys' ranges cannot say,
    /// each at the key it names (the checker reports them before any work).
    pub check: fn(&Scene) -> Vec<(&'static str, String)>,
}
