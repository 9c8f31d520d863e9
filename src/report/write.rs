//! Writing a run's report: each experiment's module builds its [`Parts`], this module draws
//! the figures to SVG next to `report.md` and renders the MiniJinja context (scenario,
//! parameters, results, provenance).

use serde::Serialize;
use std::path::{Path, PathBuf};

use super::context::{Drawing, Parts, Section, fmt_number, normal_label, value_text};
use super::plot;
use crate::pipeline::RunOutputs;
use crate::scene::{Experiment, Scenario};
use crate::tables;

#[derive(Serialize)]
struct FigureRef {
    title: String,
    file: String,
}

#[derive(Serialize)]
struct FigureGroup {
    title: String,
    figures: Vec<FigureRef>,
}

/// Render the figures and `report.md` into `out_dir`; returns the paths written.
pub fn write_report(outputs: &RunOutputs, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let scenario = outputs.scenario;
    let (parts, template) = match &scenario.points[0].experiment {
        Experiment::Collision { .. } => (super::collision::build(outputs)?, "collision.md.j2"),
        Experiment::Pair { .. } => (super::pair::build(outputs)?, "pair.md.j2"),
        Experiment::Percolation { .. } => {
            (super::percolation::build(outputs)?, "percolation.md.j2")
        }
    };
    let Parts {
        figures,
        main_groups,
        group_text,
        mut sections,
        summary,
        caveats,
        conventions,
        results_table,
        results_notes,
        extra,
    } = parts;
    let mut written = Vec::new();
    let mut refs = Vec::new();
    let mut groups: Vec<FigureGroup> = Vec::new();
    for (group, stem, drawing) in &figures {
        let svg = match drawing {
            Drawing::Chart(figure) => {
                plot::render_svg(figure).map_err(|e| format!("figure {stem}: {e}"))?
            }
            Drawing::Svg { svg, .. } => svg.clone(),
        };
        let file = format!("{stem}.svg");
        let path = out_dir.join(&file);
        super::write_atomic(&path, svg.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
        let title = drawing.title().to_string();
        refs.push(FigureRef {
            title: title.clone(),
            file: file.clone(),
        });
        match groups.iter_mut().find(|g| g.title == *group) {
            Some(g) => g.figures.push(FigureRef { title, file }),
            None => groups.push(FigureGroup {
                title: group.clone(),
                figures: vec![FigureRef { title, file }],
            }),
        }
    }
    // Groups with text but no figure still get their heading, where the text was given.
    for (title, _) in &group_text {
        if !groups.iter().any(|g| g.title == *title) {
            groups.push(FigureGroup {
                title: title.clone(),
                figures: Vec::new(),
            });
        }
    }
    let text_of = |title: &str| {
        group_text
            .iter()
            .filter(|(t, _)| t == title)
            .map(|(_, body)| body.as_str())
            .collect::<Vec<_>>()
            .join("\n\n")
    };
    let main_figures: Vec<&FigureGroup> = main_groups
        .iter()
        .filter_map(|title| groups.iter().find(|g| g.title == *title))
        .collect();
    let detail_groups: Vec<serde_json::Value> = groups
        .iter()
        .filter(|g| !main_groups.contains(&g.title))
        .map(|g| {
            serde_json::json!({
                "title": if g.title.is_empty() { "Figures" } else { g.title.as_str() },
                "text": text_of(&g.title),
                "figures": g.figures,
            })
        })
        .collect();
    sections.push(parameters_section(scenario));
    let stages: Vec<_> = outputs.records.iter().collect();
    let provenance = outputs.provenance;
    let total_seconds = provenance
        .started
        .and_then(|t| t.elapsed().ok())
        .map(|d| d.as_secs_f64());
    let mut context = serde_json::json!({
        "scenario": {
            "name": scenario.name,
            "path": scenario.path.display().to_string(),
            "source": scenario.source,
            "hash": blake3::hash(scenario.source.as_bytes()).to_hex().to_string(),
            "seed": seed_text(scenario),
            "experiment": scenario.points[0].experiment.keyword(),
            "points": scenario.points.len(),
        },
        "summary": summary,
        "caveats": caveats,
        "conventions": conventions,
        "main_figures": main_figures,
        "detail_groups": detail_groups,
        "parameters_table": parameters_table(scenario),
        "results_table": results_table
            .unwrap_or_else(|| tables::markdown(&outputs.summary, 200, 4)),
        "results_notes": results_notes,
        "figures": refs,
        "figure_groups": groups,
        "sections": sections,
        "accuracy_table": "",
        "net_damping": scenario.points.iter().any(|p| {
            p.contact
                .damping
                .as_ref()
                .is_some_and(|d| d.from_net_force())
        }),
        "provenance": {
            "version": super::provenance::version(),
            "commit": super::provenance::git_commit(),
            "date": provenance.started.map(super::provenance::utc_text),
            "command_line": provenance.command_line,
            "overrides": provenance.overrides,
            "threads": provenance.threads,
            "total_seconds": total_seconds,
            "warnings": provenance.warnings,
            "stage_times": stage_times(outputs.records),
            "stages": stages,
        },
    });
    if let Some(map) = context.as_object_mut() {
        map.extend(extra);
    }
    let markdown = super::render(template, context).map_err(|e| e.to_string())?;
    let path = out_dir.join("report.md");
    super::write_atomic(&path, markdown.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    written.push(path);
    Ok(written)
}

/// Seconds per stage kind, in first-appearance order: {stage, count, ran, seconds}.
fn stage_times(records: &[crate::pipeline::StageRecord]) -> Vec<serde_json::Value> {
    let mut kinds: Vec<(&str, usize, usize, f64)> = Vec::new();
    for r in records {
        let i = match kinds.iter().position(|k| k.0 == r.stage) {
            Some(i) => i,
            None => {
                kinds.push((&r.stage, 0, 0, 0.0));
                kinds.len() - 1
            }
        };
        kinds[i].1 += 1;
        kinds[i].2 += usize::from(!r.hit);
        kinds[i].3 += r.seconds;
    }
    kinds
        .into_iter()
        .map(|(stage, count, ran, seconds)| {
            serde_json::json!({"stage": stage, "count": count, "ran": ran, "seconds": seconds})
        })
        .collect()
}

/// Resolved SI parameters of every point as a Markdown table.
fn parameters_table(scenario: &Scenario) -> String {
    let mut header = vec!["point".to_string()];
    header.extend(scenario.lets.iter().cloned());
    header.extend(["E (Pa)", "d_l (m)", "d_f (m)", "normal law", "damping"].map(String::from));
    // Every cell escaped: a swept string may hold `|`, backticks, HTML or a newline.
    let mut text = format!(
        "{}|{}\n",
        tables::markdown::row(&header),
        "---|".repeat(header.len())
    );
    for scene in &scenario.points {
        let mut row = vec![scene.point.to_string()];
        row.extend(scene.variables.iter().map(|v| value_text(&v.value)));
        row.push(fmt_number(scene.fine.young, 4));
        row.push(fmt_number(scene.scales.d_l, 4));
        row.push(fmt_number(scene.scales.d_f, 4));
        row.push(normal_label(&scene.contact.normal));
        // The damping law's label from its model file, numbers to 4 digits.
        row.push(match &scene.contact.damping {
            Some(damping) => damping.label(&|x| fmt_number(x, 4)),
            None => "none".into(),
        });
        text += &tables::markdown::row(&row);
    }
    text
}

fn parameters_section(scenario: &Scenario) -> Section {
    let s = &scenario.points[0].scales;
    Section {
        title: "Scales of the scene".into(),
        body: format!(
            "d_l = {} m, d_f = {} m, g = {} m/s², t_g = √(d_l/g) = {} s, v_g = √(g d_l) = {} m/s, t_c = {} s \
             (Hertz contact time of a fine hitting a fixed large sphere at v_g, docs/physics.md §14.1).",
            fmt_number(s.d_l, 4),
            fmt_number(s.d_f, 4),
            fmt_number(s.g, 4),
            fmt_number(s.t_g, 4),
            fmt_number(s.v_g, 4),
            fmt_number(s.t_c, 4)
        ),
    }
}

/// The seed as the report states it: the one of every point, or the points' own when a
/// swept variable sets it (`seed = s`, `sweep s = [2, 1]`).
fn seed_text(scenario: &Scenario) -> String {
    let seeds: Vec<u64> = scenario.points.iter().map(|p| p.seed).collect();
    if seeds.iter().all(|&s| s == seeds[0]) {
        seeds[0].to_string()
    } else {
        let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
        format!(
            "per point {} (swept; see the parameters table)",
            list.join(", ")
        )
    }
}
