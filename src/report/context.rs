//! The report of a run: figures from the experiment's module, rendered to SVG next to
//! `report.md`, and the MiniJinja context (scenario, parameters, results, provenance).

use serde::Serialize;
use std::path::{Path, PathBuf};

use super::plot::{self, Figure};
use crate::pipeline::RunOutputs;
use crate::scene::{Experiment, Scenario, VariableValue};
use crate::tables::{self, Table};

/// A figure with a title and labelled axes (units in the labels); everything else default.
pub fn new_figure(title: &str, x_label: &str, y_label: &str) -> Figure {
    Figure {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        ..Figure::default()
    }
}

/// A titled block of Markdown in the report.
#[derive(Clone, Debug, Serialize)]
pub struct Section {
    pub title: String,
    pub body: String,
}

/// Points grouped for the figures.
pub struct PointGroups {
    /// Per figure (label of the non-series swept values): series label and point.
    pub by_figure: Vec<(String, Vec<(String, usize)>)>,
    /// x variable (the first numeric swept one) and the curves over it (label, (x, point)).
    pub by_curve: (Option<String>, Vec<(String, Vec<(f64, usize)>)>),
}

fn value_text(value: &VariableValue) -> String {
    match value {
        VariableValue::Number(x) => format!("{}", fmt_number(*x, 4)),
        VariableValue::Text(t) => t.clone(),
    }
}

fn assignment(scenario: &Scenario, point: usize, name: &str) -> String {
    let variable = scenario.points[point]
        .variables
        .iter()
        .find(|v| v.name == name)
        .expect("swept variable");
    match &variable.value {
        VariableValue::Number(_) => format!("{name} = {}", value_text(&variable.value)),
        VariableValue::Text(t) => t.clone(),
    }
}

fn label_of(scenario: &Scenario, point: usize, names: &[String]) -> String {
    names
        .iter()
        .map(|n| assignment(scenario, point, n))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One label per point from its swept values ("Bo = 8, e_n = 0.8"); the scenario name
/// when nothing is swept.
pub fn point_labels(scenario: &Scenario) -> Vec<(String, usize)> {
    (0..scenario.points.len())
        .map(|p| {
            let label = label_of(scenario, p, &scenario.swept);
            (
                if label.is_empty() {
                    scenario.name.clone()
                } else {
                    label
                },
                p,
            )
        })
        .collect()
}

pub fn point_groups(scenario: &Scenario) -> PointGroups {
    let swept = &scenario.swept;
    let rest: Vec<String> = swept.iter().skip(1).cloned().collect();
    let mut by_figure: Vec<(String, Vec<(String, usize)>)> = Vec::new();
    for p in 0..scenario.points.len() {
        let figure = label_of(scenario, p, &rest);
        let series = swept
            .first()
            .map(|n| assignment(scenario, p, n))
            .unwrap_or_else(|| scenario.name.clone());
        match by_figure.iter_mut().find(|(f, _)| *f == figure) {
            Some((_, s)) => s.push((series, p)),
            None => by_figure.push((figure, vec![(series, p)])),
        }
    }
    let numeric = |name: &String| {
        scenario.points[0]
            .variables
            .iter()
            .any(|v| v.name == *name && matches!(v.value, VariableValue::Number(_)))
    };
    let x_name = swept.iter().find(|n| numeric(n)).cloned();
    let others: Vec<String> = swept
        .iter()
        .filter(|n| Some(*n) != x_name.as_ref())
        .cloned()
        .collect();
    let mut curves: Vec<(String, Vec<(f64, usize)>)> = Vec::new();
    for p in 0..scenario.points.len() {
        let x = match &x_name {
            Some(name) => match scenario.points[p]
                .variables
                .iter()
                .find(|v| v.name == *name)
                .map(|v| &v.value)
            {
                Some(VariableValue::Number(x)) => *x,
                _ => p as f64,
            },
            None => p as f64,
        };
        let label = label_of(scenario, p, &others);
        let label = if label.is_empty() {
            scenario.name.clone()
        } else {
            label
        };
        match curves.iter_mut().find(|(l, _)| *l == label) {
            Some((_, c)) => c.push((x, p)),
            None => curves.push((label, vec![(x, p)])),
        }
    }
    PointGroups {
        by_figure,
        by_curve: (x_name, curves),
    }
}

/// " (e_n = 0.8)" for a non-empty figure label.
pub fn suffix(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!(" ({label})")
    }
}

/// "_e_n-0.8" for file names.
pub fn file_suffix(label: &str) -> String {
    if label.is_empty() {
        return String::new();
    }
    let cleaned: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut out = String::from("_");
    for part in cleaned.split('_').filter(|s| !s.is_empty()) {
        if out.len() > 1 {
            out.push('_');
        }
        out.push_str(part);
    }
    out
}

/// A combined table of the run by name.
pub fn table<'a>(outputs: &'a RunOutputs, name: &str) -> Option<&'a Table> {
    outputs
        .tables
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
}

#[derive(Serialize)]
struct FigureRef {
    title: String,
    file: String,
}

/// Render the figures and `report.md` into `out_dir`; returns the paths written.
pub fn write_report(outputs: &RunOutputs, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let scenario = outputs.scenario;
    let (figures, mut sections, template) = match &scenario.points[0].experiment {
        Experiment::Collision { .. } => {
            let (f, s) = super::collision::build(outputs)?;
            (f, s, "collision.md.j2")
        }
        _ => (Vec::new(), Vec::new(), "collision.md.j2"),
    };
    let mut written = Vec::new();
    let mut refs = Vec::new();
    for (stem, figure) in &figures {
        let svg = plot::render_svg(figure).map_err(|e| format!("figure {stem}: {e}"))?;
        let file = format!("{stem}.svg");
        let path = out_dir.join(&file);
        super::write_atomic(&path, svg.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
        refs.push(FigureRef {
            title: figure.title.clone(),
            file,
        });
    }
    sections.insert(0, parameters_section(scenario));
    let stages: Vec<_> = outputs.records.iter().collect();
    let context = serde_json::json!({
        "scenario": {
            "name": scenario.name,
            "path": scenario.path.display().to_string(),
            "source": scenario.source,
            "hash": blake3::hash(scenario.source.as_bytes()).to_hex().to_string(),
            "seed": scenario.seed,
            "experiment": scenario.points[0].experiment.keyword(),
            "points": scenario.points.len(),
        },
        "parameters_table": parameters_table(scenario),
        "results_table": tables::markdown(&outputs.summary, 200, 4),
        "figures": refs,
        "sections": sections,
        "accuracy_table": "",
        "provenance": {
            "version": env!("CARGO_PKG_VERSION"),
            "stages": stages,
        },
    });
    let markdown = super::render(template, context).map_err(|e| e.to_string())?;
    let path = out_dir.join("report.md");
    super::write_atomic(&path, markdown.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    written.push(path);
    Ok(written)
}

/// Resolved SI parameters of every point as a Markdown table.
fn parameters_table(scenario: &Scenario) -> String {
    let mut header = vec!["point".to_string()];
    header.extend(scenario.lets.iter().cloned());
    header.extend(["E (Pa)", "d_l (m)", "d_f (m)", "normal law", "damping"].map(String::from));
    let mut text = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for scene in &scenario.points {
        let mut row = vec![scene.point.to_string()];
        row.extend(scene.variables.iter().map(|v| value_text(&v.value)));
        row.push(fmt_number(scene.fine.young, 4));
        row.push(fmt_number(scene.scales.d_l, 4));
        row.push(fmt_number(scene.scales.d_f, 4));
        row.push(normal_label(&scene.contact.normal));
        row.push(match &scene.contact.damping {
            Some(crate::scene::DampingSpec::Restitution { restitution }) => {
                format!("restitution({})", fmt_number(*restitution, 4))
            }
            None => "none".into(),
        });
        text += &format!("| {} |\n", row.join(" | "));
    }
    text
}

fn parameters_section(scenario: &Scenario) -> Section {
    let s = &scenario.points[0].scales;
    Section {
        title: "Scales".into(),
        body: format!(
            "d_l = {} m, d_f = {} m, g = {} m/s², t_g = √(d_l/g) = {} s, v_g = √(g d_l) = {} m/s, t_c = {} s \
             (Hertz contact time of a fine hitting a fixed large sphere at v_g, physics.md §14.1).",
            fmt_number(s.d_l, 4),
            fmt_number(s.d_f, 4),
            fmt_number(s.g, 4),
            fmt_number(s.t_g, 4),
            fmt_number(s.v_g, 4),
            fmt_number(s.t_c, 4)
        ),
    }
}

/// A number with `digits` significant digits, plain or in exponent form.
pub fn fmt_number(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-3..6).contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.prec$e}", prec = digits.saturating_sub(1));
        // 1.500e-3 → 1.5e-3
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

/// Human text of a scene's normal law.
pub fn normal_label(normal: &crate::scene::NormalSpec) -> String {
    use crate::scene::NormalSpec;
    match normal {
        NormalSpec::Hertz => "hertz".into(),
        NormalSpec::Dmt { surface_energy } => {
            format!("dmt, σ = {} J/m²", fmt_number(*surface_energy, 4))
        }
        NormalSpec::Jkr { surface_energy } => {
            format!("jkr, σ = {} J/m²", fmt_number(*surface_energy, 4))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(fmt_number(0.8, 4), "0.8");
        assert_eq!(fmt_number(0.0051465, 4), "0.005147");
        assert_eq!(fmt_number(1e7, 4), "1e7");
        assert_eq!(fmt_number(9.6123e-5, 3), "9.61e-5");
        assert_eq!(fmt_number(24.0, 4), "24");
        assert_eq!(file_suffix("e_n = 0.8"), "_e_n_0.8");
    }
}
