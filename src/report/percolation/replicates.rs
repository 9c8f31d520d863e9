//! `replicates = N`: per sweep point the replicate mean of the headline numbers, the spread
//! between replicates and the within-run standard error beside it, and the bed-to-bed
//! (realisation) part of the spread. The figures over the sweep draw the same means.

#[allow(unused_imports)]
use super::*;
use crate::tables::markdown;

/// The headline columns, with their words, and the column of their within-run error.
const COLUMNS: [(&str, &str, Option<&str>); 3] = [
    (sum::INV_LAMBDA, "d_l/λ", Some(sum::INV_LAMBDA_ERR)),
    (sum::K_DL, "k d_l", None),
    (sum::P_T, "P_t", None),
];

/// The replicates' table and its text.
pub(super) fn section(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let scenario = outputs.scenario;
    let Some(n) = context::replicates(scenario) else {
        return Ok(());
    };
    let columns: Vec<_> = COLUMNS
        .iter()
        .filter_map(|(name, word, err)| {
            let values = summary_column(outputs, name)?;
            let err = err.and_then(|e| summary_column(outputs, e));
            Some((*word, values, err))
        })
        .collect();
    if columns.is_empty() {
        return Ok(());
    }
    let mut head = vec!["sweep point".to_string(), "replicates".to_string()];
    for (word, _, err) in &columns {
        head.push(format!("{word}: mean ± SE"));
        head.push(format!("{word}: SD between"));
        if err.is_some() {
            head.push(format!("{word}: within-run SE"));
            head.push(format!("{word}: realisation SD"));
        }
    }
    let mut table = markdown::row(&head);
    table.push_str(&markdown::row(&vec!["---"; head.len()]));
    for group in context::replicate_groups(scenario) {
        let mut row = vec![
            context::sweep_point_label(scenario, group[0]),
            group.len().to_string(),
        ];
        for (_, values, err) in &columns {
            let s = context::replicate_stats(&group, values, err.as_deref());
            row.push(format!("{} ± {}", f(s.mean), f(s.se)));
            row.push(f(s.sd));
            if err.is_some() {
                row.push(f(s.within));
                row.push(f(s.realisation_sd()));
            }
        }
        table.push_str(&markdown::row(&row));
    }
    parts.sections.push(context::Section {
        title: "Replicates".into(),
        body: format!(
            "Every sweep point ran {n} times (`replicates = {n}`), each replicate on its own bed and release: \
             replicate 0 with the point's seed, the others with seeds mixed from it (docs/language.md). The mean \
             over the replicates carries the standard error max(SD, within-run SE)/√n: the spread between \
             replicates, which holds each run's own noise, floored at what one run resolves. The realisation SD, \
             √max(0, SD² − within-run SE²), is the part of the spread that comes from the bed and the release \
             rather than from the finite number of fines. The figures over the sweep draw these means and errors; \
             each replicate's own numbers are the rows of `summary.parquet` (column `replicate`).\n\n{table}"
        ),
    });
    Ok(())
}
