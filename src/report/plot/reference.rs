//! Reference lines (a figure's [`Marker`](super::figure::Marker)s) and their labels.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colour::{FONT, MARKER_COLOUR};
use super::figure::{Figure, MarkerAxis};
use super::frame::{Chart, Frame, Shown};
use super::shared::{plot_err, text_width};
use crate::report::ReportError;

/// The ground under a reference line's label: white, slightly see-through.
const LABEL_GROUND: RGBAColor = RGBAColor(255, 255, 255, 0.85);

/// The lines across the plot; drawn first, so that data draw over them.
pub(super) fn draw_lines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    figure: &Figure,
    frame: &Frame,
    shown: Shown,
) -> Result<(), ReportError> {
    let err = plot_err(figure.title.as_str());
    let (x_axis, y_axis) = (&frame.x_axis, &frame.y_axis);
    let marker_style = ShapeStyle::from(MARKER_COLOUR).stroke_width(1);
    for m in &figure.markers {
        let ends = match m.axis {
            MarkerAxis::Vertical if shown.x(m.value) => {
                vec![(m.value, y_axis.lo), (m.value, y_axis.hi)]
            }
            MarkerAxis::Horizontal if shown.y(m.value) => {
                vec![(x_axis.lo, m.value), (x_axis.hi, m.value)]
            }
            _ => continue,
        };
        chart
            .draw_series(std::iter::once(PathElement::new(ends, marker_style)))
            .map_err(&err)?;
    }
    Ok(())
}

/// The lines' labels, each on a white ground; drawn after the data, so that data do not
/// hide them. Labels of vertical lines that would overlap go one row lower; one that would
/// run past the plot's right edge goes to the left of its line. A horizontal line's label
/// sits at its right end, so it does not meet a vertical line's label.
pub(super) fn draw_labels<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    figure: &Figure,
    frame: &Frame,
    shown: Shown,
) -> Result<(), ReportError> {
    let err = plot_err(figure.title.as_str());
    let (x_axis, y_axis) = (&frame.x_axis, &frame.y_axis);
    let right_edge = chart.backend_coord(&(x_axis.hi, y_axis.hi)).0;
    let mut placed: Vec<(i32, i32, i32)> = Vec::new();
    for m in &figure.markers {
        let label_style = TextStyle::from((FONT, 12).into_font()).color(&MARKER_COLOUR);
        let w = text_width(&m.label, 12.0) as i32;
        match m.axis {
            MarkerAxis::Vertical if shown.x(m.value) => {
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
            MarkerAxis::Horizontal if shown.y(m.value) => {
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
    Ok(())
}
