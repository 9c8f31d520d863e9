//! The report of a `collision` experiment: e_eff against v0/v_g per Bond number, v_cr
//! against Bo per restitution, the force law per contact law (full range and zoomed on the
//! cohesive range), and the solver's cost against its error.

use super::context::{self, Parts, Section, new_figure};
use super::plot::{Series, Style};
use crate::pipeline::RunOutputs;
use crate::tables::schema::{self, force_curve as fc, restitution as rest, solver_accuracy as acc};
use crate::tables::{self, Table};

/// The figure group of the sweep-level figures.
const MAIN: &str = "Figures";

/// Figures (written as SVG next to the report), summary and sections for a collision run.
pub fn build(outputs: &RunOutputs) -> Result<Parts, String> {
    let mut parts = Parts {
        main_groups: vec![MAIN.into()],
        ..Parts::default()
    };
    let scenario = outputs.scenario;
    let groups = context::point_groups(scenario);
    let labels = context::point_labels(scenario);
    let declared = |keyword: &str| {
        // A keyword that no measurement has is a typo here (it would hide a figure).
        assert!(
            crate::measure::ROWS.iter().any(|r| r.name == keyword),
            "{keyword}"
        );
        scenario.points[0].measures.iter().any(|m| m.is(keyword))
    };
    if declared("restitution") {
        restitution_figures(outputs, &groups, &labels, &mut parts)?;
    }
    let v_cr = if declared("critical_velocity") {
        Some(context::column(
            &outputs.summary,
            schema::summary::TABLE,
            schema::summary::V_CR_VG,
        )?)
    } else {
        None
    };
    if let Some(v_cr) = v_cr.as_ref().filter(|_| scenario.points.len() > 1) {
        critical_velocity_figure(&groups, v_cr, &mut parts);
    }
    let mut pull_off = Vec::new();
    if declared("force_curve") {
        let table = context::required_table(outputs, fc::TABLE)?;
        force_curve_figures(outputs, table, &mut parts, &mut pull_off)?;
    }

    parts.summary = summary(outputs, &labels, v_cr.as_deref(), &pull_off)?;
    results(outputs, &labels, v_cr.as_ref(), &mut parts)?;
    parts.conventions = vec![
        "Speeds in m/s and in units of v_g = √(g d_l); overlaps δ in units of d_f (δ > 0 in contact, δ < 0 a gap); forces in units of the fine's weight m_f g.".into(),
        "e_eff is the rebound speed over the impact speed of a head-on impact on the fixed large sphere (0 when the fine sticks); v_cr is the smallest impact speed at which it rebounds, found by bisection.".into(),
        "The Bond number Bo is the pull-off force over the fine's weight; `bond_dmt` sets σ through the DMT pull-off 4πσ r_eff for either law, so a JKR contact with the same σ has the smaller pull-off 3πσ r_eff (Bo_JKR = ¾ Bo_DMT).".into(),
    ];

    measurement_sections(scenario, &pull_off, &mut parts);
    solver_accuracy_section(outputs, &mut parts)?;
    Ok(parts)
}

/// e_eff against v0/v_g, one figure per group of points, and a caveat where an overlap goes
/// past Hertz's small-contact range.
fn restitution_figures(
    outputs: &RunOutputs,
    groups: &context::PointGroups,
    labels: &[(String, usize)],
    parts: &mut Parts,
) -> Result<(), String> {
    let scenario = outputs.scenario;
    let f = |x: f64| context::fmt_number(x, 3);
    let table = context::required_table(outputs, rest::TABLE)?;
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
            let (x, y) = columns_for_point(table, rest::TABLE, *point, rest::V0_VG, rest::E_EFF)?;
            figure.series.push(Series::new(
                label,
                x.into_iter().zip(y).collect(),
                Style::LinePoints,
            ));
        }
        parts.chart(
            MAIN,
            format!("restitution{}", context::file_suffix(figure_label)),
            figure,
        );
    }
    // Overlaps past Hertz's small-contact range: the numbers are the model's, not a
    // contact's (the percolation engine stops there).
    let limit = crate::physics::params::MAX_HERTZ_OVERLAP_DF;
    let mut deepest: Option<(f64, usize, f64)> = None;
    for (_, point) in labels {
        let (v0, overlap) =
            columns_for_point(table, rest::TABLE, *point, rest::V0_VG, rest::MAX_OVERLAP_M)?;
        let d_f = scenario.points[*point].scales.d_f;
        for (v, o) in v0.into_iter().zip(overlap) {
            if o / d_f > deepest.map_or(limit, |d| d.0) {
                deepest = Some((o / d_f, *point, v));
            }
        }
    }
    if let Some((overlap, point, v0)) = deepest {
        parts.caveats.push(format!(
            "The deepest overlap of these collisions is {} d_f (at {}, v0 = {} v_g), past \
             {limit} d_f, where Hertz's small-contact theory no longer holds and the \
             percolation engine stops a run: e_eff at such speeds is the model's \
             extrapolation, not a physical contact's.",
            f(overlap),
            tables::markdown::text(&labels[point].0),
            f(v0)
        ));
    }
    Ok(())
}

/// v_cr against the first swept variable (more than one point).
fn critical_velocity_figure(groups: &context::PointGroups, v_cr: &[f64], parts: &mut Parts) {
    let (x_name, curves) = (&groups.x_name, &groups.curves);
    let mut figure = new_figure(
        "Critical sticking velocity",
        &match x_name {
            Some(name) => name.to_string(),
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
    parts.chart(MAIN, "critical_velocity", figure);
}

/// The summary: v_cr per point (or its range), and the pull-off of each law.
fn summary(
    outputs: &RunOutputs,
    labels: &[(String, usize)],
    v_cr: Option<&[f64]>,
    pull_off: &[String],
) -> Result<String, String> {
    let scenario = outputs.scenario;
    let f = |x: f64| context::fmt_number(x, 3);
    let mut summary = Vec::new();
    if let Some(v_cr) = v_cr {
        let v_ms = context::column(
            &outputs.summary,
            schema::summary::TABLE,
            schema::summary::V_CR_MS,
        )?;
        let n = scenario.points.len();
        let line = |p: usize| {
            format!(
                "v_cr = {} m/s ({} v_g) at {}",
                f(v_ms.get(p).copied().unwrap_or(f64::NAN)),
                f(v_cr[p]),
                tables::markdown::text(&labels[p].0)
            )
        };
        if n <= 6 {
            summary.push(format!(
                "Critical sticking velocity (below it a head-on impact sticks): {}.",
                (0..n).map(line).collect::<Vec<_>>().join("; ")
            ));
        } else {
            // The range where anything sticks (v_cr = 0 without cohesion is stated below).
            let finite: Vec<usize> = (0..n)
                .filter(|&p| v_cr[p].is_finite() && v_cr[p] > 0.0)
                .collect();
            let lo = finite
                .iter()
                .copied()
                .min_by(|&a, &b| v_cr[a].total_cmp(&v_cr[b]));
            let hi = finite
                .iter()
                .copied()
                .max_by(|&a, &b| v_cr[a].total_cmp(&v_cr[b]));
            if let (Some(lo), Some(hi)) = (lo, hi) {
                summary.push(format!(
                    "Critical sticking velocity over the {n} points: from {} to {} (table below; below v_cr a head-on impact sticks).",
                    line(lo),
                    line(hi)
                ));
            }
        }
        let zero: Vec<usize> = (0..n)
            .filter(|&p| context::variable(scenario, p, "Bo") == Some(0.0))
            .collect();
        if !zero.is_empty() && zero.iter().all(|&p| v_cr[p] == 0.0) && n > 1 {
            summary.push(
                "Without cohesion (Bo = 0) nothing sticks: v_cr = 0 there, and the model's e_eff is e_n at every speed (docs/physics.md §3.4)."
                    .into(),
            );
        }
    }
    if !pull_off.is_empty() {
        summary.push(format!(
            "Pull-off force of the static force law (its largest tension, docs/physics.md §2.2–2.4), in units of the fine's weight m_f g: {}.",
            pull_off.join("; ")
        ));
    }
    Ok(summary.join(" "))
}

/// The results table (v_cr per point) or, without a scalar measurement, where the curves are.
fn results(
    outputs: &RunOutputs,
    labels: &[(String, usize)],
    v_cr: Option<&Vec<f64>>,
    parts: &mut Parts,
) -> Result<(), String> {
    if let Some(v_cr) = v_cr {
        let v_ms = context::column(
            &outputs.summary,
            schema::summary::TABLE,
            schema::summary::V_CR_MS,
        )?;
        let table = Table::new()
            .string("case", labels.iter().map(|(l, _)| l.clone()).collect())
            .f64("v_cr (m/s)", v_ms)
            .f64("v_cr / v_g", v_cr.clone());
        parts.results_table = Some(tables::markdown(&table, 200, 4));
        parts.results_notes.push(format!(
            "All columns, with the swept values in SI units, are in `summary.parquet`{}.",
            if context::table(outputs, rest::TABLE).is_some() {
                "; e_eff per impact speed is in `restitution.parquet`"
            } else {
                ""
            }
        ));
    } else {
        // Only the tables this run wrote (a report must not name a file that is not there).
        let curves: Vec<String> = [fc::TABLE, rest::TABLE]
            .iter()
            .filter(|t| context::table(outputs, t).is_some())
            .map(|t| format!("`{t}.parquet`"))
            .collect();
        parts.results_table = Some(format!(
            "This scenario declares no scalar measurement; the curves are in the figures above and in the tables ({}).",
            curves.join(", ")
        ));
    }
    Ok(())
}

/// One section per declared measurement.
fn measurement_sections(scenario: &crate::scene::Scenario, pull_off: &[String], parts: &mut Parts) {
    for m in &scenario.points[0].measures {
        let (title, body) = match m.keyword() {
            "restitution" => (
                "Measurement `restitution`",
                "e_eff of a head-on impact at every speed of `speeds`, per point (`restitution.parquet`: also whether \
                 the fine stuck, the contact time, the largest overlap and the solver's step count), drawn above \
                 against v0/v_g; e_eff = 0 where the fine sticks."
                    .to_string(),
            ),
            "critical_velocity" => (
                "Measurement `critical_velocity`",
                "v_cr: the impact speed separating sticking from rebound, bracketed and bisected on the 1-D equation \
                 (`v_cr_ms`, `v_cr_vg` in `summary.parquet`; the results table above)."
                    .to_string(),
            ),
            "force_curve" => (
                "Measurement `force_curve`",
                format!(
                    "The static normal force at {} overlaps per point (`force_curve.parquet`, with the JKR loading and \
                     unloading branches), drawn above in full and near contact. {}",
                    crate::measure::force_curve::overlaps(m).len(),
                    if pull_off.is_empty() {
                        String::new()
                    } else {
                        format!("Pull-off force: {}.", pull_off.join("; "))
                    }
                ),
            ),
            _ => continue,
        };
        parts.sections.push(Section {
            title: title.into(),
            body,
        });
    }
}

/// The normal-collision solver's cost against its error (Bo = 0, where e_eff = e_n exactly).
fn solver_accuracy_section(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    if let Some(table) = context::table(outputs, acc::TABLE) {
        let first_point = context::point_column(table).first().copied().unwrap_or(0);
        let mut rows = context::rows_of_point(table, first_point);
        // Seconds per solve come from the stage-internal timing table (not reproducible,
        // so not in solver_accuracy.parquet).
        let timing = outputs
            .stages
            .iter()
            .find(|s| {
                s.points.contains(&first_point)
                    && s.output.tables.iter().any(|(n, _)| n == acc::TIMING_TABLE)
            })
            .and_then(|s| s.output.tables.iter().find(|(n, _)| n == acc::TIMING_TABLE))
            .map(|(_, t)| context::column(t, acc::TIMING_TABLE, acc::SECONDS_PER_SOLVE))
            .transpose()?;
        if let Some(seconds) = timing.filter(|s| s.len() == rows.len()) {
            rows = rows.f64(acc::SECONDS_PER_SOLVE, seconds);
        }
        parts.sections.push(Section {
            title: "Cost against error of the normal-collision solver".into(),
            body: format!(
                "Adaptive Dormand–Prince 5(4) with relative tolerance `rtol`. The error is that of e_eff at Bo = 0, \
                 where the exact answer is e_n for every impact speed (docs/physics.md §3.4); shown for sweep point {first_point}.\n\n{}",
                tables::markdown(&rows, 20, 4)
            ),
        });
    }
    Ok(())
}

/// The force law per point, whole range and zoomed on the cohesive range near contact
/// (where the laws differ: DMT's jump of F_c at δ = 0, JKR's hysteresis down to −δ_c); one
/// colour per law, JKR's unloading branch dashed over its loading branch. Pushes each law's
/// largest tension (in m_f g) to `pull_off`.
fn force_curve_figures(
    outputs: &RunOutputs,
    table: &Table,
    parts: &mut Parts,
    pull_off: &mut Vec<String>,
) -> Result<(), String> {
    let scenario = outputs.scenario;
    let law_swept = scenario.swept.iter().any(|n| {
        scenario.points[0]
            .variables
            .iter()
            .any(|v| v.name == *n && matches!(v.value, crate::scene::VariableValue::Text(_)))
    });
    // The legend names the law with σ and its unit when the law is what is swept.
    let legend = |point: usize, label: &str| {
        let law = context::normal_label(&scenario.points[point].contact.normal);
        if law_swept {
            let others: Vec<&str> = label
                .split(", ")
                .filter(|part| !part.contains('('))
                .filter(|part| !part.starts_with("law = "))
                .collect();
            if others.is_empty() {
                law
            } else {
                format!("{law}, {}", others.join(", "))
            }
        } else {
            label.to_string()
        }
    };
    let weight_forces = &context::column(table, fc::TABLE, fc::FORCE_OVER_WEIGHT)?;
    let overlaps = &context::column(table, fc::TABLE, fc::OVERLAP_DF)?;
    let tension = weight_forces.iter().fold(0.0f64, |m, f| m.max(-f));
    let zoom_limit = overlaps
        .iter()
        .zip(weight_forces)
        .filter(|(_, f)| **f <= 4.0 * tension.max(1.0))
        .map(|(o, _)| *o)
        .fold(f64::NEG_INFINITY, f64::max);
    // The zoom starts a little before the deepest tension at negative overlap (JKR's −δ_c),
    // not at the far end of the gap where every law is zero.
    let tension_start = overlaps
        .iter()
        .zip(weight_forces)
        .filter(|(_, f)| **f != 0.0)
        .map(|(o, _)| *o)
        .fold(0.0f64, f64::min);
    let zoom_start = (3.0 * tension_start).min(-0.1 * zoom_limit.max(0.0));
    let labels = context::point_labels(scenario);
    // The law's own pull-off and branch ends (§2.2–2.4), which a sampled grid misses: a
    // jump at δ = 0 falls between two samples, −δ_c rarely is one.
    let weight = |point: usize| {
        let scene = &scenario.points[point];
        scene.fine.mass() * scene.scales.g
    };
    let ends = |point: usize| crate::physics::collision::force_law_ends(&scenario.points[point]);
    // The sampled range of either branch (JKR's loading branch starts above 0): exact ends
    // are drawn only inside it.
    let (lo, hi) = overlaps
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &o| {
            (a.min(o), b.max(o))
        });
    for (label, point) in &labels {
        let (_, force) = ends(*point);
        pull_off.push(format!(
            "{}: {} m_f g",
            legend(*point, label),
            context::fmt_number(force / weight(*point), 3)
        ));
    }
    for (stem, title, start, limit) in [
        (
            "force_curve",
            "Normal force against overlap (full range; zoom below)",
            f64::NEG_INFINITY,
            f64::INFINITY,
        ),
        (
            "force_curve_contact",
            "Normal force near contact (cohesive range)",
            zoom_start,
            zoom_limit,
        ),
    ] {
        let mut figure = new_figure(
            title,
            "overlap δ / d_f",
            "normal force F_n / fine weight m_f g",
        );
        figure.size = Some((900, 520));
        for (k, (label, point)) in labels.iter().enumerate() {
            for branch in [fc::LOADING, fc::UNLOADING] {
                let (x, y) = branch_columns(table, *point, branch)?;
                let mut points: Vec<(f64, f64)> = x.into_iter().zip(y).collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                // The exact ends inside the sampled range: DMT's jump drawn vertical at
                // δ = 0 (after the sample there, F = 0), JKR's branches ending where they do.
                let d_f = scenario.points[*point].scales.d_f;
                for end in ends(*point).0.iter().filter(|e| e.branch == branch) {
                    let at = end.overlap / d_f;
                    if at >= lo && at <= hi {
                        let k = points.partition_point(|(o, _)| *o <= at);
                        points.insert(k, (at, end.force / weight(*point)));
                    }
                }
                points.retain(|(o, _)| *o >= start && *o <= limit);
                if points.is_empty() {
                    continue;
                }
                let name = if branch == fc::LOADING {
                    legend(*point, label)
                } else {
                    format!("{}, unloading", legend(*point, label))
                };
                let style = if branch == fc::LOADING {
                    Style::Line
                } else {
                    Style::Dashed
                };
                let mut series = Series::new(&name, points, style);
                series.colour = Some(k);
                figure.series.push(series);
            }
        }
        figure
            .markers
            .push(super::plot::Marker::horizontal(0.0, "F_n = 0"));
        parts.chart(MAIN, stem, figure);
    }
    Ok(())
}

/// Columns `x` and `y` of the rows of point `point`.
fn columns_for_point(
    table: &Table,
    table_name: &str,
    point: usize,
    x: &str,
    y: &str,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let t = context::rows_of_point(table, point);
    Ok((
        context::column(&t, table_name, x)?,
        context::column(&t, table_name, y)?,
    ))
}

/// (δ/d_f, F/m_f g) of branch `branch` (loading or unloading) of point `point`.
fn branch_columns(
    table: &Table,
    point: usize,
    branch: &str,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let points = context::point_column(table);
    let branches = context::text_column(table, fc::TABLE, fc::BRANCH)?;
    let mask: Vec<bool> = points
        .iter()
        .zip(branches)
        .map(|(&p, b)| p == point && b == branch)
        .collect();
    let t = table.filter(&mask);
    Ok((
        context::column(&t, fc::TABLE, fc::OVERLAP_DF)?,
        context::column(&t, fc::TABLE, fc::FORCE_OVER_WEIGHT)?,
    ))
}
