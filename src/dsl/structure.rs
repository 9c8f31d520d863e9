//! Structure checks, once per file: keys, names, duplicates, references, the one experiment
//! and the contact connecting its particles. Values are evaluated later, per sweep point
//! ([`super::points`]).

use super::program::{BlockDef, LetDef, Program, SweepDef};
use super::registry::{self, Describe, Kind};
use super::syntax::*;
use crate::diag::{Diagnostics, did_you_mean};
use std::path::{Path, PathBuf};

/// Everything the per-point build needs besides the [`Program`].
#[derive(Debug, Default)]
pub struct Checked {
    pub prog: Program,
    pub name: Option<String>,
    pub seed: Option<Setting>,
    pub contact: Option<BlockDef>,
    pub bed: Option<BlockDef>,
    pub experiment: Option<(String, BlockDef)>,
    pub measures: Vec<(Ident, Vec<Setting>)>,
    /// `(path, blake3 hex)` of a bed `from` file.
    pub bed_file: Option<(PathBuf, String)>,
    /// `seed = N` written as a plain integer literal, read exactly (any u64).
    pub seed_literal: Option<u64>,
    /// `replicates = N`.
    pub replicates: Option<Setting>,
}

const RESERVED: &[&str] = &["true", "false"];

/// Most `let` definitions in one file (each is looked up by name, and every sweep point
/// records all of them).
pub const MAX_LETS: usize = 10_000;

/// Structural checks of a parsed file. `dir` resolves relative `from` paths. Each part of
/// the file is checked by its own function below, in this order.
pub fn structure(file: &File, path: &Path, dir: &Path, d: &mut Diagnostics) -> Checked {
    let mut c = Checked::default();
    c.prog.files.push(path.to_path_buf());
    let items = collect_items(file, path, &mut c, d);
    top_level(&items.top, path, &mut c, d);
    particle_materials(path, &c, d);
    let particle_names: Vec<String> = c.prog.particles.iter().map(|(n, _)| n.clone()).collect();
    experiment_block(items.experiments, path, dir, &particle_names, &mut c, d);
    contact_blocks(&items.contacts, path, &particle_names, &mut c, d);
    measures(path, &c, d);
    sweeps(path, &c, d);
    c
}

/// The file's items sorted into the program, and what the later checks read.
struct Items<'f> {
    /// Top-level settings, each once.
    top: Vec<&'f Setting>,
    /// Experiment blocks, in file order (exactly one is allowed).
    experiments: Vec<(&'f Ident, BlockDef)>,
    contacts: Vec<BlockDef>,
}

fn collect_items<'f>(
    file: &'f File,
    path: &Path,
    c: &mut Checked,
    d: &mut Diagnostics,
) -> Items<'f> {
    let mut items = Items {
        top: Vec::new(),
        experiments: Vec::new(),
        contacts: Vec::new(),
    };
    for item in &file.items {
        match item {
            Item::Setting(s) => {
                if let Some(prev) = items.top.iter().find(|p| p.key.name == s.key.name) {
                    duplicate(d, path, &s.key, "setting", &prev.key, "");
                } else if registry::TOP_LEVEL.iter().any(|k| k.name == s.key.name) {
                    items.top.push(s);
                } else {
                    let mut cands: Vec<&str> = registry::TOP_LEVEL.iter().map(|k| k.name).collect();
                    cands.extend(["let", "sweep", "measure"]);
                    cands.extend(registry::blocks().map(|b| b.keyword));
                    let hints = did_you_mean(&s.key.name, cands).into_iter().collect();
                    d.error_with(
                        path,
                        s.key.span.clone(),
                        format!("unknown setting `{}`", s.key.name),
                        hints,
                    );
                }
            }
            Item::Let { name, value } => add_let(name, value, path, c, d),
            Item::Sweep {
                names,
                zipped,
                value,
                span,
            } => {
                c.prog.sweeps.push(SweepDef {
                    names: names.clone(),
                    zipped: *zipped,
                    value: value.clone(),
                    span: span.clone(),
                });
            }
            Item::Measure { name, body, .. } => c
                .measures
                .push((name.clone(), body.clone().unwrap_or_default())),
            Item::Block {
                kind,
                names,
                body,
                span,
            } => add_block(kind, names, body, span, path, c, &mut items, d),
        }
    }
    items
}

/// A `let`: at most [`MAX_LETS`], each name once, and no built-in or output-column name.
fn add_let(name: &Ident, value: &Expr, path: &Path, c: &mut Checked, d: &mut Diagnostics) {
    if c.prog.lets.len() >= MAX_LETS {
        if c.prog.lets.len() == MAX_LETS {
            d.error(
                path,
                name.span.clone(),
                format!("more than {MAX_LETS} `let` definitions; use lists and sweeps instead"),
            );
            // Marks the limit as reported (never evaluated: errors stop the check).
            c.prog.lets.push(LetDef {
                name: name.clone(),
                value: value.clone(),
                file: 0,
            });
        }
        return;
    }
    if let Some(prev) = c.prog.lets.iter().find(|l| l.name.name == name.name) {
        duplicate(d, path, name, "let", &prev.name, "");
        return;
    }
    let reserved = registry::SCALES.iter().any(|(s, _)| *s == name.name)
        || crate::units::unit(&name.name).is_some()
        || registry::model(&name.name).is_some()
        || registry::FUNCTIONS.iter().any(|(f, _)| *f == name.name)
        || RESERVED.contains(&name.name.as_str());
    if reserved {
        d.error(
            path,
            name.span.clone(),
            format!(
                "`{}` is a built-in name (scale, unit, function or model) and cannot be redefined",
                name.name
            ),
        );
        return;
    }
    if let Some(message) = super::reserved::output_column_conflict(&name.name) {
        d.error(path, name.span.clone(), message);
        return;
    }
    c.prog.lets.push(LetDef {
        name: name.clone(),
        value: value.clone(),
        file: 0,
    });
}

/// A block with the number of names its kind takes; materials and particles once per
/// name, one `bed`.
#[allow(clippy::too_many_arguments)]
fn add_block<'f>(
    kind: &'f Ident,
    names: &[Ident],
    body: &[Setting],
    span: &Span,
    path: &Path,
    c: &mut Checked,
    items: &mut Items<'f>,
    d: &mut Diagnostics,
) {
    let spec = registry::block(&kind.name).expect("the parser refuses other block keywords");
    if names.len() != spec.names {
        let want = match spec.names {
            0 => "no name".to_string(),
            1 => "one name".to_string(),
            n => format!("{n} names"),
        };
        d.error(
            path,
            kind.span.clone(),
            format!("`{}` takes {want}, found {}", kind.name, names.len()),
        );
        return;
    }
    let def = block_keys(d, path, spec, names, body, span);
    match kind.name.as_str() {
        "material" | "particle" => {
            let list = if kind.name == "material" {
                &mut c.prog.materials
            } else {
                &mut c.prog.particles
            };
            if let Some((_, prev)) = list.iter().find(|(n, _)| *n == names[0].name) {
                let prev = prev.names[0].clone();
                duplicate(d, path, &names[0], &kind.name, &prev, "");
            } else {
                list.push((names[0].name.clone(), def));
            }
        }
        "contact" => items.contacts.push(def),
        "bed" => {
            if let Some(prev) = &c.bed {
                d.error_with(
                    path,
                    kind.span.clone(),
                    "duplicate `bed` block",
                    vec![format!(
                        "first defined on line {}",
                        line_of(d, path, prev.span.start)
                    )],
                );
            } else {
                c.bed = Some(def);
            }
        }
        _ => items.experiments.push((kind, def)),
    }
}

/// The top-level settings: `name` (required, a plain file name), `seed`, `gravity`,
/// `replicates`.
fn top_level(top: &[&Setting], path: &Path, c: &mut Checked, d: &mut Diagnostics) {
    for s in top {
        match s.key.name.as_str() {
            "name" => match &s.value.kind {
                ExprKind::Str(n) => match plain_file_name(n) {
                    Ok(()) => c.name = Some(n.clone()),
                    Err(why) => d.error_with(
                        path,
                        s.value.span.clone(),
                        format!("`name` must be a plain file name: {why}"),
                        vec![
                            "use letters, digits, `-`, `_` and `.` (not first), e.g. `name = \"bond-friction_2\"`; reports go to reports/<name>/".into(),
                        ],
                    ),
                },
                _ => d.error(path, s.value.span.clone(), "expected a string for `name`"),
            },
            "seed" => {
                c.seed = Some((*s).clone());
                if let ExprKind::Number(_) = s.value.kind {
                    let text = d
                        .sources
                        .iter()
                        .find(|(f, _)| f == path)
                        .and_then(|(_, src)| src.get(s.value.span.clone()))
                        .unwrap_or("");
                    if !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()) {
                        match text.parse::<u64>() {
                            Ok(v) => c.seed_literal = Some(v),
                            Err(_) => {
                                d.error_with(
                                    path,
                                    s.value.span.clone(),
                                    format!("`seed` must be at most {}, found {text}", u64::MAX),
                                    vec![],
                                );
                                c.seed_literal = Some(0); // reported; not read again
                            }
                        }
                    }
                }
            }
            "gravity" => c.prog.gravity = Some(s.value.clone()),
            "replicates" => c.replicates = Some((*s).clone()),
            _ => {}
        }
    }
    if c.name.is_none() && !top.iter().any(|s| s.key.name == "name") {
        d.error_with(
            path,
            0..0,
            "missing `name`",
            vec!["add `name = \"…\"` at the top of the file".into()],
        );
    }
}

/// Every particle's material is a declared one.
fn particle_materials(path: &Path, c: &Checked, d: &mut Diagnostics) {
    let material_names: Vec<String> = c.prog.materials.iter().map(|(n, _)| n.clone()).collect();
    for (_, p) in &c.prog.particles {
        if let Some(s) = p.get("material") {
            reference(d, path, s, "material", &material_names);
        }
    }
}

/// Exactly one experiment block; its particles, and the bed that `percolation` needs (and
/// only it uses).
fn experiment_block(
    experiments: Vec<(&Ident, BlockDef)>,
    path: &Path,
    dir: &Path,
    particle_names: &[String],
    c: &mut Checked,
    d: &mut Diagnostics,
) {
    if experiments.is_empty() {
        d.error_with(
            path,
            0..0,
            "missing an experiment block",
            vec![format!(
                "add one of {}",
                crate::experiment::ROWS
                    .iter()
                    .map(|r| format!("`{} {{ … }}`", r.block.keyword))
                    .collect::<Vec<_>>()
                    .join(", ")
            )],
        );
    }
    for (kind, _) in experiments.iter().skip(1) {
        d.error_with(
            path,
            kind.span.clone(),
            format!("a second experiment block `{}`", kind.name),
            vec![format!(
                "a file has exactly one; the first is `{}`",
                experiments[0].0.name
            )],
        );
    }
    if let Some((kind, def)) = experiments.into_iter().next() {
        let row = crate::experiment::row(&kind.name).expect("an experiment block has a row");
        let (large_key, fine_key) = (row.large, row.fine);
        for s in &def.settings {
            if registry::block(&kind.name)
                .and_then(|b| b.key(&s.key.name))
                .map(|k| k.kind)
                == Some(Kind::Particle)
            {
                reference(d, path, s, "particle", particle_names);
            }
        }
        let as_name = |s: Option<&Setting>| match s.map(|s| &s.value.kind) {
            Some(ExprKind::Name(n)) if particle_names.contains(n) => Some(n.clone()),
            _ => None,
        };
        c.prog.fine = as_name(def.get(fine_key));
        c.prog.large = large_key.and_then(|k| as_name(def.get(k)));
        if row.bed {
            match &c.bed {
                None => d.error_with(
                    path,
                    kind.span.clone(),
                    format!("`{}` needs a `bed {{ … }}` block", kind.name),
                    vec![],
                ),
                Some(bed) => {
                    if let Some(s) = bed.get("particle") {
                        reference(d, path, s, "particle", particle_names);
                    }
                    c.prog.large = as_name(bed.get("particle")).or_else(|| {
                        let others: Vec<&String> = particle_names
                            .iter()
                            .filter(|n| Some(*n) != c.prog.fine.as_ref())
                            .collect();
                        (others.len() == 1 && bed.get("particle").is_none())
                            .then(|| others[0].clone())
                    });
                    check_bed(d, path, dir, bed, &mut c.bed_file, c.prog.large.is_some());
                }
            }
        } else if let Some(bed) = &c.bed {
            d.error(
                path,
                bed.span.clone(),
                format!(
                    "a `bed` is used only by {}, not by `{}`",
                    crate::experiment::ROWS
                        .iter()
                        .filter(|r| r.bed)
                        .map(|r| format!("`{}`", r.block.keyword))
                        .collect::<Vec<_>>()
                        .join(", "),
                    kind.name
                ),
            );
        }
        c.experiment = Some((kind.name.clone(), def));
    }
}

/// The contact blocks name declared particles, each pair once, and one connects the
/// experiment's large and fine particles.
fn contact_blocks(
    contacts: &[BlockDef],
    path: &Path,
    particle_names: &[String],
    c: &mut Checked,
    d: &mut Diagnostics,
) {
    for (i, ct) in contacts.iter().enumerate() {
        for n in &ct.names {
            if !particle_names.contains(&n.name) {
                let hints = did_you_mean(&n.name, particle_names.iter().map(String::as_str))
                    .into_iter()
                    .collect();
                d.error_with(
                    path,
                    n.span.clone(),
                    format!("unknown particle `{}`", n.name),
                    hints,
                );
            }
        }
        let key = |b: &BlockDef| {
            let mut v = [b.names[0].name.clone(), b.names[1].name.clone()];
            v.sort();
            v
        };
        if let Some(prev) = contacts[..i].iter().find(|p| key(p) == key(ct)) {
            d.error_with(
                path,
                ct.names[0].span.start..ct.names[1].span.end,
                format!(
                    "duplicate contact `{} {}`",
                    ct.names[0].name, ct.names[1].name
                ),
                vec![format!(
                    "first defined on line {}",
                    line_of(d, path, prev.span.start)
                )],
            );
        }
    }
    if let (Some(l), Some(f)) = (&c.prog.large, &c.prog.fine) {
        let connects = |b: &&BlockDef| {
            let (a, b2) = (&b.names[0].name, &b.names[1].name);
            (a == l && b2 == f) || (a == f && b2 == l)
        };
        match contacts.iter().find(connects) {
            Some(ct) => {
                if let (Some(tw), None) = (ct.get("twisting"), ct.get("tangential")) {
                    d.push(
                        crate::diag::Severity::Warning,
                        path,
                        tw.key.span.clone(),
                        "`twisting` has no effect without `tangential`: the twisting torque is capped by the sliding friction, so it is dropped",
                        vec!["add `tangential = mindlin(friction = …)`, or remove `twisting`".into()],
                    );
                }
                c.contact = Some(ct.clone());
            }
            None => {
                let span = c.experiment.as_ref().map_or(0..0, |(_, e)| e.span.clone());
                d.error_with(
                    path,
                    span.start..span.start + c.experiment.as_ref().map_or(0, |(k, _)| k.len()),
                    format!("no `contact` block connects `{f}` and `{l}`"),
                    vec![format!("add `contact {f} {l} {{ normal = … }}`")],
                );
            }
        }
    }
}

/// Each measurement once, known, of the file's experiment, with its own parameters.
fn measures(path: &Path, c: &Checked, d: &mut Diagnostics) {
    let experiment = c.experiment.as_ref().map(|(k, _)| k.clone());
    let mut seen: Vec<&Ident> = Vec::new();
    for (name, body) in &c.measures {
        if let Some(prev) = seen.iter().find(|p| p.name == name.name) {
            duplicate(d, path, name, "measure", prev, "");
            continue;
        }
        seen.push(name);
        let Some(spec) = registry::measure(&name.name) else {
            let hints = did_you_mean(&name.name, registry::MEASURES.iter().map(|m| m.name))
                .into_iter()
                .collect();
            d.error_with(
                path,
                name.span.clone(),
                format!("unknown measure `{}`", name.name),
                hints,
            );
            continue;
        };
        if let Some(e) = &experiment
            && spec.experiment != e
        {
            d.error(
                path,
                name.span.clone(),
                format!(
                    "measure `{}` belongs to the `{}` experiment, not `{e}`",
                    name.name, spec.experiment
                ),
            );
        }
        param_keys(
            d,
            path,
            &format!("measure `{}`", name.name),
            spec.params,
            body,
            name.span.clone(),
        );
    }
}

/// Sweeps: names must be lets, each swept once.
fn sweeps(path: &Path, c: &Checked, d: &mut Diagnostics) {
    let mut swept: Vec<&Ident> = Vec::new();
    for sw in &c.prog.sweeps {
        for n in &sw.names {
            if c.prog.let_index(&n.name).is_none() {
                let hints = did_you_mean(&n.name, c.prog.lets.iter().map(|l| l.name.name.as_str()))
                    .into_iter()
                    .chain([format!("add `let {} = …` first", n.name)])
                    .collect();
                d.error_with(
                    path,
                    n.span.clone(),
                    format!("sweep over `{}`, which no `let` defines", n.name),
                    hints,
                );
            } else if let Some(prev) = swept.iter().find(|p| p.name == n.name) {
                duplicate(d, path, n, "sweep of", prev, "");
            } else {
                swept.push(n);
            }
        }
    }
}

/// Longest scenario `name` (it names a folder).
pub const MAX_NAME_LEN: usize = 100;

/// A scenario name names its report folder `reports/<name>/`: only letters, digits, `-`,
/// `_` and `.`, not starting with `.`, so that it can never point elsewhere.
pub fn plain_file_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("it is empty".into());
    }
    if name.len() > MAX_NAME_LEN {
        return Err(format!("it is longer than {MAX_NAME_LEN} characters"));
    }
    if name.starts_with('.') {
        return Err(format!("`{name}` starts with `.`"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')))
    {
        return Err(format!("`{name}` contains {c:?}"));
    }
    Ok(())
}

fn line_of(d: &Diagnostics, path: &Path, at: usize) -> usize {
    d.sources
        .iter()
        .find(|(f, _)| f == path)
        .map_or(1, |(_, s)| crate::diag::line_column(s, at).0)
}

fn duplicate(
    d: &mut Diagnostics,
    path: &Path,
    name: &Ident,
    what: &str,
    prev: &Ident,
    _extra: &str,
) {
    let line = line_of(d, path, prev.span.start);
    d.error_with(
        path,
        name.span.clone(),
        format!("duplicate {what} `{}`", name.name),
        vec![format!("first defined on line {line}")],
    );
}

/// `s` must be a bare name among `names`.
fn reference(d: &mut Diagnostics, path: &Path, s: &Setting, what: &str, names: &[String]) {
    match &s.value.kind {
        ExprKind::Name(n) if names.contains(n) => {}
        ExprKind::Name(n) => {
            let hints = did_you_mean(n, names.iter().map(String::as_str))
                .into_iter()
                .collect();
            d.error_with(
                path,
                s.value.span.clone(),
                format!("unknown {what} `{n}`"),
                hints,
            );
        }
        _ => d.error(
            path,
            s.value.span.clone(),
            format!("expected the name of a {what} for `{}`", s.key.name),
        ),
    }
}

/// Checks a block's keys: unknown (with did you mean), duplicate, missing required.
fn block_keys(
    d: &mut Diagnostics,
    path: &Path,
    spec: &registry::Block,
    names: &[Ident],
    body: &[Setting],
    span: &Span,
) -> BlockDef {
    let settings = param_keys(
        d,
        path,
        &format!("`{}`", spec.keyword),
        spec.keys,
        body,
        span.start..span.start + spec.keyword.len(),
    );
    BlockDef {
        names: names.to_vec(),
        span: span.clone(),
        settings,
    }
}

fn param_keys(
    d: &mut Diagnostics,
    path: &Path,
    what: &str,
    keys: &[registry::Key],
    body: &[Setting],
    head: Span,
) -> Vec<Setting> {
    let mut out: Vec<Setting> = Vec::new();
    // Required keys that an unknown key probably misspells: not reported missing as well.
    let mut misspelt: Vec<&str> = Vec::new();
    for s in body {
        if !keys.iter().any(|k| k.name == s.key.name) {
            if let Some(k) = keys
                .iter()
                .min_by_key(|k| strsim::levenshtein(&s.key.name, k.name))
                && did_you_mean(&s.key.name, [k.name]).is_some()
            {
                misspelt.push(k.name);
            }
            let hints = did_you_mean(&s.key.name, keys.iter().map(|k| k.name))
                .into_iter()
                .collect();
            d.error_with(
                path,
                s.key.span.clone(),
                format!("unknown key `{}` in {what}", s.key.name),
                hints,
            );
        } else if let Some(prev) = out.iter().find(|p| p.key.name == s.key.name) {
            duplicate(d, path, &s.key, "key", &prev.key, "");
        } else {
            out.push(s.clone());
        }
    }
    for k in keys
        .iter()
        .filter(|k| k.required && !misspelt.contains(&k.name))
    {
        if !out.iter().any(|s| s.key.name == k.name) {
            d.error_with(
                path,
                head.clone(),
                format!("{what} is missing the required key `{}`", k.name),
                vec![format!("`{}` is {}", k.name, k.kind.describe())],
            );
        }
    }
    out
}

fn check_bed(
    d: &mut Diagnostics,
    path: &Path,
    dir: &Path,
    bed: &BlockDef,
    file: &mut Option<(PathBuf, String)>,
    has_particle: bool,
) {
    let head = bed.span.start..bed.span.start + 3;
    match (bed.get("from"), bed.get("solid_fraction")) {
        (Some(from), sf) => {
            if let Some(sf) = sf {
                d.error(
                    path,
                    sf.key.span.clone(),
                    "`solid_fraction` is for a generated bed; a bed read `from` a file has its own",
                );
            }
            if let ExprKind::Str(f) = &from.value.kind {
                let p = dir.join(f);
                match crate::bed::import::read_capped(&p) {
                    Ok(bytes) => *file = Some((p, blake3::hash(&bytes).to_hex().to_string())),
                    Err(e) => d.error(
                        path,
                        from.value.span.clone(),
                        format!("cannot read bed file `{}`: {e}", p.display()),
                    ),
                }
            } else {
                d.error(
                    path,
                    from.value.span.clone(),
                    "expected a string (a file path) for `from`",
                );
            }
        }
        (None, None) => d.error_with(
            path,
            head.clone(),
            "`bed` needs `solid_fraction` (to generate a packing) or `from` (to read one)",
            vec![],
        ),
        (None, Some(_)) => {
            if bed.get("particle").is_none() {
                d.error(
                    path,
                    head.clone(),
                    "`bed` is missing the required key `particle`",
                );
            }
        }
    }
    if !has_particle && bed.get("particle").is_none() && bed.get("from").is_some() {
        d.error(
            path,
            head,
            "`bed` needs `particle = NAME`: more than one particle could be the bed's",
        );
    }
}
