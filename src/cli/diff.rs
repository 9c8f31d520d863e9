//! `percolate diff A B`: are two output folders the same results? Every Parquet table in
//! either folder is compared column by column, bit for bit, except `wall_s` (the compute
//! seconds in `summary.parquet`, the one column that is not reproducible). Used to check a
//! cluster run against a local one, or a rerun against a committed result.

use std::collections::BTreeMap;
use std::path::Path;

use crate::diag::escape_controls;
use crate::tables::{Table, TableError, read_parquet};

/// Columns left out of the comparison.
const NOT_REPRODUCIBLE: &[&str] = &["wall_s"];

/// `path` for a message: its text with control characters escaped.
fn shown(path: &Path) -> String {
    escape_controls(&path.display().to_string()).into_owned()
}

/// `path: what went wrong`: every error of the command names the file or folder it is about.
fn located(path: &Path, problem: impl std::fmt::Display) -> String {
    format!("{}: {}", shown(path), escape_controls(&problem.to_string()))
}

fn table(path: &Path) -> Result<Table, String> {
    read_parquet(path).map_err(|e| match e {
        // The I/O error already carries the path; name it once.
        TableError::Io { source, .. } => located(path, source),
        e => located(path, format_args!("not a readable Parquet table: {e}")),
    })
}

fn tables(dir: &Path) -> Result<BTreeMap<String, Table>, String> {
    let mut out = BTreeMap::new();
    let entries = std::fs::read_dir(dir).map_err(|e| located(dir, e))?;
    for entry in entries {
        let path = entry.map_err(|e| located(dir, e))?.path();
        if path.extension().is_some_and(|e| e == "parquet") {
            let table = table(&path)?;
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            out.insert(name.into_owned(), table);
        }
    }
    // A folder without any table is no output folder (a typo, or the wrong one): an error,
    // not a difference.
    if out.is_empty() {
        return Err(located(
            dir,
            "no Parquet table here; `percolate diff` compares two output folders of \
             `percolate run`",
        ));
    }
    Ok(out)
}

/// The differences between the tables of two folders (empty: the same results).
pub fn differences(a: &Path, b: &Path) -> Result<Vec<String>, String> {
    let (ta, tb) = (tables(a)?, tables(b)?);
    let mut out = Vec::new();
    for name in ta.keys().filter(|n| !tb.contains_key(*n)) {
        out.push(format!("{}: only in {}", escape_controls(name), shown(a)));
    }
    for name in tb.keys().filter(|n| !ta.contains_key(*n)) {
        out.push(format!("{}: only in {}", escape_controls(name), shown(b)));
    }
    for (name, x) in &ta {
        let Some(y) = tb.get(name) else { continue };
        let name = escape_controls(name);
        let kept = |t: &Table| -> Vec<_> {
            t.columns()
                .iter()
                .filter(|c| !NOT_REPRODUCIBLE.contains(&c.name.as_str()))
                .cloned()
                .collect()
        };
        let (cx, cy) = (kept(x), kept(y));
        let names =
            |c: &[crate::tables::Column]| c.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        if names(&cx) != names(&cy) {
            out.push(format!(
                "{name}: columns [{}] against [{}]",
                escape_controls(&names(&cx).join(", ")),
                escape_controls(&names(&cy).join(", "))
            ));
            continue;
        }
        if x.len() != y.len() {
            out.push(format!("{name}: {} rows against {}", x.len(), y.len()));
            continue;
        }
        for (p, q) in cx.iter().zip(&cy) {
            // Debug formatting is exact for floats (shortest round trip) and treats NaN alike.
            if format!("{:?}", p.data) != format!("{:?}", q.data) {
                out.push(format!(
                    "{name}: column `{}` differs",
                    escape_controls(&p.name)
                ));
            }
        }
    }
    Ok(out)
}

/// The command: 0 same results, 1 different, 2 unreadable.
pub fn run(a: &Path, b: &Path) -> i32 {
    match differences(a, b) {
        Ok(d) if d.is_empty() => {
            println!(
                "{} and {}: the same tables (wall_s aside)",
                shown(a),
                shown(b)
            );
            0
        }
        Ok(d) => {
            for line in d {
                println!("{line}");
            }
            1
        }
        Err(e) => {
            say!("error: {e}");
            2
        }
    }
}
