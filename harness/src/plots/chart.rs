//! What every figure module shares: the result type, fonts, sizes, the controllers' colours,
//! lines and panels, the time axis, and the paper's figure numbers and file names.

use std::error::Error;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::closed_loop::RunOutput;

/// Result of drawing a figure.
pub type PlotResult = Result<(), Box<dyn Error + Send + Sync>>;

pub(crate) const FONT: &str = "sans-serif";
pub(crate) const WIDTH: u32 = 1400;

/// Line colours of the controllers, in study order (colour-blind friendly, Okabe-Ito).
pub(crate) const COLORS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
];

/// One line of a panel.
pub(crate) struct Line {
    pub(crate) label: String,
    pub(crate) color: RGBColor,
    pub(crate) dashed: bool,
    pub(crate) points: Vec<(f64, f64)>,
}

impl Line {
    pub(crate) fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            dashed: false,
            points,
        }
    }

    pub(crate) fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// Range of all points' coordinates with 5 % margins on y.
pub(crate) fn bounds(lines: &[Line]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in lines.iter().flat_map(|l| &l.points) {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    let scale = y0.abs().max(y1.abs()).max(1.0);
    // A flat series (E_t of a day without comfort violations: 0 everywhere) gets a range
    // of its own size; a pad of a millionth labelled every tick "0.0" and "-0.0".
    let pad = if y1 - y0 <= 1e-9 * scale {
        0.5 * scale
    } else {
        (y1 - y0) * 0.05
    };
    ((x0, x1), (y0 - pad, y1 + pad))
}

/// Draws one chart with a title, labelled axes and a legend.
pub(crate) fn panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    markers: bool,
) -> PlotResult {
    let ((x0, x1), (y0, y1)) = bounds(lines);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 24))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for l in lines {
        let color = l.color;
        let style = color.stroke_width(2);
        let anno = if l.dashed {
            chart.draw_series(DashedLineSeries::new(l.points.iter().copied(), 8, 5, style))?
        } else {
            chart.draw_series(LineSeries::new(l.points.iter().copied(), style))?
        };
        anno.label(l.label.clone()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
        });
        if markers {
            chart.draw_series(l.points.iter().map(|&p| Circle::new(p, 5, color.filled())))?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// `f` of every record against the time in hours, from the first step on: the record at t0 is
/// read before any input was set, so its algebraic outputs (P_sl, unit powers) are the FMU's
/// start values, not the plant under control.
pub(crate) fn hours(
    run: &RunOutput,
    f: impl Fn(&crate::closed_loop::Record) -> f64,
) -> Vec<(f64, f64)> {
    let skip = usize::from(run.records.len() > 1);
    run.records[skip..]
        .iter()
        .map(|r| (r.time / 3600.0, f(r)))
        .collect()
}

pub(crate) fn quantity(run: &RunOutput, name: &str) -> Option<usize> {
    run.quantity_names.iter().position(|n| *n == name)
}

/// The paper's figure numbers for one capacity of one case: (power and temperature, units,
/// storage).
pub fn figure_numbers(case: u32, capacity: f64) -> [Option<u32>; 3] {
    let is = |c: f64| (capacity - c).abs() < 1e-9;
    match case {
        1 => [Some(13), Some(14), Some(15)],
        2 => [Some(16), Some(17), None],
        3 if is(0.15) => [Some(18), None, None],
        3 if is(0.30) => [Some(19), None, None],
        _ => [None, None, None],
    }
}

/// `figNN_name.png` when the paper numbers the figure, else `name.png`.
pub fn file_name(number: Option<u32>, name: &str) -> String {
    match number {
        Some(n) => format!("fig{n}_{name}.png"),
        None => format!("{name}.png"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_series_gets_a_readable_range_and_others_a_five_percent_pad() {
        let flat = Line::new("E_t", COLORS[0], vec![(0.0, 0.0), (30.0, 0.0)]);
        assert_eq!(bounds(&[flat]), ((0.0, 30.0), (-0.5, 0.5)));
        let high = Line::new("E_p", COLORS[0], vec![(0.0, 2000.0), (5.0, 2000.0)]);
        assert_eq!(bounds(&[high]).1, (1000.0, 3000.0));
        let rising = Line::new("E_p", COLORS[0], vec![(0.0, 10.0), (5.0, 30.0)]);
        assert_eq!(bounds(&[rising]).1, (9.0, 31.0));
    }

    #[test]
    fn figures_are_numbered_as_the_paper_numbers_them() {
        assert_eq!(figure_numbers(1, 0.25), [Some(13), Some(14), Some(15)]);
        assert_eq!(figure_numbers(2, 0.0), [Some(16), Some(17), None]);
        assert_eq!(figure_numbers(3, 0.15)[0], Some(18));
        assert_eq!(figure_numbers(3, 0.3)[0], Some(19));
        assert_eq!(figure_numbers(3, 0.05), [None, None, None]);
        assert_eq!(file_name(Some(14), "units"), "fig14_units.png");
        assert_eq!(file_name(None, "units"), "units.png");
    }
}
