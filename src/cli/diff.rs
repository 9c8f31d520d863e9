//! `percolate diff A B`: are two output folders the same results? Every Parquet table in
//! either folder is compared column by column, bit for bit, except `wall_s` (the compute
//! seconds in `summary.parquet`, the one column that is not reproducible). Used to check a
//! cluster run against a local one, or a rerun against a committed result.

use std::collections::BTreeMap;
use std::path::Path;

use crate::tables::{Table, read_parquet};

/// Columns left out of the comparison.
const NOT_REPRODUCIBLE: &[&str] = &["wall_s"];

fn tables(dir: &Path) -> Result<BTreeMap<String, Table>, String> {
    let mut out = BTreeMap::new();
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for entry in entries {
        let path = entry.map_err(|e| e.to_string())?.path();
        if path.extension().is_some_and(|e| e == "parquet") {
            let table = read_parquet(&path).map_err(|e| e.to_string())?;
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            out.insert(name.into_owned(), table);
        }
    }
    // A folder without any table is no output folder (a typo, or the wrong one): an error,
    // not a difference.
    if out.is_empty() {
        return Err(format!(
            "{}: no Parquet table here; `percolate diff` compares two output folders of \
             `percolate run`",
            dir.display()
        ));
    }
    Ok(out)
}

/// The differences between the tables of two folders (empty: the same results).
pub fn differences(a: &Path, b: &Path) -> Result<Vec<String>, String> {
    let (ta, tb) = (tables(a)?, tables(b)?);
    let mut out = Vec::new();
    for name in ta.keys().filter(|n| !tb.contains_key(*n)) {
        out.push(format!("{name}: only in {}", a.display()));
    }
    for name in tb.keys().filter(|n| !ta.contains_key(*n)) {
        out.push(format!("{name}: only in {}", b.display()));
    }
    for (name, x) in &ta {
        let Some(y) = tb.get(name) else { continue };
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
                names(&cx).join(", "),
                names(&cy).join(", ")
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
                out.push(format!("{name}: column `{}` differs", p.name));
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
                a.display(),
                b.display()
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
            eprintln!("error: {e}");
            2
        }
    }
}
