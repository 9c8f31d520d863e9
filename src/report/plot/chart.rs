//! Drawing a [`Figure`] as an SVG chart, in layers: the frame (axes, ticks, mesh;
//! [`super::frame`]), reference lines ([`super::reference`]), error bars and series
//! ([`super::series`]), the reference lines' labels, then legend and colour bar
//! ([`super::legend`]).

use plotters::prelude::*;

use super::colour::{FONT, MARKER_COLOUR};
use super::figure::{DEFAULT_SIZE, Figure};
use super::frame::{Extent, Frame, Shown, legend_width};
use super::shared::{plot_err, widen};
use super::{legend, reference, series};
use crate::report::ReportError;

/// Draws `figure` as an SVG document.
pub fn render_svg(figure: &Figure) -> Result<String, ReportError> {
    check(figure)?;
    let title = figure.title.as_str();
    let shown = Shown {
        log_x: figure.log_x,
        log_y: figure.log_y,
    };
    let extent = Extent::of(figure, shown);
    let colour_range = colour_range(figure);

    let size = figure.size.unwrap_or(DEFAULT_SIZE);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let err = plot_err(title);
        root.fill(&WHITE).map_err(&err)?;
        let area = root.titled(title, (FONT, 20)).map_err(&err)?;

        let legend_width = legend_width(figure, size.0);
        let bar_width = if colour_range.is_some() { 100 } else { 0 };
        let (area, side) = area.split_horizontally(size.0 - legend_width - bar_width);
        let (legend_area, bar_area) = side.split_horizontally(legend_width);

        let frame = Frame::new(figure, &extent, area.dim_in_pixel());
        let mut chart = frame.draw(&area, figure)?;
        reference::draw_lines(&mut chart, figure, &frame, shown)?;
        series::draw_error_bars(&mut chart, figure, &extent.bars)?;
        series::draw_all(&mut chart, figure, shown, colour_range)?;
        if extent.xs.is_empty() {
            area.draw_text(
                "no data to show",
                &TextStyle::from((FONT, 16).into_font()).color(&MARKER_COLOUR),
                (size.0 as i32 / 2 - 60, size.1 as i32 / 2),
            )
            .map_err(&err)?;
        }
        reference::draw_labels(&mut chart, figure, &frame, shown)?;
        if figure.series.len() > 1 {
            legend::draw_legend(&legend_area, figure)?;
        }
        if let Some((c_lo, c_hi)) = colour_range {
            legend::colour_bar(&bar_area, c_lo, c_hi, &figure.colour_label, title)?;
        }
        root.present().map_err(&err)?;
    }
    Ok(svg)
}

/// The figure's own consistency: one colour value per point, error bars of an existing
/// series with one error per point.
fn check(figure: &Figure) -> Result<(), ReportError> {
    let invalid = |message: String| ReportError::InvalidData {
        title: figure.title.clone(),
        message,
    };
    for s in &figure.series {
        if let Some(c) = &s.colour_by
            && c.len() != s.points.len()
        {
            return Err(invalid(format!(
                "series `{}` has {} points but {} colour values",
                s.label,
                s.points.len(),
                c.len()
            )));
        }
    }
    for bars in &figure.error_bars {
        match figure.series.get(bars.series) {
            None => {
                return Err(invalid(format!(
                    "error bars for series {} of {}",
                    bars.series,
                    figure.series.len()
                )));
            }
            Some(s) if s.points.len() != bars.errors.len() => {
                return Err(invalid(format!(
                    "series `{}` has {} points but {} error bars",
                    s.label,
                    s.points.len(),
                    bars.errors.len()
                )));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The finite range of all `colour_by` values, widened if constant; None without any.
pub(super) fn colour_range(figure: &Figure) -> Option<(f64, f64)> {
    let values = figure
        .series
        .iter()
        .filter_map(|s| s.colour_by.as_ref())
        .flatten()
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        let any = figure.series.iter().any(|s| s.colour_by.is_some());
        return any.then_some((0.0, 1.0));
    }
    Some(widen(lo, hi))
}
