//! Building every sweep point: each point's values are evaluated and checked (dimensions,
//! ranges) into one [`Scene`]; models and measurements are built by their registry rows'
//! constructors.

use super::eval::Evaluator;
use super::point_checks::{BedFiles, bed_checks, damping_checks, experiment_checks};
use super::program::BlockDef;
use super::reader::Reader;
use super::registry::{self, Build, Kind};
use super::structure::Checked;
use super::sweep;
use super::syntax::*;
use super::value::{ModelValue, Value};
use crate::spec::args::{Arg, Args, PairScale};

/// Smallest non-zero Bond number (pull-off force over the fine's weight) a scene may have:
/// below it the sticking speed (∝ Bo^{5/6}) and the contact's scales underflow in f64.
pub const MIN_BOND: f64 = 1e-9;
use crate::diag::Diagnostics;
use crate::physics::params::PairConstants;
use crate::scene::*;
use std::path::PathBuf;

/// Most `let` values over all sweep points (points × lets): each point stores every `let`.
pub const MAX_POINT_VALUES: usize = 10_000_000;

/// Most sweep points a scenario may have. Checking and planning are linear in the points
/// (≈ 10 µs and ≈ 2 kB each); the limit keeps `check` under a few seconds and its memory
/// small, and a run of more points would not finish anyway.
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// Builds every sweep point. Errors found at several points are reported once.
///
/// Linear in the points: a sweep list that depends on no swept variable (`linspace(…)`,
/// `[…] * d_l`) is evaluated once and shared, each point reads its own element.
pub fn points(c: &Checked, d: &mut Diagnostics) -> Vec<Scene> {
    let counts = sweep::counts(&c.prog, d);
    let Some(counts) = counts else {
        return Vec::new();
    };
    let Some(replicates) = replicates(c, &counts, d) else {
        return Vec::new();
    };
    let mut total: usize = replicates;
    for (sw, &n) in c.prog.sweeps.iter().zip(&counts) {
        match total.checked_mul(n) {
            Some(t) if t <= MAX_SWEEP_POINTS => total = t,
            _ => {
                let all: Vec<String> = counts.iter().map(usize::to_string).collect();
                let product = counts
                    .iter()
                    .try_fold(1usize, |a, &n| a.checked_mul(n))
                    .map_or("more than 2^64".to_string(), |p| p.to_string());
                let path = c.prog.files[0].clone();
                d.error_with(
                    &path,
                    sw.span.clone(),
                    format!(
                        "the sweeps give {product} points ({}{}), more than the limit of {MAX_SWEEP_POINTS}",
                        all.join(" × "),
                        if replicates > 1 {
                            format!(", each run {replicates} times")
                        } else {
                            String::new()
                        }
                    ),
                    vec!["sweep fewer values, or split the study into several scenario files".into()],
                );
                return Vec::new();
            }
        }
    }
    let values = total.saturating_mul(c.prog.lets.len().max(1));
    if values > MAX_POINT_VALUES {
        let path = c.prog.files[0].clone();
        let span = c.prog.sweeps.first().map_or(0..0, |s| s.span.clone());
        d.error_with(
            &path,
            span,
            format!(
                "{total} sweep points × {} `let`s are {values} values, more than the limit of {MAX_POINT_VALUES}",
                c.prog.lets.len()
            ),
            vec!["sweep fewer points or define fewer `let`s".into()],
        );
        return Vec::new();
    }
    let zero = vec![0; counts.len()];
    let shared: Vec<Option<Vec<Value>>> = (0..c.prog.sweeps.len())
        .map(|s| {
            if matches!(c.prog.sweeps[s].value.kind, ExprKind::List(_)) {
                return None; // a literal list: each point evaluates only its own element
            }
            // Errors are reported by the points themselves.
            let mut scratch = Diagnostics::new();
            let mut ev = Evaluator::new(&c.prog, &zero, &mut scratch);
            match ev.sweep_list(s) {
                (Some(Value::List(items)), false) => Some(items),
                _ => None,
            }
        })
        .collect();
    let mut beds = BedFiles::default();
    let mut scenes = Vec::with_capacity(total);
    for (point, choice) in sweep::cartesian(&counts).into_iter().enumerate() {
        let mut ev = Evaluator::new(&c.prog, &choice, d).with_shared(&shared);
        if let Some(scene) = build(c, &mut ev, point) {
            bed_checks(c, &scene, &mut beds, ev.diags);
            experiment_checks(c, &scene, ev.diags);
            damping_checks(c, &scene, ev.diags);
            scenes.push(scene);
        }
        // Stop at the first point that fails: the others would mostly repeat it.
        if d.has_errors() {
            break;
        }
    }
    if replicates > 1 {
        scenes = replicated(scenes, replicates);
    }
    scenes
}

/// The variable that numbers a point's replicates (`replicates = N`), 0 … N − 1: a swept
/// variable of every point, so that the summary, the labels and the report's grouping see it.
pub use crate::scene::REPLICATE;

/// `replicates = N` (1 when absent): a number, the same at every point (read at the first
/// choice of the sweeps). A `let` of the replicate variable's name is refused beside it.
fn replicates(c: &Checked, counts: &[usize], d: &mut Diagnostics) -> Option<usize> {
    let Some(setting) = &c.replicates else {
        return Some(1);
    };
    let zero = vec![0; counts.len()];
    let mut ev = Evaluator::new(&c.prog, &zero, d);
    let r = Reader {
        keys: registry::TOP_LEVEL,
        settings: std::slice::from_ref(setting),
        head: setting.key.span.clone(),
    };
    let n = r.integer(&mut ev, "replicates")? as usize;
    if n > 1
        && let Some(l) = c.prog.lets.iter().find(|l| l.name.name == REPLICATE)
    {
        let path = c.prog.files[0].clone();
        d.error_with(
            &path,
            l.name.span.clone(),
            format!(
                "`let {REPLICATE}` is taken: `replicates = {n}` numbers each point's runs with it"
            ),
            vec![format!("rename the `let`, or drop `replicates`")],
        );
        return None;
    }
    Some(n)
}

/// The seed of replicate `r` of a point whose seed is `seed`: the point's own for r = 0 (so
/// the first replicate is the run without `replicates`, and shares its cache entries), a
/// SplitMix64 mix of (seed, r) otherwise. Bed growth and fine release both take it, so each
/// replicate is an independent bed and release.
pub fn replicate_seed(seed: u64, r: u64) -> u64 {
    if r == 0 {
        return seed;
    }
    let splitmix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    splitmix(seed ^ splitmix(r))
}

/// Every scene `n` times, replicate after replicate of each point, renumbered.
fn replicated(scenes: Vec<Scene>, n: usize) -> Vec<Scene> {
    let mut out = Vec::with_capacity(scenes.len() * n);
    for base in scenes {
        for r in 0..n as u64 {
            let mut s = base.clone();
            s.point = out.len();
            s.seed = replicate_seed(base.seed, r);
            s.variables.push(Variable {
                name: REPLICATE.into(),
                value: VariableValue::Number(r as f64),
                swept: true,
            });
            out.push(s);
        }
    }
    out
}

fn build(c: &Checked, ev: &mut Evaluator, point: usize) -> Option<Scene> {
    let prog = &c.prog;
    let swept_names: Vec<&str> = prog
        .sweeps
        .iter()
        .flat_map(|s| s.names.iter().map(|n| n.name.as_str()))
        .collect();
    let mut variables = Vec::new();
    for (i, l) in prog.lets.iter().enumerate() {
        if let Some(v) = ev.let_value(i) {
            let value = match &v {
                Value::Quantity(q) => VariableValue::Number(q.value),
                Value::Text(s) => VariableValue::Text(s.clone()),
                other => VariableValue::Text(other.canonical()),
            };
            variables.push(Variable {
                name: l.name.name.clone(),
                value,
                swept: swept_names.contains(&l.name.name.as_str()),
            });
        }
    }
    let seed = match &c.seed {
        Some(_) if c.seed_literal.is_some() => c.seed_literal,
        Some(s) => {
            let r = Reader {
                keys: registry::TOP_LEVEL,
                settings: std::slice::from_ref(s),
                head: s.key.span.clone(),
            };
            r.integer(ev, "seed")
        }
        None => Some(0),
    };
    let large = prog.large.as_ref().and_then(|n| ev.particle(n));
    let fine = prog.fine.as_ref().and_then(|n| ev.particle(n));
    let scales = (|| {
        Some(Scales {
            d_l: ev.scale("d_l", 0..0, 0)?,
            d_f: ev.scale("d_f", 0..0, 0)?,
            g: ev.scale("g", 0..0, 0)?,
            t_g: ev.scale("t_g", 0..0, 0)?,
            v_g: ev.scale("v_g", 0..0, 0)?,
            t_c: ev.scale("t_c", 0..0, 0)?,
        })
    })();
    if let (Some(l), Some(f), Some((_, exp))) = (&large, &fine, &c.experiment)
        && l.diameter <= f.diameter
    {
        let key = if prog.large.is_some() && exp.get("target").is_some() {
            "target"
        } else {
            "fines"
        };
        // At the fine's diameter, the number that is usually the mistake; else where the
        // experiment names its particles.
        let span = prog
            .particles
            .iter()
            .find(|(name, _)| *name == f.name)
            .and_then(|(_, b)| b.get("diameter"))
            .map(|s| s.value.span.clone())
            .unwrap_or_else(|| {
                exp.get(key)
                    .map_or(exp.span.clone(), |s| s.value.span.clone())
            });
        ev.error(
            0,
            span,
            format!(
                "the size ratio d_l/d_f must be > 1, found {} (`{}` {} m, `{}` {} m)",
                l.diameter / f.diameter,
                l.name,
                l.diameter,
                f.name,
                f.diameter
            ),
        );
    }
    let pair = match (&large, &fine, &scales) {
        (Some(l), Some(f), Some(s)) => Some((l, f, s.g)),
        _ => None,
    };
    // Evaluated even without valid particles, so that its own errors are reported too.
    let contact = c.contact.as_ref().and_then(|ct| contact(ev, ct, pair));
    let bed = c.bed.as_ref().and_then(|b| bed(ev, b, c.bed_file.as_ref()));
    let motion = match c.bed.as_ref() {
        Some(b) => motion_of(ev, b),
        None => Some(crate::scene::Motion::Static),
    };
    let experiment = c
        .experiment
        .as_ref()
        .and_then(|(k, b)| experiment(ev, k, b));
    let mut measures = Vec::new();
    for (name, body) in &c.measures {
        if let Some(spec) = registry::measure(&name.name) {
            let r = Reader {
                keys: spec.params,
                settings: body,
                head: name.span.clone(),
            };
            measures.extend(
                r.args(ev, None)
                    .map(|args| crate::scene::Measure::new(spec.name, args.into_values())),
            );
        }
    }
    let scene = Scene {
        point,
        seed: seed?,
        variables,
        scales: scales?,
        large: large?,
        fine: fine?,
        contact: contact?,
        bed: if c.bed.is_some() { Some(bed?) } else { None },
        motion: motion?,
        experiment: experiment?,
        measures,
    };
    // A cohesion so weak that its sticking speed underflows: no physics tells it from none.
    {
        use crate::physics::contact::normal::{AnyNormal, NormalModel};
        let constants = crate::physics::params::PairConstants::new(&scene.large, &scene.fine);
        let pull_off = AnyNormal::new(&scene.contact.normal, &constants).pull_off_force();
        let bond = pull_off / (constants.fine_mass * scene.scales.g);
        // (to 1e-6, so that `bond = 1e-9` itself passes whatever the mass convention's rounding)
        if bond > 0.0 && bond < MIN_BOND * (1.0 - 1e-6) {
            ev.error(
                0,
                normal_law_span(c).unwrap_or(0..0),
                format!(
                    "the normal law's pull-off is {bond:.3e} of the fine's weight, below \
                     {MIN_BOND:e}: cohesion this weak changes no outcome, and its sticking speed \
                     (∝ Bo^(5/6), about 1e-10 v_g at Bo = 1e-9) underflows the contact's \
                     scales; write 0 for none, or a Bond number of at least {MIN_BOND:e}"
                ),
            );
            return None;
        }
    }
    // A dt the fixed-step scheme cannot resolve is an error before any work. Blamed on `dt`
    // when it is too long for the scene's own contact time t_c, else on the normal law,
    // whose contacts are then shorter than t_c (a strong cohesion, say).
    if let Some(message) = crate::physics::stability::time_step_error(&scene) {
        let dt_span = c
            .experiment
            .as_ref()
            .map(|(_, b)| b.get("dt").map_or(b.span.clone(), |s| s.value.span.clone()));
        let dt_is_long = scene.experiment.dt().is_none_or(|dt| {
            dt > crate::physics::stability::MAX_DT_CONTACT_TIMES * scene.scales.t_c
        });
        let law_span = normal_law_span(c);
        let span = match (dt_is_long, law_span) {
            (false, Some(law)) => law,
            _ => dt_span.unwrap_or(0..0),
        };
        ev.error(0, span, message);
        return None;
    }
    Some(scene)
}

/// Where the contact's normal law is written: the value of `normal = …`, or the `let` it
/// names (`normal = law`), so that an error of the law points at its parameters.
fn normal_law_span(c: &Checked) -> Option<Span> {
    let s = c.contact.as_ref()?.get("normal")?;
    Some(match &s.value.kind {
        ExprKind::Name(name) => c
            .prog
            .lets
            .iter()
            .find(|l| l.name.name == *name && l.file == 0)
            .map_or(s.value.span.clone(), |l| l.value.span.clone()),
        _ => s.value.span.clone(),
    })
}

/// Evaluates a contact slot: it must be a model of that slot.
fn slot_model(
    ev: &mut Evaluator,
    ct: &BlockDef,
    slot: registry::Slot,
) -> Option<Option<ModelValue>> {
    let Some(s) = ct.get(slot.keyword()) else {
        return Some(None);
    };
    match ev.eval(&s.value, 0)? {
        Value::Model(m) if m.spec().slot() == slot => Some(Some(m)),
        other => {
            let found = match &other {
                Value::Model(m) => format!("the {} model `{}`", m.spec().slot().keyword(), m.name),
                v => v.describe(),
            };
            ev.error(
                0,
                s.value.span.clone(),
                format!(
                    "expected {} for `{}`, found {found}",
                    registry::Describe::describe(registry::Kind::Model(slot)),
                    slot.keyword()
                ),
            );
            None
        }
    }
}

/// The contact spec: each slot's model built by its registry row's constructor (which turns
/// Bond numbers into surface energies, docs/physics.md §2.3, §2.4).
fn contact(
    ev: &mut Evaluator,
    ct: &BlockDef,
    pair: Option<(&Particle, &Particle, f64)>,
) -> Option<ContactSpec> {
    use registry::Slot::*;
    let normal = slot_model(ev, ct, Normal);
    let damping = slot_model(ev, ct, Damping);
    let tangential = slot_model(ev, ct, Tangential);
    let rolling = slot_model(ev, ct, Rolling);
    let twisting = slot_model(ev, ct, Twisting);
    let (large, fine, g) = pair?;
    let pc = PairConstants::new(large, fine);
    let scale = PairScale {
        weight: pc.fine_mass * g,
        effective_radius: pc.effective_radius,
    };
    let mut spec = ContactParts::default();
    for m in [normal?, damping?, tangential?, rolling?, twisting?]
        .into_iter()
        .flatten()
    {
        let args = model_args(ev, &m, scale)?;
        match m.spec().build {
            Build::Normal(build) => spec.normal = Some(build(&args)),
            Build::Damping(build) => spec.damping = Some(build(&args)),
            Build::Tangential(build) => spec.tangential = Some(build(&args)),
            Build::Rolling(build) => spec.rolling = Some(build(&args)),
            Build::Twisting(build) => spec.twisting = Some(build(&args)),
        }
    }
    Some(ContactSpec {
        // `normal` is a required key: without it (reported) the contact has no spec.
        normal: spec.normal?,
        damping: spec.damping,
        tangential: spec.tangential,
        rolling: spec.rolling,
        twisting: spec.twisting,
    })
}

/// The slots of a contact as their models are built.
#[derive(Default)]
struct ContactParts {
    normal: Option<NormalSpec>,
    damping: Option<DampingSpec>,
    tangential: Option<TangentialSpec>,
    rolling: Option<RollingSpec>,
    twisting: Option<TwistingSpec>,
}

/// A model value's arguments for its constructor: each parameter as given, else its
/// registry default; absent optional ones stay absent.
fn model_args(ev: &mut Evaluator, m: &ModelValue, scale: PairScale) -> Option<Args> {
    let mut values = Vec::new();
    for key in m.spec().params {
        let value = match m.arg(key.name) {
            Some(v) => v.clone(),
            None => match key.default {
                Some(text) => {
                    let e = super::parse::parse_expr(text).expect("registry defaults parse");
                    ev.eval(&e, 0)?
                }
                None => continue,
            },
        };
        let arg = match (key.kind, value) {
            (Kind::Quantity(_), Value::Quantity(q)) => Arg::Number(q.value),
            (Kind::Bool, Value::Bool(b)) => Arg::Flag(b),
            (kind, v) => panic!(
                "registry bug: `{}` of `{}` is {} but holds {}",
                key.name,
                m.name,
                registry::Describe::describe(kind),
                v.describe()
            ),
        };
        values.push((key.name, arg));
    }
    Some(Args::new(values, Some(scale)))
}

fn bed(ev: &mut Evaluator, b: &BlockDef, file: Option<&(PathBuf, String)>) -> Option<BedSpec> {
    let spec = registry::block("bed").unwrap();
    let r = Reader {
        keys: spec.keys,
        settings: &b.settings,
        head: b.span.start..b.span.start + 3,
    };
    let bx = r.list(ev, "box");
    let box_size = bx.map(|v| [v[0], v[1], v[2]]);
    if b.get("from").is_some() {
        let (path, hash) = file?;
        Some(BedSpec::File {
            path: path.clone(),
            box_size: box_size?,
            content_hash: hash.clone(),
        })
    } else {
        let sf = r.scalar(ev, "solid_fraction");
        Some(BedSpec::Generate {
            box_size: box_size?,
            solid_fraction: sf?,
        })
    }
}

/// `motion = static | vibration(amplitude = …, frequency = …, direction = x|y|z)` of the
/// bed block; the numbers are checked against their registry rows like every other number.
fn motion_of(ev: &mut Evaluator, b: &BlockDef) -> Option<crate::scene::Motion> {
    use crate::scene::Motion;
    let spec = registry::block("bed").unwrap();
    let r = Reader {
        keys: spec.keys,
        settings: &b.settings,
        head: b.span.start..b.span.start + 3,
    };
    let params = registry::VIBRATION_PARAMS;
    let usage = "`vibration(amplitude = …, frequency = …, direction = z)`, or \
                 `acceleration = …` instead of the amplitude";
    if let Some(s) = r.setting("motion")
        && let ExprKind::Call { callee, args } = &s.value.kind
        && callee.name == "vibration"
    {
        let (mut amplitude, mut acceleration, mut frequency, mut direction) =
            (None, None, None, [0.0, 0.0, 1.0]);
        for a in args {
            let key = a
                .name
                .as_ref()
                .and_then(|n| params.iter().find(|k| k.name == n.name));
            match key {
                Some(k) if k.name == "direction" => {
                    let axis = match &a.value.kind {
                        ExprKind::Name(n) => ["x", "y", "z"].iter().position(|w| w == n),
                        _ => None,
                    };
                    let Some(axis) = axis else {
                        ev.error(
                            0,
                            a.value.span.clone(),
                            "expected `x`, `y` or `z` for `direction` (the axis of the \
                             vibration: `z` vertical, `x` or `y` horizontal)"
                                .to_string(),
                        );
                        return None;
                    };
                    direction = [0.0; 3];
                    direction[axis] = 1.0;
                }
                Some(k) => {
                    let value = ev.eval(&a.value, 0)?;
                    let x = ev.expect_scalar(k, &value, a.value.span.clone(), 0)?;
                    match k.name {
                        "amplitude" => amplitude = Some((x, a.value.span.clone())),
                        "acceleration" => acceleration = Some((x, a.value.span.clone())),
                        _ => frequency = Some(x),
                    }
                }
                None => {
                    ev.error(
                        0,
                        a.value.span.clone(),
                        match &a.name {
                            Some(n) => format!(
                                "`vibration` has no argument `{}`; it takes {usage}",
                                n.name
                            ),
                            None => format!("`vibration` takes named arguments: {usage}"),
                        },
                    );
                    return None;
                }
            }
        }
        let Some(frequency) = frequency else {
            ev.error(
                0,
                s.value.span.clone(),
                format!("`vibration` needs its `frequency`: {usage}"),
            );
            return None;
        };
        let omega = std::f64::consts::TAU * frequency;
        let amplitude = match (amplitude, acceleration) {
            (Some((a, _)), None) => a,
            (None, Some((g, _))) => g / (omega * omega),
            (Some(_), Some((_, span))) => {
                ev.error(
                    0,
                    span,
                    "give the vibration's `amplitude` or its peak `acceleration`, not both \
                     (A (2π f)² is the peak acceleration)"
                        .to_string(),
                );
                return None;
            }
            (None, None) => {
                ev.error(
                    0,
                    s.value.span.clone(),
                    format!(
                        "`vibration` needs its `amplitude` or its peak `acceleration`: {usage}"
                    ),
                );
                return None;
            }
        };
        // A zero amplitude is the static bed, byte for byte.
        return Some(if amplitude == 0.0 {
            Motion::Static
        } else {
            Motion::Vibration {
                amplitude,
                frequency,
                direction,
            }
        });
    }
    match r.choice(ev, "motion")?.as_str() {
        "vibration" => {
            ev.error(
                0,
                r.setting("motion")
                    .map(|s| s.value.span.clone())
                    .unwrap_or(0..0),
                format!("`vibration` needs its frequency and amplitude: {usage}"),
            );
            None
        }
        _ => Some(Motion::Static),
    }
}

/// The experiment block, built by its row from the checked keys (the particles it names are
/// the scene's, not arguments).
fn experiment(ev: &mut Evaluator, kind: &str, b: &BlockDef) -> Option<Experiment> {
    let row = crate::experiment::row(kind).expect("the structure check admits only rows");
    let r = Reader {
        keys: row.block.keys,
        settings: &b.settings,
        head: b.span.start..b.span.start + kind.len(),
    };
    // Its particles and its integrator are the scene's, read apart; the rest are arguments.
    let numbers: Vec<registry::Key> = row
        .block
        .keys
        .iter()
        .filter(|k| !matches!(k.kind, Kind::Particle | Kind::Choice(_)))
        .copied()
        .collect();
    let args = Reader {
        keys: &numbers,
        settings: r.settings,
        head: r.head.clone(),
    }
    .args(ev, None);
    let integrator = if row.block.key("integrator").is_some() {
        integrator_of(ev, &r)
    } else {
        Some(Integrator::default())
    };
    Some((row.build)(&args?, integrator?))
}

/// `integrator = adaptive | adaptive(tolerance = x) | synchronized | standard`; the
/// tolerance is checked against its registry row like every other number.
fn integrator_of(ev: &mut Evaluator, r: &Reader) -> Option<Integrator> {
    if let Some(s) = r.setting("integrator")
        && let ExprKind::Call { callee, args } = &s.value.kind
        && callee.name == "adaptive"
    {
        let key = &registry::TOLERANCE;
        let mut tolerance = Integrator::DEFAULT_TOLERANCE;
        for a in args {
            let value = match &a.name {
                Some(n) if n.name == key.name => ev.eval(&a.value, 0)?,
                _ => {
                    ev.error(
                        0,
                        a.value.span.clone(),
                        format!(
                            "`adaptive` takes one argument, `tolerance = …` ({})",
                            key.range_text()
                        ),
                    );
                    return None;
                }
            };
            tolerance = ev.expect_scalar(key, &value, a.value.span.clone(), 0)?;
        }
        return Some(Integrator::Adaptive { tolerance });
    }
    r.choice(ev, "integrator").map(|w| match w.as_str() {
        "standard" => Integrator::Standard,
        "synchronized" => Integrator::Synchronized,
        _ => Integrator::default(),
    })
}
