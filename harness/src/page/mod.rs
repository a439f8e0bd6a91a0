//! The results page: an `index.html` for a results folder of `ies run` (and for a served
//! session, `GET /page/{testid}`) with the tables, the figures drawn by plotly.js (zoom, hover
//! values, series switched on and off from the legend) and the run's settings.
//!
//! plotly.js is not part of this repository: set-up installs the npm package
//! `plotly.js-basic-dist-min` (the line and bar charts of plotly.js, 1.2 MB) into
//! `web/node_modules` (`tests/setup-system.sh`; `$IES_PLOTLY_JS`
//! names another copy). A results folder gets a copy of `plotly-basic.min.js` beside its page, so it
//! works offline and moved elsewhere; a served page embeds it. Without it the page still has
//! its tables and settings, and each figure says what is missing.

pub mod html;
pub mod session;
pub mod study;

pub use html::{
    cell, escape, inline_script, plotly_js, render, write, Figure, Page, Script, Series, Table,
    MAX_POINTS, PLOTLY_FILE,
};
pub use session::session_page;
pub use study::{write_capacity, write_sweep};

#[cfg(test)]
mod tests {
    use super::*;

    fn page() -> Page {
        Page {
            title: "A <run>".into(),
            intro: "intro".into(),
            tables: vec![Table {
                title: "KPIs".into(),
                header: vec!["controller".into(), "E_p".into()],
                rows: vec![vec!["P1".into(), cell(12.345, 1)]],
            }],
            figures: vec![Figure {
                title: "P_sl".into(),
                x_title: "time (h)".into(),
                y_title: "kW".into(),
                series: vec![Series::over_time("P1", &[0.0, 3600.0], &[1.0, 2.0])],
            }],
            settings: serde_json::json!({"seed": 7, "note": "</script>"}),
        }
    }

    #[test]
    fn the_page_holds_tables_figures_and_settings() {
        let h = render(&page(), &Script::Beside);
        assert!(h.contains("<title>A &lt;run&gt;</title>"));
        assert!(h.contains("<td>P1</td><td>12.3</td>"));
        assert!(h.contains("<script src=\"plotly-basic.min.js\"></script>"));
        assert!(h.contains("id=\"figure-0\""));
        assert!(h.contains("\"x\":[0.0,1.0]"));
        // The settings' text cannot close the data's script element.
        assert!(!h.contains("\"</script>\""));
        let missing = render(&page(), &Script::Missing("no file".into()));
        assert!(missing.contains("not drawn, plotly.js is missing: no file"));
        assert!(!missing.contains("plotly-basic.min.js\"></script>"));
    }

    #[test]
    fn long_series_are_thinned_keeping_both_ends() {
        let t: Vec<f64> = (0..17_281).map(|k| k as f64 * 5.0).collect();
        let s = Series::over_time("x", &t, &t);
        assert!(s.x.len() <= MAX_POINTS + 1);
        assert_eq!(s.x[0], 0.0);
        assert_eq!(*s.x.last().unwrap(), 24.0);
    }
}
