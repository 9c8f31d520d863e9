//! Names a `let` cannot take because the run would write another column of that name:
//! every `let` becomes a column of `summary.parquet`, beside `point`, `bed` and the
//! summary's result columns. The list is read from the table schema itself
//! (`src/tables/schema.rs`) and from each observed measurement's own list, so a column added
//! there is reserved without a second list.

use crate::tables::schema;

const SCHEMA_SOURCE: &str = include_str!("../tables/schema.rs");

/// The summary table's columns that a `let` would collide with: the top-level column
/// constants (`point`, `bed`), every constant of `pub mod summary` except its `TABLE`, and
/// the summary columns of the observed measurements (each declares its own).
pub fn summary_columns() -> Vec<&'static str> {
    let mut out = crate::measure::observed_summary_columns();
    let mut depth = 0usize;
    let mut in_summary = false;
    for line in SCHEMA_SOURCE.lines() {
        let t = line.trim();
        if depth == 0 && t.starts_with("pub mod ") {
            in_summary = t == "pub mod summary {";
        }
        if (depth == 0 || (depth == 1 && in_summary))
            && let Some(rest) = t.strip_prefix("pub const ")
            && let Some((name, value)) = rest.split_once(": &str = \"")
            && let Some(value) = value.strip_suffix("\";")
            && name != "TABLE"
            && name != "RAW_PREFIX"
        {
            out.push(value);
        }
        depth += t.matches('{').count();
        depth = depth.saturating_sub(t.matches('}').count());
    }
    out
}

/// Why `name` cannot be a `let`, if it would collide with an output column.
pub fn output_column_conflict(name: &str) -> Option<String> {
    summary_columns().contains(&name).then(|| {
        format!(
            "`{name}` is an output column of {}.parquet; choose another name",
            schema::summary::TABLE
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_columns_are_read_from_the_schema() {
        let c = summary_columns();
        for name in [
            schema::POINT,
            schema::BED,
            schema::summary::WALL_S,
            schema::summary::TRAPPED,
            schema::summary::INV_LAMBDA,
            schema::summary::V_CR_VG,
            schema::summary::ENERGY_EXCESS_MAX,
        ] {
            assert!(c.contains(&name), "{name} missing from {c:?}");
        }
        assert!(!c.contains(&schema::summary::TABLE));
        assert!(!c.contains(&schema::bed::X_M), "a column of another table");
        // Every `pub const` of the summary module was read (none has another form).
        let declared = SCHEMA_SOURCE
            .split("pub mod summary {")
            .nth(1)
            .and_then(|s| s.split("\n}").next())
            .unwrap()
            .matches("pub const ")
            .count();
        let observed = crate::measure::observed_summary_columns();
        assert!(observed.contains(&crate::measure::residence::schema::PASSED));
        assert_eq!(c.len(), declared - 1 + 2 + observed.len());
    }
}
