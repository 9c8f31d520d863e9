//! What a chart is made of: its series, reference lines and error bars, and the figure
//! that holds them (plain data; drawn by [`super::render_svg`]).

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A polyline through the points in order.
    #[default]
    Line,
    /// A filled circle per point.
    Points,
    /// Both.
    LinePoints,
    /// A dashed polyline (e.g. a second branch drawn over the first).
    Dashed,
}

/// One data series of a [`Figure`].
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend text (shown when the figure has more than one series).
    pub label: String,
    /// (x, y) in the units of the axis labels.
    pub points: Vec<(f64, f64)>,
    /// Line, points or both.
    pub style: Style,
    /// One value per point (e.g. time along a trajectory): the series is then coloured by
    /// it on the viridis scale, with a colour bar titled [`Figure::colour_label`].
    pub colour_by: Option<Vec<f64>>,
    /// Palette index of its colour (None: its own index), so that two series of one case
    /// (e.g. loading and unloading) share a colour.
    pub colour: Option<usize>,
}

impl Series {
    /// A series drawn with `style`.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.into(),
            points,
            style,
            colour_by: None,
            colour: None,
        }
    }
}

/// Which way a reference line runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerAxis {
    /// A vertical line at x = value (e.g. v_cr).
    Vertical,
    /// A horizontal line at y = value (e.g. z0, e_n).
    Horizontal,
}

/// A labelled reference line. The axis range is widened to include it.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Vertical or horizontal.
    pub axis: MarkerAxis,
    /// Position in axis units.
    pub value: f64,
    /// Text written beside the line.
    pub label: String,
}

impl Marker {
    /// A vertical line at x = `value`.
    pub fn vertical(value: f64, label: impl Into<String>) -> Self {
        Self {
            axis: MarkerAxis::Vertical,
            value,
            label: label.into(),
        }
    }

    /// A horizontal line at y = `value`.
    pub fn horizontal(value: f64, label: impl Into<String>) -> Self {
        Self {
            axis: MarkerAxis::Horizontal,
            value,
            label: label.into(),
        }
    }
}

/// A chart: title, labelled axes (put units in the labels, e.g. `v0 / v_g`, `F_n (N)`),
/// series and reference lines.
#[derive(Debug, Clone, Default)]
pub struct Figure {
    /// Drawn above the chart.
    pub title: String,
    /// x-axis label with units.
    pub x_label: String,
    /// y-axis label with units.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The data.
    pub series: Vec<Series>,
    /// Reference lines.
    pub markers: Vec<Marker>,
    /// Label of the colour bar, used when a series has `colour_by`.
    pub colour_label: String,
    /// Same length per pixel on both (linear) axes, e.g. for a path around a sphere.
    pub equal_aspect: bool,
    /// Size in pixels; default 720 × 480.
    pub size: Option<(u32, u32)>,
    /// Fixed x range (e.g. the periodic box), instead of one fitted to the data. With
    /// `equal_aspect`, a fixed axis is not widened: the plot gets narrower instead.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range, as `x_range`.
    pub y_range: Option<(f64, f64)>,
    /// Vertical ±error bars on points of a series (e.g. the standard error of d_l/λ).
    pub error_bars: Vec<ErrorBars>,
}

/// ±`errors[k]` about point k of series `series`, drawn in that series' colour; a NaN
/// error draws no bar.
#[derive(Debug, Clone, Default)]
pub struct ErrorBars {
    /// Index into [`Figure::series`].
    pub series: usize,
    /// One half-width per point of that series, in y-axis units.
    pub errors: Vec<f64>,
}

/// The closed outline of a circle of radius `r` about (`cx`, `cy`) as `n` + 1 points, for a
/// [`Style::Line`] series (a sphere seen side on). Several outlines can share one series
/// when separated by a NaN point, which breaks the line.
pub fn circle_outline(cx: f64, cy: f64, r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

/// Default figure size in pixels.
pub const DEFAULT_SIZE: (u32, u32) = (720, 480);
