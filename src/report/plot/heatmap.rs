//! Maps over two swept variables: one cell per grid point coloured on the viridis scale,
//! missing cells grey and hatched, with an optional curve (a regime boundary) drawn over.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::Axis;
use super::colour::{FONT, MISSING_COLOUR, viridis};
use super::figure::DEFAULT_SIZE;
use super::legend::colour_bar;
use super::shared::{plot_err, text_width, widen};
use crate::report::ReportError;
use crate::tables::format_significant;

/// A map of `values[iy][ix]` over two swept variables (e.g. d_l/λ over (Bo, μ)): one cell
/// per grid point, equally sized whatever the spacing of `xs` and `ys` (a sweep grid is
/// often uneven), labelled with the swept values and, for small grids, the cell value.
/// NaN cells (no result) are grey and hatched. A viridis colour bar titled `colour_label`.
pub fn heatmap_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<f64>],
    colour_label: &str,
) -> Result<String, ReportError> {
    heatmap_with_curve_svg(title, x_label, y_label, xs, ys, values, colour_label, None)
}

/// A curve drawn over a [`heatmap_svg`] map, e.g. the static-friction limit μ√(4Bo²−1) = 1.
#[derive(Debug, Clone, Default)]
pub struct MapCurve {
    /// Written at the curve's last drawn point.
    pub label: String,
    /// (x, y) in the swept variables' units; placed on the (evenly spaced) cells by
    /// piecewise-linear interpolation between the grid values, which must ascend.
    /// Points outside the grid break the curve.
    pub points: Vec<(f64, f64)>,
}

/// Fractional cell index of `v` on ascending grid values `grid` (cell i is centred at i);
/// None outside [grid₀, grid_last].
fn grid_index(grid: &[f64], v: f64) -> Option<f64> {
    if !v.is_finite() || grid.is_empty() {
        return None;
    }
    if grid.len() == 1 {
        return (v == grid[0]).then_some(0.0);
    }
    let k = grid.windows(2).position(|w| v >= w[0] && v <= w[1])?;
    Some(k as f64 + (v - grid[k]) / (grid[k + 1] - grid[k]))
}

/// [`heatmap_svg`] with an optional curve over the cells.
#[allow(clippy::too_many_arguments)]
pub fn heatmap_with_curve_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<f64>],
    colour_label: &str,
    curve: Option<&MapCurve>,
) -> Result<String, ReportError> {
    let invalid = |message: String| ReportError::InvalidData {
        title: title.to_string(),
        message,
    };
    if values.len() != ys.len() {
        return Err(invalid(format!(
            "{} rows of values for {} y values",
            values.len(),
            ys.len()
        )));
    }
    if let Some((iy, row)) = values.iter().enumerate().find(|(_, r)| r.len() != xs.len()) {
        return Err(invalid(format!(
            "row {iy} has {} values for {} x values",
            row.len(),
            xs.len()
        )));
    }
    let finite = values.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if lo.is_finite() {
        widen(lo, hi)
    } else {
        (0.0, 1.0)
    };
    let x_axis = Axis::categories(xs);
    let y_axis = Axis::categories(ys);

    let size = DEFAULT_SIZE;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let err = plot_err(title);
        root.fill(&WHITE).map_err(&err)?;
        let area = root.titled(title, (FONT, 20)).map_err(&err)?;
        let (area, bar_area) = area.split_horizontally(size.0 - 120);
        let y_label_width = y_axis
            .labels
            .iter()
            .map(|l| text_width(l, 13.0))
            .max()
            .unwrap_or(10)
            + 35;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(y_label_width)
            .build_cartesian_2d(x_axis, y_axis)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .axis_desc_style((FONT, 15))
            .label_style((FONT, 13))
            .draw()
            .map_err(&err)?;

        let annotate = xs.len() * ys.len() <= 100;
        for (iy, row) in values.iter().enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                let (x0, y0) = (ix as f64 - 0.5, iy as f64 - 0.5);
                let cell = [(x0, y0), (x0 + 1.0, y0 + 1.0)];
                if v.is_finite() {
                    let colour = viridis((v - lo) / (hi - lo));
                    chart
                        .draw_series(std::iter::once(Rectangle::new(cell, colour.filled())))
                        .map_err(&err)?;
                    if annotate {
                        // Dark text on the light (yellow-green) end of viridis.
                        let light = 0.299 * colour.0 as f64
                            + 0.587 * colour.1 as f64
                            + 0.114 * colour.2 as f64
                            > 140.0;
                        let text_colour = if light { BLACK } else { WHITE };
                        chart
                            .draw_series(std::iter::once(Text::new(
                                format_significant(v, 3),
                                (ix as f64, iy as f64),
                                TextStyle::from((FONT, 12).into_font())
                                    .color(&text_colour)
                                    .pos(Pos::new(HPos::Center, VPos::Center)),
                            )))
                            .map_err(&err)?;
                    }
                } else {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            cell,
                            MISSING_COLOUR.filled(),
                        )))
                        .map_err(&err)?;
                    // Hatching: parallel diagonals at quarter spacing.
                    let hatch = ShapeStyle::from(RGBColor(0x99, 0x99, 0x99)).stroke_width(1);
                    let lines = (1..8).map(|k| {
                        let f = k as f64 / 4.0;
                        let a = if f <= 1.0 {
                            (x0, y0 + f)
                        } else {
                            (x0 + f - 1.0, y0 + 1.0)
                        };
                        let b = if f <= 1.0 {
                            (x0 + f, y0)
                        } else {
                            (x0 + 1.0, y0 + f - 1.0)
                        };
                        PathElement::new(vec![a, b], hatch)
                    });
                    chart.draw_series(lines).map_err(&err)?;
                }
            }
        }
        if let Some(curve) = curve {
            // Consecutive points inside the grid form one polyline.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for &(x, y) in &curve.points {
                match (grid_index(xs, x), grid_index(ys, y)) {
                    (Some(ix), Some(iy)) => runs.last_mut().expect("never empty").push((ix, iy)),
                    _ if !runs.last().expect("never empty").is_empty() => runs.push(Vec::new()),
                    _ => {}
                }
            }
            let style = ShapeStyle::from(RGBColor(0xd6, 0x27, 0x28)).stroke_width(3);
            for run in runs.iter().filter(|r| r.len() >= 2) {
                chart
                    .draw_series(std::iter::once(PathElement::new(run.clone(), style)))
                    .map_err(&err)?;
            }
            if let Some(&end) = runs
                .iter()
                .rev()
                .find(|r| r.len() >= 2)
                .and_then(|r| r.last())
            {
                // On a white ground: the map's colours behind would hide red text.
                let w = text_width(&curve.label, 13.0) as i32;
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(end)
                            + Rectangle::new(
                                [(-8 - w, -24), (-1, -3)],
                                RGBAColor(255, 255, 255, 0.85).filled(),
                            )
                            + Text::new(
                                curve.label.clone(),
                                (-4, -6),
                                TextStyle::from((FONT, 13).into_font())
                                    .color(&RGBColor(0xd6, 0x27, 0x28))
                                    .pos(Pos::new(HPos::Right, VPos::Bottom)),
                            ),
                    ))
                    .map_err(&err)?;
            }
        }
        colour_bar(&bar_area, lo, hi, colour_label, title)?;
        root.present().map_err(&err)?;
    }
    Ok(svg)
}
