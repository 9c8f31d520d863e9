//! `measure transport`: the moving-bed numbers (docs/physics.md §16). Over a sweep, the
//! percolation velocity, release rate, trapped fraction and D_z against the first swept
//! variable; per point the displacement variance against lag; a table per point with the
//! bed's motion and its regime; and what the data say about trapping and release.

#[allow(unused_imports)]
use super::*;
use super::sweep::curve_figure;
use super::text::with_error;
use crate::measure::transport::schema as tr;

/// The heading of the transport figures.
pub(super) const TRANSPORT_GROUP: &str = "Transport in a moving bed";

/// The bed's motion at point `p`, in words.
fn motion_words(scenario: &Scenario, p: usize) -> String {
    let scene = &scenario.points[p];
    match scene.motion {
        crate::scene::Motion::Static => "static".into(),
        crate::scene::Motion::Vibration {
            amplitude,
            frequency,
            direction,
        } => {
            let axis = ["x", "y", "z"][direction.iter().position(|c| *c == 1.0).unwrap_or(2)];
            format!(
                "vibration along {axis}, A = {} d_l, f t_g = {}",
                f(amplitude / scene.scales.d_l),
                f(frequency * scene.scales.t_g)
            )
        }
    }
}

/// Per point: the displacement variance against lag; over the sweep: the transport numbers
/// against the first swept variable; the section's table and findings.
pub(super) fn section(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let scenario = outputs.scenario;
    if !declares(scenario, "transport") {
        return Ok(());
    }
    let n = scenario.points.len();
    let value = |name: &str| -> Vec<f64> { (0..n).map(|p| summary_value(outputs, name, p)).collect() };
    let gamma: Vec<f64> = scenario
        .points
        .iter()
        .map(|s| s.motion.peak_acceleration_g(s.scales.g))
        .collect();
    let labels = context::point_labels(scenario);
    let regime: Vec<String> = (0..n)
        .map(|p| summary_text_value(outputs, tr::REGIME, p))
        .collect();

    // The displacement variance against lag, per point (is D settled?).
    let msd = context::required_table(outputs, tr::MSD)?;
    for point in shown_points(msd) {
        let rows = context::rows_of_point(msd, point);
        let lag = context::column(&rows, tr::MSD, tr::LAG_TG)?;
        let var_z = context::column(&rows, tr::MSD, tr::VAR_Z_DL2)?;
        let msd_xy = context::column(&rows, tr::MSD, tr::MSD_XY_DL2)?;
        let mut figure = context::new_figure(
            &format!("Displacement spread against lag{}", context::suffix(&labels[point].0)),
            "lag τ / t_g",
            "Var(Δz), ⟨Δx² + Δy²⟩ / d_l²",
        );
        figure.log_x = true;
        figure.log_y = true;
        let positive = |ys: &[f64]| -> Vec<(f64, f64)> {
            lag.iter()
                .zip(ys)
                .filter(|(x, y)| **x > 0.0 && **y > 0.0)
                .map(|(x, y)| (*x, *y))
                .collect()
        };
        figure
            .series
            .push(Series::new("Var(Δz)", positive(&var_z), Style::LinePoints));
        figure
            .series
            .push(Series::new("⟨Δx² + Δy²⟩", positive(&msd_xy), Style::LinePoints));
        parts.chart(TRANSPORT_GROUP, format!("transport_msd_{point}"), figure);
    }

    // Over the sweep, against the variable that moves the bed.
    let x_name = motion_variable(scenario, &gamma);
    if let (Some(x_name), true) = (x_name, n > 1) {
        let (v, v_se) = (value(tr::V_PERC_VG), value(tr::V_PERC_SE_VG));
        let figures = [
            (
                "transport_velocity",
                "Percolation velocity",
                "v_p / v_g (downward)",
                v.clone(),
                Some(v_se.clone()),
            ),
            (
                "transport_release_rate",
                "Release rate of resting fines",
                "release rate × t_g",
                value(tr::RELEASE_RATE_TG),
                None,
            ),
            (
                "transport_trapped_fraction",
                "Share of the interior time at rest",
                "trapped fraction",
                value(tr::TRAPPED_FRACTION),
                None,
            ),
            (
                "transport_d_z",
                "Vertical diffusivity",
                "D_z / (d_l² / t_g)",
                value(tr::D_Z_SUMMARY),
                Some(value(tr::D_Z_SE)),
            ),
        ];
        for (stem, title, y_label, y, err) in figures {
            let figure = curve_figure(outputs, title, &x_name, y_label, &y, err.as_deref());
            parts.chart(TRANSPORT_GROUP, stem.to_string(), figure);
        }
    }

    // The table per point.
    let (v, v_se) = (value(tr::V_PERC_VG), value(tr::V_PERC_SE_VG));
    let (dz, dz_se) = (value(tr::D_Z_SUMMARY), value(tr::D_Z_SE));
    let (dxy, dxy_se) = (value(tr::D_XY_SUMMARY), value(tr::D_XY_SE));
    let (trapped, trap_rate, release_rate) = (
        value(tr::TRAPPED_FRACTION),
        value(tr::TRAP_RATE_TG),
        value(tr::RELEASE_RATE_TG),
    );
    let (episodes, releases) = (value(tr::EPISODE_COUNT), value(tr::RELEASE_COUNT));
    let mut table = String::from(
        "| point | bed | Γ | regime | v_p / v_g | D_z / (d_l²/t_g) | D_xy / (d_l²/t_g) | trapped fraction | trap rate × t_g | release rate × t_g | rests (released) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for p in 0..n {
        table.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} ({}) |\n",
            super::text::case(&labels, p),
            motion_words(scenario, p),
            f(gamma[p]),
            regime[p],
            with_error(v[p], v_se[p]),
            with_error(dz[p], dz_se[p]),
            with_error(dxy[p], dxy_se[p]),
            f(trapped[p]),
            f(trap_rate[p]),
            f(release_rate[p]),
            episodes[p],
            releases[p],
        ));
    }
    let findings = findings(outputs, &gamma, &regime, &v, &v_se, &release_rate, &trapped);
    parts.sections.push(context::Section {
        title: "Measurement `transport`".into(),
        body: format!(
            "How the fines move through the bed's interior (z0 = {} d_l down to one d_l above the bottom), \
             sampled every `interval` in the bed's frame (docs/physics.md §16.3): the percolation velocity v_p \
             (downward, ± the SE between fines), the diffusivities at the longest lag with 200 pairs from 10 \
             fines (the spread-against-lag figures show whether they have settled), the share of the time at \
             rest, and the rest episodes: the trap rate per unit mobile time and the release rate per unit \
             rest time (the exponential estimate with censored rests). Γ = A ω²/g is the bed's peak \
             acceleration. A point is **mobile** when its fines rest less than 5 % of the time, **permanent** \
             when no rest ended before `until` (λ means what it means in the static study), and **dynamic** \
             when rests end (the final depths, and λ, are a snapshot of a balance between trapping and \
             release; docs/physics.md §16.2). Tables: `trap_episodes.parquet`, \
             `transport_msd.parquet`.\n\n{table}\n{findings}",
            f(z0_dl(scenario, 0))
        ),
    });
    Ok(())
}

/// What the points say about the study's open question, read from the numbers: per curve
/// over the first swept variable, the first point where rests end, and how v_p changes
/// from the curve's first point to its last.
fn findings(
    outputs: &RunOutputs,
    gamma: &[f64],
    regime: &[String],
    v: &[f64],
    v_se: &[f64],
    release_rate: &[f64],
    trapped: &[f64],
) -> String {
    let scenario = outputs.scenario;
    let Some(x_name) = motion_variable(scenario, gamma) else {
        return String::new();
    };
    let mut lines = Vec::new();
    for (label, points) in context::curves_over(scenario, &x_name) {
        let (Some(&(_, first)), Some(&(_, last))) = (points.first(), points.last()) else {
            continue;
        };
        if first == last {
            continue;
        }
        let onset = points.iter().find(|(_, p)| regime[*p] == "dynamic");
        let onset_text = match onset {
            Some((x, p)) => format!(
                "rests end from {x_name} = {} on (Γ = {}), at a release rate of {} per t_g there",
                f(*x),
                f(gamma[*p]),
                f(release_rate[*p])
            ),
            None => format!("no rest ends at any {x_name} swept"),
        };
        let regimes: Vec<String> = points
            .iter()
            .map(|(x, p)| format!("{} at {}", regime[*p], f(*x)))
            .collect();
        let change = v[last] - v[first];
        let se = (v_se[last].powi(2) + v_se[first].powi(2)).sqrt();
        let resolved = if se > 0.0 && (change / se).abs() >= 2.0 {
            format!("a change of {:.1} SE", change / se)
        } else {
            "not resolved at 2 SE".to_string()
        };
        lines.push(format!(
            "- {label}: {onset_text}; regimes: {}; the time at rest goes from {} to {}, and v_p from {} to {} v_g \
             between {x_name} = {} and {} ({resolved}).",
            regimes.join(", "),
            f(trapped[first]),
            f(trapped[last]),
            with_error(v[first], v_se[first]),
            with_error(v[last], v_se[last]),
            f(points.first().unwrap().0),
            f(points.last().unwrap().0),
        ));
    }
    if lines.is_empty() {
        return String::new();
    }
    let snapshot: Vec<String> = (0..regime.len())
        .filter(|&p| regime[p] != "permanent" && context::first_replicate(scenario, p))
        .map(|p| super::text::case(&context::point_labels(scenario), p))
        .collect();
    let lambda = if snapshot.is_empty() {
        String::new()
    } else {
        format!(
            "\n\nλ in the results table is a trapping length only where trapping is permanent; at {} it is \
             the depth distribution at `until` (docs/physics.md §16.2).",
            snapshot.join("; ")
        )
    };
    format!(
        "**What the points say.** The study conjectures that a moving bed dislodges trapped fines, so \
         that trapping and release balance instead of trapping being permanent. Per curve over \
         {x_name} (regime at each value):\n\n{}{lambda}\n",
        lines.join("\n")
    )
}

/// The swept variable that moves the bed: the first along whose curves Γ changes (else the
/// first swept variable).
fn motion_variable(scenario: &Scenario, gamma: &[f64]) -> Option<String> {
    let swept = context::numeric_swept(scenario);
    swept
        .iter()
        .find(|name| {
            context::curves_over(scenario, name)
                .iter()
                .any(|(_, c)| c.iter().any(|(_, p)| gamma[*p] != gamma[c[0].1]))
        })
        .or(swept.first())
        .cloned()
}

/// Text summary column `name` at point `p` ("" when absent).
fn summary_text_value(outputs: &RunOutputs, name: &str, p: usize) -> String {
    let points = context::point_column(&outputs.summary);
    let row = points.iter().position(|&q| q == p).unwrap_or(p);
    outputs
        .summary
        .column_string(name)
        .and_then(|c| c.get(row).cloned())
        .unwrap_or_default()
}
