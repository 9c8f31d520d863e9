//! `measure collisions`: the normal impact speeds of the collisions below z0, against v_cr
//! (docs/physics.md §11.4).

#[allow(unused_imports)]
use super::*;

/// The heading of the collision figures.
pub(super) const COLLISION_GROUP: &str = "Collisions below z0";

/// v_cr of a fine hitting a fixed bed sphere head on (1-D normal-collision equation with
/// the fine's mass, docs/physics.md §3, §14.2), in v_g.
pub(super) fn v_cr_fixed_vg(scene: &crate::scene::Scene) -> f64 {
    crate::measure::impact_speed::v_cr_fixed(scene) / scene.scales.v_g
}

/// Per point: (normal impact speeds in v_g of the collisions below z0, how many rebounded),
/// read from the engine's collision events part by part (the table is not combined).
pub(super) fn impact_speeds(outputs: &RunOutputs) -> Result<Vec<(usize, Vec<f64>, usize)>, String> {
    use schema::collisions as co;
    // (point, the events that belong to it): a stage's event table carries no point (it may
    // serve several), so its rows belong to every point the stage serves; a combined table
    // (a library caller's, with a `point` column) is split by that column.
    use std::borrow::Cow;
    let mut parts: Vec<(usize, Cow<Table>)> = Vec::new();
    for stage in outputs.stages {
        if let Some((_, part)) = stage.output.tables.iter().find(|(n, _)| n == co::TABLE) {
            parts.extend(stage.points.iter().map(|&p| (p, Cow::Borrowed(part))));
        }
    }
    if let Some(combined) = context::table(outputs, co::TABLE) {
        let mut points = context::point_column(combined);
        points.sort_unstable();
        points.dedup();
        parts.extend(
            points
                .into_iter()
                .map(|p| (p, Cow::Owned(context::rows_of_point(combined, p)))),
        );
    }
    let mut per_point: Vec<(usize, Vec<f64>, usize)> = Vec::new();
    for (p, part) in &parts {
        let v = context::column(part, co::TABLE, co::V_NORMAL_VG)?;
        let z = context::column(part, co::TABLE, co::Z_DL)?;
        let rebounded = context::column(part, co::TABLE, co::REBOUNDED)?;
        let z0 = z0_dl(
            outputs.scenario,
            (*p).min(outputs.scenario.points.len() - 1),
        );
        let mut speeds = Vec::new();
        let mut bounced = 0;
        for i in 0..v.len().min(z.len()) {
            if z[i] < z0 {
                speeds.push(v[i]);
                bounced += usize::from(rebounded.get(i).copied().unwrap_or(0.0) > 0.5);
            }
        }
        per_point.push((*p, speeds, bounced));
    }
    per_point.sort_by_key(|e| e.0);
    Ok(per_point)
}

/// The PDF of the normal impact speed of collisions below z0, one curve per point (at most
/// [`MAX_FIGURES_PER_KIND`] curves), with v_cr marked when the figure has one curve:
/// impacts slower than v_cr can stick (docs/physics.md §11.4).
pub(super) fn impact_speed_figures(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let speeds = impact_speeds(outputs)?;
    if speeds.is_empty() {
        if declares(outputs.scenario, "collisions") {
            return Err(format!(
                "the report needs table `{}` (measure collisions), which the run did not produce",
                schema::collisions::TABLE
            ));
        }
        return Ok(());
    }
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let all: Vec<f64> = speeds.iter().flat_map(|e| e.1.iter().copied()).collect();
    let mut sorted = all.clone();
    sorted.sort_by(f64::total_cmp);
    // Up to the 99th percentile: a few fast first impacts would squeeze the rest.
    let hi = sorted
        .get(((sorted.len() as f64) * 0.99) as usize)
        .or(sorted.last())
        .copied()
        .unwrap_or(1.0)
        .max(1e-6);
    let bins = 40;
    let width = hi / bins as f64;
    let mut figure = context::new_figure(
        "Normal impact speed of the collisions below z0",
        "normal impact speed v_n / v_g",
        "PDF (per v_g)",
    );
    let shown = context::pick_evenly(&speeds, MAX_FIGURES_PER_KIND);
    for (p, v, _) in &shown {
        let mut counts = vec![0usize; bins];
        for &x in v {
            if x >= 0.0 && x < hi {
                counts[((x / width) as usize).min(bins - 1)] += 1;
            }
        }
        let n = v.len().max(1) as f64;
        let points = counts
            .iter()
            .enumerate()
            .map(|(k, &c)| ((k as f64 + 0.5) * width, c as f64 / (n * width)))
            .collect();
        let label = labels
            .get(*p)
            .map_or_else(|| format!("point {p}"), |l| l.0.clone());
        figure.series.push(Series::new(label, points, Style::Line));
    }
    if shown.len() == 1 {
        let v_cr = v_cr_fixed_vg(&scenario.points[shown[0].0]);
        if v_cr.is_finite() && v_cr > 0.0 {
            figure.markers.push(Marker::vertical(
                v_cr,
                format!("v_cr = {} v_g", context::fmt_number(v_cr, 3)),
            ));
        }
    }
    parts.chart(COLLISION_GROUP, "impact_speed", figure);
    Ok(())
}
