//! `measure trap_depth`: per point the trap-height PDF below z0 with its exponential fit,
//! and where the trapped fines came to rest (docs/physics.md §11.2).

#[allow(unused_imports)]
use super::*;

/// The heading of the per-point trap-height PDFs (the main figure of a single point).
pub(super) const TRAP_GROUP: &str = "Trap heights";

/// z0, z0 − λ and z0 − 3λ (63 % and 95 % of the passing fines trapped) on `axis`, those
/// above `bottom` (the bed bottom, d_l; NaN: no limit).
pub(super) fn depth_markers(z0: f64, lambda: f64, bottom: f64, vertical: bool) -> Vec<Marker> {
    let mut levels = vec![(z0, "z0".to_string())];
    if lambda.is_finite() && lambda > 0.0 {
        levels.push((
            z0 - lambda,
            format!("z0 − λ (λ = {} d_l)", context::fmt_number(lambda, 3)),
        ));
        levels.push((z0 - 3.0 * lambda, "z0 − 3λ".into()));
    }
    // A level below the bed bottom (λ longer than the bed, stated in the caveats) is not
    // drawn: a marker widens its axis, and the bed would shrink to a line.
    levels.retain(|(v, _)| bottom.is_nan() || *v >= bottom);
    levels
        .into_iter()
        .map(|(v, label)| {
            if vertical {
                Marker::vertical(v, label)
            } else {
                Marker::horizontal(v, label)
            }
        })
        .collect()
}

/// Per point: the PDF of trap heights below z0 on a log axis, with the fit e^{−s/λ}/λ.
pub(super) fn trap_depth_figures(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    use schema::trap_depth as td;
    if !declares(outputs.scenario, "trap_depth") {
        return Ok(());
    }
    let table = context::required_table(outputs, td::TABLE)?;
    let labels = context::point_labels(outputs.scenario);
    for point in shown_points(table) {
        let rows = context::rows_of_point(table, point);
        let z = context::column(&rows, td::TABLE, td::Z_DL)?;
        let pdf = context::column(&rows, td::TABLE, td::PDF)?;
        let fit = context::column(&rows, td::TABLE, td::FIT)?;
        let lambda = lambda_of(outputs, point);
        let mut figure = context::new_figure(
            &format!(
                "Trap-height PDF below z0{}",
                context::suffix(&labels[point].0)
            ),
            "trap height z / d_l (0 at the bed top)",
            "PDF (per d_l)",
        );
        figure.log_y = true;
        figure.series.push(Series::new(
            "simulation",
            z.iter().copied().zip(pdf).collect(),
            Style::Points,
        ));
        figure.series.push(Series::new(
            "fit e^(−s/λ)/λ",
            z.into_iter().zip(fit).collect(),
            Style::Line,
        ));
        let bottom = -summary_value(outputs, sum::BED_HEIGHT_DL, point);
        figure.markers = depth_markers(z0_dl(outputs.scenario, point), lambda, bottom, true);
        parts.chart(TRAP_GROUP, format!("trap_depth_{point}"), figure);
    }
    Ok(())
}

/// Per point: where the trapped fines came to rest (x–z), with z0, z0 − λ, z0 − 3λ.
pub(super) fn trapped_position_figures(
    outputs: &RunOutputs,
    parts: &mut Parts,
) -> Result<(), String> {
    use schema::fines as fi;
    let fines = context::required_table(outputs, fi::TABLE)?;
    let labels = context::point_labels(outputs.scenario);
    let group = "Final positions of trapped fines";
    // A point where nothing trapped gets a line of text, not an empty frame.
    let mut none_trapped = Vec::new();
    for point in shown_points(fines) {
        let rows = context::rows_of_point(fines, point);
        let x = context::column(&rows, fi::TABLE, fi::X_DL)?;
        let z = context::column(&rows, fi::TABLE, fi::Z_DL)?;
        let state = context::text_column(&rows, fi::TABLE, fi::STATE)?;
        let trapped: Vec<(f64, f64)> = x
            .iter()
            .zip(&z)
            .zip(state)
            .filter(|(_, s)| *s == fi::TRAPPED)
            .map(|((x, z), _)| (*x, *z))
            .collect();
        if trapped.is_empty() {
            none_trapped.push(labels[point].0.clone());
            continue;
        }
        let lambda = lambda_of(outputs, point);
        let mut figure = context::new_figure(
            &format!(
                "Final positions of trapped fines{}",
                context::suffix(&labels[point].0)
            ),
            "x / d_l",
            "z / d_l (0 at the bed top)",
        );
        figure.equal_aspect = true;
        figure.size = Some((560, 800));
        figure.x_range = box_size_dl(outputs.scenario).map(|b| (0.0, b[0]));
        figure.series.push(scatter("trapped", trapped));
        let height = summary_value(outputs, sum::BED_HEIGHT_DL, point);
        figure.markers = depth_markers(z0_dl(outputs.scenario, point), lambda, -height, false);
        // The bed top always in view, also when every fine rests deep in the bed.
        figure.markers.push(Marker::horizontal(0.0, "bed top"));
        if height.is_finite() {
            figure
                .markers
                .push(Marker::horizontal(-height, "bed bottom"));
        }
        parts.chart(group, format!("trapped_positions_{point}"), figure);
    }
    if !none_trapped.is_empty() {
        parts.group_text.push((
            group.into(),
            format!("No fine was trapped at {}.", none_trapped.join("; ")),
        ));
    }
    Ok(())
}
