//! The report of a `collision` experiment: e_eff against v0/v_g per Bond number, v_cr
//! against Bo per restitution, the force law per contact law, and the solver's cost
//! against its error.

use super::context::new_figure;
use super::context::{self, Section};
use super::plot::{Figure, Series, Style};
use crate::pipeline::RunOutputs;
use crate::tables::{self, Table};

/// Figures (written as SVG next to the report) and extra sections for a collision run.
pub fn build(outputs: &RunOutputs) -> Result<(Vec<(String, Figure)>, Vec<Section>), String> {
    let mut figures = Vec::new();
    let mut sections = Vec::new();
    let groups = context::point_groups(outputs.scenario);

    if let Some(table) = context::table(outputs, "restitution") {
        for (figure_label, series_points) in &groups.by_figure {
            let mut figure = new_figure(
                &format!(
                    "Effective restitution against impact speed{}",
                    context::suffix(figure_label)
                ),
                "impact speed v0 / v_g",
                "effective restitution e_eff",
            );
            figure.log_x = true;
            for (label, point) in series_points {
                let (x, y) = columns_for_point(table, *point, "v0_vg", "e_eff");
                figure.series.push(Series::new(
                    label,
                    x.into_iter().zip(y).collect(),
                    Style::LinePoints,
                ));
            }
            figures.push((
                format!("restitution{}", context::file_suffix(figure_label)),
                figure,
            ));
        }
    }

    if outputs.summary.column_f64("v_cr_vg").is_some() && outputs.scenario.points.len() > 1 {
        let (x_name, curves) = &groups.by_curve;
        let v_cr = outputs.summary.column_f64("v_cr_vg").unwrap_or_default();
        let mut figure = new_figure(
            "Critical sticking velocity",
            &match x_name {
                Some(name) => format!("{name}"),
                None => "sweep point".to_string(),
            },
            "critical velocity v_cr / v_g",
        );
        figure.log_x = curves
            .iter()
            .all(|(_, pts)| pts.iter().all(|(x, _)| *x > 0.0));
        figure.log_y = true;
        for (label, points) in curves {
            let pts = points.iter().map(|(x, p)| (*x, v_cr[*p])).collect();
            figure
                .series
                .push(Series::new(label, pts, Style::LinePoints));
        }
        figures.push(("critical_velocity".into(), figure));
    }

    if let Some(table) = context::table(outputs, "force_curve") {
        let mut figure = new_figure(
            "Normal force against overlap",
            "overlap δ / d_f",
            "normal force F_n / fine weight m_f g",
        );
        for (label, point) in context::point_labels(outputs.scenario) {
            for branch in ["loading", "unloading"] {
                let (x, y) = branch_columns(table, point, branch);
                if x.is_empty() {
                    continue;
                }
                let name = if branch == "loading" {
                    label.clone()
                } else {
                    format!("{label} (unloading)")
                };
                figure.series.push(Series::new(
                    &name,
                    x.into_iter().zip(y).collect(),
                    Style::Line,
                ));
            }
        }
        figures.push(("force_curve".into(), figure));
    }

    if let Some(table) = context::table(outputs, "solver_accuracy") {
        let first_point = table_points(table).first().copied().unwrap_or(0);
        let rows = filter_point(table, first_point);
        sections.push(Section {
            title: "Cost against error of the normal-collision solver".into(),
            body: format!(
                "Adaptive Dormand–Prince 5(4) with relative tolerance `rtol`. The error is that of e_eff at Bo = 0, \
                 where the exact answer is e_n for every impact speed (physics.md §3.4); shown for sweep point {first_point}.\n\n{}",
                tables::markdown(&rows, 20, 4)
            ),
        });
    }
    Ok((figures, sections))
}

fn table_points(table: &Table) -> Vec<usize> {
    let mut points: Vec<usize> = table
        .column_u64("point")
        .unwrap_or_default()
        .iter()
        .map(|&p| p as usize)
        .collect();
    points.dedup();
    points
}

fn filter_point(table: &Table, point: usize) -> Table {
    let mask: Vec<bool> = table
        .column_u64("point")
        .unwrap_or_default()
        .iter()
        .map(|&p| p as usize == point)
        .collect();
    table.filter(&mask)
}

fn columns_for_point(table: &Table, point: usize, x: &str, y: &str) -> (Vec<f64>, Vec<f64>) {
    let t = filter_point(table, point);
    (
        t.column_f64(x).unwrap_or_default().to_vec(),
        t.column_f64(y).unwrap_or_default().to_vec(),
    )
}

fn branch_columns(table: &Table, point: usize, branch: &str) -> (Vec<f64>, Vec<f64>) {
    let points = table.column_u64("point").unwrap_or_default();
    let branches = table.column_string("branch").unwrap_or_default();
    let mask: Vec<bool> = points
        .iter()
        .zip(branches)
        .map(|(&p, b)| p as usize == point && b == branch)
        .collect();
    let t = table.filter(&mask);
    (
        t.column_f64("overlap_df").unwrap_or_default().to_vec(),
        t.column_f64("force_over_weight")
            .unwrap_or_default()
            .to_vec(),
    )
}
