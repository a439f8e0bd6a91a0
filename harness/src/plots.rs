//! PNG figures of the study, like the paper's Figures 13 to 20: delivered power against the
//! grid's instruction, the building temperature in its comfort band, power and cooling of each
//! unit, the storage states against the day-ahead references, and (Case 3) the indices against
//! the available regulation capacity.
//!
//! Text is drawn with plotters' `ttf` feature, which finds a sans-serif system font through
//! fontconfig (on Debian: packages `fontconfig` and `fonts-dejavu-core`).

use std::error::Error;
use std::path::Path;

use plant_model::index::x::{C_SOC, C_SOT, T_BR};
use plotters::coord::Shift;
use plotters::prelude::*;
use scenario::Scenario;

use crate::closed_loop::RunOutput;
use crate::results::{Kind, ProblemSummary, Summary};

/// Result of drawing a figure.
pub type PlotResult = Result<(), Box<dyn Error + Send + Sync>>;

const FONT: &str = "sans-serif";
const WIDTH: u32 = 1400;

/// Line colours of the controllers, in study order (colour-blind friendly, Okabe-Ito).
const COLORS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
];

/// One line of a panel.
struct Line {
    label: String,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

impl Line {
    fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            dashed: false,
            points,
        }
    }

    fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// Range of all points' coordinates with 5 % margins on y.
fn bounds(lines: &[Line]) -> ((f64, f64), (f64, f64)) {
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
    let pad = ((y1 - y0) * 0.05).max(1e-6 * y1.abs().max(1.0));
    ((x0, x1), (y0 - pad, y1 + pad))
}

/// Draws one chart with a title, labelled axes and a legend.
fn panel(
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
fn hours(run: &RunOutput, f: impl Fn(&crate::closed_loop::Record) -> f64) -> Vec<(f64, f64)> {
    let skip = usize::from(run.records.len() > 1);
    run.records[skip..]
        .iter()
        .map(|r| (r.time / 3600.0, f(r)))
        .collect()
}

fn quantity(run: &RunOutput, name: &str) -> Option<usize> {
    run.quantity_names.iter().position(|n| *n == name)
}

/// The figures of one capacity's runs, written into `dir`.
pub fn capacity_figures(
    dir: &Path,
    runs: &[(Kind, RunOutput)],
    scenario: &Scenario,
    summary: &Summary,
) -> PlotResult {
    let cap = format!("c = {:.0} %", summary.capacity * 100.0);
    let time = "time (h)";

    // Delivered power vs instruction, one panel per controller (Figures 13, 14).
    let path = dir.join("power.png");
    let root = BitMapBackend::new(&path, (WIDTH, 360 * runs.len() as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    for ((kind, run), area) in runs.iter().zip(root.split_evenly((runs.len(), 1))) {
        let lines = [
            Line::new(
                "instruction (1 + xi) y_e^b",
                BLACK,
                hours(run, |r| r.instruction_kw),
            ),
            Line::new("baseline y_e^b", COLORS[6], hours(run, |r| r.baseline_kw)).dashed(),
            Line::new(format!("P_sl ({kind})"), COLORS[0], hours(run, |r| r.p_sl)),
        ];
        panel(
            &area,
            &format!("{kind}: power delivered to the grid vs instruction ({cap})"),
            time,
            "power (kW)",
            &lines,
            false,
        )?;
    }
    root.present()?;

    // Building temperature with the comfort band (Figures 15, 16).
    let path = dir.join("temperature.png");
    let root = BitMapBackend::new(&path, (WIDTH, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut lines: Vec<Line> = runs
        .iter()
        .enumerate()
        .map(|(i, (kind, run))| {
            Line::new(
                format!("t_br ({kind})"),
                COLORS[i % COLORS.len()],
                hours(run, |r| r.x[T_BR]),
            )
        })
        .collect();
    let reference = &runs[0].1;
    lines.push(
        Line::new(
            "comfort band min",
            BLACK,
            hours(reference, |r| scenario.comfort.band(r.time)[0]),
        )
        .dashed(),
    );
    lines.push(
        Line::new(
            "comfort band max",
            BLACK,
            hours(reference, |r| scenario.comfort.band(r.time)[1]),
        )
        .dashed(),
    );
    panel(
        &root,
        &format!("Building temperature t_br and comfort band ({cap})"),
        time,
        "temperature (degC)",
        &lines,
        false,
    )?;
    root.present()?;

    // Power and cooling of each unit, per controller (Figures 17, 18).
    for (kind, run) in runs {
        let path = dir.join(format!("units_{kind}.png"));
        let root = BitMapBackend::new(&path, (WIDTH, 900)).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((2, 1));
        let pick = |names: &[(&str, &str)]| -> Vec<Line> {
            names
                .iter()
                .enumerate()
                .filter_map(|(i, (name, label))| {
                    quantity(run, name).map(|j| {
                        Line::new(*label, COLORS[i % COLORS.len()], hours(run, |r| r.q[j]))
                    })
                })
                .collect()
        };
        let mut power = pick(&[
            ("P_pv", "P_pv PV"),
            ("P_fc", "P_fc fuel cell"),
            ("P_mt", "P_mt microturbine"),
            ("P_ba", "P_ba battery (+ discharging)"),
            ("P_cp", "P_cp EC compressor"),
            ("P_pmp", "P_pmp pumps"),
        ]);
        power.push(Line::new("P_sl to the grid", BLACK, hours(run, |r| r.p_sl)).dashed());
        panel(
            &areas[0],
            &format!("{kind}: electric power of each unit ({cap})"),
            time,
            "power (kW)",
            &power,
            false,
        )?;
        let cooling = pick(&[
            ("Q_ab", "Q_ab absorption chiller"),
            ("Q_ec", "Q_ec electric chiller"),
            ("Q_st", "Q_st cold storage (+ discharging)"),
            ("Q_sl", "Q_sl supplied to the building"),
        ]);
        panel(
            &areas[1],
            &format!("{kind}: cooling power of each unit ({cap})"),
            time,
            "cooling power (kW)",
            &cooling,
            false,
        )?;
        root.present()?;
    }

    // Storage states vs the day-ahead references (Figures 19, 20).
    let path = dir.join("storage.png");
    let root = BitMapBackend::new(&path, (WIDTH, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((2, 1));
    for (area, (state, idx, unit, title)) in areas.iter().zip([
        (
            "C_soc",
            C_SOC,
            0,
            "Battery state of charge C_soc vs reference",
        ),
        (
            "C_sot",
            C_SOT,
            1,
            "Cold storage state C_sot (cold-tank fraction) vs reference",
        ),
    ]) {
        let mut lines: Vec<Line> = runs
            .iter()
            .enumerate()
            .map(|(i, (kind, run))| {
                Line::new(
                    format!("{state} ({kind})"),
                    COLORS[i % COLORS.len()],
                    hours(run, |r| r.x[idx]),
                )
            })
            .collect();
        lines.push(
            Line::new(
                format!("{state} reference (day-ahead plan)"),
                BLACK,
                hours(reference, |r| r.storage_ref[unit]),
            )
            .dashed(),
        );
        panel(
            area,
            &format!("{title} ({cap})"),
            time,
            &format!("{state} (fraction, 1)"),
            &lines,
            false,
        )?;
    }
    root.present()?;
    Ok(())
}

/// The indices against the capacity (Case 3), one panel per index.
pub fn sweep_figure(path: &Path, summaries: &[&Summary]) -> PlotResult {
    let mut names: Vec<&String> = summaries.iter().flat_map(|s| s.problems.keys()).collect();
    names.sort();
    names.dedup();
    let root = BitMapBackend::new(path, (WIDTH, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    type Pick = fn(&ProblemSummary) -> f64;
    let indices: [(&str, &str, Pick); 4] = [
        ("E_glb", "E_glb (1)", |p| p.kpis.e_glb),
        ("E_p", "E_p (kW, summed over 5 s samples)", |p| p.kpis.e_p),
        ("E_t", "E_t (K, summed over 5 s samples)", |p| p.kpis.e_t),
        ("E_e", "E_e (CAD)", |p| p.kpis.e_e),
    ];
    for (area, (title, y, pick)) in root.split_evenly((2, 2)).iter().zip(indices) {
        let lines: Vec<Line> = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let points = summaries
                    .iter()
                    .filter_map(|s| s.problems.get(*n).map(|p| (s.capacity * 100.0, pick(p))))
                    .collect();
                Line::new(n.as_str(), COLORS[i % COLORS.len()], points)
            })
            .collect();
        panel(
            area,
            &format!("{title} vs available regulation capacity"),
            "available regulation capacity c (%)",
            y,
            &lines,
            true,
        )?;
    }
    root.present()?;
    Ok(())
}
