//! The resolved scene: one fully evaluated sweep point in SI units.
//!
//! The checker (`crate::dsl`) turns a `.scn` file into a [`Scenario`] holding one [`Scene`]
//! per sweep point. Everything downstream (physics, engine, measurements, tables, report)
//! reads only these plain structs. Their serde form is canonical (fixed field order,
//! shortest round-trip floats), so the pipeline hashes parts of it into stage keys.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A checked scenario file: its source and its sweep points, in sweep order.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Scenario {
    /// `name = "…"` of the file.
    pub name: String,
    /// Path the scenario was read from (`<embedded quickstart>` for the built-in default).
    pub path: PathBuf,
    /// The scenario text exactly as read (shown in the report, hashed for provenance).
    pub source: String,
    /// `seed = N` (default 0).
    pub seed: u64,
    /// Names of swept variables, in declaration order (outermost sweep first).
    pub swept: Vec<String>,
    /// Names of all `let` variables, in declaration order (swept ones included).
    pub lets: Vec<String>,
    /// One resolved scene per sweep point; a file without sweeps has exactly one.
    pub points: Vec<Scene>,
    /// Warnings of the checker, one line each (`file:line:col: warning: …`): declared parts
    /// that have no effect. Printed by the CLI and listed in the report.
    pub warnings: Vec<String>,
}

/// Name of the newtype wrapper ([`serialize_not_keyed`]) that stage keys hash as a constant
/// and every other serializer writes as its content: for where an input was found, whose
/// content is keyed by its hash instead.
pub const NOT_KEYED: &str = "percolate::not_keyed";

/// Serializes `value` as [`NOT_KEYED`]'s content (`#[serde(serialize_with)]`).
pub fn serialize_not_keyed<T: Serialize, S: serde::Serializer>(
    value: &T,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.serialize_newtype_struct(NOT_KEYED, value)
}

/// One sweep point, fully resolved, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Index of this point in [`Scenario::points`].
    pub point: usize,
    /// `seed` of this point (per-fine streams derive from it): the scenario's, or a swept
    /// variable's when `seed = name`.
    pub seed: u64,
    /// Value of every `let` variable at this point, in declaration order.
    pub variables: Vec<Variable>,
    /// The scene's scales (`d_l`, `d_f`, `g`, `t_g`, `v_g`, `t_c`), docs/physics.md §14.1.
    pub scales: Scales,
    /// The large particle: the bed sphere or the collision / pair target.
    pub large: Particle,
    /// The fine particle: the percolating fine or the collision / pair projectile.
    pub fine: Particle,
    /// The fine–large contact model, one sub-model per slot.
    pub contact: ContactSpec,
    /// The static bed (percolation only).
    pub bed: Option<BedSpec>,
    /// How the bed moves (`bed { motion = … }`, docs/physics.md §16). Absent from the
    /// serde form when static, so a static scene keeps the stage keys it always had.
    pub motion: Motion,
    /// The experiment this scenario runs.
    pub experiment: Experiment,
    /// Requested measurements, in file order.
    pub measures: Vec<Measure>,
}

/// The derived form, field by field in declaration order, with `motion` written only for a
/// moving bed: a static scene serialises (and keys) exactly as before motion existed. (A
/// derive's `skip_serializing_if` would still mark the skipped field's place in a key.)
impl Serialize for Scene {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let moving = !self.motion.is_static();
        let mut s = serializer.serialize_struct("Scene", 10 + usize::from(moving))?;
        s.serialize_field("point", &self.point)?;
        s.serialize_field("seed", &self.seed)?;
        s.serialize_field("variables", &self.variables)?;
        s.serialize_field("scales", &self.scales)?;
        s.serialize_field("large", &self.large)?;
        s.serialize_field("fine", &self.fine)?;
        s.serialize_field("contact", &self.contact)?;
        s.serialize_field("bed", &self.bed)?;
        if moving {
            s.serialize_field("motion", &self.motion)?;
        }
        s.serialize_field("experiment", &self.experiment)?;
        s.serialize_field("measures", &self.measures)?;
        s.end()
    }
}

/// The literal of the default trap level z0 in d_l, written once: it makes both
/// [`DEFAULT_Z0_DL`] and the registry's default text of `trap_depth { below }` (`-2 d_l`).
macro_rules! default_z0_dl_literal {
    () => {
        -2
    };
}
pub(crate) use default_z0_dl_literal;

/// z0 when the file declares no `measure trap_depth { below = … }`: 2 d_l below the bed top
/// (docs/physics.md §0), the level below which traps, collisions and v_hor samples count.
#[allow(clippy::unnecessary_cast)] // the literal is an integer so that the registry text reads `-2 d_l`
pub const DEFAULT_Z0_DL: f64 = default_z0_dl_literal!() as f64;

impl Scene {
    /// z0 of this point, m: its `trap_depth { below }`, else [`DEFAULT_Z0_DL`] d_l.
    pub fn z0(&self) -> f64 {
        self.declared_z0()
            .unwrap_or(DEFAULT_Z0_DL * self.scales.d_l)
    }

    /// z0 of this point in d_l (exactly [`DEFAULT_Z0_DL`] without a `trap_depth`).
    pub fn z0_dl(&self) -> f64 {
        self.declared_z0()
            .map_or(DEFAULT_Z0_DL, |below| below / self.scales.d_l)
    }

    fn declared_z0(&self) -> Option<f64> {
        // z0 is declared by `measure trap_depth { below }` (its row: src/measure/trap_depth.rs).
        self.measures
            .iter()
            .find(|m| m.is("trap_depth"))
            .map(|m| m.number("below"))
    }
}

/// A `let` variable's value at one sweep point.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value: VariableValue,
    /// True if a `sweep` sets this variable.
    pub swept: bool,
}

/// Scalars are stored in SI; model values (and strings) by their canonical text,
/// e.g. `jkr(bond_dmt = 8)`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum VariableValue {
    Number(f64),
    Text(String),
}

/// Scales available in scenario files (docs/physics.md §14.1).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Scales {
    /// Diameter of the large particle, m.
    pub d_l: f64,
    /// Diameter of the fine particle, m.
    pub d_f: f64,
    /// Gravitational acceleration (magnitude, acting along −z), m/s².
    pub g: f64,
    /// `t_g = sqrt(d_l/g)`, s.
    pub t_g: f64,
    /// `v_g = sqrt(g d_l)`, m/s.
    pub v_g: f64,
    /// Elastic Hertz contact time of a fine hitting a fixed large sphere head-on at v_g:
    /// `t_c = 3.2181 (m_f²/(K² v_g))^{1/5}`, s.
    pub t_c: f64,
}

/// A particle species, SI.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Particle {
    /// Name in the file (`particle NAME {…}`).
    pub name: String,
    /// Name of its material block.
    pub material: String,
    /// Diameter, m.
    pub diameter: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Young's modulus, Pa.
    pub young: f64,
    /// Poisson ratio.
    pub poisson: f64,
}

impl Particle {
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }
    /// `m = ρ π d³/6`.
    pub fn mass(&self) -> f64 {
        self.density * std::f64::consts::PI * self.diameter.powi(3) / 6.0
    }
    /// Moment of inertia of a solid sphere, `I = 0.4 m R²`.
    pub fn inertia(&self) -> f64 {
        0.4 * self.mass() * self.radius().powi(2)
    }
}

/// The contact model between fine and large particles: LAMMPS-style slots (STYLE.md).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ContactSpec {
    pub normal: NormalSpec,
    /// `None`: no normal damping (elastic).
    pub damping: Option<DampingSpec>,
    /// `None`: frictionless.
    pub tangential: Option<TangentialSpec>,
    /// `None`: no rolling resistance (no rolling history, no rolling torque).
    pub rolling: Option<RollingSpec>,
    /// `None`: no twisting resistance.
    pub twisting: Option<TwistingSpec>,
}

/// The contact sub-models of every slot, one line each: the spec variant with its fields and
/// the model's type in `src/physics/contact/<slot>/`. A line makes the variant of the slot's
/// spec (plain serde data, hashed into the stage keys; the order and the fields are the keys'
/// format) and hands `Variant => module::Type` to the slot's list macro (`normal_list!` …),
/// through which the physics slot declares the model's file, freezes the variant into the
/// type and collects the model's row in the language. So a model is its file and this line.
///
/// (`$d` is a literal `$`, so that the generated list macros can have metavariables.)
macro_rules! contact_models {
    ($d:tt $(
        $(#[$slot_attr:meta])*
        $spec:ident, $list:ident {
            $(
                $(#[$attr:meta])*
                $variant:ident $({ $($field:ident : $ty:ty),* $(,)? })? => $module:ident :: $model:ident
            ),+ $(,)?
        }
    )+) => {
        $(
            $(#[$slot_attr])*
            #[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
            pub enum $spec {
                $($(#[$attr])* $variant $({ $($field: $ty),* })?,)+
            }

            #[doc = concat!("`", stringify!($spec), "`'s models as `Variant => module::Type`, passed to `callback! { head; list }`.")]
            macro_rules! $list {
                ($d callback:ident ! { $d ($d head:tt)* }) => {
                    $d callback! { $d ($d head)* ; $($variant => $module::$model),+ }
                };
            }
            pub(crate) use $list;
        )+
    };
}

contact_models! { $
    /// Normal elastic/cohesive law (docs/physics.md §2). Cohesion is always stored as the
    /// surface energy σ (J/m²); Bond-number inputs are converted by the checker (§2.3, §2.4).
    NormalSpec, normal_list {
        Hertz => hertz::Hertz,
        Dmt { surface_energy: f64 } => dmt::Dmt,
        Jkr { surface_energy: f64 } => jkr::Jkr,
    }

    /// Normal damping (docs/physics.md §3).
    DampingSpec, damping_list {
        /// `restitution(e)`: η_n = C δ^{1/4} from the Hertz stiffness (§3.1, §14.3).
        Restitution { restitution: f64 } => restitution::Restitution,
        /// `restitution_net(e)`: η_n from the net DMT force, zero until Kδ^{3/2} > F_c (§3.2).
        RestitutionNet { restitution: f64 } => restitution_net::RestitutionNet,
    }

    /// Tangential model (docs/physics.md §4).
    TangentialSpec, tangential_list {
        /// `mindlin(friction = μ, damping = x_γt)`; k_t = 8 G_eff (§14.4).
        Mindlin { friction: f64, damping: f64 } => mindlin::Mindlin,
    }

    /// Rolling resistance (docs/physics.md §5).
    RollingSpec, rolling_list {
        /// `sds(friction = μ_r, stiffness = k_r, damping = γ_r)`; `None` = the §14.4 defaults.
        Sds {
            friction: f64,
            stiffness: Option<f64>,
            damping: Option<f64>,
        } => sds::Sds,
        /// `constant(friction = μ_r)`: constant directional torque μ_r r_eff F_n0 (§5.1).
        Constant { friction: f64 } => constant::Constant,
    }

    /// Twisting resistance (docs/physics.md §6).
    TwistingSpec, twisting_list {
        /// `marshall`; `lammps_stiffness = true` selects k_tw = 0.5·8G_eff·a² instead of 4 G_eff a³.
        Marshall { lammps_stiffness: bool } => marshall::Marshall,
    }
}

/// The static bed (percolation).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum BedSpec {
    /// `bed { particle, box, solid_fraction }`: random packing by particle growth (§9).
    Generate {
        box_size: [f64; 3],
        solid_fraction: f64,
    },
    /// `bed { from = "file"  box = [Lx, Ly, Lz] }`: an existing packing.
    File {
        /// Absolute path (a relative `from` is resolved against the scenario's folder). Left
        /// out of stage keys: the same bytes read from another folder are the same bed.
        #[serde(serialize_with = "serialize_not_keyed")]
        path: PathBuf,
        box_size: [f64; 3],
        /// blake3 of the file's bytes (hex), so that editing the file changes the bed key.
        content_hash: String,
    },
}

/// How the bed moves (docs/physics.md §16). The fines are one-way coupled: they feel the
/// spheres, the spheres do not feel them.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub enum Motion {
    /// The study's bed: it never moves.
    #[default]
    Static,
    /// `motion = vibration(amplitude, frequency, direction)`: rigid sinusoidal translation
    /// of the whole bed (periodic images included), X(t) = A ê sin(2π f t) (§16.1).
    Vibration {
        /// A, m (> 0; a zero amplitude is [`Motion::Static`]).
        amplitude: f64,
        /// f, Hz.
        frequency: f64,
        /// ê, a unit axis: [0, 0, 1] (vertical) or [1, 0, 0], [0, 1, 0] (horizontal).
        direction: [f64; 3],
    },
}

impl Motion {
    pub fn is_static(&self) -> bool {
        matches!(self, Motion::Static)
    }

    /// Peak bed acceleration in units of g, Γ = A (2π f)² / g (0 for a static bed).
    pub fn peak_acceleration_g(&self, g: f64) -> f64 {
        match *self {
            Motion::Static => 0.0,
            Motion::Vibration {
                amplitude,
                frequency,
                ..
            } => amplitude * (std::f64::consts::TAU * frequency).powi(2) / g,
        }
    }

    /// The language's word for it.
    pub fn keyword(&self) -> &'static str {
        match self {
            Motion::Static => "static",
            Motion::Vibration { .. } => "vibration",
        }
    }
}

/// Time integration of the fines (docs/physics.md §7).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub enum Integrator {
    /// §7.2, the paper's scheme: velocity Verlet with the synchronized frame, fixed Δt.
    Synchronized,
    /// §7.1: LAMMPS velocity Verlet, fixed Δt.
    Standard,
    /// The default: per-fine adaptive sub-steps inside each Δt (contact onset and end
    /// located, dashpot implicit in v_n, current normal, step size from a local error
    /// estimate); `tolerance` is the error of e_eff of one impact (sub-steps ∝ √(1/tolerance)).
    Adaptive { tolerance: f64 },
}

impl Integrator {
    /// Tolerance of the default adaptive scheme: the error of e_eff (and the relative
    /// energy error) of one impact, ≲ 0.6 × tolerance over the tested grid (worst case 0.38).
    pub const DEFAULT_TOLERANCE: f64 = 1e-4;
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Adaptive {
            tolerance: Integrator::DEFAULT_TOLERANCE,
        }
    }
}

/// The experiment block.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum Experiment {
    /// `collision { target, projectile, speeds }`: the 1-D normal-collision equation with the
    /// two-body reduced mass (§14.2).
    Collision { speeds: Vec<f64> },
    /// `pair { target, projectile, drop, offset, until, dt }`: one fine onto one fixed sphere.
    Pair {
        drop: f64,
        offset: f64,
        until: f64,
        dt: f64,
        integrator: Integrator,
    },
    /// `percolation { fines, count, release, until, dt }`.
    Percolation {
        count: usize,
        release: f64,
        until: f64,
        dt: f64,
        integrator: Integrator,
    },
}

impl Experiment {
    /// The integrator of a pair or percolation experiment (`None` for the 1-D collision).
    pub fn integrator(&self) -> Option<Integrator> {
        match self {
            Experiment::Collision { .. } => None,
            Experiment::Pair { integrator, .. } | Experiment::Percolation { integrator, .. } => {
                Some(*integrator)
            }
        }
    }

    /// Δt of a pair or percolation experiment, s (`None` for the 1-D collision).
    pub fn dt(&self) -> Option<f64> {
        match self {
            Experiment::Collision { .. } => None,
            Experiment::Pair { dt, .. } | Experiment::Percolation { dt, .. } => Some(*dt),
        }
    }

    /// `until` of a pair or percolation experiment, s (`None` for the 1-D collision).
    pub fn until(&self) -> Option<f64> {
        match self {
            Experiment::Collision { .. } => None,
            Experiment::Pair { until, .. } | Experiment::Percolation { until, .. } => Some(*until),
        }
    }

    pub fn keyword(&self) -> &'static str {
        match self {
            Experiment::Collision { .. } => "collision",
            Experiment::Pair { .. } => "pair",
            Experiment::Percolation { .. } => "percolation",
        }
    }
}

/// Particle files for other tools, written when the tables are assembled (not part of any
/// stage's input: changing them recomputes nothing).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub enum Export {
    /// VTK XML PolyData for ParaView.
    Vtk,
    /// Extended XYZ for OVITO and ASE.
    Xyz,
}

/// The fall the paper states for its two-particle figure (docs/physics.md §10), in d_f: every
/// pair run is also run from it, for comparison, so the checker bounds `until` by it too.
pub const PAPER_DROP_DF: f64 = 2.0;

/// The swept variable that numbers a point's runs under `replicates = N` (0 … N − 1; the
/// points of one sweep point are consecutive).
pub const REPLICATE: &str = "replicate";

/// A checked parameter value (SI), of a measurement or a contact model.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum Param {
    /// A quantity, SI.
    Number(f64),
    /// A list of quantities, SI.
    Numbers(Vec<f64>),
    /// A whole number.
    Count(u64),
    /// `true` / `false`.
    Flag(bool),
    /// Particle files to write.
    Exports(Vec<Export>),
}

/// A `measure NAME {…}` line, resolved: the measurement's keyword and every parameter of its
/// row (given, else its default), in row order. What the parameters mean is the measurement
/// file's business (`src/measure/<name>.rs`); the scene only carries them, and its serde
/// form (keyword, then the parameters by name) is what stage keys hash.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Measure {
    keyword: &'static str,
    params: Vec<(&'static str, Param)>,
}

impl Measure {
    /// `measure keyword` with these checked parameters (all of its row's, in row order).
    pub fn new(keyword: &'static str, params: Vec<(&'static str, Param)>) -> Self {
        Measure { keyword, params }
    }

    /// `measure keyword`, as in its row.
    pub fn keyword(&self) -> &'static str {
        self.keyword
    }

    /// Whether this is `measure keyword`.
    pub fn is(&self, keyword: &str) -> bool {
        self.keyword == keyword
    }

    fn param(&self, name: &str) -> Option<&Param> {
        self.params.iter().find(|(n, _)| *n == name).map(|(_, p)| p)
    }

    fn missing(&self, name: &str, what: &str) -> ! {
        panic!(
            "measure {}: {what} `{name}` was not checked (its row declares every parameter)",
            self.keyword
        )
    }

    /// Quantity parameter `name`, SI.
    pub fn number(&self, name: &str) -> f64 {
        match self.param(name) {
            Some(Param::Number(x)) => *x,
            _ => self.missing(name, "the quantity"),
        }
    }

    /// List parameter `name`, SI.
    pub fn numbers(&self, name: &str) -> &[f64] {
        match self.param(name) {
            Some(Param::Numbers(x)) => x,
            _ => self.missing(name, "the list"),
        }
    }

    /// Whole-number parameter `name`.
    pub fn count(&self, name: &str) -> u64 {
        match self.param(name) {
            Some(Param::Count(x)) => *x,
            _ => self.missing(name, "the whole number"),
        }
    }

    /// The particle files of parameter `name` (empty when the row has no such parameter).
    pub fn exports(&self, name: &str) -> &[Export] {
        match self.param(name) {
            Some(Param::Exports(x)) => x,
            _ => &[],
        }
    }

    /// The same measurement without the particle files it writes: they are written on
    /// assembly, so they are no input of any stage.
    pub fn without_exports(&self) -> Self {
        Measure {
            keyword: self.keyword,
            params: self
                .params
                .iter()
                .filter(|(_, p)| !matches!(p, Param::Exports(_)))
                .cloned()
                .collect(),
        }
    }
}
