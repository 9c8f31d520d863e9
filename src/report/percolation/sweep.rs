//! Over the sweep: d_l/λ (map and curves), k d_l, P_t, the collisional prediction, μ̃,
//! the single-contact fraction and the pull-off panel (docs/physics.md §11, §15).

#[allow(unused_imports)]
use super::*;

/// The heading of the sweep-level figures.
pub(super) const SWEEP_GROUP: &str = "Over the sweep";

/// What the error bars of d_l/λ are, for the figure titles.
fn error_words(scenario: &Scenario) -> String {
    match context::replicates(scenario) {
        Some(n) => format!("mean of {n} replicates ± its standard error"),
        None => "± standard error".into(),
    }
}

/// Summary column `name` of a declared measurement ([`measured`]), as its sweep point's
/// replicate mean under `replicates = N` (every point of a sweep point holds the mean).
fn measured_mean(
    outputs: &RunOutputs,
    declared: bool,
    name: &str,
) -> Result<Option<Vec<f64>>, String> {
    Ok(measured(outputs, declared, name)?
        .map(|v| context::replicate_means(outputs.scenario, &v, None).0))
}

/// d_l/λ and its standard error per point: the run's own (`inv_lambda_err`), or under
/// `replicates = N` the replicate mean and the standard error of that mean
/// ([`context::ReplicateStats::se`]: the spread between replicates, floored at the runs' own).
type Column = Option<Vec<f64>>;

fn inv_lambda_with_error(outputs: &RunOutputs, declared: bool) -> Result<(Column, Column), String> {
    let Some(inv) = measured(outputs, declared, sum::INV_LAMBDA)? else {
        return Ok((None, None));
    };
    let err = measured(outputs, declared, sum::INV_LAMBDA_ERR)?;
    let (mean, se) = context::replicate_means(outputs.scenario, &inv, err.as_deref());
    Ok((Some(mean), se))
}

/// (x, y) variables of a map: (Bo, mu) when both are swept, else the two swept ones.
/// The palette's grey (tab10 index 7), for reference lines drawn as series.
const GREY: usize = 7;

pub(super) fn map_axes(scenario: &Scenario) -> Option<(String, String)> {
    let swept = context::numeric_swept(scenario);
    if swept.len() != 2 {
        return None;
    }
    // The Bond number along x when it is one of the two (the paper's phase charts).
    match swept.iter().position(|n| n == "Bo") {
        Some(i) => Some(("Bo".into(), swept[1 - i].clone())),
        None => Some((swept[0].clone(), swept[1].clone())),
    }
}

/// Sorted distinct values of `name` over the points.
pub(super) fn grid_values(scenario: &Scenario, name: &str) -> Vec<f64> {
    let mut v: Vec<f64> = (0..scenario.points.len())
        .filter_map(|p| context::variable(scenario, p, name))
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// values[iy][ix] of `value(point)` over the (x, y) grid; NaN where no point lies.
pub(super) fn grid(
    scenario: &Scenario,
    x: &str,
    y: &str,
    value: impl Fn(usize) -> f64,
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let (xs, ys) = (grid_values(scenario, x), grid_values(scenario, y));
    let mut values = vec![vec![f64::NAN; xs.len()]; ys.len()];
    for p in 0..scenario.points.len() {
        let (Some(vx), Some(vy)) = (
            context::variable(scenario, p, x),
            context::variable(scenario, p, y),
        ) else {
            continue;
        };
        let ix = xs.iter().position(|&v| v == vx);
        let iy = ys.iter().position(|&v| v == vy);
        if let (Some(ix), Some(iy)) = (ix, iy) {
            values[iy][ix] = value(p);
        }
    }
    (xs, ys, values)
}

/// The SI unit of swept variable `name` when it is recognisably one of the scene's
/// dimensional values at every point (Young's modulus, a diameter, a surface energy).
pub(super) fn si_unit(scenario: &Scenario, name: &str) -> Option<&'static str> {
    let matches = |value: &dyn Fn(&crate::scene::Scene) -> f64| {
        scenario.points.iter().all(|scene| {
            context::variable(scenario, scene.point, name).is_some_and(|x| {
                let v = value(scene);
                x != 0.0 && (x - v).abs() <= 1e-12 * v.abs()
            })
        })
    };
    if matches(&|s| s.fine.young) || matches(&|s| s.large.young) {
        Some("Pa")
    } else if matches(&|s| s.fine.diameter) || matches(&|s| s.large.diameter) {
        Some("m")
    } else if matches(&|s| {
        s.contact
            .normal
            .cohesion()
            .map_or(f64::NAN, |c| c.surface_energy)
    }) {
        Some("J/m²")
    } else {
        None
    }
}

/// `y(point)` against swept variable `x_name`, one curve per value of the others, with
/// ±`err(point)` bars when given.
pub(super) fn curve_figure(
    outputs: &RunOutputs,
    title: &str,
    x_name: &str,
    y_label: &str,
    y: &[f64],
    err: Option<&[f64]>,
) -> Figure {
    let scenario = outputs.scenario;
    let x_label = match si_unit(scenario, x_name) {
        Some(unit) => format!("{x_name} ({unit})"),
        None => x_name.to_string(),
    };
    let mut figure = context::new_figure(title, &x_label, y_label);
    // A sweep over decades (e.g. E = 1 … 100 MPa) on a log axis.
    let xs = grid_values(scenario, x_name);
    if let (Some(&lo), Some(&hi)) = (xs.first(), xs.last())
        && lo > 0.0
        && hi / lo >= 30.0
    {
        figure.log_x = true;
    }
    for (label, points) in context::curves_over(scenario, x_name) {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .map(|(x, p)| (*x, y.get(*p).copied().unwrap_or(f64::NAN)))
            .collect();
        if let Some(err) = err {
            figure.error_bars.push(ErrorBars {
                series: figure.series.len(),
                errors: points
                    .iter()
                    .map(|(_, p)| err.get(*p).copied().unwrap_or(f64::NAN))
                    .collect(),
            });
        }
        figure
            .series
            .push(Series::new(label, pts, Style::LinePoints));
    }
    figure
}

/// d_l/λ (map and curves), k d_l, P_t, the collisional prediction, μ̃ and the
/// single-contact fraction.
pub(super) fn sweep_figures(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let scenario = outputs.scenario;
    if scenario.points.len() < 2 {
        return Ok(());
    }
    let swept = context::numeric_swept(scenario);
    let trap_depth = declares(scenario, "trap_depth");
    let contact_fraction = declares(scenario, "contact_fraction");
    let (inv_lambda, inv_err) = inv_lambda_with_error(outputs, trap_depth)?;
    if let Some(inv) = &inv_lambda {
        inv_lambda_figures(outputs, &swept, inv, inv_err.as_deref(), parts)?;
    }
    let x_bo = if swept.iter().any(|n| n == "Bo") {
        Some("Bo".to_string())
    } else {
        swept.first().cloned()
    };
    collision_figures(
        outputs,
        x_bo.as_deref(),
        inv_lambda.as_deref(),
        inv_err.as_deref(),
        parts,
    )?;
    let has = |n: &str| swept.iter().any(|s| s == n);
    if !(has("Bo") && has("mu"))
        && let (Some(x_name), Some(fraction)) = (
            &x_bo,
            measured_mean(outputs, contact_fraction, sum::SINGLE_CONTACT_FRACTION)?,
        )
    {
        let figure = curve_figure(
            outputs,
            "Share of trapped fines resting on a single bed sphere",
            x_name,
            "single-contact share",
            &fraction,
            None,
        );
        parts.chart(SWEEP_GROUP, "single_contact", figure);
    }
    if has("Bo") && has("mu") {
        if let Some(inv) = &inv_lambda {
            mu_tilde_figure(outputs, inv, parts);
        }
        if let Some(fraction) =
            measured_mean(outputs, contact_fraction, sum::SINGLE_CONTACT_FRACTION)?
        {
            single_contact_map(outputs, &fraction, parts)?;
        }
    }
    Ok(())
}

/// d_l/λ over the first two swept variables (a map, hatched where few fines are trapped)
/// and against each of them.
fn inv_lambda_figures(
    outputs: &RunOutputs,
    swept: &[String],
    inv: &[f64],
    inv_err: Option<&[f64]>,
    parts: &mut Parts,
) -> Result<(), String> {
    let scenario = outputs.scenario;
    let group = SWEEP_GROUP;
    let trap_depth = declares(scenario, "trap_depth");
    let trapped_below = measured_mean(outputs, trap_depth, sum::TRAPPED_BELOW)?;
    let reliable = |p: usize| {
        trapped_below
            .as_ref()
            .map(|t| t.get(p).is_some_and(|&n| n >= RELIABLE_TRAPPED))
            .unwrap_or(true)
    };
    if let Some((x, y)) = map_axes(scenario) {
        let (xs, ys, values) = grid(scenario, &x, &y, |p| {
            if reliable(p) { inv[p] } else { f64::NAN }
        });
        let title =
            format!("d_l/λ over ({x}, {y}); hatched: fewer than 100 fines trapped below z0");
        let svg = plot::heatmap_svg(&title, &x, &y, &xs, &ys, &values, "d_l/λ")
            .map_err(|e| e.to_string())?;
        parts.svg(group, "inv_lambda_map", title, svg);
    }
    for (i, x_name) in swept.iter().take(2).enumerate() {
        let figure = curve_figure(
            outputs,
            &format!("d_l/λ against {x_name} ({})", error_words(scenario)),
            x_name,
            "d_l/λ",
            inv,
            inv_err,
        );
        parts.chart(
            group,
            format!(
                "inv_lambda_{}",
                if i == 0 {
                    "x".to_string()
                } else {
                    format!("x{i}")
                }
            ),
            figure,
        );
    }
    Ok(())
}

/// k d_l (raw and debounced), P_t and the measured d_l/λ against the collisional
/// prediction, over Bo (or the first swept variable).
fn collision_figures(
    outputs: &RunOutputs,
    x_bo: Option<&str>,
    inv_lambda: Option<&[f64]>,
    inv_err: Option<&[f64]>,
    parts: &mut Parts,
) -> Result<(), String> {
    let scenario = outputs.scenario;
    let group = SWEEP_GROUP;
    let collisions = declares(scenario, "collisions");
    let probability = declares(scenario, "trapping_probability");
    if let (Some(x_name), Some(k)) = (&x_bo, measured_mean(outputs, collisions, sum::K_DL)?) {
        let mut figure = curve_figure(
            outputs,
            "Collisions per d_l of descent below z0",
            x_name,
            "k d_l",
            &k,
            None,
        );
        if let Some(k_db) = measured_mean(outputs, collisions, sum::K_DL_DEBOUNCED)? {
            let debounced = curve_figure(outputs, "", x_name, "", &k_db, None);
            // Each debounced curve dashed in the colour of its raw count.
            for (i, s) in debounced.series.into_iter().enumerate() {
                let label = format!("{}, debounced", s.label);
                figure.series.push(Series {
                    label,
                    style: Style::Dashed,
                    colour: Some(i),
                    ..s
                });
            }
        }
        parts.chart(group, "k_dl", figure);
    }
    if let (Some(x_name), Some(p_t)) = (&x_bo, measured_mean(outputs, probability, sum::P_T)?) {
        let mut figure = curve_figure(
            outputs,
            "Trapping probability per collision",
            x_name,
            "P_t",
            &p_t,
            None,
        );
        figure.y_label = "P_t = ∫₀^v_cr PDF(v_hor)".into();
        parts.chart(group, "p_t", figure);
    }
    if let (Some(inv), Some(prediction)) = (
        &inv_lambda,
        measured_mean(outputs, probability, sum::COLLISION_PREDICTION)?,
    ) {
        let mut figure = context::new_figure(
            "Measured d_l/λ against the collisional prediction",
            "−k d_l ln(1 − P_t)",
            "d_l/λ",
        );
        let curve_name = x_bo.unwrap_or_default();
        let mut hi: f64 = 0.0;
        for (label, points) in context::curves_over(scenario, curve_name) {
            let pts: Vec<(f64, f64)> = points
                .iter()
                .map(|(_, p)| (prediction[*p], inv[*p]))
                .collect();
            hi = pts
                .iter()
                .flat_map(|(a, b)| [*a, *b])
                .filter(|v| v.is_finite())
                .fold(hi, f64::max);
            if let Some(err) = &inv_err {
                figure.error_bars.push(ErrorBars {
                    series: figure.series.len(),
                    errors: points.iter().map(|(_, p)| err[*p]).collect(),
                });
            }
            figure.series.push(Series::new(label, pts, Style::Points));
        }
        if hi > 0.0 {
            // The reference line in grey and dashed, so that it does not read as a dataset.
            figure.series.push(Series {
                colour: Some(GREY),
                ..Series::new("y = x", vec![(0.0, 0.0), (hi, hi)], Style::Dashed)
            });
        }
        parts.chart(group, "collision_prediction", figure);
    }

    Ok(())
}

/// d_l/λ against μ̃ = μ√(4Bo² − 1): a fine at rest on one sphere holds where μ̃ ≥ 1 (§11.5).
fn mu_tilde_figure(outputs: &RunOutputs, inv: &[f64], parts: &mut Parts) {
    let scenario = outputs.scenario;
    let group = SWEEP_GROUP;
    // μ̃ = μ√(4Bo² − 1): a fine at rest on one sphere holds where μ̃ ≥ 1 (§11.5).
    let mut figure = curve_figure(
        outputs,
        "d_l/λ against the static-friction parameter μ̃",
        "mu",
        "d_l/λ",
        inv,
        None,
    );
    figure.x_label = "μ̃ = μ √(4 Bo² − 1)".into();
    figure.log_x = true;
    for (s, (_, points)) in figure
        .series
        .iter_mut()
        .zip(context::curves_over(scenario, "mu"))
    {
        for ((x, _), (_, p)) in s.points.iter_mut().zip(&points) {
            let bo = context::variable(scenario, *p, "Bo").unwrap_or(f64::NAN);
            let mu = context::variable(scenario, *p, "mu").unwrap_or(f64::NAN);
            *x = if 4.0 * bo * bo > 1.0 {
                mu * (4.0 * bo * bo - 1.0).sqrt()
            } else {
                f64::NAN
            };
        }
    }
    // μ̃ is undefined where 4Bo² ≤ 1 (Bo = 0): such a curve has no point to draw and
    // would only leave an empty legend entry.
    // Each curve keeps the colour it has in the other figures.
    for (i, s) in figure.series.iter_mut().enumerate() {
        s.colour.get_or_insert(i);
    }
    figure
        .series
        .retain(|s| s.points.iter().any(|(x, _)| x.is_finite()));
    figure.markers.push(Marker::vertical(1.0, "μ̃ = 1"));
    parts.chart(group, "inv_lambda_mu_tilde", figure);
}

/// The single-contact share over (Bo, μ), with the static-equilibrium curve μ√(4Bo² − 1) = 1;
/// hatched where few fines are trapped.
fn single_contact_map(
    outputs: &RunOutputs,
    fraction: &[f64],
    parts: &mut Parts,
) -> Result<(), String> {
    let scenario = outputs.scenario;
    let group = SWEEP_GROUP;
    let trap_depth = declares(scenario, "trap_depth");
    let trapped = measured_mean(outputs, trap_depth, sum::TRAPPED)?;
    let ok = |p: usize| {
        trapped
            .as_ref()
            .map(|t| t[p] >= RELIABLE_TRAPPED)
            .unwrap_or(true)
    };
    let (xs, ys, values) = grid(scenario, "Bo", "mu", |p| {
        if ok(p) { fraction[p] } else { f64::NAN }
    });
    let (lo, hi) = (
        xs.first().copied().unwrap_or(0.0),
        xs.last().copied().unwrap_or(0.0),
    );
    let points = (0..=400)
        .map(|i| lo + (hi - lo) * i as f64 / 400.0)
        .filter(|bo| 4.0 * bo * bo > 1.0)
        .map(|bo| (bo, 1.0 / (4.0 * bo * bo - 1.0).sqrt()))
        .collect();
    let curve = MapCurve {
        label: "μ √(4Bo² − 1) = 1".into(),
        points,
    };
    let title = "Share of trapped fines resting on one sphere; hatched: fewer than 100 trapped";
    let svg = plot::heatmap_with_curve_svg(
        title,
        "Bo",
        "mu",
        &xs,
        &ys,
        &values,
        "single-contact fraction",
        Some(&curve),
    )
    .map_err(|e| e.to_string())?;
    parts.svg(group, "single_contact_map", title, svg);
    Ok(())
}

/// For a sweep over the normal law with JKR among the laws: d_l/λ against the Bond number
/// of the actual pull-off force (3πσ r_eff for JKR, 4πσ r_eff for DMT, over m_f g), one
/// line per law, next to the curves against the swept Bo (which, with `bond_dmt`, is the
/// DMT value for both).
pub(super) fn pull_off_figure(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    use crate::physics::contact::normal::dmt::DMT_PULL_OFF_FACTOR;
    let scenario = outputs.scenario;
    // Only where some law's pull-off is not the DMT one that `bond_dmt` sweeps (JKR).
    if scenario.points.len() < 2
        || !scenario.points.iter().any(|s| {
            s.contact
                .normal
                .cohesion()
                .is_some_and(|c| c.pull_off_factor != DMT_PULL_OFF_FACTOR)
        })
    {
        return Ok(());
    }
    let trap_depth = declares(scenario, "trap_depth");
    let (Some(inv), inv_err) = inv_lambda_with_error(outputs, trap_depth)? else {
        return Ok(());
    };
    // Per law: (Bo of the pull-off, d_l/λ, its standard error) per point.
    type Line<'a> = (&'a str, Vec<(f64, f64, f64)>);
    let mut lines: Vec<Line> = Vec::new();
    for (p, scene) in scenario.points.iter().enumerate() {
        if !context::first_replicate(scenario, p) {
            continue; // one value per sweep point: its replicates' mean
        }
        let (r_l, r_f) = (0.5 * scene.large.diameter, 0.5 * scene.fine.diameter);
        let r_eff = r_l * r_f / (r_l + r_f);
        let weight = scene.fine.density * std::f64::consts::PI / 6.0
            * scene.fine.diameter.powi(3)
            * scene.scales.g;
        // The law's name and pull-off k π σ r_eff from its model file (0 without cohesion).
        let normal = &scene.contact.normal;
        let pull_off = normal.cohesion().map_or(0.0, |c| c.pull_off_force(r_eff));
        let law = normal.name();
        let err = inv_err.as_ref().map_or(f64::NAN, |e| e[p]);
        match lines.iter_mut().find(|(l, _)| *l == law) {
            Some((_, pts)) => pts.push((pull_off / weight, inv[p], err)),
            None => lines.push((law, vec![(pull_off / weight, inv[p], err)])),
        }
    }
    let mut figure = context::new_figure(
        &format!(
            "d_l/λ against the Bond number of the actual pull-off force ({})",
            error_words(scenario)
        ),
        "Bo_pull-off = F_pull-off / m_f g (JKR 3πσ r_eff, DMT 4πσ r_eff)",
        "d_l/λ",
    );
    for (law, mut pts) in lines {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        figure.error_bars.push(ErrorBars {
            series: figure.series.len(),
            errors: pts.iter().map(|p| p.2).collect(),
        });
        figure.series.push(Series::new(
            law,
            pts.iter().map(|p| (p.0, p.1)).collect(),
            Style::LinePoints,
        ));
    }
    parts.chart(SWEEP_GROUP, "inv_lambda_pull_off", figure);
    Ok(())
}
