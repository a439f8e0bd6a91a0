//! The paper's Figure 20: the indices against the available regulation capacity (Case 3), each
//! controller's mean over the seeds with error bars of one standard deviation (and the seeds'
//! min and max as thin bars).

use std::path::Path;

use plotters::prelude::*;

use super::chart::{bounds, Line, PlotResult, COLORS, FONT, WIDTH};
use crate::stats::{CapacityStats, Spread};

/// One controller's points of a panel: the capacity (%) and the index's spread over the seeds.
struct Series<'a> {
    name: &'a str,
    color: RGBColor,
    points: Vec<(f64, Spread)>,
}

/// The four panels of Figure 20 (E_p up left, E_t up right, E_e down left, E_glb down right)
/// from the per-capacity statistics over seeds, controllers in `order`.
pub fn sweep_figure(path: &Path, stats: &[CapacityStats], order: &[&str]) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let indices = [
        ("E_p", "E_p (kW, summed over 5 s samples)"),
        ("E_t", "E_t (K, summed over 5 s samples)"),
        ("E_e", "E_e (CAD)"),
        ("E_glb", "E_glb (1)"),
    ];
    for (area, (index, y_label)) in root.split_evenly((2, 2)).iter().zip(indices) {
        let series: Vec<Series<'_>> = order
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let points = stats
                    .iter()
                    .filter_map(|cs| {
                        let s = cs.problems.get(*name)?.get(index)?;
                        Some((cs.capacity * 100.0, *s))
                    })
                    .collect();
                Series {
                    name,
                    color: COLORS[i % COLORS.len()],
                    points,
                }
            })
            .collect();
        // The axes cover every seed's value.
        let extent: Vec<Line> = series
            .iter()
            .map(|s| {
                let points = s
                    .points
                    .iter()
                    .flat_map(|(c, s)| [(*c, s.min), (*c, s.max)])
                    .collect();
                Line::new(s.name, s.color, points)
            })
            .collect();
        let ((x0, x1), (y0, y1)) = bounds(&extent);
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{index} vs available regulation capacity (mean +- std over seeds)"),
                (FONT, 22),
            )
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(x0 - 1.0..x1 + 1.0, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("available regulation capacity c (%)")
            .y_desc(y_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (
            k,
            Series {
                name,
                color,
                points: pts,
            },
        ) in series.iter().enumerate()
        {
            let color = *color;
            // Controllers side by side at each capacity, so that their bars do not overlap.
            let shift = (k as f64 - (series.len() as f64 - 1.0) / 2.0) * 0.3;
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|(c, s)| (c + shift, s.mean)),
                    color.stroke_width(2),
                ))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
                });
            chart.draw_series(pts.iter().map(|(c, s)| {
                ErrorBar::new_vertical(
                    c + shift,
                    s.mean - s.std,
                    s.mean,
                    s.mean + s.std,
                    color.stroke_width(2),
                    10,
                )
            }))?;
            chart.draw_series(pts.iter().map(|(c, s)| {
                ErrorBar::new_vertical(c + shift, s.min, s.mean, s.max, color.stroke_width(1), 4)
            }))?;
            chart.draw_series(
                pts.iter()
                    .map(|(c, s)| Circle::new((c + shift, s.mean), 4, color.filled())),
            )?;
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
    }
    root.present()?;
    Ok(())
}
