//! SVG figures with plotters: line/point charts ([`render_svg`]) and maps over two swept
//! variables ([`heatmap_svg`]).
//!
//! Axes are our own [`Ranged`] type so that linear and log axes share one code path and
//! tick choice is ours: "nice" 1–2–5 steps on linear axes, decades (or 1–2–5 within a
//! decade) on log axes. Values that an axis cannot show — NaN, ±∞, and non-positive values
//! on a log axis — are skipped, and a line is broken where a value was skipped rather than
//! drawn across the gap.
//!
//! One file per part: [`figure`] (the data of a chart), [`axis`] (ranges and ticks),
//! [`colour`] (palette, viridis), [`chart`] ([`render_svg`], which draws in layers:
//! [`frame`] (extent, axes, layout, mesh), [`reference`] (reference lines and their
//! labels), [`series`] (error bars, lines, points), [`legend`] (legend, colour bar)), [`shared`] (helpers of every layer) and
//! [`heatmap`] (maps).

mod axis;
mod chart;
mod colour;
mod figure;
mod frame;
mod heatmap;
mod legend;
mod reference;
mod series;
mod shared;

pub use chart::render_svg;
pub use colour::{series_colour, viridis};
pub use figure::{
    DEFAULT_SIZE, ErrorBars, Figure, Marker, MarkerAxis, Series, Style, circle_outline,
};
pub use heatmap::{MapCurve, heatmap_svg, heatmap_with_curve_svg};
