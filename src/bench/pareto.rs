//! The Pareto figure of the scheme table ([`super::schemes`]): one log–log panel per hard
//! case, |error| against force evaluations per contact, one series per scheme, each point
//! labelled by its Δt (t_c) or tolerance. Drawn with plotters directly: the report's
//! [`crate::report::Figure`] has no point labels and one panel per figure.

use super::schemes::SchemeBench;
use plotters::prelude::*;

/// File name of the figure.
pub const PARETO_FIGURE: &str = "pareto_schemes.svg";
/// Errors below this are drawn on it (a log axis has no 0; adaptive scatter is ~1e-12).
pub const ERROR_FLOOR: f64 = 1e-12;

const FONT: &str = "sans-serif";
const SCHEMES: [(&str, RGBColor); 3] = [
    ("synchronized", RGBColor(0x1f, 0x77, 0xb4)),
    ("standard", RGBColor(0xff, 0x7f, 0x0e)),
    ("adaptive", RGBColor(0x2c, 0xa0, 0x2c)),
];
const COLUMNS: usize = 4;
const PANEL: (u32, u32) = (460, 400);

/// |error| drawn for a row (floored at [`ERROR_FLOOR`]).
fn shown(e: f64) -> f64 {
    if e.is_finite() {
        e.abs().max(ERROR_FLOOR)
    } else {
        f64::NAN
    }
}

/// Decade range around the values, padded so the labels fit inside.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.1, 10.0);
    }
    let lo = 10f64.powf((lo.log10() - 0.3).floor());
    let hi = 10f64.powf((hi.log10() + 0.3).ceil());
    (lo, hi)
}

/// The figure as an SVG document.
pub fn render(b: &SchemeBench) -> Result<String, String> {
    let panels = b.cases.len() + 1;
    let rows = panels.div_ceil(COLUMNS);
    let size = (PANEL.0 * COLUMNS as u32, PANEL.1 * rows as u32 + 40);
    let mut svg = String::new();
    {
        let err = |e: &dyn std::fmt::Display| format!("Pareto figure: {e}");
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(
                "Error against cost per contact, by scheme (point labels: Δt in t_c, or tolerance)",
                (FONT, 20),
            )
            .map_err(|e| err(&e))?;
        let areas = root.split_evenly((rows, COLUMNS));
        for (c, case) in b.cases.iter().enumerate() {
            let area = &areas[c];
            let xs = (0..b.settings.len()).map(|s| b.row(s, c).evaluations_per_contact());
            let ys = (0..b.settings.len()).map(|s| shown(b.row(s, c).error));
            let (x0, x1) = decades(xs);
            let (y0, y1) = decades(ys);
            let mut chart = ChartBuilder::on(area)
                .caption(case.title(), (FONT, 15))
                .margin(8)
                .margin_right(18)
                .x_label_area_size(40)
                .y_label_area_size(58)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc("force evaluations per contact")
                .y_desc(if matches!(case, super::schemes::Case::Threshold { .. }) {
                    "|relative error|"
                } else {
                    "|error|"
                })
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .axis_desc_style((FONT, 13))
                .label_style((FONT, 11))
                .bold_line_style(RGBColor(0xdd, 0xdd, 0xdd))
                .light_line_style(RGBColor(0xf4, 0xf4, 0xf4))
                .draw()
                .map_err(|e| err(&e))?;
            for (name, colour) in SCHEMES {
                let points: Vec<(f64, f64, String)> = (0..b.settings.len())
                    .filter(|&s| b.settings[s].scheme() == name)
                    .map(|s| {
                        let r = b.row(s, c);
                        (
                            r.evaluations_per_contact(),
                            shown(r.error),
                            b.settings[s].short(),
                        )
                    })
                    .filter(|p| p.1.is_finite() && p.0 > 0.0)
                    .collect();
                let label = TextStyle::from((FONT, 11).into_font()).color(&colour);
                if name == "synchronized" {
                    // Head-on, synchronized and standard coincide (n_half = n when the motion
                    // is along the normal): open, larger markers and a dashed line keep both
                    // visible, labels on the other side.
                    chart
                        .draw_series(DashedLineSeries::new(
                            points.iter().map(|p| (p.0, p.1)),
                            6,
                            4,
                            colour.stroke_width(2),
                        ))
                        .map_err(|e| err(&e))?;
                    chart
                        .draw_series(points.iter().map(|p| {
                            EmptyElement::at((p.0, p.1))
                                + Circle::new((0, 0), 7, colour.stroke_width(2))
                                + Text::new(p.2.clone(), (-34, 2), label.clone())
                        }))
                        .map_err(|e| err(&e))?;
                } else {
                    chart
                        .draw_series(LineSeries::new(
                            points.iter().map(|p| (p.0, p.1)),
                            colour.stroke_width(2),
                        ))
                        .map_err(|e| err(&e))?;
                    chart
                        .draw_series(points.iter().map(|p| {
                            EmptyElement::at((p.0, p.1))
                                + Circle::new((0, 0), 4, colour.filled())
                                + Text::new(p.2.clone(), (6, -14), label.clone())
                        }))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        // The last cell: the legend and how to read the figure.
        let legend = &areas[b.cases.len()];
        let text = |s: &str, y: i32, colour: &RGBColor, size: u32| {
            legend.draw(&Text::new(
                s.to_string(),
                (30, y),
                TextStyle::from((FONT, size).into_font()).color(colour),
            ))
        };
        let mut y = 40;
        for (name, colour) in SCHEMES {
            let marker = if name == "synchronized" {
                Circle::new((18, y + 7), 7, colour.stroke_width(2))
            } else {
                Circle::new((18, y + 7), 5, colour.filled())
            };
            legend.draw(&marker).map_err(|e| err(&e))?;
            let what = match name {
                "synchronized" => "synchronized (paper, §7.2), Δt",
                "standard" => "standard Verlet (§7.1), Δt",
                _ => "adaptive, tolerance (Δt = 0.1 t_c)",
            };
            text(what, y, &colour, 15).map_err(|e| err(&e))?;
            y += 30;
        }
        let grey = RGBColor(0x44, 0x44, 0x44);
        for line in [
            "Lower left is better. Error against the exact",
            "1-D solution (gravity during contact: DMT at Bo+1).",
            "Cost: force evaluations (steps or sub-steps)",
            "per contact; wall times are in the table.",
            "Head-on, synchronized and standard give the same",
            "numbers (n_half = n for motion along the normal);",
            "they differ only in the elastic drift.",
            &format!("Errors below {ERROR_FLOOR:.0e} are drawn at {ERROR_FLOOR:.0e}."),
        ] {
            y += 22;
            text(line, y, &grey, 13).map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
