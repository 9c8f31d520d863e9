//! Drawing a [`Figure`] as an SVG chart: frame, ticks, series, markers, error bars, legend
//! and colour bar.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::Axis;
use super::colour::{FONT, MARKER_COLOUR, series_colour, viridis};
use super::figure::{DEFAULT_SIZE, Figure, MarkerAxis, Series, Style};
use crate::report::ReportError;

/// The ground under a reference line's label: white, slightly see-through.
const LABEL_GROUND: RGBAColor = RGBAColor(255, 255, 255, 0.85);

pub(super) fn plot_err<E: std::fmt::Display>(title: &str) -> impl Fn(E) -> ReportError + '_ {
    move |e| ReportError::Plot {
        title: title.to_string(),
        message: e.to_string(),
    }
}

/// Pixel width of `text` at `size` px, estimated (the SVG viewer picks the real font).
pub(super) fn text_width(text: &str, size: f64) -> u32 {
    (text.chars().count() as f64 * size * 0.55).ceil() as u32
}

/// Draws `figure` as an SVG document.
pub fn render_svg(figure: &Figure) -> Result<String, ReportError> {
    let title = figure.title.as_str();
    let invalid = |message: String| ReportError::InvalidData {
        title: title.to_string(),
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
    let (lx, ly) = (figure.log_x, figure.log_y);
    let shown = |&(x, y): &(f64, f64)| Axis::shows(lx, x) && Axis::shows(ly, y);
    // Each drawable bar as (x, y − e, y + e), clipped to what a log axis can show.
    let bars: Vec<(usize, f64, f64, f64)> = figure
        .error_bars
        .iter()
        .flat_map(|b| {
            let s = &figure.series[b.series];
            s.points
                .iter()
                .zip(&b.errors)
                .filter(|(p, e)| shown(p) && e.is_finite() && **e > 0.0)
                .map(move |(p, e)| {
                    let lo = p.1 - e;
                    let lo = if ly && lo <= 0.0 { p.1 / 10.0 } else { lo };
                    (b.series, p.0, lo, p.1 + e)
                })
        })
        .collect();

    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for s in &figure.series {
        for p in s.points.iter().filter(|p| shown(p)) {
            xs.push(p.0);
            ys.push(p.1);
        }
    }
    for &(_, _, lo, hi) in &bars {
        ys.push(lo);
        ys.push(hi);
    }
    for m in &figure.markers {
        match m.axis {
            MarkerAxis::Vertical if Axis::shows(lx, m.value) => xs.push(m.value),
            MarkerAxis::Horizontal if Axis::shows(ly, m.value) => ys.push(m.value),
            _ => {}
        }
    }
    let fixed = |range: Option<(f64, f64)>, log: bool| {
        range
            .filter(|(lo, hi)| hi > lo && Axis::shows(log, *lo))
            .map(|(lo, hi)| {
                if log {
                    Axis::log_ticks(lo, hi)
                } else {
                    Axis::linear_ticks(lo, hi)
                }
            })
    };
    let x_fixed = fixed(figure.x_range, lx);
    let y_fixed = fixed(figure.y_range, ly);
    let mut x_axis = x_fixed.clone().unwrap_or_else(|| Axis::fit(&xs, lx));
    let mut y_axis = y_fixed.clone().unwrap_or_else(|| Axis::fit(&ys, ly));
    let colour_range = colour_range(figure);

    let size = figure.size.unwrap_or(DEFAULT_SIZE);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let err = plot_err(title);
        root.fill(&WHITE).map_err(&err)?;
        let area = root.titled(title, (FONT, 20)).map_err(&err)?;

        let legend = figure.series.len() > 1;
        let legend_width = if legend {
            let widest = figure
                .series
                .iter()
                .map(|s| text_width(&s.label, 13.0))
                .max()
                .unwrap_or(0);
            (widest + 50).min(size.0 / 3)
        } else {
            0
        };
        let bar_width = if colour_range.is_some() { 100 } else { 0 };
        let (area, side) = area.split_horizontally(size.0 - legend_width - bar_width);
        let (legend_area, bar_area) = side.split_horizontally(legend_width);

        let y_label_width = |y_axis: &Axis| {
            y_axis
                .labels
                .iter()
                .map(|l| text_width(l, 13.0))
                .max()
                .unwrap_or(10)
                + 35
        };
        // Extra right and top margins that keep a fixed axis at equal scale.
        let (mut extra_right, mut extra_top) = (0u32, 0u32);
        if figure.equal_aspect && !lx && !ly {
            // Plotting-area size as ChartBuilder lays it out: margins 12, label areas.
            let (w, h) = area.dim_in_pixel();
            let plot_w = (w as f64 - 24.0 - y_label_width(&y_axis) as f64).max(1.0);
            let plot_h = (h as f64 - 24.0 - 48.0).max(1.0);
            let per_pixel =
                ((x_axis.hi - x_axis.lo) / plot_w).max((y_axis.hi - y_axis.lo) / plot_h);
            let grow = |a: &Axis, pixels: f64| {
                let (mid, half) = ((a.lo + a.hi) / 2.0, per_pixel * pixels / 2.0);
                Axis::linear_ticks(mid - half, mid + half)
            };
            if x_fixed.is_some() {
                extra_right = (plot_w - (x_axis.hi - x_axis.lo) / per_pixel).max(0.0) as u32;
            } else {
                x_axis = grow(&x_axis, plot_w);
            }
            if y_fixed.is_some() {
                extra_top = (plot_h - (y_axis.hi - y_axis.lo) / per_pixel).max(0.0) as u32;
            } else {
                y_axis = grow(&y_axis, plot_h);
            }
        }
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .margin_right(12 + extra_right)
            .margin_top(12 + extra_top)
            .x_label_area_size(48)
            .y_label_area_size(y_label_width(&y_axis))
            .build_cartesian_2d(x_axis.clone(), y_axis.clone())
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc(figure.x_label.as_str())
            .y_desc(figure.y_label.as_str())
            .axis_desc_style((FONT, 15))
            .label_style((FONT, 13))
            .bold_line_style(RGBColor(0xdd, 0xdd, 0xdd))
            .light_line_style(RGBColor(0xf2, 0xf2, 0xf2))
            .draw()
            .map_err(&err)?;

        // Reference lines first, so that data draw over them.
        let marker_style = ShapeStyle::from(MARKER_COLOUR).stroke_width(1);
        for m in &figure.markers {
            match m.axis {
                MarkerAxis::Vertical if Axis::shows(lx, m.value) => {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(m.value, y_axis.lo), (m.value, y_axis.hi)],
                            marker_style,
                        )))
                        .map_err(&err)?;
                }
                MarkerAxis::Horizontal if Axis::shows(ly, m.value) => {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(x_axis.lo, m.value), (x_axis.hi, m.value)],
                            marker_style,
                        )))
                        .map_err(&err)?;
                }
                _ => {}
            }
        }

        for &(i, x, lo, hi) in &bars {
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

        for (i, s) in figure.series.iter().enumerate() {
            let colour = colour_of(figure, i);
            let draw_line = matches!(s.style, Style::Line | Style::LinePoints);
            if s.style == Style::Dashed && s.colour_by.is_none() {
                let runs = drawable_runs(s, &shown);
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
            let draw_points = matches!(s.style, Style::Points | Style::LinePoints);
            // Consecutive drawable points; a skipped value breaks the line.
            let mut runs: Vec<Vec<usize>> = vec![Vec::new()];
            for (k, p) in s.points.iter().enumerate() {
                if shown(p) {
                    runs.last_mut().expect("never empty").push(k);
                } else if !runs.last().expect("never empty").is_empty() {
                    runs.push(Vec::new());
                }
            }
            match (&s.colour_by, colour_range) {
                (Some(c), Some((c_lo, c_hi))) => {
                    let level = |k: usize| {
                        let t = (c[k] - c_lo) / (c_hi - c_lo);
                        // 32 levels: neighbouring segments of one level merge into one path.
                        (t.clamp(0.0, 1.0) * 31.0).round() as usize
                    };
                    if draw_line {
                        for run in runs.iter().filter(|r| r.len() >= 2) {
                            let mut start = 0;
                            while start + 1 < run.len() {
                                let l = level(run[start]);
                                let mut end = start + 1;
                                while end + 1 < run.len() && level(run[end]) == l {
                                    end += 1;
                                }
                                let path: Vec<(f64, f64)> =
                                    run[start..=end].iter().map(|&k| s.points[k]).collect();
                                let style =
                                    ShapeStyle::from(viridis(l as f64 / 31.0)).stroke_width(2);
                                chart
                                    .draw_series(std::iter::once(PathElement::new(path, style)))
                                    .map_err(&err)?;
                                start = end;
                            }
                        }
                    }
                    if draw_points {
                        chart
                            .draw_series(runs.iter().flatten().map(|&k| {
                                Circle::new(
                                    s.points[k],
                                    3,
                                    viridis(level(k) as f64 / 31.0).filled(),
                                )
                            }))
                            .map_err(&err)?;
                    }
                }
                _ => {
                    if draw_line {
                        for run in runs.iter().filter(|r| r.len() >= 2) {
                            chart
                                .draw_series(LineSeries::new(
                                    run.iter().map(|&k| s.points[k]),
                                    colour.stroke_width(2),
                                ))
                                .map_err(&err)?;
                        }
                    }
                    if draw_points || runs.iter().all(|r| r.len() < 2) {
                        // A series of isolated points is shown even when asked for a line.
                        chart
                            .draw_series(
                                runs.iter()
                                    .flatten()
                                    .map(|&k| Circle::new(s.points[k], 3, colour.filled())),
                            )
                            .map_err(&err)?;
                    }
                }
            }
        }

        if xs.is_empty() {
            area.draw_text(
                "no data to show",
                &TextStyle::from((FONT, 16).into_font()).color(&MARKER_COLOUR),
                (size.0 as i32 / 2 - 60, size.1 as i32 / 2),
            )
            .map_err(&err)?;
        }

        // The reference lines' labels last, each on a white ground, so that data do not
        // hide them.
        // Labels of vertical lines that would overlap go one row lower; one that would run
        // past the plot's right edge goes to the left of its line.
        let right_edge = chart.backend_coord(&(x_axis.hi, y_axis.hi)).0;
        let mut placed: Vec<(i32, i32, i32)> = Vec::new();
        for m in &figure.markers {
            let label_style = TextStyle::from((FONT, 12).into_font()).color(&MARKER_COLOUR);
            let w = text_width(&m.label, 12.0) as i32;
            match m.axis {
                MarkerAxis::Vertical if Axis::shows(lx, m.value) => {
                    let px = chart.backend_coord(&(m.value, y_axis.hi)).0;
                    let left = px + 6 + w > right_edge;
                    let (x0, x1) = if left {
                        (px - 6 - w, px - 2)
                    } else {
                        (px + 2, px + 6 + w)
                    };
                    let row = (0..)
                        .find(|r| !placed.iter().any(|&(a, b, q)| q == *r && a < x1 && x0 < b))
                        .unwrap_or(0);
                    placed.push((x0, x1, row));
                    let dy = 4 + 17 * row;
                    let (text_x, pos) = if left {
                        (-4, Pos::new(HPos::Right, VPos::Top))
                    } else {
                        (4, Pos::new(HPos::Left, VPos::Top))
                    };
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((m.value, y_axis.hi))
                                + Rectangle::new(
                                    [(x0 - px, dy - 2), (x1 - px, dy + 15)],
                                    LABEL_GROUND.filled(),
                                )
                                + Text::new(m.label.clone(), (text_x, dy), label_style.pos(pos)),
                        ))
                        .map_err(&err)?;
                }
                MarkerAxis::Horizontal if Axis::shows(ly, m.value) => {
                    // At the right end, so it does not meet a vertical marker's label.
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((x_axis.hi, m.value))
                                + Rectangle::new([(-6 - w, -19), (-2, -2)], LABEL_GROUND.filled())
                                + Text::new(
                                    m.label.clone(),
                                    (-4, -4),
                                    label_style.pos(Pos::new(HPos::Right, VPos::Bottom)),
                                ),
                        ))
                        .map_err(&err)?;
                }
                _ => {}
            }
        }

        if legend {
            for (i, s) in figure.series.iter().enumerate() {
                let y = 40 + 22 * i as i32;
                let colour = if s.colour_by.is_some() {
                    viridis(0.5)
                } else {
                    colour_of(figure, i)
                };
                if s.style == Style::Dashed {
                    for x0 in [8, 20] {
                        legend_area
                            .draw(&Rectangle::new(
                                [(x0, y - 1), (x0 + 8, y + 1)],
                                colour.filled(),
                            ))
                            .map_err(&err)?;
                    }
                }
                if matches!(s.style, Style::Line | Style::LinePoints) {
                    // A thin bar, not a path, so that every polyline in the SVG is data.
                    legend_area
                        .draw(&Rectangle::new([(8, y - 1), (34, y + 1)], colour.filled()))
                        .map_err(&err)?;
                }
                if matches!(s.style, Style::Points | Style::LinePoints) {
                    legend_area
                        .draw(&Circle::new((21, y), 3, colour.filled()))
                        .map_err(&err)?;
                }
                legend_area
                    .draw(&Text::new(
                        s.label.clone(),
                        (40, y),
                        TextStyle::from((FONT, 13).into_font())
                            .pos(Pos::new(HPos::Left, VPos::Center)),
                    ))
                    .map_err(&err)?;
            }
        }
        if let Some((c_lo, c_hi)) = colour_range {
            colour_bar(&bar_area, c_lo, c_hi, &figure.colour_label, title)?;
        }
        root.present().map_err(&err)?;
    }
    Ok(svg)
}

/// The colour of series `i` of `figure`: its own palette index unless it names one.
pub(super) fn colour_of(figure: &Figure, i: usize) -> RGBColor {
    series_colour(figure.series[i].colour.unwrap_or(i))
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

pub(super) fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    }
}

/// A vertical viridis bar from `lo` (bottom) to `hi` with ticks and `label` on its right.
pub(super) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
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
