//! `measure residence`: per point the distribution (CDF) of the residence time below z0,
//! one curve per end state, and the medians in the text (docs/physics.md §11.7).

#[allow(unused_imports)]
use super::*;
use crate::measure::residence::schema as rt;

/// The heading of the residence figures.
pub(super) const RESIDENCE_GROUP: &str = "Residence below z0";

/// The end states in the order drawn, with their legend words.
const STATES: [(&str, &str); 3] = [
    (schema::fines::EXITED, "exited"),
    (schema::fines::TRAPPED, "trapped"),
    (schema::fines::FREE, "free at the end (censored)"),
];

/// The empirical CDF of `values`: (value, share ≤ value), at most [`MAX_SCATTER_POINTS`].
fn cdf(mut values: Vec<f64>) -> Vec<(f64, f64)> {
    values.sort_by(f64::total_cmp);
    let n = values.len() as f64;
    let points: Vec<(f64, f64)> = values
        .into_iter()
        .enumerate()
        .map(|(i, v)| (v, (i + 1) as f64 / n))
        .collect();
    context::pick_evenly(&points, MAX_SCATTER_POINTS)
}

/// Per point: the CDF of residence time below z0 per end state; and the section's text.
pub(super) fn section(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let scenario = outputs.scenario;
    if !declares(scenario, "residence") {
        return Ok(());
    }
    let table = context::required_table(outputs, rt::TABLE)?;
    let labels = context::point_labels(scenario);
    for point in shown_points(table) {
        let rows = context::rows_of_point(table, point);
        let residence = context::column(&rows, rt::TABLE, rt::RESIDENCE_TG)?;
        let state = context::text_column(&rows, rt::TABLE, rt::STATE)?;
        let mut figure = context::new_figure(
            &format!(
                "Residence time below z0{}",
                context::suffix(&labels[point].0)
            ),
            "time from passing z0 to the end state / t_g",
            "share of the fines in that state (CDF)",
        );
        for (which, word) in STATES {
            let values: Vec<f64> = residence
                .iter()
                .zip(state)
                .filter(|(_, s)| s.as_str() == which)
                .map(|(r, _)| *r)
                .collect();
            if !values.is_empty() {
                let label = format!("{word} ({})", values.len());
                figure
                    .series
                    .push(Series::new(label, cdf(values), Style::Line));
            }
        }
        if !figure.series.is_empty() {
            parts.chart(RESIDENCE_GROUP, format!("residence_{point}"), figure);
        }
    }
    let n = scenario.points.len();
    let text = |p: usize| {
        format!(
            "{} fines passed z0; median residence {} t_g for those that exited, {} t_g for those trapped below z0's passage.",
            summary_value(outputs, rt::PASSED, p),
            f(summary_value(outputs, rt::EXITED_MEDIAN_TG, p)),
            f(summary_value(outputs, rt::TRAPPED_MEDIAN_TG, p)),
        )
    };
    let values = if n == 1 {
        text(0)
    } else {
        (0..n)
            .map(|p| format!("- {}: {}", labels[p].0, text(p)))
            .collect::<Vec<_>>()
            .join("\n")
    };
    parts.sections.push(context::Section {
        title: "Measurement `residence`".into(),
        body: format!(
            "The time each fine spent below z0 = {} d_l: from its first passage of z0 until it was trapped, left through \
             the bed bottom, or the run ended (censored, `free`); one row per fine that passed z0 in `residence.parquet` \
             (docs/physics.md §11.7). The figures show its CDF per end state, in t_g = √(d_l/g).\n\n{values}",
            f(z0_dl(scenario, 0))
        ),
    });
    Ok(())
}
