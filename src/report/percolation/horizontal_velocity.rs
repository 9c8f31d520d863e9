//! `measure horizontal_velocity`: the v_hor PDFs of free fines below z0 (docs/physics.md §11.4).

#[allow(unused_imports)]
use super::*;

/// The v_hor PDFs of free fines below z0: one figure per value of the swept variables after
/// the first, one curve per value of the first; the expected peak at v_g/3 marked.
pub(super) fn horizontal_velocity_figures(
    outputs: &RunOutputs,
    parts: &mut Parts,
) -> Result<(), String> {
    use schema::horizontal_velocity as hv;
    if !declares(outputs.scenario, "horizontal_velocity") {
        return Ok(());
    }
    let table = context::required_table(outputs, hv::TABLE)?;
    let groups = context::point_groups(outputs.scenario);
    let present = context::point_column(table);
    let figures: Vec<_> = groups
        .by_figure
        .iter()
        .filter(|(_, series)| series.iter().any(|(_, p)| present.contains(p)))
        .cloned()
        .collect();
    for (label, series) in context::pick_evenly(&figures, MAX_FIGURES_PER_KIND) {
        let mut figure = context::new_figure(
            &format!(
                "Horizontal speed of free fines below z0{}",
                context::suffix(&label)
            ),
            "v_hor / v_g",
            "PDF (per v_g)",
        );
        for (name, point) in &series {
            let rows = context::rows_of_point(table, *point);
            let v = context::column(&rows, hv::TABLE, hv::V_HOR_VG)?;
            let pdf = context::column(&rows, hv::TABLE, hv::PDF)?;
            if !v.is_empty() {
                figure.series.push(Series::new(
                    name.clone(),
                    v.into_iter().zip(pdf).collect(),
                    Style::Line,
                ));
            }
        }
        figure.markers.push(Marker::vertical(1.0 / 3.0, "v_g/3"));
        parts.chart(
            "Horizontal velocity",
            format!("v_hor{}", context::file_suffix(&label)),
            figure,
        );
    }
    Ok(())
}
