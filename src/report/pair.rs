//! The report of a `pair` experiment (one fine dropped onto one fixed large sphere): the
//! path of every case around the sphere in the x–z plane, coloured by time, for the
//! scenario's fall and for the paper's stated fall of 2 d_f (docs/physics.md §10); the outcomes
//! of both geometries side by side; and why they differ, from the normal impact speed
//! against the critical velocity v_cr of the 1-D normal-collision equation.

use crate::tables::markdown;
use serde_json::json;

use super::context::{self, Parts};
use super::plot::{self, Figure, Series, Style};
use crate::pipeline::RunOutputs;
use crate::scene::Scenario;
use crate::tables::schema::{pair_outcomes as po, trajectory as tr};
use crate::tables::{self, Table};

/// The two geometries: the table of trajectories, the `geometry` value in `pair_outcomes`
/// and the file stem.
const GEOMETRIES: [(&str, &str, &str); 2] = [
    (tr::TABLE, po::SCENARIO, "pair_scenario"),
    (tr::PAPER_TABLE, po::PAPER, "pair_paper"),
];

/// At most this many samples are drawn per path: enough for a smooth curve on ~400 px.
const MAX_PATH_SAMPLES: usize = 2000;

/// One row of `pair_outcomes`.
#[derive(Clone, Debug)]
struct OutcomeRow {
    point: usize,
    geometry: String,
    drop_m: f64,
    impact_speed_ms: f64,
    impact_normal_ms: f64,
    /// v_cr of the case's law with the fine's mass (computed by the pair stage).
    v_cr_ms: f64,
    outcome: String,
    contact_time_s: f64,
    slide_angle_deg: f64,
    rest_angle_deg: f64,
}

/// Figures, sections and the template's `pair` fields for a pair run.
pub fn build(outputs: &RunOutputs) -> Result<Parts, String> {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let rows = outcome_rows(outputs)?;
    let mut parts = Parts::default();

    let mut cases: Vec<serde_json::Value> =
        labels.iter().map(|(label, point)| json!({"label": label, "point": point, "scenario": null, "paper": null})).collect();
    let mut headings = serde_json::Map::new();
    let trajectories = scenario.points[0]
        .measures
        .iter()
        .any(|m| m.is("trajectory"));
    for (table_name, geometry, stem) in GEOMETRIES {
        let table = match context::table_or_raw(outputs, table_name) {
            Some(table) => table,
            None if trajectories => {
                return Err(format!(
                    "the report needs table `{table_name}` (measure trajectory), which the run did not produce"
                ));
            }
            None => {
                headings.insert(geometry.into(), json!(null));
                continue;
            }
        };
        let fall = rows
            .iter()
            .find(|r| r.geometry == geometry)
            .map(|r| r.drop_m / scenario.points[0].scales.d_f);
        let heading = match fall {
            Some(f) => format!(
                "{geometry} geometry, fall {} d_f",
                context::fmt_number(f, 3)
            ),
            None => format!("{geometry} geometry"),
        };
        headings.insert(geometry.into(), json!(heading));
        // The paths are shown by the template's own table of cases, not as detail.
        parts.main_groups.push(heading.clone());
        for (label, point) in &labels {
            let samples = context::rows_of_point(&table, *point);
            if samples.is_empty() {
                continue;
            }
            let outcome = rows
                .iter()
                .find(|r| r.point == *point && r.geometry == geometry)
                .map(|r| r.outcome.clone());
            let title = format!(
                "{label} — {heading}{}",
                outcome.map(|o| format!(": {o}")).unwrap_or_default()
            );
            let figure = path_figure(scenario, *point, &samples, table_name, &title)?;
            let file_stem = format!("{stem}_{point}");
            cases[*point][geometry] = json!({"title": title, "file": format!("{file_stem}.svg")});
            parts.chart(&heading, file_stem, figure);
        }
    }

    cases.retain(|c| !c["scenario"].is_null() || !c["paper"].is_null());
    let outcome_table = outcome_table(scenario, &labels, &rows);
    let explanation = explanation(scenario, &labels, &rows);
    for m in &scenario.points[0].measures {
        let (title, body) = match m.keyword() {
            "outcome" => (
                "Measurement `outcome`",
                "How each case ends (`rebound`, `stick`, `slide_trap`, `slide_detach`; conventions above), with the \
                 last contact time and the angles swept and at rest, for the scenario's fall (`summary.parquet`) and \
                 the paper's fall of 2 d_f (`pair_outcomes.parquet`, both geometries): the results table above.",
            ),
            "trajectory" => (
                "Measurement `trajectory`",
                "The fine's position, velocity, spin and overlap over time relative to the target's centre \
                 (`trajectory.parquet`; `trajectory_paper.parquet` at the paper's fall), drawn above in the x–z plane.",
            ),
            _ => continue,
        };
        parts.sections.push(context::Section {
            title: title.into(),
            body: body.into(),
        });
    }
    parts.summary = summary(&labels, &rows);
    parts.results_table = Some(outcome_table);
    parts.results_notes.push(
        "Both geometries per case; every column is in `pair_outcomes.parquet`, the scenario geometry's also in \
         `summary.parquet`. \"—\": does not apply (e.g. the rest angle of a fine that left the sphere)."
            .into(),
    );
    parts.conventions = vec![
        "Positions in units of d_l with the target's centre at the origin; θ is the polar angle from the top of the target.".into(),
        "Outcomes (docs/physics.md §14.6): `rebound` — the fine leaves at its first impact; `stick` — it stays where it hit; \
         `slide_trap` — it slides along the surface and comes to rest; `slide_detach` — it slides and then leaves the surface."
            .into(),
        "v_cr is the critical velocity of the 1-D normal-collision equation for the case's contact law with the fine's mass \
         (the target is fixed); a head-on impact slower than v_cr sticks."
            .into(),
    ];
    parts.extra.insert(
        "pair".into(),
        json!({
            "cases": cases,
            "headings": headings,
            "explanation": explanation,
        }),
    );
    Ok(parts)
}

/// The outcome of every case in each geometry, in one paragraph per geometry.
fn summary(labels: &[(String, usize)], rows: &[OutcomeRow]) -> String {
    let geometries: Vec<&str> = GEOMETRIES
        .iter()
        .map(|g| g.1)
        .filter(|g| rows.iter().any(|r| r.geometry == *g))
        .collect();
    if geometries.is_empty() {
        return String::new();
    }
    let mut text = format!(
        "Outcome of each case ({}):\n",
        geometries
            .iter()
            .map(|g| format!("{g} geometry"))
            .collect::<Vec<_>>()
            .join(" / ")
    );
    for (label, point) in labels {
        let outcomes: Vec<String> = geometries
            .iter()
            .map(|g| {
                rows.iter()
                    .find(|r| r.point == *point && r.geometry == *g)
                    .map_or("—".to_string(), |r| format!("**{}**", r.outcome))
            })
            .collect();
        text += &format!("\n- {}: {}", markdown::text(label), outcomes.join(" / "));
    }
    text
}

/// The rows of `pair_outcomes` (both geometries of every case).
fn outcome_rows(outputs: &RunOutputs) -> Result<Vec<OutcomeRow>, String> {
    let t = context::required_table(outputs, po::TABLE)?;
    let nums = |name: &str| context::column(t, po::TABLE, name);
    let text = |name: &str| context::text_column(t, po::TABLE, name);
    let points = context::point_column(t);
    let (geometry, outcome) = (text(po::GEOMETRY)?, text(po::OUTCOME)?);
    let (drop, speed, normal, v_cr) = (
        nums(po::DROP_M)?,
        nums(po::IMPACT_SPEED_MS)?,
        nums(po::IMPACT_NORMAL_MS)?,
        nums(po::V_CR_MS)?,
    );
    let (contact, slide, rest) = (
        nums(po::CONTACT_TIME_S)?,
        nums(po::SLIDE_ANGLE_DEG)?,
        nums(po::REST_ANGLE_DEG)?,
    );
    Ok((0..t.len())
        .map(|i| OutcomeRow {
            point: points.get(i).copied().unwrap_or(i),
            geometry: geometry[i].clone(),
            drop_m: drop[i],
            impact_speed_ms: speed[i],
            impact_normal_ms: normal[i],
            v_cr_ms: v_cr[i],
            outcome: outcome[i].clone(),
            contact_time_s: contact[i],
            slide_angle_deg: slide[i],
            rest_angle_deg: rest[i],
        })
        .collect())
}

/// The fine centre's path in the x–z plane (units of d_l, target centre at the origin)
/// coloured by t/t_g, the target's outline and the fine's outline at the end; equal aspect
/// so that the sphere is round.
fn path_figure(
    scenario: &Scenario,
    point: usize,
    samples: &Table,
    table_name: &str,
    title: &str,
) -> Result<Figure, String> {
    let scales = &scenario.points[point].scales;
    let d_l = scales.d_l;
    let x = context::column(samples, table_name, tr::X_M)?;
    let z = context::column(samples, table_name, tr::Z_M)?;
    let t = context::column(samples, table_name, tr::T_S)?;
    let n = x.len().min(z.len()).min(t.len());
    let stride = n.div_ceil(MAX_PATH_SAMPLES).max(1);
    let mut keep: Vec<usize> = (0..n).step_by(stride).collect();
    if n > 0 && keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    let path: Vec<(f64, f64)> = keep.iter().map(|&i| (x[i] / d_l, z[i] / d_l)).collect();
    let time: Vec<f64> = keep.iter().map(|&i| t[i] / scales.t_g).collect();

    let mut figure = context::new_figure(title, "x / d_l", "z / d_l");
    figure.equal_aspect = true;
    figure.size = Some((760, 560));
    figure.colour_label = "t / t_g".into();
    figure.series.push(Series::new(
        "target",
        plot::circle_outline(0.0, 0.0, 0.5, 120),
        Style::Line,
    ));
    if let Some(&(xe, ze)) = path.last() {
        let r_f = 0.5 * scales.d_f / d_l;
        figure.series.push(Series::new(
            "fine (end)",
            plot::circle_outline(xe, ze, r_f, 48),
            Style::Line,
        ));
    }
    figure.series.push(Series {
        label: "fine centre".into(),
        points: path,
        style: Style::Line,
        colour_by: Some(time),
        ..Series::default()
    });
    Ok(figure)
}

/// Both geometries per case: fall, impact speeds, v_cr, outcome, contact time, angles.
fn outcome_table(scenario: &Scenario, labels: &[(String, usize)], rows: &[OutcomeRow]) -> String {
    let mut ordered: Vec<&OutcomeRow> = Vec::new();
    for (_, point) in labels {
        for (_, geometry, _) in GEOMETRIES {
            ordered.extend(
                rows.iter()
                    .filter(|r| r.point == *point && r.geometry == geometry),
            );
        }
    }
    if ordered.is_empty() {
        return "*No outcomes were recorded.*".into();
    }
    let scales = |r: &OutcomeRow| &scenario.points[r.point].scales;
    // A value that does not apply (e.g. the rest angle of a fine that left) prints as —.
    let column = |value: &dyn Fn(&OutcomeRow) -> f64| -> Vec<Option<f64>> {
        ordered
            .iter()
            .map(|r| Some(value(r)).filter(|v| v.is_finite()))
            .collect()
    };
    let table = Table::new()
        .string(
            "case",
            ordered.iter().map(|r| labels[r.point].0.clone()).collect(),
        )
        .string(
            "geometry",
            ordered.iter().map(|r| r.geometry.clone()).collect(),
        )
        .opt_f64("fall (d_f)", column(&|r| r.drop_m / scales(r).d_f))
        .opt_f64("impact speed (m/s)", column(&|r| r.impact_speed_ms))
        .opt_f64("normal impact v_n (m/s)", column(&|r| r.impact_normal_ms))
        .opt_f64("v_cr (m/s)", column(&|r| r.v_cr_ms))
        .opt_f64("v_n / v_cr", column(&|r| r.impact_normal_ms / r.v_cr_ms))
        .string(
            "outcome",
            ordered.iter().map(|r| r.outcome.clone()).collect(),
        )
        .opt_f64(
            "contact time (t_c)",
            column(&|r| r.contact_time_s / scales(r).t_c),
        )
        .opt_f64("slide angle (°)", column(&|r| r.slide_angle_deg))
        .opt_f64("rest angle (°)", column(&|r| r.rest_angle_deg));
    tables::markdown(&table, 100, 3)
}

/// Why the geometries differ, from the numbers: per geometry the impact, where v_n stands
/// against v_cr, and the outcomes.
fn explanation(scenario: &Scenario, labels: &[(String, usize)], rows: &[OutcomeRow]) -> String {
    let f = |x: f64| context::fmt_number(x, 3);
    let scales = &scenario.points[0].scales;
    let mut paragraphs = Vec::new();
    let mut outcomes_by_geometry: Vec<Vec<(usize, String)>> = Vec::new();
    for (_, geometry, _) in GEOMETRIES {
        let rows: Vec<&OutcomeRow> = rows.iter().filter(|r| r.geometry == geometry).collect();
        let Some(first) = rows.first() else { continue };
        outcomes_by_geometry.push(rows.iter().map(|r| (r.point, r.outcome.clone())).collect());
        let (v, v_n) = (first.impact_speed_ms, first.impact_normal_ms);
        let mut text = format!(
            "**{geometry} geometry** (fall {} d_f): ",
            f(first.drop_m / scales.d_f)
        );
        if v.is_finite() && v_n.is_finite() && v > 0.0 {
            // Free fall: the velocity is vertical, so v_n = v cos θ at the contact point.
            let cos_theta = (v_n / v).clamp(-1.0, 1.0);
            let v_t = (v * v - v_n * v_n).max(0.0).sqrt();
            let centripetal = v_t * v_t / (0.5 * (scales.d_l + scales.d_f));
            text += &format!(
                "the fine hits at {} m/s, at θ = {}° from the top, with normal component v_n = {} m/s \
                 ({} v_g) and tangential component {} m/s. ",
                f(v),
                f(cos_theta.acos().to_degrees()),
                f(v_n),
                f(v_n / scales.v_g),
                f(v_t)
            );
            let above: Vec<String> = rows
                .iter()
                .filter(|r| r.impact_normal_ms > r.v_cr_ms)
                .map(|r| {
                    format!(
                        "{} (v_cr = {} m/s)",
                        markdown::text(&labels[r.point].0),
                        f(r.v_cr_ms)
                    )
                })
                .collect();
            let below: Vec<String> = rows
                .iter()
                .filter(|r| r.impact_normal_ms <= r.v_cr_ms)
                .map(|r| {
                    format!(
                        "{} (v_cr = {} m/s)",
                        markdown::text(&labels[r.point].0),
                        f(r.v_cr_ms)
                    )
                })
                .collect();
            if below.is_empty() {
                text += &format!("v_n exceeds v_cr in every case: {}. ", above.join("; "));
            } else if above.is_empty() {
                text += &format!("v_n is below v_cr in every case: {}. ", below.join("; "));
            } else {
                text += &format!(
                    "v_n exceeds v_cr for {} and is below it for {}. ",
                    above.join("; "),
                    below.join("; ")
                );
            }
            text += &format!(
                "Sliding on with the impact's tangential speed would need a centripetal acceleration \
                 of up to v_t²/(R_l + R_f) = {} m/s² against g cos θ = {} m/s². ",
                f(centripetal),
                f(scales.g * cos_theta)
            );
        }
        let outcomes: Vec<String> = rows
            .iter()
            .map(|r| format!("{}: {}", markdown::text(&labels[r.point].0), r.outcome))
            .collect();
        let all_same = rows.iter().all(|r| r.outcome == first.outcome);
        if all_same && rows.len() > 1 {
            text += &format!("Every case ends as `{}`.", first.outcome);
        } else {
            text += &format!("Outcomes: {}.", outcomes.join("; "));
        }
        paragraphs.push(text);
    }
    if outcomes_by_geometry.len() == 2 {
        let differ: Vec<String> = outcomes_by_geometry[0]
            .iter()
            .filter_map(|(p, o)| {
                let other = outcomes_by_geometry[1].iter().find(|(q, _)| q == p)?;
                (other.1 != *o).then(|| {
                    format!(
                        "{} (`{o}` against `{}`)",
                        markdown::text(&labels[*p].0),
                        other.1
                    )
                })
            })
            .collect();
        if differ.is_empty() {
            paragraphs.push("Both geometries give the same outcome in every case.".into());
        } else {
            paragraphs.push(format!(
                "The geometries differ for {}. The normal impact speed decides: above v_cr the \
                 normal rebound cannot be held by cohesion (the 1-D equation of docs/physics.md §3 with \
                 m = m_f), and the fine leaves; below it the contact survives the impact and \
                 friction and cohesion then decide between sticking, sliding to rest and sliding \
                 off (docs/physics.md §10, §14.6). The tool reports what the equations give; it is \
                 not tuned towards the paper's text.",
                differ.join("; ")
            ));
        }
    }
    if paragraphs.is_empty() {
        return "*No outcomes were recorded, so the geometries cannot be compared.*".into();
    }
    paragraphs.join("\n\n")
}
