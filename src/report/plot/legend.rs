//! The keys beside a chart: the legend of its series and the colour bar of a
//! `colour_by` value (also used by the maps).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::Axis;
use super::colour::{FONT, viridis};
use super::figure::{Figure, Style};
use super::shared::{colour_of, plot_err, text_width};
use crate::report::ReportError;

/// One row per series: its line, dashes and/or point, and its label. A coloured series
/// shows the middle of viridis.
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), ReportError> {
    let err = plot_err(figure.title.as_str());
    for (i, s) in figure.series.iter().enumerate() {
        let y = 40 + 22 * i as i32;
        let colour = if s.colour_by.is_some() {
            viridis(0.5)
        } else {
            colour_of(figure, i)
        };
        if s.style == Style::Dashed {
            for x0 in [8, 20] {
                area.draw(&Rectangle::new(
                    [(x0, y - 1), (x0 + 8, y + 1)],
                    colour.filled(),
                ))
                .map_err(&err)?;
            }
        }
        if matches!(s.style, Style::Line | Style::LinePoints) {
            // A thin bar, not a path, so that every polyline in the SVG is data.
            area.draw(&Rectangle::new([(8, y - 1), (34, y + 1)], colour.filled()))
                .map_err(&err)?;
        }
        if matches!(s.style, Style::Points | Style::LinePoints) {
            area.draw(&Circle::new((21, y), 3, colour.filled()))
                .map_err(&err)?;
        }
        area.draw(&Text::new(
            s.label.clone(),
            (40, y),
            TextStyle::from((FONT, 13).into_font()).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(&err)?;
    }
    Ok(())
}

/// A vertical viridis bar from `lo` (bottom) to `hi` with ticks and `label` on its right.
pub(super) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    title: &str,
) -> Result<(), ReportError> {
    let err = plot_err(title);
    let bar_axis = Axis::linear_ticks(lo, hi);
    let label_width = bar_axis
        .labels
        .iter()
        .map(|l| text_width(l, 12.0))
        .max()
        .unwrap_or(10)
        // Room for the rotated label beside the tick labels (13 px text, clear of the edge).
        + 44;
    let mut chart = ChartBuilder::on(area)
        .margin_top(12)
        .margin_bottom(60)
        .margin_left(4)
        .margin_right(8)
        .right_y_label_area_size(label_width)
        .build_cartesian_2d(
            Axis {
                lo: 0.0,
                hi: 1.0,
                log: false,
                ticks: Vec::new(),
                labels: Vec::new(),
                minor: Vec::new(),
            },
            bar_axis,
        )
        .map_err(&err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(label)
        .axis_desc_style((FONT, 13))
        .label_style((FONT, 12))
        .draw()
        .map_err(&err)?;
    let n = 64;
    chart
        .draw_series((0..n).map(|i| {
            let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            let colour = viridis((a + b) / 2.0);
            Rectangle::new(
                [(0.0, lo + a * (hi - lo)), (1.0, lo + b * (hi - lo))],
                colour.filled(),
            )
        }))
        .map_err(&err)?;
    Ok(())
}
