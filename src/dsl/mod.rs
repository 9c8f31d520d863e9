//! The scenario language, in order: parse ([`parse`], pest → [`syntax`]) → check the
//! structure once ([`structure`]) → build every sweep point ([`points`]: [`sweep`] expands
//! the sweeps, [`eval`] evaluates with dimensional analysis, [`reader`] reads keys by their
//! registry kind, [`point_checks`] checks what `run` would fail on) → [`Scenario`].
//! Keys, models and measurements, with their defaults and constructors, come from one
//! [`registry`]; [`defaults`] builds a measurement from its defaults alone.

mod arith;
mod call;
pub mod defaults;
pub mod eval;
pub mod parse;
mod point_checks;
pub mod points;
pub mod program;
mod reader;
pub mod registry;
mod reserved;
pub mod structure;
pub mod sweep;
pub mod syntax;
pub mod value;

use crate::diag::{Diagnostics, did_you_mean};
use crate::scene::Scenario;
use std::path::{Path, PathBuf};

/// The embedded default scenario (`percolate run` without a file).
pub const QUICKSTART: &str = include_str!("../../scenarios/quickstart.scn");

/// Reads and checks a scenario file. `overrides` are `--set NAME=VALUE` strings.
pub fn load_file(path: &Path, overrides: &[String]) -> Result<Scenario, Diagnostics> {
    // Refused before reading (a multi-gigabyte file would be read whole otherwise).
    if let Ok(meta) = std::fs::metadata(path)
        && meta.len() > parse::MAX_SOURCE_BYTES as u64
    {
        let mut d = Diagnostics::new();
        d.add_source(path, "");
        d.error(
            path,
            0..0,
            format!(
                "the scenario is {} bytes, more than the limit of {} MiB; generate long lists with `linspace`/`logspace` instead of writing them out",
                meta.len(),
                parse::MAX_SOURCE_BYTES >> 20
            ),
        );
        return Err(d);
    }
    // Read at most one byte past the limit: a device or a file growing while read
    // (`/dev/zero`) is refused after 4 MiB instead of filling memory.
    let mut bytes = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| {
        use std::io::Read;
        f.take(parse::MAX_SOURCE_BYTES as u64 + 1)
            .read_to_end(&mut bytes)
    });
    let error = |span: std::ops::Range<usize>, source: &str, message: String| {
        let mut d = Diagnostics::new();
        d.add_source(path, source);
        d.error(path, span, message);
        Err(d)
    };
    if let Err(e) = read {
        return error(0..0, "", format!("cannot read scenario: {e}"));
    }
    if bytes.len() > parse::MAX_SOURCE_BYTES {
        return error(
            0..0,
            "",
            format!(
                "the scenario is more than the limit of {} MiB; generate long lists with \
                 `linspace`/`logspace` instead of writing them out",
                parse::MAX_SOURCE_BYTES >> 20
            ),
        );
    }
    match String::from_utf8(bytes) {
        Ok(source) => load_source(path, &source, overrides),
        Err(e) => {
            // Located at the first byte that is not UTF-8 (the valid text before it is shown).
            let at = e.utf8_error().valid_up_to();
            let valid = String::from_utf8_lossy(&e.as_bytes()[..at]).into_owned();
            let byte = e.as_bytes()[at];
            error(
                at..at,
                &valid,
                format!(
                    "byte 0x{byte:02x} is not UTF-8: save the scenario as UTF-8 (a Latin-1 \
                     `é` or `µ` is the usual cause)"
                ),
            )
        }
    }
}

/// Stack of the thread that checks a scenario: parsing and evaluation recurse once per
/// nesting level, bounded by [`parse::MAX_NESTING`], [`parse::MAX_EXPRESSION_DEPTH`] and
/// [`eval::MAX_EVAL_DEPTH`]; this stack holds the deepest input those bounds allow with a wide
/// margin, on any caller's thread (a rayon worker has 2 MiB). Reserved, not committed.
pub const CHECK_STACK_BYTES: usize = 256 << 20;

/// Checks scenario text read from `path` (which names it in diagnostics and resolves
/// relative paths such as a bed's `from`). Warnings (a declared part that has no effect)
/// are returned in [`Scenario::warnings`].
pub fn load_source(
    path: &Path,
    source: &str,
    overrides: &[String],
) -> Result<Scenario, Diagnostics> {
    std::thread::scope(|scope| {
        let checker = std::thread::Builder::new()
            .name("percolate-check".into())
            .stack_size(CHECK_STACK_BYTES)
            .spawn_scoped(scope, || load_source_here(path, source, overrides));
        match checker {
            Ok(handle) => handle
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            // No thread to be had: check on this one (the bounds still hold at 8 MiB).
            Err(_) => load_source_here(path, source, overrides),
        }
    })
}

fn load_source_here(
    path: &Path,
    source: &str,
    overrides: &[String],
) -> Result<Scenario, Diagnostics> {
    let mut d = Diagnostics::new();
    d.add_source(path, source);
    let file = match parse::parse_file(source) {
        Ok(f) => f,
        Err(e) => {
            d.error(path, e.span, e.message);
            return Err(d);
        }
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut checked = structure::structure(&file, path, dir, &mut d);
    apply_overrides(&mut checked.prog, overrides, &mut d);
    // Values are checked even after structural errors, so that one run reports everything;
    // whatever is missing or misnamed evaluates to nothing, silently.
    let points = points::points(&checked, &mut d);
    d.normalize();
    if d.has_errors() {
        return Err(d);
    }
    let prog = &checked.prog;
    // `replicates = N > 1` added the replicate variable to every point.
    let replicated = points.first().is_some_and(|p| {
        p.variables
            .iter()
            .any(|v| v.name == points::REPLICATE && v.swept)
    }) && !prog.lets.iter().any(|l| l.name.name == points::REPLICATE);
    let warnings = d
        .items
        .iter()
        .filter(|w| w.severity == crate::diag::Severity::Warning)
        .map(|w| w.one_line())
        .collect();
    Ok(Scenario {
        warnings,
        name: checked.name.clone().unwrap_or_default(),
        path: path.to_path_buf(),
        source: source.to_string(),
        seed: points.first().map_or(0, |p| p.seed),
        swept: prog
            .sweeps
            .iter()
            .flat_map(|s| s.names.iter().map(|n| n.name.clone()))
            .chain(replicated.then(|| points::REPLICATE.to_string()))
            .collect(),
        lets: prog
            .lets
            .iter()
            .map(|l| l.name.name.clone())
            .chain(replicated.then(|| points::REPLICATE.to_string()))
            .collect(),
        points,
    })
}

/// `--set NAME=VALUE`: VALUE, an expression, replaces the `let`'s value. Overriding a swept
/// variable fixes it (its sweep is dropped); one in a zipped sweep cannot be overridden.
fn apply_overrides(prog: &mut program::Program, overrides: &[String], d: &mut Diagnostics) {
    for (i, o) in overrides.iter().enumerate() {
        let file = PathBuf::from(format!("--set #{}", i + 1));
        d.add_source(&file, o);
        let Some((name, value)) = o.split_once('=') else {
            d.error_with(
                &file,
                0..o.len(),
                format!("`--set {o}` is not NAME=VALUE"),
                vec!["e.g. `--set Bo=4`".into()],
            );
            continue;
        };
        let name_span = (name.len() - name.trim_start().len())..name.trim_end().len();
        let name = name.trim();
        let Some(li) = prog.let_index(name) else {
            let hints = did_you_mean(name, prog.lets.iter().map(|l| l.name.name.as_str()))
                .into_iter()
                .collect();
            d.error_with(
                &file,
                name_span,
                format!("`--set` of `{name}`, which no `let` defines"),
                hints,
            );
            continue;
        };
        let offset = name.len() + (o.len() - o.trim_start().len()) + 1;
        let offset = o.find('=').map_or(offset, |p| p + 1);
        match parse::parse_expr(value) {
            Ok(mut e) => {
                shift(&mut e, offset);
                if let Some(si) = prog
                    .sweeps
                    .iter()
                    .position(|s| s.names.iter().any(|n| n.name == name))
                {
                    if prog.sweeps[si].zipped {
                        d.error(
                            &file,
                            name_span,
                            format!("`{name}` is part of a zipped sweep and cannot be set alone"),
                        );
                        continue;
                    }
                    prog.sweeps.remove(si);
                }
                prog.files.push(file);
                let def = &mut prog.lets[li];
                def.value = e;
                def.file = prog.files.len() - 1;
            }
            Err(e) => d.error(&file, e.span.start + offset..e.span.end + offset, e.message),
        }
    }
}

/// Moves every span of `e` by `by` bytes (an override's value sits after `NAME=`).
fn shift(e: &mut syntax::Expr, by: usize) {
    use syntax::ExprKind::*;
    e.span = e.span.start + by..e.span.end + by;
    match &mut e.kind {
        List(v) | Tuple(v) => v.iter_mut().for_each(|x| shift(x, by)),
        Call { callee, args } => {
            callee.span = callee.span.start + by..callee.span.end + by;
            for a in args {
                if let Some(n) = &mut a.name {
                    n.span = n.span.start + by..n.span.end + by;
                }
                shift(&mut a.value, by);
            }
        }
        Neg(x) => shift(x, by),
        Binary { lhs, rhs, .. } => {
            shift(lhs, by);
            shift(rhs, by);
        }
        Number(_) | Str(_) | Name(_) => {}
    }
}

/// Line and column (1-based) of the first setting, argument or measure in `source` named by
/// `keys`, tried in order: where a refusal that depends on the whole run (its memory or work
/// estimate) points the user to the input that drives it. Line 1, column 1 if none is
/// written (the value is a default) or the text does not parse.
pub fn locate_key(source: &str, keys: &[&str]) -> (usize, usize) {
    use syntax::{ExprKind, Item};
    let Ok(file) = parse::parse_file(source) else {
        return (1, 1);
    };
    let mut found: Vec<(&str, usize)> = Vec::new();
    fn expr<'a>(e: &'a syntax::Expr, found: &mut Vec<(&'a str, usize)>) {
        match &e.kind {
            ExprKind::Call { args, .. } => {
                for a in args {
                    if let Some(n) = &a.name {
                        found.push((&n.name, n.span.start));
                    }
                    expr(&a.value, found);
                }
            }
            ExprKind::List(items) | ExprKind::Tuple(items) => {
                items.iter().for_each(|i| expr(i, found))
            }
            ExprKind::Neg(inner) => expr(inner, found),
            ExprKind::Binary { lhs, rhs, .. } => {
                expr(lhs, found);
                expr(rhs, found);
            }
            _ => {}
        }
    }
    fn settings<'a>(body: &'a [syntax::Setting], found: &mut Vec<(&'a str, usize)>) {
        for s in body {
            found.push((&s.key.name, s.key.span.start));
        }
        for s in body {
            expr(&s.value, found);
        }
    }
    for item in &file.items {
        match item {
            Item::Setting(s) => settings(std::slice::from_ref(s), &mut found),
            Item::Block { body, .. } => settings(body, &mut found),
            Item::Measure { name, body, .. } => {
                found.push((&name.name, name.span.start));
                settings(body.as_deref().unwrap_or(&[]), &mut found);
            }
            Item::Let { .. } | Item::Sweep { .. } => {}
        }
    }
    keys.iter()
        .find_map(|k| found.iter().find(|(name, _)| name == k))
        .map_or((1, 1), |&(_, at)| crate::diag::line_column(source, at))
}
