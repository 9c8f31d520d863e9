//! The one registry of the language: blocks and their keys, contact models and their
//! parameters, and the measurements' rows (each declared in its own file under
//! `src/measure/`, listed in [`crate::measure::ROWS`]). The checker, the "did you mean"
//! hints and `percolate check`'s listing all read it.

pub use crate::spec::{
    BINS, Block, EXPORT, HEIGHT, Key, Kind, MeasureRow, OVERLAP, Range, SNAPSHOT_TIME, Slot, key,
    number_text, optional, with_default,
};
pub use crate::spec::{Build, ModelRow as Model};
use crate::units::*;

/// A kind's words for messages and the listing (the model slots name their models from
/// this registry).
pub trait Describe {
    fn describe(self) -> String;
}

impl Describe for Kind {
    /// Words for messages and the listing.
    fn describe(self) -> String {
        match self {
            Kind::Quantity(d) => d.describe(),
            Kind::Quantities(d) => format!("a list of {}", plural(d)),
            Kind::Vector3(d) => format!("a list of three {}", plural(d)),
            Kind::Integer => "a whole number".into(),
            Kind::Text => "a string".into(),
            Kind::Particle => "the name of a particle".into(),
            Kind::Material => "the name of a material".into(),
            Kind::Choice(c) => format!("one of {}", quoted(c)),
            Kind::Words(c) => format!("a list of {}", quoted(c)),
            Kind::Model(s) => format!("a {} model ({})", s.keyword(), quoted(&slot_models(s))),
            Kind::Bool => "`true` or `false`".into(),
        }
    }
}

fn plural(d: Dim) -> String {
    let w = d.describe();
    let w = w
        .strip_prefix("a ")
        .or_else(|| w.strip_prefix("an "))
        .unwrap_or(&w);
    let plural_of = |noun: &str| match noun.strip_suffix('y') {
        Some(stem) => format!("{stem}ies"),
        None => format!("{noun}s"),
    };
    match w.split_once(' ') {
        Some((noun, rest)) => format!("{} {rest}", plural_of(noun)),
        None => plural_of(w),
    }
}

fn quoted(words: &[&str]) -> String {
    words
        .iter()
        .map(|w| format!("`{w}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

// The physical range of every number a user writes, in SI. Each numeric key's row names
// one of these, so that a value outside what the engines model (or outside what f64 can
// carry through the derived scales: t_c, dt, step counts) is refused at that key, never
// later at a key computed from it. Bounds are generous: they exclude nonsense, not physics.

/// Seeds are `u64`.
const SEED: Range = Range::closed(0.0, u64::MAX as f64);
/// Realisations per sweep point: 1000 replicates already resolve a spread to 2 %, and the
/// sweep-point limit bounds their product with the sweeps.
const REPLICATES: Range = Range::closed(1.0, 1000.0);
/// From microgravity (10⁻⁶ m/s²) to a centrifuge's 10⁵ g.
const GRAVITY: Range = Range::closed(1e-6, 1e6);
/// From aerogels (~0.1 kg/m³) to past the densest metals (osmium, 22 590 kg/m³).
const DENSITY_RANGE: Range = Range::closed(0.1, 1e5);
/// From soft gels (~1 kPa) to past diamond (~1.2 TPa).
const YOUNG: Range = Range::closed(1e3, 1e13);
/// From nanoparticles (1 nm) to boulders (10 m).
const DIAMETER: Range = Range::closed(1e-9, 10.0);
/// Bed box sides, up to 1 km (the bed checks bound them against the bed diameter).
const BOX: Range = Range::above(0.0, 1e3);
/// The adaptive integrator's error per impact. Below 10⁻⁸ the step's position error bound
/// (10⁻⁴ × tolerance × d_f, the engine's adaptive step) reaches the rounding of f64
/// positions (≈ 10⁻¹⁶ of the box, 10⁻¹⁴ d_f), so the control cannot be met, and an impact
/// takes √(3/tol) > 17 000 sub-steps; above 10⁻² the e_eff of an impact is off by more
/// than a percent, which no measurement of this tool tolerates.
const TOLERANCE_RANGE: Range = Range::closed(1e-8, 1e-2);

/// The parameter of `integrator = adaptive(tolerance = …)`.
pub const TOLERANCE: Key = with_default(
    "tolerance",
    Kind::Quantity(DIMENSIONLESS),
    "1e-4",
    TOLERANCE_RANGE,
    "error of e_eff of one impact (sub-steps per impact ∝ √(1/tolerance))",
);
/// Parameters of the integrators (only `adaptive` has one).
pub const INTEGRATOR_PARAMS: &[Key] = &[TOLERANCE];

/// Vibration amplitudes: up to 1 m (a bed shaken by more than its own size is no longer a
/// bed); 0 is the static bed.
const AMPLITUDE: Range = Range::closed(0.0, 1.0);
/// Peak bed accelerations, up to 10⁶ m/s² (10⁵ g).
const PEAK_ACCELERATION: Range = Range::closed(0.0, 1e6);
/// Vibration frequencies, above 0 and up to 1 MHz (far past any contact's own frequency
/// at the study's scales, where the rigid-bed picture fails first).
const FREQUENCY_RANGE: Range = Range::above(0.0, 1e6);
/// Parameters of `motion = vibration(…)` (docs/physics.md §16.1); `direction` is one of
/// the words `x`, `y`, `z`, read apart.
pub const VIBRATION_PARAMS: &[Key] = &[
    optional(
        "amplitude",
        Kind::Quantity(LENGTH),
        AMPLITUDE,
        "amplitude A of X(t) = A ê sin(2π f t); or give `acceleration`",
    ),
    optional(
        "acceleration",
        Kind::Quantity(ACCELERATION),
        PEAK_ACCELERATION,
        "peak acceleration A (2π f)², e.g. `2 g` for Γ = 2; or give `amplitude`",
    ),
    key(
        "frequency",
        Kind::Quantity(FREQUENCY),
        FREQUENCY_RANGE,
        "frequency f, e.g. `50 Hz`",
    ),
    with_default(
        "direction",
        Kind::Choice(&["x", "y", "z"]),
        "z",
        Range::ANY,
        "axis ê of the vibration: `z` vertical, `x` or `y` horizontal",
    ),
];

/// What the generator reaches (`crate::bed::growth::MAX_SOLID_FRACTION`): random close
/// packing is ≈ 0.64, and the walls of a finite box lower it.
const SOLID_FRACTION: Range = Range {
    lo: Some((0.0, false)),
    hi: Some((crate::bed::growth::MAX_SOLID_FRACTION, true)),
};
/// Top-level settings (`name = "…"` …).
pub const TOP_LEVEL: &[Key] = &[
    key(
        "name",
        Kind::Text,
        Range::ANY,
        "scenario name; reports go to reports/<name>/",
    ),
    with_default("seed", Kind::Integer, "0", SEED, "random seed"),
    with_default(
        "replicates",
        Kind::Integer,
        "1",
        REPLICATES,
        "independent realisations of every sweep point (each its own bed and release seeds)",
    ),
    with_default(
        "gravity",
        Kind::Quantity(ACCELERATION),
        "9.8 m/s^2",
        GRAVITY,
        "magnitude of gravity along −z; the scale `g`",
    ),
];

pub const BLOCKS: &[Block] = &[
    Block {
        keyword: "material",
        names: 1,
        experiment: false,
        doc: "a material: `material NAME { … }`",
        keys: &[
            key("density", Kind::Quantity(DENSITY), DENSITY_RANGE, "density"),
            key("young", Kind::Quantity(PRESSURE), YOUNG, "Young's modulus"),
            key(
                "poisson",
                Kind::Quantity(DIMENSIONLESS),
                Range {
                    lo: Some((-1.0, false)),
                    hi: Some((0.5, false)),
                },
                "Poisson ratio",
            ),
        ],
    },
    Block {
        keyword: "particle",
        names: 1,
        experiment: false,
        doc: "a particle species: `particle NAME { … }`",
        keys: &[
            key("material", Kind::Material, Range::ANY, "its material block"),
            key("diameter", Kind::Quantity(LENGTH), DIAMETER, "diameter"),
        ],
    },
    Block {
        keyword: "contact",
        names: 2,
        experiment: false,
        doc: "the contact model between two particles: `contact A B { … }`",
        keys: &[
            key(
                "normal",
                Kind::Model(Slot::Normal),
                Range::ANY,
                "normal elastic/cohesive law",
            ),
            optional(
                "damping",
                Kind::Model(Slot::Damping),
                Range::ANY,
                "normal damping; none if absent",
            ),
            optional(
                "tangential",
                Kind::Model(Slot::Tangential),
                Range::ANY,
                "sliding friction; frictionless if absent",
            ),
            optional(
                "rolling",
                Kind::Model(Slot::Rolling),
                Range::ANY,
                "rolling resistance",
            ),
            optional(
                "twisting",
                Kind::Model(Slot::Twisting),
                Range::ANY,
                "twisting resistance",
            ),
        ],
    },
    Block {
        keyword: "bed",
        names: 0,
        experiment: false,
        doc: "the bed: generated (`particle box solid_fraction`) or read (`from box`); static unless `motion` moves it",
        keys: &[
            optional("particle", Kind::Particle, Range::ANY, "the bed's particle"),
            key("box", Kind::Vector3(LENGTH), BOX, "box size [Lx, Ly, Lz]"),
            optional(
                "solid_fraction",
                Kind::Quantity(DIMENSIONLESS),
                SOLID_FRACTION,
                "target φ",
            ),
            optional(
                "from",
                Kind::Text,
                Range::ANY,
                "CSV or Parquet file of an existing packing",
            ),
            with_default(
                "motion",
                Kind::Choice(&["static", "vibration"]),
                "static",
                Range::ANY,
                "how the bed moves: `static`, or \
                 `vibration(amplitude = …, frequency = …, direction = z)` (rigid sinusoidal \
                 translation, docs/physics.md §16)",
            ),
        ],
    },
];

/// The block called `keyword`.
pub fn block(keyword: &str) -> Option<&'static Block> {
    blocks().find(|b| b.keyword == keyword)
}

/// Every block: the scene's own ([`BLOCKS`]), then the experiments' (each declared in its
/// file under `src/experiment/`, listed in [`crate::experiment::ROWS`]).
pub fn blocks() -> impl Iterator<Item = &'static Block> {
    BLOCKS
        .iter()
        .chain(crate::experiment::ROWS.iter().map(|r| &r.block))
}

/// Every contact sub-model's row, slot by slot in list order (each model's file declares its
/// row; its slot's list in `src/physics/contact/<slot>/mod.rs` collects it).
pub fn models() -> impl Iterator<Item = &'static Model> {
    use crate::physics::contact::{damping, normal, rolling, tangential, twisting};
    [
        normal::ROWS,
        damping::ROWS,
        tangential::ROWS,
        rolling::ROWS,
        twisting::ROWS,
    ]
    .into_iter()
    .flatten()
    .copied()
}

/// The models of `slot`, in registry order.
pub fn slot_models(slot: Slot) -> Vec<&'static str> {
    models()
        .filter(|m| m.slot() == slot)
        .map(|m| m.name)
        .collect()
}

pub fn model(name: &str) -> Option<&'static Model> {
    models().find(|m| m.name == name)
}

/// Every measurement's row, in listing order (each declared in its own file).
pub const MEASURES: &[&MeasureRow] = crate::measure::ROWS;

/// The measurement `name`'s row (each measurement's file declares its row).
pub fn measure(name: &str) -> Option<&'static MeasureRow> {
    MEASURES.iter().copied().find(|m| m.name == name)
}

/// Scales every scenario may use (docs/physics.md §14.1).
pub const SCALES: &[(&str, &str)] = &[
    ("d_l", "diameter of the large particle"),
    ("d_f", "diameter of the fine particle"),
    ("g", "gravity, 9.8 m/s^2 unless `gravity =` says otherwise"),
    ("t_g", "sqrt(d_l/g)"),
    ("v_g", "sqrt(g d_l)"),
    (
        "t_c",
        "Hertz contact time of a fine hitting the large sphere at v_g",
    ),
];

/// Functions of the expression language.
pub const FUNCTIONS: &[(&str, &str)] = &[
    ("sqrt", "sqrt(x)"),
    (
        "linspace",
        "linspace(a, b, n): n values evenly spaced from a to b",
    ),
    (
        "logspace",
        "logspace(a, b, n): n values geometrically spaced from a to b",
    ),
];

fn describe_key(out: &mut String, k: &Key) {
    let need = match (k.required, k.default) {
        (true, _) => "required".to_string(),
        (false, Some(d)) => format!("default {d}"),
        (false, None) => "optional".to_string(),
    };
    let range = if k.range == Range::ANY {
        String::new()
    } else {
        format!(", {}", k.range_text())
    };
    out.push_str(&format!(
        "    {:<16} {} ({need}{range})",
        k.name,
        k.kind.describe()
    ));
    if !k.doc.is_empty() {
        out.push_str(&format!(" — {}", k.doc));
    }
    out.push('\n');
}

/// A human listing of the language: blocks and keys, models, measurements, scales.
pub fn describe() -> String {
    let mut out = String::from("Top-level settings:\n");
    for k in TOP_LEVEL {
        describe_key(&mut out, k);
    }
    out.push_str("\nBlocks:\n");
    for b in blocks() {
        out.push_str(&format!("  {} — {}\n", b.keyword, b.doc));
        for k in b.keys {
            describe_key(&mut out, k);
        }
    }
    out.push_str("\nIntegrator `adaptive(…)`:\n");
    for k in INTEGRATOR_PARAMS {
        describe_key(&mut out, k);
    }
    out.push_str("\nBed motion `vibration(…)`:\n");
    for k in VIBRATION_PARAMS {
        describe_key(&mut out, k);
    }
    out.push_str("\nContact models:\n");
    for m in models() {
        out.push_str(&format!(
            "  {} [{}] — {}\n",
            m.name,
            m.slot().keyword(),
            m.doc
        ));
        if !m.one_of.is_empty() {
            out.push_str(&format!("    exactly one of {}\n", quoted(m.one_of)));
        }
        for k in m.params {
            describe_key(&mut out, k);
        }
    }
    out.push_str("\nMeasurements:\n");
    for m in MEASURES {
        out.push_str(&format!("  {} [{}] — {}\n", m.name, m.experiment, m.doc));
        for k in m.params {
            describe_key(&mut out, k);
        }
    }
    out.push_str("\nScales:\n");
    for (s, d) in SCALES {
        out.push_str(&format!("    {s:<16} {d}\n"));
    }
    out.push_str("\nFunctions:\n");
    for (s, d) in FUNCTIONS {
        out.push_str(&format!("    {s:<16} {d}\n"));
    }
    out
}

/// Every key of the language: top-level settings, block keys, model, measurement and
/// integrator parameters.
pub fn all_keys() -> impl Iterator<Item = (String, &'static Key)> {
    let top = TOP_LEVEL.iter().map(|k| ("top level".to_string(), k));
    let blocks = blocks().flat_map(|b| {
        b.keys
            .iter()
            .map(move |k| (format!("block `{}`", b.keyword), k))
    });
    let models = models().flat_map(|m| {
        m.params
            .iter()
            .map(move |k| (format!("model `{}`", m.name), k))
    });
    let measures = MEASURES.iter().flat_map(|m| {
        m.params
            .iter()
            .map(move |k| (format!("measure `{}`", m.name), k))
    });
    let integrator = INTEGRATOR_PARAMS
        .iter()
        .map(|k| ("integrator `adaptive`".to_string(), k));
    let motion = VIBRATION_PARAMS
        .iter()
        .map(|k| ("motion `vibration`".to_string(), k));
    top.chain(blocks)
        .chain(models)
        .chain(measures)
        .chain(integrator)
        .chain(motion)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A numeric parameter added without a physical range fails here.
    #[test]
    fn every_numeric_key_has_a_bounded_range() {
        let unbounded: Vec<String> = all_keys()
            .filter(|(_, k)| k.is_numeric() && !k.range.is_bounded())
            .map(|(at, k)| format!("`{}` of {at}", k.name))
            .collect();
        assert!(unbounded.is_empty(), "no bounded range: {unbounded:?}");
        // And its default, if any, lies in it.
        for (at, k) in all_keys() {
            if let (true, Some(text)) = (k.is_numeric(), k.default)
                && let Ok(x) = text.parse::<f64>()
            {
                assert!(k.range.contains(x), "default of `{}` of {at}", k.name);
            }
        }
    }

    #[test]
    fn the_tolerance_row_holds_the_default_tolerance() {
        let x: f64 = TOLERANCE.default.unwrap().parse().unwrap();
        assert_eq!(x, crate::scene::Integrator::DEFAULT_TOLERANCE);
        assert!(TOLERANCE.range.contains(x));
    }

    #[test]
    fn ranges_are_described_in_si() {
        let d = BLOCKS[1].key("diameter").unwrap();
        assert_eq!(d.range_text(), "1e-9 m ≤ diameter ≤ 10 m");
        assert_eq!(number_text(4294967295.0), "4294967295");
        assert_eq!(number_text(1e300), "1e300");
        assert_eq!(number_text(0.17), "0.17");
    }
}
