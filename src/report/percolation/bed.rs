//! The bed: its statistics and figures (a slice through it, its top layer, g(r), φ(z);
//! docs/physics.md §9).

#[allow(unused_imports)]
use super::*;

/// The heading of the bed's figures; the bed's statistics go under it.
pub(super) const BED_GROUP: &str = "The bed";

/// The rows of a bed table that belong to the first distinct bed.
/// Height of the horizontal slice through the bed's top layer, d_l below the bed top.
const TOP_SLICE_DL: f64 = -0.5;

pub(super) fn first_bed(table: &Table) -> Table {
    match context::numbers(table, schema::BED) {
        Some(bed) => table.filter(&bed.iter().map(|&b| b == 0.0).collect::<Vec<_>>()),
        None => table.clone(),
    }
}

/// The bed's statistics (Markdown, under the group's heading) and its figures: a slice
/// through the middle of the bed (x–z), a slice through its top layer (x–y), g(r) and φ(z).
pub(super) fn bed_section(outputs: &RunOutputs, parts: &mut Parts) -> Result<(), String> {
    let scenario = outputs.scenario;
    let d_l = scenario.points[0].scales.d_l;
    let group = BED_GROUP;
    // Bed tables hold every distinct bed of the run (column `bed`); the figures show the
    // first, the one of point 0.
    use schema::{bed as b, bed_phi, bed_rdf};
    let bed = Some(first_bed(context::required_table(outputs, b::TABLE)?));
    let box_dl = box_size_dl(scenario);
    let mut lines = Vec::new();
    // Points on different beds (a swept seed, box or solid fraction): say which one this is.
    if let Some(beds) = summary_column(outputs, schema::BED) {
        let mut distinct: Vec<u64> = beds
            .iter()
            .filter(|b| b.is_finite())
            .map(|&b| b as u64)
            .collect();
        distinct.sort_unstable();
        distinct.dedup();
        if distinct.len() > 1 {
            let on_first: Vec<String> = (0..beds.len())
                .filter(|&p| beds[p] == 0.0)
                .map(|p| p.to_string())
                .collect();
            lines.push(format!(
                "- the run has {} distinct beds (the summary's `bed` column gives each point's; \
                 the bed tables hold them all); below: bed 0, the bed of point{} {}",
                distinct.len(),
                if on_first.len() == 1 { "" } else { "s" },
                on_first.join(", ")
            ));
        }
    }
    if let Some(bed) = &bed {
        let (x, y, z, d) = (
            context::column(bed, b::TABLE, b::X_M)?,
            context::column(bed, b::TABLE, b::Y_M)?,
            context::column(bed, b::TABLE, b::Z_M)?,
            context::column(bed, b::TABLE, b::DIAMETER_M)?,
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
            let mut cut_top = 0;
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
                // The top layer as a slice too: cut by the plane z = TOP_SLICE_DL (spheres
                // seen whole from above would overlap on the page, though none overlap).
                let dz = cz - TOP_SLICE_DL;
                if dz.abs() < r {
                    cut_top += 1;
                    top_layer.extend(plot::circle_outline(cx, cy, (r * r - dz * dz).sqrt(), 72));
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
                &format!(
                    "Bed: slice through its top layer, the plane z = {} d_l ({cut_top} spheres cut)",
                    f(TOP_SLICE_DL)
                ),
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
        (sum::BED_SPHERES, "spheres (summary)", ""),
        (
            sum::BED_SOLID_FRACTION_INTERIOR,
            "solid fraction in the interior (2 d_l from top and bottom)",
            "",
        ),
        (sum::BED_MAX_OVERLAP_D, "maximum overlap", " d_l"),
        (sum::BED_MEAN_CONTACTS, "mean contact number", ""),
        (
            sum::BED_FABRIC_ANISOTROPY,
            "fabric anisotropy (largest − smallest eigenvalue of ⟨n ⊗ n⟩; 0 if isotropic)",
            "",
        ),
        (
            sum::BED_FABRIC_ZZ,
            "vertical share of contact directions F_zz (1/3 if isotropic)",
            "",
        ),
        (sum::BED_HEIGHT_DL, "bed height", " d_l"),
    ] {
        if bed.is_some() && name == sum::BED_SPHERES {
            continue; // counted from the table above
        }
        if let Some(v) = summary_column(outputs, name) {
            // Point 0's value: the bed shown (bed 0 is the first point's).
            lines.push(format!("- {text}: {}{unit}", f(v[0])));
        }
    }
    {
        let rdf = &first_bed(context::required_table(outputs, bed_rdf::TABLE)?);
        let r = context::column(rdf, bed_rdf::TABLE, bed_rdf::R_D)?;
        let g = context::column(rdf, bed_rdf::TABLE, bed_rdf::G)?;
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
    {
        let profile = &first_bed(context::required_table(outputs, bed_phi::TABLE)?);
        let z = context::column(profile, bed_phi::TABLE, bed_phi::Z_D)?;
        let phi = context::column(profile, bed_phi::TABLE, bed_phi::PHI)?;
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
    Ok(())
}
