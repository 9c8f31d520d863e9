//! The cache never lies: the same request on a warm cache and on an empty one gives the
//! same tables.
//!
//! The one-line edits are generated from the language's registry — every top-level key,
//! every block key, every contact-model parameter and model switch, every measurement and
//! measurement parameter — applied to small scenarios of each experiment. Each edited
//! scenario runs on a cache that already holds the original and every earlier edit, then
//! on an empty cache, and every Parquet table must be equal (the summary's `wall_s`, the
//! one non-reproducible column, aside). A key that no valid edit reached fails the test, so
//! a new registry row cannot slip past it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use percolate::dsl::registry::{self, Kind, Slot};
use percolate::dsl::syntax::{ExprKind, Item, Setting};
use percolate::dsl::{self, parse};
use percolate::pipeline::{self, Progress, Store};
use percolate::tables::{Table, read_parquet};

const COLLISION: &str = r#"
name = "diff-collision"
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
material steel { density = 7800 kg/m^3  young = 200 GPa  poisson = 0.3 }
particle grit  { material = steel  diameter = 0.7 mm }
contact fine large {
  normal  = dmt(bond = Bo)
  damping = restitution(0.6)
}
collision { target = large  projectile = fine  speeds = logspace(0.05, 2, 6) * v_g }
sweep Bo = [2, 8]
measure restitution
measure critical_velocity
measure force_curve { overlap = linspace(-0.001, 0.01, 30) * d_f }
"#;

const PAIR: &str = r#"
name = "diff-pair"
let mu = 0.3
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
material steel { density = 7800 kg/m^3  young = 200 GPa  poisson = 0.3 }
particle grit  { material = steel  diameter = 0.7 mm }
contact fine large {
  normal     = dmt(bond = 8)
  damping    = restitution(0.5)
  tangential = mindlin(friction = mu, damping = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
pair { target = large  projectile = fine  drop = 0.25 d_f  offset = 0.5 d_l  until = 4 t_g  dt = 0.1 t_c }
sweep mu = [0.3, 0.02]
measure trajectory
measure outcome
"#;

const PERCOLATION: &str = r#"
name = "diff-percolation"
seed = 3
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = d_l / 7 }
material steel { density = 7800 kg/m^3  young = 200 GPa  poisson = 0.3 }
particle grit  { material = steel  diameter = 0.7 mm }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [4, 4, 6] * d_l  solid_fraction = 0.58 }
percolation { fines = fine  count = 24  release = d_f + d_l  until = 30 t_g  dt = 0.1 t_c }
sweep Bo = [4, 12]
measure trap_depth { below = -1 d_l  bins = 10 }
measure collisions
measure contact_fraction
measure horizontal_velocity { bins = 12 }
measure trapping_probability
measure positions { at = [1, 5] * t_g }
"#;

/// One edit of a base scenario: what it changes (`block.key`) and the edited text.
struct Edit {
    what: String,
    source: String,
}

fn splice(source: &str, span: std::ops::Range<usize>, text: &str) -> String {
    format!("{}{}{}", &source[..span.start], text, &source[span.end..])
}

/// Candidate replacements of a value of this kind (the first that checks is used).
fn perturbations(kind: Kind, text: &str, names: &Names) -> Vec<String> {
    match kind {
        Kind::Quantity(_) | Kind::Quantities(_) | Kind::Vector3(_) => {
            vec![format!("({text}) * 1.05"), format!("({text}) * 0.95")]
        }
        Kind::Integer => vec![format!("({text}) + 1"), format!("({text}) - 1")],
        Kind::Bool => vec![
            if text.trim() == "true" {
                "false"
            } else {
                "true"
            }
            .into(),
        ],
        Kind::Choice(choices) => choices
            .iter()
            .filter(|c| **c != text.trim())
            .map(|c| c.to_string())
            .collect(),
        Kind::Words(words) => words.iter().map(|w| w.to_string()).collect(),
        Kind::Text => vec![format!("\"{}-edited\"", text.trim().trim_matches('"'))],
        Kind::Particle => names
            .particles
            .iter()
            .filter(|p| *p != text.trim())
            .cloned()
            .collect(),
        Kind::Material => names
            .materials
            .iter()
            .filter(|m| *m != text.trim())
            .cloned()
            .collect(),
        // Model values are edited parameter by parameter (see `model_edits`).
        Kind::Model(_) => Vec::new(),
    }
}

/// Names declared in the file (for particle and material references).
#[derive(Default)]
struct Names {
    particles: Vec<String>,
    materials: Vec<String>,
    /// The particle names of the `contact A B` header, with their spans.
    contact: Vec<(String, std::ops::Range<usize>)>,
}

struct Generator<'a> {
    base: &'a str,
    names: Names,
    edits: Vec<Edit>,
    /// Every (context, key) of the registry that occurs in the base, and those an edit
    /// reached.
    wanted: BTreeSet<String>,
    reached: BTreeSet<String>,
}

impl Generator<'_> {
    /// Keep the first candidate that the checker accepts.
    fn try_edit(&mut self, what: String, candidates: Vec<String>) {
        // Removing a key is a bonus edit: the checker may rightly refuse it (a bed that
        // is generated needs its particle), so only the others must reach the scenario.
        if !what.ends_with("(removed)") {
            self.wanted.insert(what.clone());
        }
        for source in candidates {
            if dsl::load_source(Path::new("edit.scn"), &source, &[]).is_ok() {
                self.reached.insert(what.clone());
                self.edits.push(Edit { what, source });
                return;
            }
        }
    }

    /// Edits of the settings of one block (or of the top level): each present key
    /// perturbed (and removed if optional), each absent key with a default added.
    fn settings(
        &mut self,
        context: &str,
        keys: &[registry::Key],
        body: &[Setting],
        insert_at: Option<usize>,
    ) {
        for key in keys {
            let what = format!("{context}.{}", key.name);
            match body.iter().find(|s| s.key.name == key.name) {
                Some(setting) => {
                    let span = setting.value.span.clone();
                    let text = &self.base[span.clone()];
                    if let Kind::Model(slot) = key.kind {
                        self.model_edits(&what, slot, setting);
                    } else {
                        let mut candidates: Vec<String> =
                            perturbations(key.kind, text, &self.names)
                                .into_iter()
                                .map(|t| splice(self.base, span.clone(), &t))
                                .collect();
                        if key.kind == Kind::Particle {
                            // The contact between the experiment's particles follows the
                            // reference (a contact `fine large` is needed for `grit` too).
                            candidates = self.follow_contact(text.trim(), span.clone());
                        }
                        self.try_edit(what.clone(), candidates);
                    }
                    if !key.required {
                        let whole = setting.key.span.start..setting.value.span.end;
                        let removed = splice(self.base, whole, "");
                        self.try_edit(format!("{what} (removed)"), vec![removed]);
                    }
                }
                None => {
                    let (Some(at), Some(default)) = (insert_at, key.default) else {
                        continue;
                    };
                    let mut candidates: Vec<String> = perturbations(key.kind, default, &self.names);
                    if let Kind::Model(slot) = key.kind {
                        candidates = registry::slot_models(slot)
                            .iter()
                            .map(|m| m.to_string())
                            .collect();
                    }
                    // A bed motion other than `static` needs its parameters: its call form.
                    if key.name == "motion" {
                        candidates =
                            vec!["vibration(acceleration = 2 g, frequency = 0.5 / t_g)".into()];
                    }
                    let candidates = candidates
                        .into_iter()
                        .map(|t| splice(self.base, at..at, &format!(" {} = {t} ", key.name)))
                        .collect();
                    self.try_edit(format!("{what} (added)"), candidates);
                }
            }
        }
    }

    /// A particle reference replaced by each other particle, with the contact header's
    /// matching name replaced too (edits are applied back to front so spans stay valid).
    fn follow_contact(&self, old: &str, span: std::ops::Range<usize>) -> Vec<String> {
        let mut out = Vec::new();
        for new in self.names.particles.iter().filter(|p| *p != old) {
            let mut spans = vec![span.clone()];
            spans.extend(
                self.names
                    .contact
                    .iter()
                    .filter(|(n, s)| n == old && *s != span)
                    .map(|(_, s)| s.clone()),
            );
            spans.sort_by_key(|s| std::cmp::Reverse(s.start));
            let mut text = self.base.to_string();
            for s in spans {
                text = splice(&text, s, new);
            }
            out.push(text);
        }
        out
    }

    /// Edits of a contact-model value: each parameter perturbed, each absent parameter with
    /// a default added, and a switch to every other model of the slot (keeping the
    /// arguments the other model also has).
    fn model_edits(&mut self, what: &str, slot: Slot, setting: &Setting) {
        let base = self.base;
        let (callee, args, call_span) = match &setting.value.kind {
            ExprKind::Call { callee, args } => (
                callee.name.clone(),
                args.clone(),
                setting.value.span.clone(),
            ),
            ExprKind::Name(name) => (name.clone(), Vec::new(), setting.value.span.clone()),
            _ => return,
        };
        let Some(model) = registry::model(&callee) else {
            return;
        };
        for (i, arg) in args.iter().enumerate() {
            let name = match &arg.name {
                Some(n) => n.name.clone(),
                None if model.positional && i == 0 => model.params[0].name.to_string(),
                None => continue,
            };
            let Some(param) = model.param(&name) else {
                continue;
            };
            let text = &base[arg.value.span.clone()];
            let candidates = perturbations(param.kind, text, &self.names)
                .into_iter()
                .map(|t| splice(base, arg.value.span.clone(), &t))
                .collect();
            self.try_edit(format!("{what}.{}.{name}", model.name), candidates);
        }
        let given: Vec<String> = args
            .iter()
            .enumerate()
            .filter_map(|(i, a)| match &a.name {
                Some(n) => Some(n.name.clone()),
                None if i == 0 && model.positional => Some(model.params[0].name.to_string()),
                None => None,
            })
            .collect();
        for param in model.params {
            if given.iter().any(|g| g == param.name) {
                continue;
            }
            let what = format!("{what}.{}.{} (added)", model.name, param.name);
            // A cohesion given another way: swap the argument's name.
            if model.one_of.contains(&param.name) {
                if let Some(arg) = args.iter().find(|a| {
                    a.name
                        .as_ref()
                        .is_some_and(|n| model.one_of.contains(&n.name.as_str()))
                }) {
                    // The same value (bond ↔ bond_dmt), or a small one in SI units for a
                    // cohesion of another dimension (surface_energy).
                    let name_span = arg.name.as_ref().unwrap().span.clone();
                    let mut candidates = vec![splice(base, name_span, param.name)];
                    if let Kind::Quantity(dim) = param.kind {
                        let whole = name_span_start(arg)..arg.value.span.end;
                        let text = format!("{} = 1e-3 {}", param.name, dim.si_unit());
                        candidates.push(splice(base, whole, &text));
                    }
                    self.try_edit(what, candidates);
                }
                continue;
            }
            let Some(default) = param.default else {
                continue;
            };
            let new_arg = perturbations(param.kind, default, &self.names)
                .into_iter()
                .map(|t| {
                    let inner = if args.is_empty() {
                        format!("{}({} = {t})", model.name, param.name)
                    } else {
                        let open = base[call_span.clone()].find('(').unwrap() + call_span.start + 1;
                        return splice(base, open..open, &format!("{} = {t}, ", param.name));
                    };
                    splice(base, call_span.clone(), &inner)
                })
                .collect();
            self.try_edit(what, new_arg);
        }
        for other in registry::slot_models(slot) {
            if other == model.name {
                continue;
            }
            let Some(other_model) = registry::model(other) else {
                continue;
            };
            let kept: Vec<String> = args
                .iter()
                .enumerate()
                .filter_map(|(i, a)| {
                    let name = match &a.name {
                        Some(n) => n.name.clone(),
                        None if i == 0 && model.positional => model.params[0].name.to_string(),
                        None => return None,
                    };
                    other_model
                        .param(&name)
                        .map(|_| format!("{name} = {}", &base[a.value.span.clone()]))
                })
                .collect();
            let text = if kept.is_empty() {
                other.to_string()
            } else {
                format!("{other}({})", kept.join(", "))
            };
            let swapped = splice(base, call_span.clone(), &text);
            // A model the default integrator refuses (a dashpot only the fixed-step schemes
            // take) is tried with the study's scheme too: the edit's second line.
            let fixed_step = swapped.replacen(
                "dt = 0.1 t_c }",
                "dt = 0.1 t_c  integrator = synchronized }",
                1,
            );
            self.try_edit(format!("{what} → {other}"), vec![swapped, fixed_step]);
        }
    }
}

fn name_span_start(arg: &percolate::dsl::syntax::Arg) -> usize {
    arg.name
        .as_ref()
        .map_or(arg.value.span.start, |n| n.span.start)
}

fn generate(base: &str) -> Generator<'_> {
    let file = parse::parse_file(base).expect("base parses");
    let mut names = Names::default();
    let mut experiment = String::new();
    for item in &file.items {
        if let Item::Block { kind, names: n, .. } = item {
            match kind.name.as_str() {
                "particle" => names.particles.push(n[0].name.clone()),
                "material" => names.materials.push(n[0].name.clone()),
                "contact" => {
                    names.contact = n.iter().map(|i| (i.name.clone(), i.span.clone())).collect()
                }
                k if registry::block(k).is_some_and(|b| b.experiment) => experiment = k.into(),
                _ => {}
            }
        }
    }
    let mut g = Generator {
        base,
        names,
        edits: Vec::new(),
        wanted: BTreeSet::new(),
        reached: BTreeSet::new(),
    };
    let top: Vec<Setting> = file
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Setting(s) => Some(s.clone()),
            _ => None,
        })
        .collect();
    // Top-level keys are added at the start of the file.
    g.settings("top", registry::TOP_LEVEL, &top, Some(0));
    let mut declared = Vec::new();
    for item in &file.items {
        match item {
            Item::Block {
                kind, body, span, ..
            } => {
                let block = registry::block(&kind.name).expect("known block");
                g.settings(&kind.name.clone(), block.keys, body, Some(span.end - 1));
            }
            Item::Measure { name, body, span } => {
                declared.push(name.name.clone());
                let measure = registry::measure(&name.name).expect("known measure");
                let context = format!("measure {}", name.name);
                let removed = splice(base, span.clone(), "");
                g.try_edit(format!("{context} (removed)"), vec![removed]);
                match body {
                    Some(body) => g.settings(&context, measure.params, body, Some(span.end - 1)),
                    None => {
                        // No body yet: add one holding each defaulted parameter.
                        for param in measure.params {
                            let Some(default) = param.default else {
                                continue;
                            };
                            let candidates = perturbations(param.kind, default, &g.names)
                                .into_iter()
                                .map(|t| {
                                    splice(
                                        base,
                                        span.end..span.end,
                                        &format!(" {{ {} = {t} }}", param.name),
                                    )
                                })
                                .collect();
                            g.try_edit(format!("{context}.{} (added)", param.name), candidates);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    for measure in registry::MEASURES {
        if measure.experiment == experiment && !declared.iter().any(|d| d == measure.name) {
            let added = format!("{base}\nmeasure {}\n", measure.name);
            g.try_edit(format!("measure {} (added)", measure.name), vec![added]);
        }
    }
    g
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-diff-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run `source` on `cache` into `out` and read back every Parquet table written; a stage
/// that fails gives its message instead (warm and cold must then fail alike).
fn run(source: &str, cache: &Path, out: &Path) -> BTreeMap<String, Table> {
    let scenario = dsl::load_source(Path::new("edit.scn"), source, &[]).expect("checked");
    let store = Store::new(cache);
    let _ = std::fs::remove_dir_all(out);
    std::fs::create_dir_all(out).unwrap();
    match pipeline::run_stages(&scenario, &store, &Progress::silent()) {
        Ok(run) => {
            percolate::report::write_outputs(&scenario, &run.outputs, &run.records, out)
                .expect("written");
            tables_in(out)
        }
        Err(e) => {
            let error = Table::new().string("error", vec![e.to_string()]);
            BTreeMap::from([("<run failed>".to_string(), error)])
        }
    }
}

fn tables_in(out: &Path) -> BTreeMap<String, Table> {
    let mut tables = BTreeMap::new();
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "parquet") {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            tables.insert(name, read_parquet(&path).unwrap());
        }
    }
    tables
}

/// Tables equal column by column, `wall_s` (compute seconds) aside. Returns what differs.
fn differences(warm: &BTreeMap<String, Table>, cold: &BTreeMap<String, Table>) -> Vec<String> {
    let mut out = Vec::new();
    let names = |m: &BTreeMap<String, Table>| m.keys().cloned().collect::<Vec<_>>();
    if names(warm) != names(cold) {
        out.push(format!(
            "files {:?} (warm) vs {:?} (cold)",
            names(warm),
            names(cold)
        ));
    }
    for (file, w) in warm {
        let Some(c) = cold.get(file) else { continue };
        let columns = |t: &Table| {
            t.columns()
                .iter()
                .filter(|col| col.name != "wall_s")
                .cloned()
                .collect::<Vec<_>>()
        };
        let (wc, cc) = (columns(w), columns(c));
        if wc.len() != cc.len() || wc.iter().zip(&cc).any(|(a, b)| a.name != b.name) {
            out.push(format!(
                "{file}: columns {:?} (warm) vs {:?} (cold)",
                w.column_names(),
                c.column_names()
            ));
            continue;
        }
        for (a, b) in wc.iter().zip(&cc) {
            // Bitwise for floats, so NaN equals NaN and −0 differs from +0.
            if format!("{:?}", a.data) != format!("{:?}", b.data) {
                out.push(format!("{file}: column `{}` differs", a.name));
            }
        }
    }
    out
}

/// Every generated edit: warm (cache holding the base and all earlier edits) = cold.
fn differential(tag: &str, base: &str) {
    let g = generate(base);
    let missing: Vec<&String> = g.wanted.difference(&g.reached).collect();
    assert!(
        missing.is_empty(),
        "registry entries that no valid one-line edit of the {tag} scenario reached: {missing:?}"
    );
    let dir = temp_dir(tag);
    let warm_cache = dir.join("warm");
    let base_cold = run(base, &dir.join("cold-base"), &dir.join("out-cold"));
    let base_warm = run(base, &warm_cache, &dir.join("out-warm"));
    assert!(differences(&base_warm, &base_cold).is_empty());
    let mut failures = Vec::new();
    for (i, edit) in g.edits.iter().enumerate() {
        let warm = run(&edit.source, &warm_cache, &dir.join("out-warm"));
        let cold_cache = dir.join(format!("cold-{i}"));
        let cold = run(&edit.source, &cold_cache, &dir.join("out-cold"));
        let _ = std::fs::remove_dir_all(&cold_cache);
        for d in differences(&warm, &cold) {
            failures.push(format!("{}: {d}", edit.what));
        }
        // And back: the original on the cache the edit has just added to.
        let back = run(base, &warm_cache, &dir.join("out-warm"));
        for d in differences(&back, &base_cold) {
            failures.push(format!("back from {}: {d}", edit.what));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{tag}: {} edits, warm = cold for all", g.edits.len());
    assert!(
        failures.is_empty(),
        "warm and cold caches disagree:\n{}",
        failures.join("\n")
    );
}

#[test]
fn collision_edits_warm_equals_cold() {
    differential("collision", COLLISION);
}

#[test]
fn pair_edits_warm_equals_cold() {
    differential("pair", PAIR);
}

#[test]
fn percolation_edits_warm_equals_cold() {
    differential("percolation", PERCOLATION);
}

/// Sweep points reordered, removed and shared between scenarios: each run's per-point
/// tables carry the points of its own summary, whatever an earlier scenario cached.
#[test]
fn shared_and_reordered_points_keep_their_labels() {
    let dir = temp_dir("points");
    let cache = dir.join("cache");
    let with_sweep =
        |values: &str| COLLISION.replace("sweep Bo = [2, 8]", &format!("sweep Bo = [{values}]"));
    let pair_sweep =
        |values: &str| PAIR.replace("sweep mu = [0.3, 0.02]", &format!("sweep mu = [{values}]"));
    let cases = [
        with_sweep("1, 2, 3, 4, 5, 6, 7, 8, 9"),
        with_sweep("3, 6, 9"),
        with_sweep("9, 6, 3"),
        with_sweep("6"),
        with_sweep("2, 9, 2"),
        pair_sweep("0.1, 0.2, 0.3, 0.4, 0.5"),
        pair_sweep("0.5, 0.2"),
        pair_sweep("0.4"),
    ];
    for (i, source) in cases.iter().enumerate() {
        let out = dir.join(format!("out-{i}"));
        let warm = run(source, &cache, &out);
        let cold = run(
            source,
            &dir.join(format!("cold-{i}")),
            &dir.join(format!("cold-out-{i}")),
        );
        let d = differences(&warm, &cold);
        assert!(d.is_empty(), "case {i}: {d:?}");
        let summary = &warm["summary.parquet"];
        let points: Vec<u64> = summary.column_u64("point").unwrap().to_vec();
        for (file, table) in &warm {
            if let Some(p) = table.column_u64("point") {
                let labels: BTreeSet<u64> = p.iter().copied().collect();
                let expected: BTreeSet<u64> = points.iter().copied().collect();
                assert_eq!(labels, expected, "case {i}: {file} points vs summary");
            }
        }
        assert!(out.join("report.md").exists(), "case {i}: report written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Observing a run does not change it: each measurement that records something during the
/// percolation run (snapshots, v_hor samples, residence times, the energy account, trapping
/// events), added to a scenario, leaves every table of the scenario without it the same,
/// bit for bit (the summary's new columns and `wall_s` aside). Snapshots used to cut the
/// free-flight jumps at their steps, which moved trajectories at round-off and changed the
/// trapped share.
#[test]
fn declaring_an_observing_measurement_does_not_change_the_run() {
    let observed = [
        "measure horizontal_velocity { bins = 12 }",
        "measure trapping_probability",
        "measure positions { at = [1, 5] * t_g }",
        "measure residence",
        "measure energy",
    ];
    let mut base = PERCOLATION.to_string();
    for line in &observed[..3] {
        base = base.replace(&format!("{line}\n"), "");
    }
    // Snapshots inside free flights need fines that fly: many, over a long run.
    let base = base
        .replace("count = 24", "count = 60")
        .replace("until = 30 t_g", "until = 40 t_g");
    let dir = temp_dir("observers");
    let plain = run(&base, &dir.join("cache-plain"), &dir.join("out"));
    assert!(!plain.contains_key("<run failed>"), "{plain:?}");
    let mut failures = Vec::new();
    for line in observed {
        let source = format!("{base}{line}\n");
        let with = run(
            &source,
            &dir.join(format!("cache-{line}")),
            &dir.join("out"),
        );
        let mut same: BTreeMap<String, Table> = BTreeMap::new();
        for (file, table) in &with {
            if let Some(p) = plain.get(file) {
                // Only the columns of the plain run (a measurement may add summary columns).
                let mut t = Table::new();
                for name in p.column_names() {
                    let column = table.columns().iter().find(|c| c.name == name);
                    match column {
                        Some(c) => t.push_column(&c.name, c.data.clone()).unwrap(),
                        None => failures.push(format!("{line}: {file} lost column {name}")),
                    }
                }
                same.insert(file.clone(), t);
            }
        }
        for d in differences(&same, &plain) {
            failures.push(format!("{line}: {d}"));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
