//! Colours: the series palette, the viridis scale of colour bars and maps, and the greys
//! of markers and missing cells.

use plotters::style::RGBColor;

/// The matplotlib "tab10" palette: distinguishable and familiar.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// The colour of series `i`.
pub fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(super) const MARKER_COLOUR: RGBColor = RGBColor(0x55, 0x55, 0x55);
pub(super) const MISSING_COLOUR: RGBColor = RGBColor(0xd0, 0xd0, 0xd0);
pub(super) const FONT: &str = "sans-serif";

/// Viridis (plotters' eight-sample table, linearly interpolated); `t` in [0, 1], a
/// non-finite `t` draws as 0.
pub fn viridis(t: f64) -> RGBColor {
    use plotters::style::colors::colormaps::ViridisRGB;
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    ViridisRGB::get_color(t)
}
