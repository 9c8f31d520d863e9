//! The data of a chart: error bars, then each series as lines, dashes or points, plain or
//! coloured along a value (viridis).

use plotters::prelude::*;

use super::colour::viridis;
use super::figure::{Figure, Series, Style};
use super::frame::{Chart, Shown};
use super::shared::{colour_of, plot_err};
use crate::report::ReportError;

/// Colour levels along a `colour_by` value: neighbouring segments of one level merge into
/// one path.
const LEVELS: f64 = 31.0;

/// Each bar (series, x, y − e, y + e) as a vertical line with 8-px caps, in its series'
/// colour.
pub(super) fn draw_error_bars<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    figure: &Figure,
    bars: &[(usize, f64, f64, f64)],
) -> Result<(), ReportError> {
    let err = plot_err(figure.title.as_str());
    for &(i, x, lo, hi) in bars {
        let style = ShapeStyle::from(colour_of(figure, i)).stroke_width(1);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x, lo), (x, hi)],
                style,
            )))
            .map_err(&err)?;
        for y in [lo, hi] {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((x, y)) + PathElement::new(vec![(-4, 0), (4, 0)], style),
                ))
                .map_err(&err)?;
        }
    }
    Ok(())
}

/// Every series in order (later ones on top).
pub(super) fn draw_all<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    figure: &Figure,
    shown: Shown,
    colour_range: Option<(f64, f64)>,
) -> Result<(), ReportError> {
    let err = plot_err(figure.title.as_str());
    for (i, s) in figure.series.iter().enumerate() {
        let colour = colour_of(figure, i);
        // Consecutive drawable points; a skipped value breaks the line.
        let runs = drawable_runs(s, &|p| shown.point(p));
        if s.style == Style::Dashed && s.colour_by.is_none() {
            for run in runs.iter().filter(|r| r.len() >= 2) {
                chart
                    .draw_series(DashedLineSeries::new(
                        run.iter().map(|&k| s.points[k]),
                        8,
                        5,
                        colour.stroke_width(2),
                    ))
                    .map_err(&err)?;
            }
            continue;
        }
        match (&s.colour_by, colour_range) {
            (Some(c), Some(range)) => draw_coloured(chart, s, c, range, &runs).map_err(&err)?,
            _ => draw_plain(chart, s, colour, &runs).map_err(&err)?,
        }
    }
    Ok(())
}

/// The indices of consecutive drawable points of `s`; a skipped value breaks the line.
pub(super) fn drawable_runs(s: &Series, shown: &impl Fn(&(f64, f64)) -> bool) -> Vec<Vec<usize>> {
    let mut runs: Vec<Vec<usize>> = vec![Vec::new()];
    for (k, p) in s.points.iter().enumerate() {
        if shown(p) {
            runs.last_mut().expect("never empty").push(k);
        } else if !runs.last().expect("never empty").is_empty() {
            runs.push(Vec::new());
        }
    }
    runs
}

fn draws_line(s: &Series) -> bool {
    matches!(s.style, Style::Line | Style::LinePoints)
}

fn draws_points(s: &Series) -> bool {
    matches!(s.style, Style::Points | Style::LinePoints)
}

/// A series coloured along `values` over `(lo, hi)`: one path per run of equal colour
/// level, and filled points.
fn draw_coloured<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series,
    values: &[f64],
    (c_lo, c_hi): (f64, f64),
    runs: &[Vec<usize>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let level = |k: usize| {
        let t = (values[k] - c_lo) / (c_hi - c_lo);
        (t.clamp(0.0, 1.0) * LEVELS).round() as usize
    };
    if draws_line(s) {
        for run in runs.iter().filter(|r| r.len() >= 2) {
            let mut start = 0;
            while start + 1 < run.len() {
                let l = level(run[start]);
                let mut end = start + 1;
                while end + 1 < run.len() && level(run[end]) == l {
                    end += 1;
                }
                let path: Vec<(f64, f64)> = run[start..=end].iter().map(|&k| s.points[k]).collect();
                let style = ShapeStyle::from(viridis(l as f64 / LEVELS)).stroke_width(2);
                chart.draw_series(std::iter::once(PathElement::new(path, style)))?;
                start = end;
            }
        }
    }
    if draws_points(s) {
        chart.draw_series(
            runs.iter()
                .flatten()
                .map(|&k| Circle::new(s.points[k], 3, viridis(level(k) as f64 / LEVELS).filled())),
        )?;
    }
    Ok(())
}

/// A series in one colour: lines through each run, points where asked; a series of
/// isolated points is shown as points even when asked for a line.
fn draw_plain<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series,
    colour: RGBColor,
    runs: &[Vec<usize>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    if draws_line(s) {
        for run in runs.iter().filter(|r| r.len() >= 2) {
            chart.draw_series(LineSeries::new(
                run.iter().map(|&k| s.points[k]),
                colour.stroke_width(2),
            ))?;
        }
    }
    if draws_points(s) || runs.iter().all(|r| r.len() < 2) {
        chart.draw_series(
            runs.iter()
                .flatten()
                .map(|&k| Circle::new(s.points[k], 3, colour.filled())),
        )?;
    }
    Ok(())
}
