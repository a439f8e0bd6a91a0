//! The page of a served session (`GET /page/{testid}`): its KPIs, its results so far and its
//! scenario, plotly.js embedded.

use serde_json::{Map, Value};

use super::html::{cell, inline_script, render, Figure, Page, Series, Table};
use crate::testcase::columns::Columns;

fn figure(columns: &Columns, title: &str, y_title: &str, lines: &[(&str, &str, bool)]) -> Figure {
    let t = columns.times();
    Figure {
        title: title.into(),
        x_title: "time (h)".into(),
        y_title: y_title.into(),
        series: lines
            .iter()
            .filter_map(|(point, label, dashed)| {
                columns.column(point).map(|y| {
                    let s = Series::over_time(*label, t, y);
                    if *dashed {
                        s.dashed()
                    } else {
                        s
                    }
                })
            })
            .collect(),
    }
}

/// The page's HTML.
pub fn session_page(columns: &Columns, kpis: &Map<String, Value>, settings: &Value) -> String {
    let rows = kpis
        .iter()
        .map(|(k, v)| {
            vec![
                k.clone(),
                v.as_f64()
                    .map_or_else(|| "not defined".into(), |x| cell(x, 4)),
            ]
        })
        .collect();
    let page = Page {
        title: "ies serve: session results".into(),
        intro: format!(
            "{} samples recorded; the KPIs are those of GET /kpi (see the server's OpenAPI \
             description at /openapi.json).",
            columns.len()
        ),
        tables: vec![Table {
            title: "KPIs so far".into(),
            header: vec!["KPI".into(), "value".into()],
            rows,
        }],
        figures: vec![
            figure(
                columns,
                "Power delivered to the grid",
                "kW",
                &[
                    ("P_sl", "P_sl", false),
                    ("instruction", "instruction (1 + xi) y_e^b", true),
                ],
            ),
            figure(
                columns,
                "Building temperature",
                "degC",
                &[("t_br", "t_br", false)],
            ),
            figure(
                columns,
                "Storage states",
                "1",
                &[("C_soc", "C_soc", false), ("C_sot", "C_sot", false)],
            ),
            figure(
                columns,
                "Battery power reference and overwrites",
                "kW / flag",
                &[
                    ("P_bar_u", "P_bar applied", false),
                    ("P_bar_activate", "P_bar overwritten", true),
                ],
            ),
        ],
        settings: settings.clone(),
    };
    render(&page, &inline_script())
}
