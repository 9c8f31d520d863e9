//! Stock-LAMMPS input decks, one per sweep point (docs/lammps.md).
//!
//! * a `pair` scene ([`pair`]): `pair_style granular` between the fine and the fixed target,
//!   LAMMPS's velocity Verlet (`fix nve/sphere`, percolate's `integrator = standard`,
//!   docs/physics.md §7.1) at the scene's Δt, gravity on the fine, `fix freeze` on the target;
//! * a `percolation` scene ([`percolation`]): the very bed percolate builds for the point,
//!   written as a LAMMPS data file beside the deck, periodic in x and y with an open bottom,
//!   every fine inserted at once, at rest, at percolate's release position; fines that never
//!   meet each other and bed spheres that neither meet nor move; exited fines deleted during
//!   the run; the final state of every fine dumped for classification.
//!
//! Both take their contact coefficients from the one mapping of [`coeffs`]. What stock LAMMPS
//! cannot express is refused, with the place in the file and a declaration that would be
//! valid: a collision experiment; rolling or twisting coefficients that percolate makes
//! contact-dependent (§14.4); the `constant` rolling model; a tangential dashpot on a cohesive
//! law; for percolation, an integrator other than `standard` and a moving bed.

mod coeffs;
mod pair;
pub mod percolation;

use std::fmt::Write as _;
use std::ops::Range;

use crate::diag::Diagnostics;
use crate::dsl::parse::parse_file;
use crate::dsl::syntax::{Item, Setting};
use crate::scene::{Experiment, Integrator, Scenario, Scene, VariableValue};

pub use coeffs::{DASHPOT_WEIGHT_EXPONENT, equivalent_material};

/// The oldest LAMMPS release the decks are written for (`pair_style granular` with
/// `dmt`/`jkr`, `dpd/ext/tstat`).
pub const LAMMPS_VERSION: &str = "22Jul2025";

/// Neighbour skin, in d_f: the fine moves less than 1e-3 d_f per step at the stable Δt, so
/// the list is rebuilt every few hundred steps at most.
const SKIN_DF: f64 = 0.1;

/// One sweep point's deck: its files, `pP.lammps` first.
#[derive(Clone, Debug, PartialEq)]
pub struct Deck {
    /// Index of the sweep point.
    pub point: usize,
    /// (file name, text): `pP.lammps`, `pP.json` (the numbers a reader of the deck's output
    /// needs to classify it as percolate does, and the swept values), and for a percolation
    /// scene `pP-bed.data`.
    pub files: Vec<(String, String)>,
}

/// Every point's deck, and what the decks change from the scene (printed as warnings).
#[derive(Clone, Debug, PartialEq)]
pub struct Decks {
    pub decks: Vec<Deck>,
    pub warnings: Vec<String>,
}

/// A number as LAMMPS reads it back exactly: the shortest text that round-trips.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Where in the source a refusal points: the value of a key in a block, or the block, or
/// the file's start.
struct Places {
    items: Vec<Item>,
}

impl Places {
    fn new(source: &str) -> Self {
        Places {
            items: parse_file(source).map(|f| f.items).unwrap_or_default(),
        }
    }

    fn block(&self, kind: &str) -> Option<(&[Setting], Range<usize>)> {
        self.items.iter().find_map(|item| match item {
            Item::Block { kind: k, body, .. } if k.name == kind => {
                Some((body.as_slice(), k.span.clone()))
            }
            _ => None,
        })
    }

    /// `key = value` in the block of `kind`, or the block when the key is absent.
    fn key(&self, kind: &str, key: &str) -> Range<usize> {
        match self.block(kind) {
            Some((body, block)) => body
                .iter()
                .find(|s| s.key.name == key)
                .map_or(block, |s| s.key.span.start..s.value.span.end),
            None => 0..0,
        }
    }

    fn contact_key(&self, key: &str) -> Range<usize> {
        self.key("contact", key)
    }

    fn experiment(&self, kind: &str) -> Range<usize> {
        self.block(kind).map_or(0..0, |(_, span)| span)
    }
}

/// The swept variables of a point, as `name = value` (SI numbers).
fn swept(scene: &Scene) -> Vec<(String, String)> {
    scene
        .variables
        .iter()
        .filter(|v| v.swept)
        .map(|v| {
            let value = match &v.value {
                VariableValue::Number(x) => num(*x),
                VariableValue::Text(s) => s.clone(),
            };
            (v.name.clone(), value)
        })
        .collect()
}

/// The swept values as a JSON object (text values, as in the deck's header).
fn swept_json(scene: &Scene) -> serde_json::Map<String, serde_json::Value> {
    swept(scene)
        .into_iter()
        .map(|(n, v)| (n, serde_json::Value::String(v)))
        .collect()
}

/// The deck's opening comment: who wrote it, for which point, how to run it, and what it
/// writes (`writes`, one comment line each).
fn header(w: &mut String, scenario: &Scenario, scene: &Scene, writes: &[String]) {
    let swept = swept(scene);
    let _ = writeln!(
        w,
        "# LAMMPS input deck written by percolate {} (`percolate export lammps`)",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        w,
        "# scenario `{}` ({}), sweep point {}{}",
        scenario.name,
        scenario.path.display(),
        scene.point,
        if swept.is_empty() {
            String::new()
        } else {
            format!(
                ": {}",
                swept
                    .iter()
                    .map(|(n, v)| format!("{n} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let _ = writeln!(
        w,
        "# For stock LAMMPS {LAMMPS_VERSION} or later: lmp -in p{P}.lammps. What maps to what: docs/lammps.md.",
        P = scene.point
    );
    for line in writes {
        let _ = writeln!(w, "# {line}");
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "units           si");
    let _ = writeln!(w, "dimension       3");
    let _ = writeln!(w, "atom_style      sphere");
    let _ = writeln!(w, "atom_modify     map array");
}

/// `pP.json` of a deck: the point, its swept values, then `fields`.
fn point_json(scene: &Scene, fields: serde_json::Value) -> String {
    let mut json = serde_json::json!({
        "point": scene.point,
        "swept": swept_json(scene),
    });
    if let (Some(map), serde_json::Value::Object(more)) = (json.as_object_mut(), fields) {
        map.extend(more);
    }
    serde_json::to_string_pretty(&json).expect("plain JSON") + "\n"
}

/// The integrator's keyword in the language.
fn integrator_name(integrator: Integrator) -> &'static str {
    match integrator {
        Integrator::Adaptive { .. } => "adaptive",
        Integrator::Synchronized => "synchronized",
        Integrator::Standard => "standard",
    }
}

/// Every point's deck, or every reason stock LAMMPS cannot run this scene (with the place in
/// the file and what would be valid).
pub fn decks(scenario: &Scenario) -> Result<Decks, Diagnostics> {
    let places = Places::new(&scenario.source);
    let mut diagnostics = Diagnostics::new();
    diagnostics.add_source(&scenario.path, &scenario.source);
    let mut refuse = |span: Range<usize>, message: String, hints: Vec<String>| {
        diagnostics.error_with(&scenario.path, span, message, hints);
    };
    let mut warnings = Vec::new();
    // Every point is checked before any bed is built.
    let mut checked = Vec::new();
    for scene in &scenario.points {
        match scene.experiment {
            Experiment::Pair { integrator, .. } => {
                if integrator != Integrator::Standard {
                    let message = format!(
                        "{}: warning: the deck integrates with LAMMPS's velocity Verlet at the scene's dt, which is percolate's `integrator = standard`; this scene uses `{}`, so compare the deck with a run at `integrator = standard`",
                        scenario.path.display(),
                        integrator_name(integrator)
                    );
                    if !warnings.contains(&message) {
                        warnings.push(message);
                    }
                }
                if let Some(coeffs) = coeffs::pair_coeffs(scene, &places, &mut refuse) {
                    checked.push((scene, coeffs));
                }
            }
            Experiment::Percolation { .. } => {
                let ok = percolation::check(scene, &places, &mut refuse);
                if let (true, Some(coeffs)) =
                    (ok, coeffs::pair_coeffs(scene, &places, &mut refuse))
                {
                    checked.push((scene, coeffs));
                }
            }
            Experiment::Collision { .. } => refuse(
                places.experiment("collision"),
                "a `collision` experiment is the 1-D normal-collision equation (§12), not a particle simulation, so there is no LAMMPS deck for it".to_string(),
                vec!["valid: a `pair { target, projectile, drop, offset, until, dt }` experiment (e.g. scenarios/two-particle.scn), or a `percolation` experiment with `integrator = standard`".to_string()],
            ),
        }
    }
    diagnostics.normalize();
    if diagnostics.has_errors() {
        return Err(diagnostics);
    }
    // Points that share a bed block and seed share the bed: it is built once.
    let mut beds = percolation::Beds::default();
    let mut decks = Vec::new();
    for (scene, coeffs) in checked {
        if let Experiment::Pair { .. } = scene.experiment {
            decks.push(pair::deck(scenario, scene, &coeffs));
            continue;
        }
        match beds.get(scene) {
            Ok(bed) => decks.push(percolation::deck(scenario, scene, &coeffs, bed)),
            Err(e) => {
                let mut diagnostics = Diagnostics::new();
                diagnostics.add_source(&scenario.path, &scenario.source);
                diagnostics.error_with(
                    &scenario.path,
                    places.experiment("bed"),
                    format!("the bed of sweep point {} cannot be built: {e}", scene.point),
                    vec!["valid: a bed that `percolate run` builds for this scene (docs/physics.md §9)".to_string()],
                );
                return Err(diagnostics);
            }
        }
    }
    Ok(Decks { decks, warnings })
}
