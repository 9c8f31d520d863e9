//! The report of a `percolation` experiment: the bed (sections through it, g(r), φ(z)),
//! per point the trap-height PDF with its exponential fit and the final positions of the
//! trapped fines, v_hor PDFs, snapshots, and over the sweep d_l/λ (map and curves), k d_l,
//! P_t, the collisional prediction and the single-contact fraction (docs/physics.md §11, §15).
//! Every figure is drawn only when its table or column exists.

use serde_json::json;

use super::context::{self, Parts};
use super::plot::{self, ErrorBars, Figure, MapCurve, Marker, Series, Style};
use crate::pipeline::RunOutputs;
use crate::scene::{Measure, Scenario};
use crate::tables::Table;

/// Points with fewer fines trapped below z0 (or, for the contact fraction, trapped at all)
/// give unreliable statistics: hatched on the maps, flagged in the text (docs/physics.md §11.2).
pub const RELIABLE_TRAPPED: f64 = 100.0;

/// At most this many points are drawn per scatter series (evenly thinned; the legend gives
/// the full count), so that a snapshot of 10⁴ fines stays a small SVG.
pub const MAX_SCATTER_POINTS: usize = 4000;

/// `points` thinned to [`MAX_SCATTER_POINTS`], with a legend label "`what` (count)" or
/// "`what` (count, n drawn)".
fn scatter(what: &str, points: Vec<(f64, f64)>) -> Series {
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

/// The heading of the bed's figures; the bed's statistics go under it.
const BED_GROUP: &str = "The bed";

/// At most this many figures of one kind (per-point PDFs, positions, snapshots, v_hor).
pub const MAX_FIGURES_PER_KIND: usize = 12;

/// The heading of the sweep-level figures.
const SWEEP_GROUP: &str = "Over the sweep";

/// The heading of the collision figures.
const COLLISION_GROUP: &str = "Collisions below z0";

/// The heading of the per-point trap-height PDFs (the main figure of a single point).
const TRAP_GROUP: &str = "Trap heights";

/// Figures, summary, caveats, sections and the template's `percolation` fields for a
/// percolation run.
pub fn build(outputs: &RunOutputs) -> Result<Parts, String> {
    let scenario = outputs.scenario;
    let mut parts = Parts::default();
    sweep_figures(outputs, &mut parts)?;
    pull_off_figure(outputs, &mut parts);
    bed_section(outputs, &mut parts);
    trap_depth_figures(outputs, &mut parts);
    trapped_position_figures(outputs, &mut parts);
    horizontal_velocity_figures(outputs, &mut parts);
    impact_speed_figures(outputs, &mut parts);
    snapshot_figures(outputs, &mut parts);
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
    parts.sections = measurement_sections(outputs);
    parts.extra.insert(
        "percolation".into(),
        json!({
            "fines": fines_count(scenario),
        }),
    );
    Ok(parts)
}

/// Fines released per point.
fn fines_count(scenario: &Scenario) -> usize {
    match &scenario.points[0].experiment {
        crate::scene::Experiment::Percolation { count, .. } => *count,
        _ => 0,
    }
}

/// z0 of point `point` in units of d_l: `Measure::TrapDepth { below }` (default −2 d_l).
fn z0_dl(scenario: &Scenario, point: usize) -> f64 {
    let scene = &scenario.points[point];
    scene.z0() / scene.scales.d_l
}

/// Summary column `name` if present and not all NaN.
fn summary_column(outputs: &RunOutputs, name: &str) -> Option<Vec<f64>> {
    context::numbers(&outputs.summary, name).filter(|v| v.iter().any(|x| x.is_finite()))
}

/// λ/d_l of point `point`: `lambda_dl`, else 1/`inv_lambda`.
fn lambda_of(outputs: &RunOutputs, point: usize) -> f64 {
    let lambda = summary_value(outputs, "lambda_dl", point);
    if lambda.is_finite() {
        lambda
    } else {
        1.0 / summary_value(outputs, "inv_lambda", point)
    }
}

/// Summary value of point `point` (NaN when the column or the row is missing).
fn summary_value(outputs: &RunOutputs, name: &str, point: usize) -> f64 {
    let points = context::point_column(&outputs.summary);
    let row = points.iter().position(|&p| p == point).unwrap_or(point);
    context::numbers(&outputs.summary, name)
        .and_then(|v| v.get(row).copied())
        .unwrap_or(f64::NAN)
}

fn f(x: f64) -> String {
    context::fmt_number(x, 4)
}

// ---------------------------------------------------------------------------------------
// The bed
// ---------------------------------------------------------------------------------------

/// The rows of a bed table that belong to the first distinct bed.
fn first_bed(table: &Table) -> Table {
    match context::numbers(table, "bed") {
        Some(bed) => table.filter(&bed.iter().map(|&b| b == 0.0).collect::<Vec<_>>()),
        None => table.clone(),
    }
}

/// The bed's statistics (Markdown, under the group's heading) and its figures: a slice
/// through the middle of the bed (x–z), a view of its top layer (x–y), g(r) and φ(z).
fn bed_section(outputs: &RunOutputs, parts: &mut Parts) {
    let scenario = outputs.scenario;
    let d_l = scenario.points[0].scales.d_l;
    let group = BED_GROUP;
    // Bed tables hold every distinct bed of the run (column `bed`); the figures show the
    // first, the one of point 0.
    let bed = context::table(outputs, "bed").map(first_bed);
    let box_dl = box_size_dl(scenario);
    let mut lines = Vec::new();
    if let Some(bed) = &bed {
        let (x, y, z, d) = (
            context::numbers(bed, "x_m").unwrap_or_default(),
            context::numbers(bed, "y_m").unwrap_or_default(),
            context::numbers(bed, "z_m").unwrap_or_default(),
            context::numbers(bed, "diameter_m").unwrap_or_default(),
        );
        let n = x.len().min(y.len()).min(z.len()).min(d.len());
        lines.push(format!("- spheres: {n}"));
        if n > 0 {
            let top = (0..n)
                .map(|i| z[i] + 0.5 * d[i])
                .fold(f64::NEG_INFINITY, f64::max);
            let y_mid = match box_dl {
                Some(b) => 0.5 * b[1] * d_l,
                None => {
                    let (lo, hi) = y
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                            (a.min(v), b.max(v))
                        });
                    0.5 * (lo + hi)
                }
            };
            // Slice: every sphere cut by the plane y = y_mid, drawn as its circle of
            // intersection (radius √(r² − Δy²)); one series, outlines separated by NaN breaks.
            let mut section = Vec::new();
            let mut top_layer = Vec::new();
            let mut cut = 0;
            for i in 0..n {
                let (cx, cy, cz, r) =
                    (x[i] / d_l, y[i] / d_l, (z[i] - top) / d_l, 0.5 * d[i] / d_l);
                let dy = (y[i] - y_mid) / d_l;
                if dy.abs() < r {
                    cut += 1;
                    section.extend(plot::circle_outline(cx, cz, (r * r - dy * dy).sqrt(), 72));
                    section.push((f64::NAN, f64::NAN));
                }
                if cz + r > -1.0 {
                    top_layer.extend(plot::circle_outline(cx, cy, r, 72));
                    top_layer.push((f64::NAN, f64::NAN));
                }
            }
            let mut side = context::new_figure(
                &format!(
                    "Bed: slice through the plane y = {} d_l ({cut} spheres cut)",
                    f(y_mid / d_l)
                ),
                "x / d_l",
                "z / d_l (0 at the bed top)",
            );
            side.equal_aspect = true;
            side.size = Some((560, 800));
            side.x_range = box_dl.map(|b| (0.0, b[0]));
            side.series
                .push(Series::new("bed spheres", section, Style::Line));
            side.markers.push(Marker::horizontal(0.0, "bed top"));
            parts.chart(group, "bed_side", side);
            let mut plan = context::new_figure(
                "Bed: top layer seen from above, spheres reaching above z = −d_l",
                "x / d_l",
                "y / d_l",
            );
            plan.equal_aspect = true;
            plan.size = Some((640, 640));
            plan.x_range = box_dl.map(|b| (0.0, b[0]));
            plan.y_range = box_dl.map(|b| (0.0, b[1]));
            plan.series
                .push(Series::new("bed spheres", top_layer, Style::Line));
            parts.chart(group, "bed_top", plan);
        }
    }
    for (name, text, unit) in [
        ("bed_spheres", "spheres (summary)", ""),
        (
            "bed_solid_fraction_interior",
            "solid fraction in the interior (2 d_l from top and bottom)",
            "",
        ),
        ("bed_max_overlap_d", "maximum overlap", " d_l"),
        ("bed_mean_contacts", "mean contact number", ""),
        (
            "bed_fabric_anisotropy",
            "fabric anisotropy (largest − smallest eigenvalue of ⟨n ⊗ n⟩; 0 if isotropic)",
            "",
        ),
        (
            "bed_fabric_zz",
            "vertical share of contact directions F_zz (1/3 if isotropic)",
            "",
        ),
        ("bed_height_dl", "bed height", " d_l"),
    ] {
        if bed.is_some() && name == "bed_spheres" {
            continue; // counted from the table above
        }
        if let Some(v) = summary_column(outputs, name) {
            lines.push(format!("- {text}: {}{unit}", f(v[0])));
        }
    }
    if let Some(rdf) = &context::table(outputs, "bed_rdf").map(first_bed) {
        let r = context::numbers(rdf, "r_d").unwrap_or_default();
        let g = context::numbers(rdf, "g").unwrap_or_default();
        let mut figure =
            context::new_figure("Bed: radial distribution function", "r / d_l", "g(r)");
        figure.series.push(Series::new(
            "g(r)",
            r.into_iter().zip(g).collect(),
            Style::Line,
        ));
        figure.markers.push(Marker::horizontal(1.0, "g = 1"));
        figure
            .markers
            .push(Marker::vertical(1.0, "contact r = d_l"));
        parts.chart(group, "bed_rdf", figure);
    }
    if let Some(profile) = &context::table(outputs, "bed_phi").map(first_bed) {
        let z = context::numbers(profile, "z_d").unwrap_or_default();
        let phi = context::numbers(profile, "phi").unwrap_or_default();
        let mut figure = context::new_figure(
            "Bed: solid fraction against height",
            "solid fraction φ",
            "z / d_l (0 at the bed top)",
        );
        figure.size = Some((560, 640));
        figure.series.push(Series::new(
            "φ(z)",
            phi.into_iter().zip(z).collect(),
            Style::Line,
        ));
        if let Some(crate::scene::BedSpec::Generate { solid_fraction, .. }) =
            &scenario.points[0].bed
        {
            figure.markers.push(Marker::vertical(
                *solid_fraction,
                format!("target φ = {}", f(*solid_fraction)),
            ));
        }
        parts.chart(group, "bed_phi", figure);
    }
    if !lines.is_empty() {
        parts.group_text.push((group.into(), lines.join("\n")));
    }
}

/// The bed's box in units of d_l, if declared.
fn box_size_dl(scenario: &Scenario) -> Option<[f64; 3]> {
    let scene = &scenario.points[0];
    let d_l = scene.scales.d_l;
    match &scene.bed {
        Some(crate::scene::BedSpec::Generate { box_size, .. })
        | Some(crate::scene::BedSpec::File { box_size, .. }) => Some(box_size.map(|v| v / d_l)),
        None => None,
    }
}

// ---------------------------------------------------------------------------------------
// Per point
// ---------------------------------------------------------------------------------------

/// The points that have rows in `table`, at most [`MAX_FIGURES_PER_KIND`], spread evenly.
fn shown_points(table: &Table) -> Vec<usize> {
    let mut points = context::point_column(table);
    points.sort_unstable();
    points.dedup();
    context::pick_evenly(&points, MAX_FIGURES_PER_KIND)
}

/// z0, z0 − λ and z0 − 3λ (63 % and 95 % of the passing fines trapped) on `axis`.
fn depth_markers(z0: f64, lambda: f64, vertical: bool) -> Vec<Marker> {
    let mut levels = vec![(z0, "z0".to_string())];
    if lambda.is_finite() && lambda > 0.0 {
        levels.push((
            z0 - lambda,
            format!("z0 − λ (λ = {} d_l)", context::fmt_number(lambda, 3)),
        ));
        levels.push((z0 - 3.0 * lambda, "z0 − 3λ".into()));
    }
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
fn trap_depth_figures(outputs: &RunOutputs, parts: &mut Parts) {
    let Some(table) = context::table(outputs, "trap_depth") else {
        return;
    };
    let labels = context::point_labels(outputs.scenario);
    for point in shown_points(table) {
        let rows = context::rows_of_point(table, point);
        let z = context::numbers(&rows, "z_dl").unwrap_or_default();
        let pdf = context::numbers(&rows, "pdf").unwrap_or_default();
        let fit = context::numbers(&rows, "fit").unwrap_or_default();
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
        figure.markers = depth_markers(z0_dl(outputs.scenario, point), lambda, true);
        parts.chart(TRAP_GROUP, format!("trap_depth_{point}"), figure);
    }
}

/// Per point: where the trapped fines came to rest (x–z), with z0, z0 − λ, z0 − 3λ.
fn trapped_position_figures(outputs: &RunOutputs, parts: &mut Parts) {
    let Some(fines) = context::table(outputs, "fines") else {
        return;
    };
    let labels = context::point_labels(outputs.scenario);
    for point in shown_points(fines) {
        let rows = context::rows_of_point(fines, point);
        let x = context::numbers(&rows, "x_dl").unwrap_or_default();
        let z = context::numbers(&rows, "z_dl").unwrap_or_default();
        let state = rows.column_string("state").unwrap_or_default();
        let trapped: Vec<(f64, f64)> = x
            .iter()
            .zip(&z)
            .zip(state)
            .filter(|(_, s)| *s == "trapped")
            .map(|((x, z), _)| (*x, *z))
            .collect();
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
        figure.markers = depth_markers(z0_dl(outputs.scenario, point), lambda, false);
        let height = summary_value(outputs, "bed_height_dl", point);
        if height.is_finite() {
            figure
                .markers
                .push(Marker::horizontal(-height, "bed bottom"));
        }
        parts.chart(
            "Final positions of trapped fines",
            format!("trapped_positions_{point}"),
            figure,
        );
    }
}

/// The v_hor PDFs of free fines below z0: one figure per value of the swept variables after
/// the first, one curve per value of the first; the expected peak at v_g/3 marked.
fn horizontal_velocity_figures(outputs: &RunOutputs, parts: &mut Parts) {
    let Some(table) = context::table(outputs, "horizontal_velocity") else {
        return;
    };
    let groups = context::point_groups(outputs.scenario);
    let present = context::point_column(table);
    let figures: Vec<_> = groups
        .by_figure
        .iter()
        .filter(|(_, series)| series.iter().any(|(_, p)| present.contains(p)))
        .cloned()
        .collect();
    for (label, series) in context::pick_evenly(&figures, MAX_FIGURES_PER_KIND) {
        let mut figure = context::new_figure(
            &format!(
                "Horizontal speed of free fines below z0{}",
                context::suffix(&label)
            ),
            "v_hor / v_g",
            "PDF (per v_g)",
        );
        for (name, point) in &series {
            let rows = context::rows_of_point(table, *point);
            let v = context::numbers(&rows, "v_hor_vg").unwrap_or_default();
            let pdf = context::numbers(&rows, "pdf").unwrap_or_default();
            if !v.is_empty() {
                figure.series.push(Series::new(
                    name.clone(),
                    v.into_iter().zip(pdf).collect(),
                    Style::Line,
                ));
            }
        }
        figure.markers.push(Marker::vertical(1.0 / 3.0, "v_g/3"));
        parts.chart(
            "Horizontal velocity",
            format!("v_hor{}", context::file_suffix(&label)),
            figure,
        );
    }
}

/// v_cr of a fine hitting a fixed bed sphere head on (1-D normal-collision equation with
/// the fine's mass, docs/physics.md §3, §14.2), in v_g.
fn v_cr_fixed_vg(scene: &crate::scene::Scene) -> f64 {
    let m_f = crate::physics::params::PairConstants::new(&scene.large, &scene.fine).fine_mass;
    crate::physics::collision::NormalCollision::with_mass(scene, m_f)
        .critical_velocity()
        .v_cr
        / scene.scales.v_g
}

/// Per point: (normal impact speeds in v_g of the collisions below z0, how many rebounded),
/// read from the engine's collision events part by part (the table is not combined).
fn impact_speeds(outputs: &RunOutputs) -> Vec<(usize, Vec<f64>, usize)> {
    let mut per_point: Vec<(usize, Vec<f64>, usize)> = Vec::new();
    // A stage's event table carries no point (it may serve several): its rows belong to
    // every point the stage serves.
    for stage in outputs.stages {
        let Some(part) = stage
            .output
            .tables
            .iter()
            .find(|(n, _)| n == "collisions")
            .map(|(_, t)| t)
        else {
            continue;
        };
        let v = context::numbers(part, "v_normal_vg").unwrap_or_default();
        let z = context::numbers(part, "z_dl").unwrap_or_default();
        let rebounded = context::numbers(part, "rebounded").unwrap_or_default();
        for &p in &stage.points {
            let z0 = z0_dl(outputs.scenario, p.min(outputs.scenario.points.len() - 1));
            let mut speeds = Vec::new();
            let mut bounced = 0;
            for i in 0..v.len().min(z.len()) {
                if z[i] < z0 {
                    speeds.push(v[i]);
                    bounced += usize::from(rebounded.get(i).copied().unwrap_or(0.0) > 0.5);
                }
            }
            per_point.push((p, speeds, bounced));
        }
    }
    per_point.sort_by_key(|e| e.0);
    per_point
}

/// The PDF of the normal impact speed of collisions below z0, one curve per point (at most
/// [`MAX_FIGURES_PER_KIND`] curves), with v_cr marked when the figure has one curve:
/// impacts slower than v_cr can stick (docs/physics.md §11.4).
fn impact_speed_figures(outputs: &RunOutputs, parts: &mut Parts) {
    let speeds = impact_speeds(outputs);
    if speeds.is_empty() {
        return;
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
}

/// Snapshots of the fines at the requested times, moving and trapped coloured apart.
fn snapshot_figures(outputs: &RunOutputs, parts: &mut Parts) {
    let Some(table) = context::table(outputs, "positions") else {
        return;
    };
    let labels = context::point_labels(outputs.scenario);
    let mut points = context::point_column(table);
    points.sort_unstable();
    points.dedup();
    let t_tg = context::numbers(table, "time_tg")
        .or_else(|| {
            let t_g = outputs.scenario.points[0].scales.t_g;
            context::numbers(table, "time_s").map(|t| t.iter().map(|t| t / t_g).collect())
        })
        .unwrap_or_default();
    let mut times: Vec<f64> = t_tg.clone();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let times = context::pick_evenly(&times, MAX_FIGURES_PER_KIND);
    let points = context::pick_evenly(&points, (MAX_FIGURES_PER_KIND / times.len().max(1)).max(1));
    let all_points = context::point_column(table);
    let x = context::numbers(table, "x_dl").unwrap_or_default();
    let z = context::numbers(table, "z_dl").unwrap_or_default();
    let state = table.column_string("state").unwrap_or_default();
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
                    "trapped" => trapped.push((x[i], z[i])),
                    "moving" | "free" => moving.push((x[i], z[i])),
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
            let height = summary_value(outputs, "bed_height_dl", point);
            if height.is_finite() {
                figure
                    .markers
                    .push(Marker::horizontal(-height, "bed bottom"));
            }
            parts.chart("Snapshots", format!("snapshot_{point}_{k}"), figure);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Over the sweep
// ---------------------------------------------------------------------------------------

/// (x, y) variables of a map: (Bo, mu) when both are swept, else the two swept ones.
fn map_axes(scenario: &Scenario) -> Option<(String, String)> {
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
fn grid_values(scenario: &Scenario, name: &str) -> Vec<f64> {
    let mut v: Vec<f64> = (0..scenario.points.len())
        .filter_map(|p| context::variable(scenario, p, name))
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// values[iy][ix] of `value(point)` over the (x, y) grid; NaN where no point lies.
fn grid(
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
fn si_unit(scenario: &Scenario, name: &str) -> Option<&'static str> {
    use crate::scene::NormalSpec;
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
    } else if matches(&|s| match s.contact.normal {
        NormalSpec::Dmt { surface_energy } | NormalSpec::Jkr { surface_energy } => surface_energy,
        NormalSpec::Hertz => f64::NAN,
    }) {
        Some("J/m²")
    } else {
        None
    }
}

/// `y(point)` against swept variable `x_name`, one curve per value of the others, with
/// ±`err(point)` bars when given.
fn curve_figure(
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
fn sweep_figures(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let scenario = outputs.scenario;
    if scenario.points.len() < 2 {
        return Ok(());
    }
    let group = SWEEP_GROUP;
    let swept = context::numeric_swept(scenario);
    let trapped_below = summary_column(outputs, "trapped_below");
    let reliable = |p: usize| {
        trapped_below
            .as_ref()
            .map(|t| t.get(p).is_some_and(|&n| n >= RELIABLE_TRAPPED))
            .unwrap_or(true)
    };
    let inv_lambda = summary_column(outputs, "inv_lambda");
    let inv_err = summary_column(outputs, "inv_lambda_err");

    if let Some(inv) = &inv_lambda {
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
                &format!("d_l/λ against {x_name} (± standard error)"),
                x_name,
                "d_l/λ",
                inv,
                inv_err.as_deref(),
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
    }

    let x_bo = if swept.iter().any(|n| n == "Bo") {
        Some("Bo".to_string())
    } else {
        swept.first().cloned()
    };
    if let (Some(x_name), Some(k)) = (&x_bo, summary_column(outputs, "k_dl")) {
        let mut figure = curve_figure(
            outputs,
            "Collisions per d_l of descent below z0",
            x_name,
            "k d_l",
            &k,
            None,
        );
        if let Some(k_db) = summary_column(outputs, "k_dl_debounced") {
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
    if let (Some(x_name), Some(p_t)) = (&x_bo, summary_column(outputs, "p_t")) {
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
    if let (Some(inv), Some(prediction)) =
        (&inv_lambda, summary_column(outputs, "collision_prediction"))
    {
        let mut figure = context::new_figure(
            "Measured d_l/λ against the collisional prediction",
            "−k d_l ln(1 − P_t)",
            "d_l/λ",
        );
        let curve_name = x_bo.clone().unwrap_or_default();
        let mut hi: f64 = 0.0;
        for (label, points) in context::curves_over(scenario, &curve_name) {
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
            figure.series.push(Series::new(
                "y = x",
                vec![(0.0, 0.0), (hi, hi)],
                Style::Line,
            ));
        }
        parts.chart(group, "collision_prediction", figure);
    }

    let has = |n: &str| swept.iter().any(|s| s == n);
    if !(has("Bo") && has("mu"))
        && let (Some(x_name), Some(fraction)) =
            (&x_bo, summary_column(outputs, "single_contact_fraction"))
    {
        let figure = curve_figure(
            outputs,
            "Share of trapped fines resting on a single bed sphere",
            x_name,
            "single-contact share",
            &fraction,
            None,
        );
        parts.chart(group, "single_contact", figure);
    }
    if has("Bo") && has("mu") {
        if let Some(inv) = &inv_lambda {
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
            figure.markers.push(Marker::vertical(1.0, "μ̃ = 1"));
            parts.chart(group, "inv_lambda_mu_tilde", figure);
        }
        if let Some(fraction) = summary_column(outputs, "single_contact_fraction") {
            let trapped = summary_column(outputs, "trapped");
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
            let title =
                "Share of trapped fines resting on one sphere; hatched: fewer than 100 trapped";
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
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Text
// ---------------------------------------------------------------------------------------

/// The swept values of point `p` ("Bo = 8, mu = 0.1"), or the scenario name.
fn case(labels: &[(String, usize)], p: usize) -> String {
    labels[p].0.clone()
}

/// The numeric `let` values of a scenario without sweeps ("Bo = 8, mu = 0.1"), or its name.
fn single_point_values(scenario: &Scenario) -> String {
    let values: Vec<String> = scenario.points[0]
        .variables
        .iter()
        .filter_map(|v| match &v.value {
            crate::scene::VariableValue::Number(x) => {
                Some(format!("{} = {}", v.name, context::fmt_number(*x, 4)))
            }
            crate::scene::VariableValue::Text(_) => None,
        })
        .collect();
    if values.is_empty() {
        format!("`{}`", scenario.name)
    } else {
        values.join(", ")
    }
}

/// "0.2958 ± 0.01176" (the error to 2 significant digits, the value to the same decimal).
fn with_error(value: f64, error: f64) -> String {
    if !value.is_finite() {
        return "—".into();
    }
    if !(error.is_finite() && error > 0.0) {
        return context::fmt_number(value, 4);
    }
    let decimals = (1 - error.log10().floor() as i32).max(0) as usize;
    if decimals <= 8 && value.abs() >= 1e-3 {
        format!("{value:.decimals$} ± {error:.decimals$}")
    } else {
        format!(
            "{} ± {}",
            context::fmt_number(value, 3),
            context::fmt_number(error, 2)
        )
    }
}

/// λ/d_l ± its error from d_l/λ ± SE: σ_λ = SE/(d_l/λ)².
fn lambda_with_error(inv: f64, inv_err: f64) -> String {
    if !(inv.is_finite() && inv > 0.0) {
        return "—".into();
    }
    with_error(1.0 / inv, inv_err / (inv * inv))
}

/// `x %` to 3 significant digits.
fn percent(share: f64) -> String {
    if share.is_finite() {
        format!("{} %", context::fmt_number(100.0 * share, 3))
    } else {
        "—".into()
    }
}

/// Bed depth available below z0 at point `p`, d_l (NaN without the bed height).
fn depth_below_z0(outputs: &RunOutputs, p: usize) -> f64 {
    let height = summary_value(outputs, "bed_height_dl", p);
    height + z0_dl(outputs.scenario, p)
}

/// The headline results in prose: d_l/λ ± SE with λ and the trapped share per point (or
/// the range over a long sweep), then the other declared measurements.
fn summary_text(outputs: &RunOutputs) -> String {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let count = fines_count(scenario) as f64;
    let z0 = z0_dl(scenario, 0);
    let has = |name: &str| summary_column(outputs, name).is_some();
    let v = |name: &str, p: usize| summary_value(outputs, name, p);
    let mut out = Vec::new();
    let headline = |p: usize, at: &str| {
        let inv = v("inv_lambda", p);
        let mut text = format!("**d_l/λ = {}**", with_error(inv, v("inv_lambda_err", p)));
        if inv.is_finite() && inv > 0.0 {
            text += &format!(
                " (λ = {} d_l)",
                lambda_with_error(inv, v("inv_lambda_err", p))
            );
        } else {
            text += " (λ not estimated: no fine trapped below z0)";
        }
        text += at;
        let trapped = v("trapped", p);
        if trapped.is_finite() && count > 0.0 {
            text += &format!(
                "; {} of the {} fines trapped ({} below z0)",
                percent(trapped / count),
                count,
                v("trapped_below", p)
            );
        }
        text
    };
    if has("inv_lambda") {
        if n == 1 {
            out.push(format!(
                "{}. The estimate uses the trap depths below z0 = {} d_l.",
                headline(0, &format!(" at {}", single_point_values(scenario))),
                f(z0)
            ));
        } else if n <= 12 {
            let mut text = format!(
                "Trapping length over the {n} sweep points (d_l/λ ± standard error, censored estimate below z0 = {} d_l):\n",
                f(z0)
            );
            for p in 0..n {
                text += &format!("\n- {}: {}", case(&labels, p), headline(p, ""));
            }
            out.push(text);
        } else {
            let inv = summary_column(outputs, "inv_lambda").unwrap_or_default();
            let finite: Vec<usize> = (0..n).filter(|&p| inv[p].is_finite()).collect();
            let lo = finite
                .iter()
                .copied()
                .min_by(|&a, &b| inv[a].total_cmp(&inv[b]));
            let hi = finite
                .iter()
                .copied()
                .max_by(|&a, &b| inv[a].total_cmp(&inv[b]));
            if let (Some(lo), Some(hi)) = (lo, hi) {
                out.push(format!(
                    "Over the {n} sweep points d_l/λ runs from {} at {} to {} at {} (every point in the table below).",
                    with_error(inv[lo], v("inv_lambda_err", lo)),
                    case(&labels, lo),
                    with_error(inv[hi], v("inv_lambda_err", hi)),
                    case(&labels, hi)
                ));
            }
        }
    }
    let mut others = Vec::new();
    let range = |name: &str| -> Option<String> {
        let values = summary_column(outputs, name)?;
        let finite: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(if n == 1 || lo == hi {
            context::fmt_number(finite.first().copied().unwrap_or(f64::NAN), 3)
        } else {
            format!(
                "{} to {}",
                context::fmt_number(lo, 3),
                context::fmt_number(hi, 3)
            )
        })
    };
    if let Some(k) = range("k_dl") {
        others.push(format!(
            "a fine collides k d_l = {k} times per d_l of descent below z0"
        ));
    }
    if let Some(share) = summary_column(outputs, "single_contact_fraction") {
        if n == 1 {
            others.push(format!(
                "{} of the trapped fines rest on a single bed sphere",
                percent(share[0])
            ));
        } else if let Some(r) = range("single_contact_fraction") {
            others.push(format!(
                "the share of trapped fines resting on a single sphere runs {r}"
            ));
        }
    }
    if let Some(p_t) = range("p_t") {
        others.push(format!(
            "the trapping probability per collision P_t = {p_t}"
        ));
    }
    if let Some(peak) = range("v_hor_peak_vg") {
        others.push(format!(
            "the horizontal speed of free fines below z0 peaks at {peak} v_g"
        ));
    }
    if !others.is_empty() {
        out.push(format!("Also: {}.", others.join("; ")));
    }
    out.join("\n\n")
}

/// Where the results need care: λ longer than the bed below z0, too few fines trapped below
/// z0, fines still free at the end, a bed with overlaps.
fn caveats(outputs: &RunOutputs) -> Vec<String> {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let mut out = Vec::new();
    let mut long = Vec::new();
    let mut few = Vec::new();
    let mut free = Vec::new();
    for p in 0..n {
        let lambda = lambda_of(outputs, p);
        let depth = depth_below_z0(outputs, p);
        if lambda.is_finite() && depth.is_finite() && lambda > depth {
            long.push(format!(
                "{} (λ = {} d_l)",
                case(&labels, p),
                context::fmt_number(lambda, 3)
            ));
        }
        let below = summary_value(outputs, "trapped_below", p);
        if below.is_finite() && below < RELIABLE_TRAPPED {
            few.push(format!("{} ({below})", case(&labels, p)));
        }
        let still = summary_value(outputs, "free", p);
        if still.is_finite() && still > 0.0 {
            free.push(format!("{} ({still})", case(&labels, p)));
        }
    }
    if !long.is_empty() {
        out.push(format!(
            "λ exceeds the {} d_l of bed below z0 at {}: most fines that pass z0 leave through the bottom, and λ is an \
             extrapolation of the exponential beyond the bed (its relative error is still 1/√n with n the fines trapped below z0).",
            f(depth_below_z0(outputs, 0)),
            long.join("; ")
        ));
    }
    if !few.is_empty() {
        out.push(format!(
            "Fewer than {RELIABLE_TRAPPED} fines trapped below z0 (d_l/λ rests on few events; hatched on a map): {}.",
            few.join("; ")
        ));
    }
    if !free.is_empty() {
        out.push(format!(
            "Fines still moving when `until` ended the run (counted as censored at their depth): {}. A longer `until` would settle them.",
            free.join("; ")
        ));
    }
    if let Some(overlap) = summary_column(outputs, "bed_max_overlap_d")
        && overlap.iter().any(|&o| o > 0.01)
    {
        out.push(format!(
            "The bed's largest sphere overlap is {} d_l (more than 1 % of d_l).",
            f(overlap.iter().copied().fold(0.0, f64::max))
        ));
    }
    out
}

/// How to read the report: origin of z, z0, the λ estimator and its censoring, the
/// collision count, hatching.
fn conventions(outputs: &RunOutputs) -> Vec<String> {
    let scenario = outputs.scenario;
    let z0 = z0_dl(scenario, 0);
    let mut out = vec![
        "Lengths are in units of the bed-sphere diameter d_l, speeds in v_g = √(g d_l), times in t_g = √(d_l/g). \
         Heights z are measured from the top of the bed (the highest bed-sphere centre + d_l/2), negative downward. \
         Swept values are printed in SI units as resolved (E = 1e7 is a Young's modulus of 10 MPa)."
            .to_string(),
    ];
    let measures = &scenario.points[0].measures;
    let declared = |k: &str| measures.iter().any(|m| m.keyword() == k);
    if declared("trap_depth") {
        out.push(format!(
            "z0 = {} d_l is where trapping statistics start (`measure trap_depth {{ below }}`); s = z0 − z is the depth below it.",
            f(z0)
        ));
        out.push(
            "λ is the censored maximum-likelihood trapping length of the survival law P(s) = e^(−s/λ): \
             d_l/λ = n/S with n the fines trapped below z0 and S the summed depth below z0 of every fine that passed it — \
             a trapped fine counts to its trap depth, an exited fine is censored at the bed bottom, a fine still free at the end at its depth. \
             Its standard error is √n/S (n is Poisson). `lambda_truncated_dl` in `summary.parquet` is the estimate from the trapped fines alone."
                .into(),
        );
    }
    if declared("collisions") {
        out.push(
            "k d_l counts collisions (free → contact transitions of an untrapped fine) below z0 per d_l of descent below z0; \
             the debounced count ignores contacts after a free interval shorter than 10 Δt (micro-rebounds)."
                .into(),
        );
    }
    if map_axes(scenario).is_some() {
        out.push(format!(
            "On the maps, hatched grey cells are points with fewer than {RELIABLE_TRAPPED} fines trapped below z0 (their d_l/λ is not drawn)."
        ));
    }
    out.push(
        "A \"—\" in a table means no value: λ cannot be estimated when no fine is trapped below z0 (d_l/λ = 0 with no error, λ infinite); \
         `summary.parquet` holds a null there."
            .into(),
    );
    out
}

/// The results per point with readable headers, counts as integers, d_l/λ with its error;
/// only the columns a reader needs (every column is in `summary.parquet`).
fn results_table(outputs: &RunOutputs) -> (String, Vec<String>) {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let v = |name: &str, p: usize| summary_value(outputs, name, p);
    let has = |name: &str| summary_column(outputs, name).is_some();
    let count_column = |name: &str| -> Vec<String> {
        (0..n)
            .map(|p| {
                let x = v(name, p);
                if x.is_finite() {
                    format!("{}", x.round() as i64)
                } else {
                    "—".into()
                }
            })
            .collect()
    };
    let number_column = |name: &str, digits: usize| -> Vec<String> {
        (0..n)
            .map(|p| {
                let x = v(name, p);
                if x.is_finite() {
                    context::fmt_number(x, digits)
                } else {
                    "—".into()
                }
            })
            .collect()
    };
    let mut columns: Vec<(String, Vec<String>, bool)> = vec![(
        if scenario.swept.is_empty() {
            "point".into()
        } else {
            "case".into()
        },
        (0..n).map(|p| case(&labels, p)).collect(),
        false,
    )];
    if has("inv_lambda") {
        columns.push((
            "d_l/λ ± SE".into(),
            (0..n)
                .map(|p| with_error(v("inv_lambda", p), v("inv_lambda_err", p)))
                .collect(),
            true,
        ));
        columns.push((
            "λ (d_l)".into(),
            (0..n)
                .map(|p| lambda_with_error(v("inv_lambda", p), v("inv_lambda_err", p)))
                .collect(),
            true,
        ));
    }
    for (name, header) in [
        ("trapped", "trapped"),
        ("trapped_below", "trapped below z0"),
        ("exited", "exited"),
        ("free", "free at end"),
    ] {
        if has(name) {
            columns.push((header.into(), count_column(name), true));
        }
    }
    for (name, header, digits) in [
        ("k_dl", "k d_l", 3),
        ("p_t", "P_t", 3),
        ("collision_prediction", "−k d_l ln(1 − P_t)", 3),
        ("single_contact_fraction", "single-contact share", 3),
        ("v_hor_peak_vg", "v_hor peak (v_g)", 3),
        ("v_cr_vg", "v_cr (v_g)", 3),
    ] {
        if has(name) {
            columns.push((header.into(), number_column(name, digits), true));
        }
    }
    if columns.len() == 1 {
        return ("*No trap counts were measured.*".into(), Vec::new());
    }
    let mut text = format!(
        "| {} |\n|{}\n",
        columns
            .iter()
            .map(|c| c.0.as_str())
            .collect::<Vec<_>>()
            .join(" | "),
        columns
            .iter()
            .map(|c| if c.2 { " ---: |" } else { " :--- |" })
            .collect::<String>()
    );
    let shown = n.min(200);
    for p in 0..shown {
        text += &format!(
            "| {} |\n",
            columns
                .iter()
                .map(|c| c.1[p].replace('|', "\\|"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    if shown < n {
        text += &format!("\n*({shown} of {n} points shown; all are in `summary.parquet`.)*\n");
    }
    let mut notes = vec![
        "Every column (bed statistics, step counts, compute time, the swept values in SI units) is in `summary.parquet`; \
         \"—\": no value (see the conventions)."
            .to_string(),
    ];
    if has("trapped") {
        notes.push(format!(
            "Counts are out of {} fines released per point.",
            fines_count(scenario)
        ));
    }
    (text, notes)
}

/// One section per declared measurement: what it measures and its values.
fn measurement_sections(outputs: &RunOutputs) -> Vec<context::Section> {
    let scenario = outputs.scenario;
    let impacts = impact_speeds(outputs);
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let v = |name: &str, p: usize| summary_value(outputs, name, p);
    let per_point = |value: &dyn Fn(usize) -> String| -> String {
        if n == 1 {
            value(0)
        } else {
            (0..n)
                .map(|p| format!("- {}: {}", case(&labels, p), value(p)))
                .collect::<Vec<_>>()
                .join("\n")
        }
    };
    let mut out = Vec::new();
    for m in &scenario.points[0].measures {
        let (title, body) = match m {
            Measure::TrapDepth { below, bins } => (
                "Measurement `trap_depth`",
                format!(
                    "The PDF of the heights at which fines were trapped below z0 = {} d_l ({bins} bins down to the bed bottom; \
                     `trap_depth.parquet`, normalised by the fines that passed z0), and λ (conventions above). \
                     The figures show the PDF on a log axis with the fitted e^(−s/λ)/λ.",
                    f(*below / scenario.points[0].scales.d_l)
                ),
            ),
            Measure::Collisions => (
                "Measurement `collisions`",
                format!(
                    "Collisions per d_l of descent below z0 (every event is a row of `collisions.parquet`, with the impact's \
                     normal and tangential speeds). v_cr is the critical velocity of a head-on impact on a fixed bed sphere \
                     (1-D normal-collision equation, docs/physics.md §3); a slower impact can stick.\n\n{}",
                    per_point(&|p| {
                        let mut text = format!(
                            "k d_l = {}; debounced (free intervals shorter than 10 Δt ignored) {}",
                            context::fmt_number(v("k_dl", p), 4),
                            context::fmt_number(v("k_dl_debounced", p), 4)
                        );
                        if let Some((_, speeds, rebounded)) = impacts.iter().find(|e| e.0 == p) {
                            let v_cr = v_cr_fixed_vg(&scenario.points[p]);
                            let slow = speeds.iter().filter(|&&x| x < v_cr).count();
                            text += &format!(
                                "; {} collisions below z0, {} of them slower than v_cr = {} v_g, {} rebounded",
                                speeds.len(),
                                percent(slow as f64 / speeds.len().max(1) as f64),
                                context::fmt_number(v_cr, 3),
                                percent(*rebounded as f64 / speeds.len().max(1) as f64)
                            );
                        }
                        text + "."
                    })
                ),
            ),
            Measure::ContactFraction => (
                "Measurement `contact_fraction`",
                format!(
                    "The share of trapped fines whose final contact count is exactly one bed sphere (a fine held by \
                     cohesion and friction on one sphere, rather than in a pore between several; docs/physics.md §11.5).\n\n{}",
                    per_point(&|p| format!(
                        "{} of {} trapped fines on a single sphere.",
                        percent(v("single_contact_fraction", p)),
                        v("trapped", p)
                    ))
                ),
            ),
            Measure::HorizontalVelocity { bins } => (
                "Measurement `horizontal_velocity`",
                format!(
                    "The PDF of the horizontal speed of free fines below z0 ({bins} bins, `horizontal_velocity.parquet`); \
                     the collisional model expects a peak near v_g/3.\n\n{}",
                    per_point(&|p| format!(
                        "peak at {} v_g.",
                        context::fmt_number(v("v_hor_peak_vg", p), 3)
                    ))
                ),
            ),
            Measure::TrappingProbability => (
                "Measurement `trapping_probability`",
                format!(
                    "P_t = ∫₀^v_cr PDF(v_hor): the probability that a collision is slower than the critical velocity, and the \
                     collisional prediction d_l/λ ≈ −k d_l ln(1 − P_t).\n\n{}",
                    per_point(&|p| format!(
                        "P_t = {}, prediction {} against measured d_l/λ = {} (v_cr = {} v_g).",
                        context::fmt_number(v("p_t", p), 3),
                        context::fmt_number(v("collision_prediction", p), 3),
                        with_error(v("inv_lambda", p), v("inv_lambda_err", p)),
                        context::fmt_number(v("v_cr_vg", p), 3)
                    ))
                ),
            ),
            Measure::Positions { at, .. } => (
                "Measurement `positions`",
                format!(
                    "Snapshots of every fine at {} requested time{} (`positions.parquet`), drawn above as x–z projections.",
                    at.len(),
                    if at.len() == 1 { "" } else { "s" }
                ),
            ),
            _ => continue,
        };
        out.push(context::Section {
            title: title.into(),
            body,
        });
    }
    out
}

/// For a sweep over the normal law with JKR among the laws: d_l/λ against the Bond number
/// of the actual pull-off force (3πσ r_eff for JKR, 4πσ r_eff for DMT, over m_f g), one
/// line per law, next to the curves against the swept Bo (which, with `bond_dmt`, is the
/// DMT value for both).
fn pull_off_figure(outputs: &RunOutputs, parts: &mut Parts) {
    use crate::scene::NormalSpec;
    let scenario = outputs.scenario;
    if scenario.points.len() < 2
        || !scenario
            .points
            .iter()
            .any(|s| matches!(s.contact.normal, NormalSpec::Jkr { .. }))
    {
        return;
    }
    let Some(inv) = summary_column(outputs, "inv_lambda") else {
        return;
    };
    let inv_err = summary_column(outputs, "inv_lambda_err");
    // Per law: (Bo of the pull-off, d_l/λ, its standard error) per point.
    type Line<'a> = (&'a str, Vec<(f64, f64, f64)>);
    let mut lines: Vec<Line> = Vec::new();
    for (p, scene) in scenario.points.iter().enumerate() {
        let (r_l, r_f) = (0.5 * scene.large.diameter, 0.5 * scene.fine.diameter);
        let r_eff = r_l * r_f / (r_l + r_f);
        let weight = scene.fine.density * std::f64::consts::PI / 6.0
            * scene.fine.diameter.powi(3)
            * scene.scales.g;
        let (law, pull_off) = match scene.contact.normal {
            NormalSpec::Dmt { surface_energy } => {
                ("DMT", 4.0 * std::f64::consts::PI * surface_energy * r_eff)
            }
            NormalSpec::Jkr { surface_energy } => {
                ("JKR", 3.0 * std::f64::consts::PI * surface_energy * r_eff)
            }
            NormalSpec::Hertz => ("Hertz", 0.0),
        };
        let err = inv_err.as_ref().map_or(f64::NAN, |e| e[p]);
        match lines.iter_mut().find(|(l, _)| *l == law) {
            Some((_, pts)) => pts.push((pull_off / weight, inv[p], err)),
            None => lines.push((law, vec![(pull_off / weight, inv[p], err)])),
        }
    }
    let mut figure = context::new_figure(
        "d_l/λ against the Bond number of the actual pull-off force (± standard error)",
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
}
