//! What every experiment's report module shares: the [`Parts`] it hands to the writer
//! ([`super::write`]), the labels and groups of sweep points, and access to the run's tables
//! (a column the report needs and a table lacks is an error, never a figure silently
//! dropped).

use serde::Serialize;

use super::plot::Figure;
use crate::pipeline::RunOutputs;
use crate::scene::{Scenario, VariableValue};
use crate::tables::{Table, schema};

/// A figure with a title and labelled axes (units in the labels); everything else default.
pub fn new_figure(title: &str, x_label: &str, y_label: &str) -> Figure {
    Figure {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        ..Figure::default()
    }
}

/// A titled block of Markdown in the report.
#[derive(Clone, Debug, Serialize)]
pub struct Section {
    pub title: String,
    pub body: String,
}

/// A curve label and its (x, point) pairs.
pub type Curve = (String, Vec<(f64, usize)>);

/// Points grouped for the figures.
pub struct PointGroups {
    /// Per figure (label of the non-series swept values): series label and point.
    pub by_figure: Vec<(String, Vec<(String, usize)>)>,
    /// The x variable of curves: the first numeric swept one (None: the point index).
    pub x_name: Option<String>,
    /// Curves over x, one per value of the other swept variables: label, (x, point).
    pub curves: Vec<Curve>,
}

pub fn value_text(value: &VariableValue) -> String {
    match value {
        VariableValue::Number(x) => fmt_number(*x, 4),
        VariableValue::Text(t) => t.clone(),
    }
}

fn assignment(scenario: &Scenario, point: usize, name: &str) -> String {
    let variable = scenario.points[point]
        .variables
        .iter()
        .find(|v| v.name == name)
        .expect("swept variable");
    match &variable.value {
        VariableValue::Number(_) => format!("{name} = {}", value_text(&variable.value)),
        VariableValue::Text(t) if model_name_suffices(scenario, name) => {
            format!("{name} = {}", model_name(t))
        }
        VariableValue::Text(t) => t.clone(),
    }
}

/// `jkr(bond_dmt = 8)` → `jkr`: the model of a model value's canonical text.
pub fn model_name(text: &str) -> &str {
    text.split('(').next().unwrap_or(text).trim()
}

/// Whether the model alone names the value of model-valued variable `name` once the other
/// swept variables are known, as for `sweep law = [dmt(bond_dmt = Bo), jkr(bond_dmt = Bo)]`
/// crossed with a sweep of Bo: then series are grouped by the model (two lines), not by
/// each point's canonical text (one point each).
pub fn model_name_suffices(scenario: &Scenario, name: &str) -> bool {
    let mut seen: std::collections::HashMap<(String, String), &str> = Default::default();
    for scene in &scenario.points {
        let Some(VariableValue::Text(text)) = scene
            .variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| &v.value)
        else {
            return false;
        };
        let others: Vec<String> = scenario
            .swept
            .iter()
            .filter(|n| *n != name)
            .filter_map(|n| scene.variables.iter().find(|v| v.name == *n))
            .map(|v| match &v.value {
                VariableValue::Number(x) => x.to_bits().to_string(),
                VariableValue::Text(t) => t.clone(),
            })
            .collect();
        let key = (model_name(text).to_string(), others.join("\u{1f}"));
        match seen.get(&key) {
            Some(previous) if *previous != text.as_str() => return false,
            Some(_) => {}
            None => {
                seen.insert(key, text);
            }
        }
    }
    true
}

fn label_of(scenario: &Scenario, point: usize, names: &[String]) -> String {
    names
        .iter()
        .map(|n| assignment(scenario, point, n))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The label of sweep point `point` without its replicate number ("Bo = 8"); the scenario
/// name when nothing else is swept.
pub fn sweep_point_label(scenario: &Scenario, point: usize) -> String {
    let names: Vec<String> = scenario
        .swept
        .iter()
        .filter(|n| *n != crate::scene::REPLICATE)
        .cloned()
        .collect();
    let label = label_of(scenario, point, &names);
    if label.is_empty() {
        scenario.name.clone()
    } else {
        label
    }
}

/// One label per point from its swept values ("Bo = 8, e_n = 0.8"); the scenario name
/// when nothing is swept.
pub fn point_labels(scenario: &Scenario) -> Vec<(String, usize)> {
    (0..scenario.points.len())
        .map(|p| {
            let label = label_of(scenario, p, &scenario.swept);
            (
                if label.is_empty() {
                    scenario.name.clone()
                } else {
                    label
                },
                p,
            )
        })
        .collect()
}

pub fn point_groups(scenario: &Scenario) -> PointGroups {
    let swept = &scenario.swept;
    let rest: Vec<String> = swept.iter().skip(1).cloned().collect();
    let mut by_figure: Vec<(String, Vec<(String, usize)>)> = Vec::new();
    for p in 0..scenario.points.len() {
        let figure = label_of(scenario, p, &rest);
        let series = swept
            .first()
            .map(|n| assignment(scenario, p, n))
            .unwrap_or_else(|| scenario.name.clone());
        match by_figure.iter_mut().find(|(f, _)| *f == figure) {
            Some((_, s)) => s.push((series, p)),
            None => by_figure.push((figure, vec![(series, p)])),
        }
    }
    let numeric = |name: &String| {
        scenario.points[0]
            .variables
            .iter()
            .any(|v| v.name == *name && matches!(v.value, VariableValue::Number(_)))
    };
    let x_name = swept.iter().find(|n| numeric(n)).cloned();
    let others: Vec<String> = swept
        .iter()
        .filter(|n| Some(*n) != x_name.as_ref())
        .cloned()
        .collect();
    let mut curves: Vec<(String, Vec<(f64, usize)>)> = Vec::new();
    for p in 0..scenario.points.len() {
        let x = match &x_name {
            Some(name) => match scenario.points[p]
                .variables
                .iter()
                .find(|v| v.name == *name)
                .map(|v| &v.value)
            {
                Some(VariableValue::Number(x)) => *x,
                _ => p as f64,
            },
            None => p as f64,
        };
        let label = label_of(scenario, p, &others);
        let label = if label.is_empty() {
            scenario.name.clone()
        } else {
            label
        };
        match curves.iter_mut().find(|(l, _)| *l == label) {
            Some((_, c)) => c.push((x, p)),
            None => curves.push((label, vec![(x, p)])),
        }
    }
    PointGroups {
        by_figure,
        x_name,
        curves,
    }
}

/// " (e_n = 0.8)" for a non-empty figure label.
pub fn suffix(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!(" ({label})")
    }
}

/// Longest readable part of a file-name suffix, in bytes (a file name must stay well
/// under the 255 bytes of common file systems).
const READABLE_SUFFIX: usize = 80;

/// "_e_n_0.8" for file names: a suffix that is distinct for distinct labels, so two sweep
/// values never share a figure. A label of plain words (`mu = 0.02`, `e_n = 0.8, Bo = 8`,
/// `dense`) is spelled out, and can be read back from it; any other (a swept string with
/// `|`, spaces, non-ASCII, or a long one) gets its readable part plus `__` and a blake3 of
/// the exact label, which no spelled-out suffix contains.
pub fn file_suffix(label: &str) -> String {
    if label.is_empty() {
        return String::new();
    }
    let cleaned: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let readable: Vec<&str> = cleaned.split('_').filter(|s| !s.is_empty()).collect();
    let readable = readable.join("_");
    if plain_label(label) && readable.len() <= READABLE_SUFFIX {
        return format!("_{readable}");
    }
    let mut cut = READABLE_SUFFIX.min(readable.len());
    while !readable.is_char_boundary(cut) {
        cut -= 1;
    }
    let hash = blake3::hash(label.as_bytes()).to_hex();
    format!("_{}__{}", &readable[..cut], &hash[..12])
}

/// Whether [`file_suffix`] can spell `label` out and still tell it from every other: one
/// word of `[A-Za-z0-9.-]` (no `_` in it), or assignments `name = number` joined by `, `,
/// where each `_`-separated part of a name starts with a letter and a number starts with a
/// digit, `-` or `.` and has no `_` (so the suffix's parts say where each name ends).
fn plain_label(label: &str) -> bool {
    let word = |s: &str| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '-')
    };
    if word(label) {
        return true;
    }
    label.split(", ").all(|piece| {
        let Some((name, value)) = piece.split_once(" = ") else {
            return false;
        };
        let name_ok = name.split('_').all(|part| {
            part.starts_with(|c: char| c.is_ascii_alphabetic())
                && part.chars().all(|c| c.is_ascii_alphanumeric())
        });
        let value_ok =
            word(value) && value.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '.');
        name_ok && value_ok
    })
}

/// A combined table of the run by name.
pub fn table<'a>(outputs: &'a RunOutputs, name: &str) -> Option<&'a Table> {
    outputs
        .tables
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
}

/// A figure to write: a chart drawn by [`plot::render_svg`], or a finished SVG (a map from
/// [`plot::heatmap_svg`]).
pub enum Drawing {
    Chart(Figure),
    Svg { title: String, svg: String },
}

impl Drawing {
    pub fn title(&self) -> &str {
        match self {
            Drawing::Chart(f) => &f.title,
            Drawing::Svg { title, .. } => title,
        }
    }
}

/// What an experiment's module hands to the report.
#[derive(Default)]
pub struct Parts {
    /// (group heading, file stem, drawing), in report order; the group heading may be empty.
    pub figures: Vec<(String, String, Drawing)>,
    /// The groups shown before the results table (the sweep-level figures the scenario
    /// exists for), in this order; every other group is per-point detail, after it.
    pub main_groups: Vec<String>,
    /// Markdown shown under a group's heading, before its figures (a group may have text
    /// and no figures).
    pub group_text: Vec<(String, String)>,
    /// Free sections after the detail (one per declared measurement, e.g.).
    pub sections: Vec<Section>,
    /// The headline results in prose, with their errors (Markdown).
    pub summary: String,
    /// Where the results need care (Markdown items).
    pub caveats: Vec<String>,
    /// Units, origins, estimators and symbols of the report (Markdown items).
    pub conventions: Vec<String>,
    /// The readable results table; None: the whole summary table.
    pub results_table: Option<String>,
    /// Footnotes of the results table.
    pub results_notes: Vec<String>,
    /// Fields the experiment's template reads beyond those of `base.md.j2`.
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl Parts {
    /// Adds a chart to group `group`, written as `stem.svg`.
    pub fn chart(&mut self, group: &str, stem: impl Into<String>, figure: Figure) {
        self.figures
            .push((group.to_string(), stem.into(), Drawing::Chart(figure)));
    }

    /// Adds a finished SVG to group `group`, written as `stem.svg`.
    pub fn svg(
        &mut self,
        group: &str,
        stem: impl Into<String>,
        title: impl Into<String>,
        svg: String,
    ) {
        self.figures.push((
            group.to_string(),
            stem.into(),
            Drawing::Svg {
                title: title.into(),
                svg,
            },
        ));
    }
}

/// A table of the run by name: a combined table, or else one a stage keeps to itself (a
/// `raw_` table such as `trajectory_paper`, which the assembler does not combine),
/// concatenated over the stages in order.
pub fn table_or_raw(outputs: &RunOutputs, name: &str) -> Option<Table> {
    if let Some(t) = table(outputs, name) {
        return Some(t.clone());
    }
    let parts: Vec<Table> = outputs
        .stages
        .iter()
        .flat_map(|s| s.output.tables.iter())
        .filter(|(n, _)| n == name)
        .map(|(_, t)| t.clone())
        .collect();
    if parts.is_empty() {
        None
    } else {
        Table::concat(&parts).ok()
    }
}

/// Column `name` as floats whatever its numeric kind (counts are written as f64 or u64,
/// nullable floats as OptF64: nulls become NaN); a Boolean becomes 0/1.
pub fn numbers(table: &Table, name: &str) -> Option<Vec<f64>> {
    use crate::tables::ColumnData;
    Some(match &table.column(name)?.data {
        ColumnData::F64(v) => v.clone(),
        ColumnData::OptF64(v) => v.iter().map(|x| x.unwrap_or(f64::NAN)).collect(),
        ColumnData::U64(v) => v.iter().map(|&x| x as f64).collect(),
        ColumnData::OptU64(v) => v.iter().map(|x| x.map_or(f64::NAN, |x| x as f64)).collect(),
        ColumnData::I64(v) => v.iter().map(|&x| x as f64).collect(),
        ColumnData::Bool(v) => v.iter().map(|&x| if x { 1.0 } else { 0.0 }).collect(),
        ColumnData::Str(_) => return None,
    })
}

/// Column `name` of table `table_name` as floats ([`numbers`]); a missing column is an
/// error that names both, so that renaming a column on the writing side fails the report
/// instead of silently dropping its figure.
pub fn column(table: &Table, table_name: &str, name: &str) -> Result<Vec<f64>, String> {
    numbers(table, name).ok_or_else(|| missing_column(table, table_name, name))
}

/// Text column `name` of table `table_name`; a missing column is an error as in [`column`].
pub fn text_column<'a>(
    table: &'a Table,
    table_name: &str,
    name: &str,
) -> Result<&'a [String], String> {
    table
        .column_string(name)
        .ok_or_else(|| missing_column(table, table_name, name))
}

fn missing_column(table: &Table, table_name: &str, name: &str) -> String {
    format!(
        "the report reads column `{name}` of table `{table_name}`, which has no such column \
         (it has: {})",
        table.column_names().join(", ")
    )
}

/// Table `name` of the run, which the scenario's declarations promise (e.g. `trap_depth`
/// when the measurement is declared): its absence is an error, not a missing figure.
pub fn required_table<'a>(outputs: &'a RunOutputs, name: &str) -> Result<&'a Table, String> {
    table(outputs, name).ok_or_else(|| {
        format!(
            "the report needs table `{name}`, which the run did not produce (tables: {})",
            outputs
                .tables
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// The `point` column as indices (u64, or any numeric kind).
pub fn point_column(table: &Table) -> Vec<usize> {
    numbers(table, schema::POINT)
        .unwrap_or_default()
        .iter()
        .map(|&p| p as usize)
        .collect()
}

/// The rows of `table` that belong to sweep point `point`.
pub fn rows_of_point(table: &Table, point: usize) -> Table {
    let mask: Vec<bool> = point_column(table).iter().map(|&p| p == point).collect();
    table.filter(&mask)
}

/// At most `max` of `items`, spread evenly from first to last, order kept.
pub fn pick_evenly<T: Clone>(items: &[T], max: usize) -> Vec<T> {
    if items.len() <= max || max == 0 {
        return items
            .iter()
            .take(if max == 0 { 0 } else { items.len() })
            .cloned()
            .collect();
    }
    if max == 1 {
        return vec![items[0].clone()];
    }
    let mut picked: Vec<usize> = (0..max)
        .map(|i| (i as f64 * (items.len() - 1) as f64 / (max - 1) as f64).round() as usize)
        .collect();
    picked.dedup();
    picked.into_iter().map(|i| items[i].clone()).collect()
}

/// Value of numeric variable `name` at sweep point `point`.
pub fn variable(scenario: &Scenario, point: usize, name: &str) -> Option<f64> {
    scenario.points[point]
        .variables
        .iter()
        .find(|v| v.name == name)
        .and_then(|v| match v.value {
            VariableValue::Number(x) => Some(x),
            VariableValue::Text(_) => None,
        })
}

/// The swept variables with numeric values, in declaration order.
pub fn numeric_swept(scenario: &Scenario) -> Vec<String> {
    scenario
        .swept
        .iter()
        .filter(|n| *n != crate::scene::REPLICATE && variable(scenario, 0, n).is_some())
        .cloned()
        .collect()
}

/// Runs per sweep point under `replicates = N` (`None` without replicates). The replicates of
/// one sweep point are consecutive points, replicate 0 first.
pub fn replicates(scenario: &Scenario) -> Option<usize> {
    if !scenario.swept.iter().any(|n| n == crate::scene::REPLICATE) {
        return None;
    }
    let n = (0..scenario.points.len())
        .filter(|&p| variable(scenario, p, crate::scene::REPLICATE) == Some(0.0))
        .count();
    (n > 0 && scenario.points.len().is_multiple_of(n)).then(|| scenario.points.len() / n)
}

/// Whether point `p` is the first replicate of its sweep point (every point without
/// replicates): figures over the sweep draw one value per sweep point, at its first replicate.
pub fn first_replicate(scenario: &Scenario, p: usize) -> bool {
    variable(scenario, p, crate::scene::REPLICATE).is_none_or(|r| r == 0.0)
}

/// The replicate statistics of one sweep point's values (non-finite ones left out).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplicateStats {
    /// Replicates with a finite value.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation between replicates (NaN for fewer than 2).
    pub sd: f64,
    /// Root mean square of the within-run standard errors (NaN when none is given).
    pub within: f64,
    /// Standard error of the mean: `max(sd, within)/√n`. The spread between replicates holds
    /// the within-run noise already; the floor keeps a few replicates that happen to agree
    /// from claiming more than each run can resolve.
    pub se: f64,
}

impl ReplicateStats {
    /// The bed-to-bed (realisation) part of the spread: `√max(0, sd² − within²)`.
    pub fn realisation_sd(&self) -> f64 {
        (self.sd * self.sd - self.within * self.within)
            .max(0.0)
            .sqrt()
    }
}

/// Statistics of `values` over the replicates `points` (their within-run errors `err`).
pub fn replicate_stats(points: &[usize], values: &[f64], err: Option<&[f64]>) -> ReplicateStats {
    let ok: Vec<usize> = points
        .iter()
        .copied()
        .filter(|&p| values.get(p).is_some_and(|v| v.is_finite()))
        .collect();
    let n = ok.len();
    let mean = ok.iter().map(|&p| values[p]).sum::<f64>() / n as f64;
    let sd = if n >= 2 {
        let ss: f64 = ok.iter().map(|&p| (values[p] - mean).powi(2)).sum();
        (ss / (n - 1) as f64).sqrt()
    } else {
        f64::NAN
    };
    let within = err.map_or(f64::NAN, |e| {
        let sq: Vec<f64> = ok
            .iter()
            .filter_map(|&p| e.get(p).copied().filter(|x| x.is_finite()))
            .map(|x| x * x)
            .collect();
        if sq.is_empty() {
            f64::NAN
        } else {
            (sq.iter().sum::<f64>() / sq.len() as f64).sqrt()
        }
    });
    let spread = match (sd.is_finite(), within.is_finite()) {
        (true, true) => sd.max(within),
        (true, false) => sd,
        (false, true) => within,
        (false, false) => f64::NAN,
    };
    ReplicateStats {
        n,
        mean: if n > 0 { mean } else { f64::NAN },
        sd,
        within,
        se: spread / (n as f64).sqrt(),
    }
}

/// The points of each sweep point, in order: consecutive runs of `replicates` points (one
/// point each without replicates).
pub fn replicate_groups(scenario: &Scenario) -> Vec<Vec<usize>> {
    let n = replicates(scenario).unwrap_or(1);
    (0..scenario.points.len())
        .collect::<Vec<_>>()
        .chunks(n)
        .map(<[usize]>::to_vec)
        .collect()
}

/// Per point, its sweep point's replicate mean of `values` and the standard error of that
/// mean ([`ReplicateStats::se`]); without replicates, `values` and `err` as given.
pub fn replicate_means(
    scenario: &Scenario,
    values: &[f64],
    err: Option<&[f64]>,
) -> (Vec<f64>, Option<Vec<f64>>) {
    if replicates(scenario).is_none() {
        return (values.to_vec(), err.map(<[f64]>::to_vec));
    }
    let (mut mean, mut se) = (values.to_vec(), vec![f64::NAN; values.len()]);
    for group in replicate_groups(scenario) {
        let s = replicate_stats(&group, values, err);
        for &p in &group {
            if p < mean.len() {
                mean[p] = s.mean;
                se[p] = s.se;
            }
        }
    }
    (mean, Some(se))
}

/// Curves over swept variable `x_name`: one per combination of the other swept variables,
/// labelled by them, each a list of (x, point) sorted by x.
pub fn curves_over(scenario: &Scenario, x_name: &str) -> Vec<(String, Vec<(f64, usize)>)> {
    let others: Vec<String> = scenario
        .swept
        .iter()
        .filter(|n| *n != x_name && *n != crate::scene::REPLICATE)
        .cloned()
        .collect();
    let mut curves: Vec<(String, Vec<(f64, usize)>)> = Vec::new();
    for p in (0..scenario.points.len()).filter(|&p| first_replicate(scenario, p)) {
        let x = variable(scenario, p, x_name).unwrap_or(p as f64);
        let label = label_of(scenario, p, &others);
        let label = if label.is_empty() {
            scenario.name.clone()
        } else {
            label
        };
        match curves.iter_mut().find(|(l, _)| *l == label) {
            Some((_, c)) => c.push((x, p)),
            None => curves.push((label, vec![(x, p)])),
        }
    }
    for (_, c) in &mut curves {
        c.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    curves
}

/// A number with `digits` significant digits, plain or in exponent form.
pub fn fmt_number(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-3..6).contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.prec$e}", prec = digits.saturating_sub(1));
        // 1.500e-3 → 1.5e-3
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

/// Human text of a scene's normal law: its model file's label, numbers to 4 digits.
pub fn normal_label(normal: &crate::scene::NormalSpec) -> String {
    normal.label(&|x| fmt_number(x, 4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(fmt_number(0.8, 4), "0.8");
        assert_eq!(fmt_number(0.0051465, 4), "0.005147");
        assert_eq!(fmt_number(1e7, 4), "1e7");
        assert_eq!(fmt_number(9.6123e-5, 3), "9.61e-5");
        assert_eq!(fmt_number(24.0, 4), "24");
        assert_eq!(file_suffix("e_n = 0.8"), "_e_n_0.8");
        assert_eq!(file_suffix("e_n = 0.8, Bo = 1e-5"), "_e_n_0.8_Bo_1e-5");
        assert_eq!(file_suffix("dense"), "_dense");
    }

    #[test]
    fn file_suffixes_are_distinct_for_distinct_labels() {
        let labels = [
            "p|q",
            "p q",
            "p_q",
            "p__q",
            "p-q",
            "a = 1, b = 2",
            "a_1_b = 2",
            "a = 1_b = 2",
            "law = jkr, b = 1",
            "law_jkr_b = 1",
            "",
            "|",
            "||",
            "ü",
            "u",
            "x = 1",
            "x_1",
        ];
        let long = "a".repeat(300);
        let longer = format!("{long}b");
        let mut seen = std::collections::HashMap::new();
        for label in labels
            .iter()
            .copied()
            .chain([long.as_str(), longer.as_str()])
        {
            let suffix = file_suffix(label);
            assert!(suffix.len() < 120, "{suffix}");
            assert!(
                suffix
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c)),
                "{suffix}"
            );
            if let Some(other) = seen.insert(suffix.clone(), label) {
                panic!("{label:?} and {other:?} share {suffix}");
            }
        }
    }
}
