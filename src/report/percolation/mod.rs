//! The report of a `percolation` experiment: the bed (sections through it, g(r), φ(z)),
//! per point the trap-height PDF with its exponential fit and the final positions of the
//! trapped fines, v_hor PDFs, snapshots, and over the sweep d_l/λ (map and curves), k d_l,
//! P_t, the collisional prediction and the single-contact fraction (docs/physics.md §11, §15).
//! A figure is drawn when the scenario declares what it shows; a declared measurement whose
//! table or column is missing is an error, never a figure silently left out.
//!
//! One file per part of the report, each with one reason to change: [`bed`], one per
//! measurement ([`trap_depth`], [`collisions`], [`horizontal_velocity`], [`positions`]),
//! the figures over the sweep ([`sweep`]) and the text ([`text`]).

mod bed;
mod collisions;
mod horizontal_velocity;
mod positions;
mod replicates;
mod sweep;
mod text;
mod trap_depth;

/// The sections of measurements added as one file each (docs/extending.md, "Adding a measurement"):
/// one name per line; the file's `section` draws its figures and appends its text section.
macro_rules! measurement_section_files {
    ($($module:ident),* $(,)?) => {
        $(mod $module;)*

        /// Every listed section, in list order.
        fn listed_sections(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
            $($module::section(outputs, parts)?;)*
            Ok(())
        }
    };
}

measurement_section_files! {
    residence,
    transport,
}

use serde_json::json;

use super::context::{self, Parts};
use super::plot::{self, ErrorBars, Figure, MapCurve, Marker, Series, Style};
use crate::pipeline::RunOutputs;
use crate::scene::Scenario;
use crate::tables::Table;
use crate::tables::schema::{self, summary as sum};

use bed::bed_section;
use collisions::impact_speed_figures;
use horizontal_velocity::horizontal_velocity_figures;
use positions::snapshot_figures;
use sweep::{SWEEP_GROUP, pull_off_figure, sweep_figures};
use text::{caveats, conventions, measurement_sections, results_table, summary_text};
use trap_depth::{TRAP_GROUP, trap_depth_figures, trapped_position_figures};

/// Points with fewer fines trapped below z0 (or, for the contact fraction, trapped at all)
/// give unreliable statistics: hatched on the maps, flagged in the text (docs/physics.md §11.2).
pub const RELIABLE_TRAPPED: f64 = 100.0;

/// At most this many points are drawn per scatter series (evenly thinned; the legend gives
/// the full count), so that a snapshot of 10⁴ fines stays a small SVG.
pub const MAX_SCATTER_POINTS: usize = 4000;

/// `points` thinned to [`MAX_SCATTER_POINTS`], with a legend label "`what` (count)" or
/// "`what` (count, n drawn)".
pub(super) fn scatter(what: &str, points: Vec<(f64, f64)>) -> Series {
    let n = points.len();
    let label = if n > MAX_SCATTER_POINTS {
        format!("{what} ({n}, {MAX_SCATTER_POINTS} drawn)")
    } else {
        format!("{what} ({n})")
    };
    Series::new(
        label,
        context::pick_evenly(&points, MAX_SCATTER_POINTS),
        Style::Points,
    )
}

/// At most this many figures of one kind (per-point PDFs, positions, snapshots, v_hor).
pub const MAX_FIGURES_PER_KIND: usize = 12;

/// Figures, summary, caveats, sections and the template's `percolation` fields for a
/// percolation run.
pub fn build(outputs: &RunOutputs) -> Result<Parts, String> {
    let scenario = outputs.scenario;
    let mut parts = Parts::default();
    sweep_figures(outputs, &mut parts)?;
    pull_off_figure(outputs, &mut parts)?;
    bed_section(outputs, &mut parts)?;
    trap_depth_figures(outputs, &mut parts)?;
    trapped_position_figures(outputs, &mut parts)?;
    horizontal_velocity_figures(outputs, &mut parts)?;
    impact_speed_figures(outputs, &mut parts)?;
    snapshot_figures(outputs, &mut parts)?;
    parts.main_groups = if scenario.points.len() > 1 {
        vec![SWEEP_GROUP.into()]
    } else {
        vec![TRAP_GROUP.into()]
    };
    parts.summary = summary_text(outputs);
    parts.caveats = caveats(outputs);
    parts.conventions = conventions(outputs);
    let (table, notes) = results_table(outputs);
    parts.results_table = Some(table);
    parts.results_notes = notes;
    parts.sections = measurement_sections(outputs)?;
    listed_sections(outputs, &mut parts)?;
    summary_only_sections(outputs, &mut parts);
    replicates::section(outputs, &mut parts)?;
    parts.extra.insert(
        "percolation".into(),
        json!({
            "fines": fines_count(scenario),
        }),
    );
    Ok(parts)
}

/// A declared percolation measurement without a report section of its own still gets one:
/// its doc line and its summary values per point, so that a measurement added as one file
/// is in the report without a report file.
fn summary_only_sections(outputs: &RunOutputs, parts: &mut Parts) {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    for m in &scenario.points[0].measures {
        let keyword = m.keyword();
        let title = format!("Measurement `{keyword}`");
        let Some(columns) = crate::measure::summary_columns_of(keyword) else {
            continue;
        };
        if columns.is_empty() || parts.sections.iter().any(|s| s.title == title) {
            continue;
        }
        let doc = crate::measure::ROWS
            .iter()
            .find(|r| r.name == keyword)
            .map_or("", |r| r.doc);
        let value = |p: usize| {
            columns
                .iter()
                .map(|c| {
                    let x = summary_value(outputs, c, p);
                    // Counts in full, not to four digits.
                    let count = matches!(
                        outputs.summary.column(c).map(|col| &col.data),
                        Some(
                            crate::tables::ColumnData::U64(_)
                                | crate::tables::ColumnData::OptU64(_)
                        )
                    );
                    if count && x.is_finite() {
                        format!("`{c}` = {}", x as u64)
                    } else {
                        format!("`{c}` = {}", f(x))
                    }
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let values = if labels.len() == 1 {
            value(0)
        } else {
            labels
                .iter()
                .map(|(label, p)| {
                    format!("- {}: {}", crate::tables::markdown::text(label), value(*p))
                })
                .collect::<Vec<_>>()
                .join("\n")
        };
        parts.sections.push(context::Section {
            title,
            body: format!(
                "{}; its values, from `summary.parquet`:\n\n{values}",
                capitalised(doc)
            ),
        });
    }
}

/// `text` with its first letter in upper case.
fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    chars
        .next()
        .map_or(String::new(), |c| c.to_uppercase().chain(chars).collect())
}

/// Fines released per point.
pub(super) fn fines_count(scenario: &Scenario) -> usize {
    match &scenario.points[0].experiment {
        crate::scene::Experiment::Percolation { count, .. } => *count,
        _ => 0,
    }
}

/// z0 of point `point` in units of d_l: `measure trap_depth { below }` (default −2 d_l).
pub(super) fn z0_dl(scenario: &Scenario, point: usize) -> f64 {
    let scene = &scenario.points[point];
    scene.z0() / scene.scales.d_l
}

/// Summary column `name` if present and not all NaN.
pub(super) fn summary_column(outputs: &RunOutputs, name: &str) -> Option<Vec<f64>> {
    context::numbers(&outputs.summary, name).filter(|v| v.iter().any(|x| x.is_finite()))
}

/// Whether the scenario declares `measure keyword`. A keyword that no measurement has is a
/// typo in the report's code (it would silently hide a section), so it panics.
pub(super) fn declares(scenario: &Scenario, keyword: &str) -> bool {
    assert!(
        crate::measure::ROWS.iter().any(|r| r.name == keyword),
        "report asks for an unknown measurement `{keyword}`"
    );
    scenario.points[0].measures.iter().any(|m| m.is(keyword))
}

/// Summary column `name` of a declared measurement (`declared`): None when the measurement
/// is not declared or gives no finite value (a result that does not apply); a declared
/// measurement whose column is missing is an error, not a figure silently left out.
pub(super) fn measured(
    outputs: &RunOutputs,
    declared: bool,
    name: &str,
) -> Result<Option<Vec<f64>>, String> {
    if !declared {
        return Ok(None);
    }
    let values = context::column(&outputs.summary, sum::TABLE, name)?;
    Ok(Some(values).filter(|v| v.iter().any(|x| x.is_finite())))
}

/// λ/d_l of point `point`: `lambda_dl`, else 1/`inv_lambda`.
pub(super) fn lambda_of(outputs: &RunOutputs, point: usize) -> f64 {
    let lambda = summary_value(outputs, sum::LAMBDA_DL, point);
    if lambda.is_finite() {
        lambda
    } else {
        1.0 / summary_value(outputs, sum::INV_LAMBDA, point)
    }
}

/// Summary value of point `point` (NaN when the column or the row is missing).
pub(super) fn summary_value(outputs: &RunOutputs, name: &str, point: usize) -> f64 {
    let points = context::point_column(&outputs.summary);
    let row = points.iter().position(|&p| p == point).unwrap_or(point);
    context::numbers(&outputs.summary, name)
        .and_then(|v| v.get(row).copied())
        .unwrap_or(f64::NAN)
}

pub(super) fn f(x: f64) -> String {
    context::fmt_number(x, 4)
}

/// The bed's box in units of d_l, if declared.
pub(super) fn box_size_dl(scenario: &Scenario) -> Option<[f64; 3]> {
    let scene = &scenario.points[0];
    let d_l = scene.scales.d_l;
    match &scene.bed {
        Some(crate::scene::BedSpec::Generate { box_size, .. })
        | Some(crate::scene::BedSpec::File { box_size, .. }) => Some(box_size.map(|v| v / d_l)),
        None => None,
    }
}

/// The points that have rows in `table`, at most [`MAX_FIGURES_PER_KIND`], spread evenly.
pub(super) fn shown_points(table: &Table) -> Vec<usize> {
    let mut points = context::point_column(table);
    points.sort_unstable();
    points.dedup();
    context::pick_evenly(&points, MAX_FIGURES_PER_KIND)
}
