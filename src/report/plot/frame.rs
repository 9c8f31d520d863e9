//! The frame of a chart: what the data span, the axes' ranges, the layout of the plotting
//! area beside the legend and colour bar, and the mesh with its ticks and axis labels.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axis::Axis;
use super::colour::FONT;
use super::figure::{Figure, MarkerAxis};
use super::shared::{plot_err, text_width};
use crate::report::ReportError;

/// The chart's coordinates: our own axes in x and y.
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// Which values the axes can show: finite ones, and only positive ones on a log axis.
#[derive(Clone, Copy, Debug)]
pub(super) struct Shown {
    pub log_x: bool,
    pub log_y: bool,
}

impl Shown {
    pub fn x(&self, x: f64) -> bool {
        Axis::shows(self.log_x, x)
    }
    pub fn y(&self, y: f64) -> bool {
        Axis::shows(self.log_y, y)
    }
    pub fn point(&self, &(x, y): &(f64, f64)) -> bool {
        self.x(x) && self.y(y)
    }
}

/// What the axes must span: every shown point, error bar end and reference line.
pub(super) struct Extent {
    /// Each drawable bar as (series, x, y − e, y + e), clipped to what a log axis can show.
    pub bars: Vec<(usize, f64, f64, f64)>,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
}

impl Extent {
    pub fn of(figure: &Figure, shown: Shown) -> Extent {
        let bars: Vec<(usize, f64, f64, f64)> = figure
            .error_bars
            .iter()
            .flat_map(|b| {
                let s = &figure.series[b.series];
                s.points
                    .iter()
                    .zip(&b.errors)
                    .filter(|(p, e)| shown.point(p) && e.is_finite() && **e > 0.0)
                    .map(move |(p, e)| {
                        let lo = p.1 - e;
                        let lo = if shown.log_y && lo <= 0.0 {
                            p.1 / 10.0
                        } else {
                            lo
                        };
                        (b.series, p.0, lo, p.1 + e)
                    })
            })
            .collect();

        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        for s in &figure.series {
            for p in s.points.iter().filter(|p| shown.point(p)) {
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
                MarkerAxis::Vertical if shown.x(m.value) => xs.push(m.value),
                MarkerAxis::Horizontal if shown.y(m.value) => ys.push(m.value),
                _ => {}
            }
        }
        Extent { bars, xs, ys }
    }
}

/// The axis of a range the figure fixes, if it is usable on that axis.
pub(super) fn fixed_axis(range: Option<(f64, f64)>, log: bool) -> Option<Axis> {
    range
        .filter(|(lo, hi)| hi > lo && Axis::shows(log, *lo))
        .map(|(lo, hi)| {
            if log {
                Axis::log_ticks(lo, hi)
            } else {
                Axis::linear_ticks(lo, hi)
            }
        })
}

/// Width of the legend column: the widest label plus its symbol, at most a third of the
/// figure; 0 for a single series (no legend).
pub(super) fn legend_width(figure: &Figure, width: u32) -> u32 {
    if figure.series.len() <= 1 {
        return 0;
    }
    let widest = figure
        .series
        .iter()
        .map(|s| text_width(&s.label, 13.0))
        .max()
        .unwrap_or(0);
    (widest + 50).min(width / 3)
}

/// Width of the y label area: the widest tick label plus the rotated axis label.
fn y_label_width(y_axis: &Axis) -> u32 {
    y_axis
        .labels
        .iter()
        .map(|l| text_width(l, 13.0))
        .max()
        .unwrap_or(10)
        + 35
}

/// The axes and the extra (right, top) margins of the plotting area.
pub(super) struct Frame {
    pub x_axis: Axis,
    pub y_axis: Axis,
    pub extra_right: u32,
    pub extra_top: u32,
}

impl Frame {
    /// Fixed ranges where the figure gives them, else fitted to `extent`; with
    /// `equal_aspect` on linear axes, one unit is as long in x as in y: a fitted axis
    /// grows, a fixed one gets extra margin instead.
    pub fn new(figure: &Figure, extent: &Extent, area_pixels: (u32, u32)) -> Frame {
        let (lx, ly) = (figure.log_x, figure.log_y);
        let x_fixed = fixed_axis(figure.x_range, lx);
        let y_fixed = fixed_axis(figure.y_range, ly);
        let mut x_axis = x_fixed.clone().unwrap_or_else(|| Axis::fit(&extent.xs, lx));
        let mut y_axis = y_fixed.clone().unwrap_or_else(|| Axis::fit(&extent.ys, ly));
        let (mut extra_right, mut extra_top) = (0u32, 0u32);
        if figure.equal_aspect && !lx && !ly {
            // Plotting-area size as ChartBuilder lays it out: margins 12, label areas.
            let (w, h) = area_pixels;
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
        Frame {
            x_axis,
            y_axis,
            extra_right,
            extra_top,
        }
    }

    /// The chart on `area` with its mesh: grid lines, ticks, tick labels, axis labels.
    pub fn draw<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        figure: &Figure,
    ) -> Result<Chart<'a, DB>, ReportError> {
        let err = plot_err(figure.title.as_str());
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(12 + self.extra_right)
            .margin_top(12 + self.extra_top)
            .x_label_area_size(48)
            .y_label_area_size(y_label_width(&self.y_axis))
            .build_cartesian_2d(self.x_axis.clone(), self.y_axis.clone())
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
        Ok(chart)
    }
}
