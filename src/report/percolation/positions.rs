//! `measure positions`: snapshots of the fines at the requested times.

#[allow(unused_imports)]
use super::*;

/// Snapshots of the fines at the requested times, moving and trapped coloured apart.
pub(super) fn snapshot_figures(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    use schema::positions as pos;
    if !declares(outputs.scenario, "positions") {
        return Ok(());
    }
    let table = context::required_table(outputs, pos::TABLE)?;
    let labels = context::point_labels(outputs.scenario);
    let mut points = context::point_column(table);
    points.sort_unstable();
    points.dedup();
    let t_tg = context::column(table, pos::TABLE, pos::TIME_TG)?;
    let mut times: Vec<f64> = t_tg.clone();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let times = context::pick_evenly(&times, MAX_FIGURES_PER_KIND);
    let points = context::pick_evenly(&points, (MAX_FIGURES_PER_KIND / times.len().max(1)).max(1));
    let all_points = context::point_column(table);
    let x = context::column(table, pos::TABLE, pos::X_DL)?;
    let z = context::column(table, pos::TABLE, pos::Z_DL)?;
    let state = context::text_column(table, pos::TABLE, pos::STATE)?;
    for &point in &points {
        for (k, &time) in times.iter().enumerate() {
            let mut moving = Vec::new();
            let mut trapped = Vec::new();
            for i in 0..all_points
                .len()
                .min(x.len())
                .min(z.len())
                .min(state.len())
                .min(t_tg.len())
            {
                if all_points[i] != point || t_tg[i] != time {
                    continue;
                }
                match state[i].as_str() {
                    pos::TRAPPED => trapped.push((x[i], z[i])),
                    pos::MOVING | schema::fines::FREE => moving.push((x[i], z[i])),
                    _ => {}
                }
            }
            let mut figure = context::new_figure(
                &format!(
                    "Fines at t = {} t_g{}",
                    context::fmt_number(time, 3),
                    context::suffix(&labels[point].0)
                ),
                "x / d_l",
                "z / d_l (0 at the bed top)",
            );
            figure.equal_aspect = true;
            figure.size = Some((560, 800));
            figure.x_range = box_size_dl(outputs.scenario).map(|b| (0.0, b[0]));
            figure.series.push(scatter("moving", moving));
            figure.series.push(scatter("trapped", trapped));
            figure.markers.push(Marker::horizontal(0.0, "bed top"));
            let height = summary_value(outputs, sum::BED_HEIGHT_DL, point);
            if height.is_finite() {
                figure
                    .markers
                    .push(Marker::horizontal(-height, "bed bottom"));
            }
            parts.chart("Snapshots", format!("snapshot_{point}_{k}"), figure);
        }
    }
    Ok(())
}
