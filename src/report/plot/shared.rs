//! Small helpers that every drawing layer uses (error mapping, text width, series colour,
//! range widening); a leaf of the plot module, so that the layers do not import each other
//! through [`super::chart`].

use plotters::prelude::RGBColor;

use super::colour::series_colour;
use super::figure::Figure;
use crate::report::ReportError;

/// Maps a plotting error of the figure titled `title` to a [`ReportError`].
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

/// The colour of series `i` of `figure`: its own palette index unless it names one.
pub(super) fn colour_of(figure: &Figure, i: usize) -> RGBColor {
    series_colour(figure.series[i].colour.unwrap_or(i))
}

/// `(lo, hi)`, padded if empty so that an axis or colour bar has a width.
pub(super) fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    }
}
