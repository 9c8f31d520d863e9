//! The module graph keeps the pipeline's layering: reads every `src/**/*.rs`,
//! extracts its `crate::…`, `super::…` and `self::…` paths (use trees included, comments
//! and strings left out), and checks
//!
//! * the top-level graph: no cycle, and every import in [`ALLOWED`] (the intended layering,
//!   printed when it fails);
//! * inside every module folder, at every depth, the graph of its child modules: no cycle
//!   (a child's use of its parent's own items is not an edge; a name the parent re-exports
//!   from a child counts as that child).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Who may import whom at the top level: a module imports only what its row lists. The
/// order is the pipeline's, leaves first; `bench` and `cli` sit on top.
const ALLOWED: &[(&str, &[&str])] = &[
    // The sheared bed reports its own CPU time (`cpu`).
    ("bed", &["cpu"]),
    ("cpu", &[]),
    ("diag", &[]),
    // Markdown cells show control characters escaped as the terminal does (`diag`).
    ("tables", &["diag"]),
    ("units", &[]),
    ("scene", &[]),
    // What the language accepts (key kinds, ranges, rows), as plain data: the checker reads
    // the rows that the measurements and the contact models declare in their own files; a
    // model's row builds the scene's spec.
    ("spec", &["scene", "units"]),
    // A contact model's file declares its row in the language (`spec`).
    ("physics", &["scene", "spec", "units"]),
    ("engine", &["bed", "physics", "scene"]),
    // A measurement declares its row in the language (`spec`, with its keys' dimensions).
    (
        "measure",
        &[
            "bed", "engine", "physics", "scene", "spec", "tables", "units",
        ],
    ),
    // An experiment's file declares its block (`spec`) and checks its scene (the pair's start
    // is physics).
    ("experiment", &["physics", "scene", "spec", "units"]),
    (
        // `let` names that would collide with output columns are read from the schema and
        // from the measurements' own summary lists. The checker knows no engine: the limits
        // it shares with it (stable time step, grid margin, the pair's start) are physics.
        "dsl",
        &[
            "bed",
            "diag",
            "experiment",
            "measure",
            "physics",
            "scene",
            "spec",
            "tables",
            "units",
        ],
    ),
    // Progress and warning lines reach the terminal through its escaper (`diag`).
    (
        "pipeline",
        &[
            "bed", "diag", "dsl", "engine", "measure", "physics", "scene", "tables",
        ],
    ),
    // A measurement's report section reads the table schema its measurement file declares
    // (`measure::residence::schema`): one file per measurement (docs/extending.md, "Adding a measurement").
    (
        "report",
        &["measure", "physics", "pipeline", "scene", "tables"],
    ),
    // The study's report reads published tables, and, like a run's report, the laws' exact
    // values from the scene (a force law's ends, the parameter table: `physics`) and the
    // estimators its measurements define (`measure::trap_depth::truncated_lambda`).
    (
        "paper",
        &[
            "measure", "physics", "pipeline", "report", "scene", "tables",
        ],
    ),
    // The benchmark publishes its output folder as a unit, as a run does
    // (`pipeline::publish`).
    (
        "bench",
        &[
            "bed", "cpu", "dsl", "engine", "measure", "physics", "pipeline", "report", "scene",
            "tables",
        ],
    ),
    // Input decks for other codes are written from the checked scene: the contact constants
    // and the pair's start (`physics`), the pair outcome's thresholds, the bed and the release
    // points (`engine`, `bed`), the fine states a LAMMPS run is read back into (`tables`), and
    // the source spans of a refused scene (`dsl`'s parser, rendered by `diag`).
    (
        "export",
        &["bed", "diag", "dsl", "engine", "physics", "scene", "tables"],
    ),
    (
        "cli",
        &[
            "bench", "diag", "dsl", "export", "paper", "pipeline", "report", "scene", "tables",
        ],
    ),
];

/// Child-module cycles that exist today, each named with its reason; the test fails when one
/// of them is gone too, so that the exception is removed with it.
const KNOWN_CYCLES: &[(&str, &str, &str)] = &[];

/// One module of the crate: its path below the crate root and its source.
struct Module {
    path: Vec<String>,
    file: String,
    /// The source with comments, strings and char literals blanked (line breaks kept).
    code: String,
}

/// `src/a/b.rs` and `src/a/b/mod.rs` → `[a, b]`; `lib.rs` → `[]`; `main.rs` is another crate.
fn module_path(rel: &Path) -> Option<Vec<String>> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop()?;
    let stem = last.strip_suffix(".rs")?;
    if parts.is_empty() && stem == "main" {
        return None;
    }
    if !(parts.is_empty() && stem == "lib") && stem != "mod" {
        parts.push(stem.to_string());
    }
    Some(parts)
}

fn read_modules(src: &Path) -> Vec<Module> {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("read src folder") {
            let path = entry.expect("folder entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(src, &mut files);
    files.sort();
    files
        .into_iter()
        .filter_map(|f| {
            let rel = f.strip_prefix(src).expect("below src");
            let path = module_path(rel)?;
            let text = std::fs::read_to_string(&f).expect("read source");
            Some(Module {
                path,
                file: format!("src/{}", rel.display()),
                code: strip(&text),
            })
        })
        .collect()
}

/// Blanks comments (nested block comments too), string literals (raw ones too) and char
/// literals, keeping line breaks so that line numbers stay true. Lifetimes are kept.
fn strip(s: &str) -> String {
    let c: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    let mut i = 0;
    while i < c.len() {
        let at = |k: usize| c.get(k).copied().unwrap_or('\0');
        let ident_before = i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
        if at(i) == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if at(i) == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if at(i) == '/' && at(i + 1) == '*' {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if at(i) == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
        } else if !ident_before && at(i) == 'r' && (at(i + 1) == '"' || at(i + 1) == '#') {
            // Raw string r#"…"#: find the hashes, then the closing quote with as many.
            let mut k = i + 1;
            while at(k) == '#' {
                k += 1;
            }
            if at(k) != '"' {
                out.push(c[i]);
                i += 1;
                continue;
            }
            let hashes = k - i - 1;
            k += 1;
            while k < c.len() && !(c[k] == '"' && (1..=hashes).all(|h| at(k + h) == '#')) {
                k += 1;
            }
            for &ch in &c[i..(k + 1 + hashes).min(c.len())] {
                blank(&mut out, ch);
            }
            i = k + 1 + hashes;
        } else if at(i) == '"' {
            blank(&mut out, '"');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    blank(&mut out, c[i]);
                    i += 1;
                }
                if i < c.len() {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
            blank(&mut out, '"');
            i += 1;
        } else if at(i) == '\'' {
            // A char literal ('x', '\n', '\u{..}'); otherwise a lifetime, kept.
            let end = if at(i + 1) == '\\' {
                (i + 2..c.len().min(i + 12)).find(|&k| c[k] == '\'')
            } else {
                (at(i + 2) == '\'').then_some(i + 2)
            };
            match end {
                Some(e) => {
                    for &ch in &c[i..=e] {
                        blank(&mut out, ch);
                    }
                    i = e + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// A leaf path of a use tree and the local name it binds, if renamed.
type UseLeaf = (Vec<String>, Option<String>);

/// A referenced path, the line it is on, and its alias.
type Reference = (Vec<String>, usize, Option<String>);

/// Parses the use tree (or plain path) at `s[i..]`: `a::b::{c, d::{e as f}, *}` → the leaf
/// paths `[a,b,c]`, `[a,b,d,e]`, `[a,b]`, with the local name each binds (`f` for `e as f`).
fn use_tree(s: &[char], mut i: usize) -> (Vec<UseLeaf>, usize) {
    let skip = |mut i: usize| {
        while i < s.len() && s[i].is_whitespace() {
            i += 1;
        }
        i
    };
    i = skip(i);
    if s.get(i) == Some(&'{') {
        let mut all = Vec::new();
        i += 1;
        loop {
            i = skip(i);
            match s.get(i) {
                None => return (all, i),
                Some('}') => return (all, i + 1),
                Some(',') => i += 1,
                _ => {
                    let before = i;
                    let (mut sub, next) = use_tree(s, i);
                    all.append(&mut sub);
                    // Anything unparsable: step over it rather than loop.
                    i = if next == before { next + 1 } else { next };
                }
            }
        }
    }
    if s.get(i) == Some(&'*') {
        return (vec![(Vec::new(), None)], i + 1);
    }
    let start = i;
    while i < s.len() && is_ident(s[i]) {
        i += 1;
    }
    if i == start {
        return (vec![(Vec::new(), None)], i);
    }
    let name: String = s[start..i].iter().collect();
    let j = skip(i);
    if s.get(j) == Some(&':') && s.get(j + 1) == Some(&':') {
        let (sub, next) = use_tree(s, j + 2);
        let paths = sub
            .into_iter()
            .map(|(mut p, alias)| {
                p.insert(0, name.clone());
                (p, alias)
            })
            .collect();
        return (paths, next);
    }
    // `name as alias`
    let word: String = s[j..].iter().take_while(|c| is_ident(**c)).collect();
    if j > i && word == "as" {
        let a0 = skip(j + 2);
        let alias: String = s[a0..].iter().take_while(|c| is_ident(**c)).collect();
        let end = a0 + alias.chars().count();
        return (vec![(vec![name], Some(alias))], end);
    }
    (vec![(vec![name], None)], i)
}

/// Every path of `module` that starts at `crate::`, `super::` or `self::`, made absolute
/// (below the crate root), with the line it is on and the local name it binds.
fn references(module: &Module) -> Vec<(Vec<String>, usize, Option<String>)> {
    let s: Vec<char> = module.code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let word_start = i;
        if !is_ident(s[i]) {
            i += 1;
            continue;
        }
        while i < s.len() && is_ident(s[i]) {
            i += 1;
        }
        let word: String = s[word_start..i].iter().collect();
        let before = word_start.checked_sub(1).map(|k| s[k]);
        // `$crate::` is a macro's own path; `x::crate` cannot occur.
        if !matches!(word.as_str(), "crate" | "super" | "self")
            || before == Some('$')
            || before == Some(':')
        {
            continue;
        }
        let mut j = i;
        while j < s.len() && s[j].is_whitespace() {
            j += 1;
        }
        if !(s.get(j) == Some(&':') && s.get(j + 1) == Some(&':')) {
            continue;
        }
        let line = s[..word_start].iter().filter(|c| **c == '\n').count() + 1;
        let (tree, next) = use_tree(&s, word_start);
        for (path, alias) in tree {
            if let Some(abs) = absolute(&module.path, &path) {
                out.push((abs, line, alias));
            }
        }
        i = next.max(i);
    }
    out
}

/// `path` (starting with `crate`, `super` or `self`) as seen from module `me`, made absolute.
fn absolute(me: &[String], path: &[String]) -> Option<Vec<String>> {
    let (first, rest) = path.split_first()?;
    let mut base: Vec<String> = match first.as_str() {
        "crate" => Vec::new(),
        "self" => me.to_vec(),
        "super" => me[..me.len().checked_sub(1)?].to_vec(),
        _ => return None,
    };
    let mut rest = rest;
    while let Some((head, tail)) = rest.split_first() {
        match head.as_str() {
            "super" => {
                base.pop()?;
            }
            "self" => {}
            _ => break,
        }
        rest = tail;
    }
    base.extend(rest.iter().filter(|p| *p != "self").cloned());
    Some(base)
}

/// The module graph: for each folder module (at every depth), the edges between its
/// children, each child named by its path.
struct Graph {
    /// parent → (child → {child it uses, with the first place}).
    levels: BTreeMap<Vec<String>, BTreeMap<String, BTreeMap<String, String>>>,
}

fn graph(modules: &[Module]) -> Graph {
    let known: BTreeSet<Vec<String>> = modules.iter().map(|m| m.path.clone()).collect();
    // Names a module binds with `use child::…::Name` (or `self::`/`crate::` to its own
    // child): a sibling's `super::Name` means that child.
    let mut reexports: BTreeMap<(Vec<String>, String), String> = BTreeMap::new();
    let refs: Vec<Vec<Reference>> = modules.iter().map(references).collect();
    for (m, rs) in modules.iter().zip(&refs) {
        for (p, _, alias) in rs {
            let n = m.path.len();
            if p.len() > n + 1 && p[..n] == m.path[..] && known.contains(&p[..=n]) {
                let local = alias.clone().unwrap_or_else(|| p.last().cloned().unwrap());
                reexports.insert((m.path.clone(), local), p[n].clone());
            }
        }
    }
    // Plain `use child::Name` in a folder module (a 2018 relative path) re-exports too.
    for m in modules {
        let s: Vec<char> = m.code.chars().collect();
        let text = m.code.as_str();
        let mut from = 0;
        while let Some(k) = text[from..].find("use ") {
            let at = from + k;
            from = at + 4;
            let ci = text[..at].chars().count();
            if ci > 0 && is_ident(s[ci - 1]) {
                continue;
            }
            let (tree, _) = use_tree(&s, ci + 4);
            for (p, alias) in tree {
                let mut child = m.path.clone();
                child.push(p.first().cloned().unwrap_or_default());
                if p.len() >= 2 && known.contains(&child) {
                    let local = alias.unwrap_or_else(|| p.last().cloned().unwrap());
                    reexports.insert((m.path.clone(), local), p[0].clone());
                }
            }
        }
    }
    let mut levels: BTreeMap<Vec<String>, BTreeMap<String, BTreeMap<String, String>>> =
        BTreeMap::new();
    for (m, rs) in modules.iter().zip(&refs) {
        for (p, line, _) in rs {
            let common = m.path.iter().zip(p).take_while(|(a, b)| a == b).count();
            if common >= m.path.len() {
                continue; // into itself or its own children
            }
            let parent = m.path[..common].to_vec();
            let from = m.path[common].clone();
            let Some(next) = p.get(common) else {
                continue; // the parent itself
            };
            let mut child = parent.clone();
            child.push(next.clone());
            let to = if known.contains(&child) {
                next.clone()
            } else if let Some(c) = reexports.get(&(parent.clone(), next.clone())) {
                c.clone()
            } else {
                continue; // an item of the parent itself
            };
            if to != from {
                levels
                    .entry(parent)
                    .or_default()
                    .entry(from)
                    .or_default()
                    .entry(to)
                    .or_insert_with(|| format!("{}:{line}: {}", m.file, p.join("::")));
            }
        }
    }
    Graph { levels }
}

/// The strongly connected components with more than one member (Tarjan), sorted.
fn cycles(edges: &BTreeMap<String, BTreeMap<String, String>>) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&String> = edges
        .keys()
        .chain(edges.values().flat_map(|t| t.keys()))
        .collect();
    let nodes: Vec<&String> = nodes.into_iter().collect();
    let index_of: BTreeMap<&String, usize> =
        nodes.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    let succ: Vec<Vec<usize>> = nodes
        .iter()
        .map(|n| {
            edges
                .get(*n)
                .map(|t| t.keys().map(|k| index_of[k]).collect())
                .unwrap_or_default()
        })
        .collect();
    struct State {
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        found: Vec<Vec<usize>>,
    }
    fn visit(v: usize, succ: &[Vec<usize>], st: &mut State) {
        st.index[v] = Some(st.next);
        st.low[v] = st.next;
        st.next += 1;
        st.stack.push(v);
        st.on_stack[v] = true;
        for &w in &succ[v] {
            match st.index[w] {
                None => {
                    visit(w, succ, st);
                    st.low[v] = st.low[v].min(st.low[w]);
                }
                Some(iw) if st.on_stack[w] => st.low[v] = st.low[v].min(iw),
                _ => {}
            }
        }
        if Some(st.low[v]) == st.index[v] {
            let mut component = Vec::new();
            loop {
                let w = st.stack.pop().expect("on the stack");
                st.on_stack[w] = false;
                component.push(w);
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                st.found.push(component);
            }
        }
    }
    let n = nodes.len();
    let mut st = State {
        index: vec![None; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next: 0,
        found: Vec::new(),
    };
    for v in 0..n {
        if st.index[v].is_none() {
            visit(v, &succ, &mut st);
        }
    }
    let mut out: Vec<Vec<String>> = st
        .found
        .into_iter()
        .map(|c| {
            let mut names: Vec<String> = c.into_iter().map(|i| nodes[i].clone()).collect();
            names.sort();
            names
        })
        .collect();
    out.sort();
    out
}

/// The edges inside one cycle, with where each is made: what to cut.
fn describe(edges: &BTreeMap<String, BTreeMap<String, String>>, cycle: &[String]) -> String {
    let mut s = String::new();
    for a in cycle {
        for (b, at) in edges.get(a).into_iter().flatten() {
            if cycle.contains(b) {
                s += &format!("      {a} → {b}  ({at})\n");
            }
        }
    }
    s
}

fn crate_graph() -> Graph {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let modules = read_modules(&src);
    assert!(
        modules.len() > 50,
        "found only {} modules under {}",
        modules.len(),
        src.display()
    );
    graph(&modules)
}

#[test]
fn top_level_modules_follow_the_layering() {
    let g = crate_graph();
    let top = g.levels.get(&Vec::new()).cloned().unwrap_or_default();
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let mut problems = Vec::new();
    for (from, targets) in &top {
        let Some(ok) = allowed.get(from.as_str()) else {
            problems.push(format!("  `{from}` is not in the layering table"));
            continue;
        };
        for (to, at) in targets {
            if !ok.contains(&to.as_str()) {
                problems.push(format!("  {from} → {to} is not allowed ({at})"));
            }
        }
    }
    for c in cycles(&top) {
        problems.push(format!(
            "  cycle {}:\n{}",
            c.join(" ↔ "),
            describe(&top, &c)
        ));
    }
    let table: String = ALLOWED
        .iter()
        .map(|(m, to)| format!("  {m} → {}\n", to.join(", ")))
        .collect();
    let actual: String = top
        .iter()
        .map(|(m, to)| {
            let to: Vec<&str> = to.keys().map(String::as_str).collect();
            format!("  {m} → {}\n", to.join(", "))
        })
        .collect();
    assert!(
        problems.is_empty(),
        "the top-level module graph breaks the layering:\n{}\n\nallowed:\n{table}\nactual:\n{actual}",
        problems.join("\n")
    );
    // Every module of the crate has its row, so a new one must be placed on purpose.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for m in read_modules(&src) {
        if let Some(first) = m.path.first() {
            assert!(
                allowed.contains_key(first.as_str()),
                "module `{first}` ({}) has no row in ALLOWED",
                m.file
            );
        }
    }
}

#[test]
fn child_modules_have_no_cycles() {
    let g = crate_graph();
    let mut problems = Vec::new();
    let mut seen_known = BTreeSet::new();
    for (parent, edges) in &g.levels {
        if parent.is_empty() {
            continue; // the top level has its own test
        }
        let name = parent.join("::");
        for c in cycles(edges) {
            let label = c.join(" ↔ ");
            if KNOWN_CYCLES
                .iter()
                .any(|(p, l, _)| *p == name && *l == label)
            {
                seen_known.insert((name.clone(), label));
                continue;
            }
            problems.push(format!(
                "  in `{name}`: cycle {label}:\n{}",
                describe(edges, &c)
            ));
        }
    }
    for (p, l, why) in KNOWN_CYCLES {
        if !seen_known.contains(&(p.to_string(), l.to_string())) {
            problems.push(format!(
                "  the known cycle {l} in `{p}` ({why}) is gone: remove it from KNOWN_CYCLES"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "child-module cycles:\n{}",
        problems.join("\n")
    );
}

/// The extractor on a small made-up crate: use trees, aliases, `super::super`, re-exports,
/// comments and strings, and that a cycle is found and an acyclic graph passes.
#[test]
fn the_extractor_reads_paths_and_finds_cycles() {
    let m = |path: &[&str], text: &str| Module {
        path: path.iter().map(|s| s.to_string()).collect(),
        file: format!("{}.rs", path.join("/")),
        code: strip(text),
    };
    let modules = vec![
        m(
            &["a"],
            "mod x; mod y; pub use x::Thing as Other; pub struct Own;",
        ),
        m(
            &["a", "x"],
            "use super::{y::{self, Y}, Own};\n// use super::z::Nope;\nconst S: &str = \"crate::b::Q\";",
        ),
        m(
            &["a", "y"],
            "fn f() { let _ = super::Other::new(); let c = 'x'; }",
        ),
        m(
            &["a", "z"],
            "use crate::a::y::Y; /* crate::b::Hidden */ use super::super::b as bee;",
        ),
        m(
            &["b"],
            "pub struct Q<'a>(&'a str); fn g() { crate::a::Own; $crate::c::Not; }",
        ),
        m(&["c"], "use crate::{a::x::Thing, b::Q};"),
    ];
    let g = graph(&modules);
    let top = &g.levels[&Vec::new()];
    let names = |t: &BTreeMap<String, String>| t.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&top["a"]), ["b"], "z → b through super::super");
    assert_eq!(names(&top["b"]), ["a"], "$crate:: is not a reference");
    assert_eq!(names(&top["c"]), ["a", "b"], "a braced use tree");
    assert_eq!(cycles(top), vec![vec!["a".to_string(), "b".to_string()]]);
    let inner = &g.levels[&vec!["a".to_string()]];
    assert_eq!(
        names(&inner["x"]),
        ["y"],
        "comments and strings are ignored"
    );
    assert_eq!(
        names(&inner["y"]),
        ["x"],
        "a re-exported alias is its child"
    );
    assert_eq!(names(&inner["z"]), ["y"]);
    assert_eq!(cycles(inner), vec![vec!["x".to_string(), "y".to_string()]]);
    // Without the re-export's user, no cycle is left.
    let acyclic: Vec<Module> = modules
        .into_iter()
        .filter(|m| m.path != ["a", "y"] && m.path != ["b"])
        .collect();
    let g = graph(&acyclic);
    assert!(g.levels.values().all(|e| cycles(e).is_empty()));
}
