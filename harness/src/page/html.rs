//! The page itself: its tables, figures and script, the HTML it renders to, and where
//! plotly.js comes from. [`super::session`] and [`super::study`] fill it.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;

/// The script file beside a page.
pub const PLOTLY_FILE: &str = "plotly-basic.min.js";

/// Points at most per series (longer series are thinned to every n-th sample).
pub const MAX_POINTS: usize = 2_000;

/// A table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Its caption.
    pub title: String,
    /// Column headers.
    pub header: Vec<String>,
    /// Cells, row by row.
    pub rows: Vec<Vec<String>>,
}

/// One line of a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Time, h.
    pub x: Vec<f64>,
    /// Values.
    pub y: Vec<f64>,
    /// Dashed (references, bounds).
    pub dashed: bool,
}

impl Series {
    /// A series of `y` against time `t_s` (s, shown in hours), thinned to [`MAX_POINTS`].
    pub fn over_time(name: impl Into<String>, t_s: &[f64], y: &[f64]) -> Self {
        let n = t_s.len().min(y.len());
        let stride = n.div_ceil(MAX_POINTS).max(1);
        let keep = |i: &usize| i % stride == 0 || *i + 1 == n;
        Self {
            name: name.into(),
            x: (0..n).filter(keep).map(|i| t_s[i] / 3600.0).collect(),
            y: (0..n).filter(keep).map(|i| y[i]).collect(),
            dashed: false,
        }
    }

    /// The same series, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// A figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// Its title.
    pub title: String,
    /// The x axis title.
    pub x_title: String,
    /// The y axis title.
    pub y_title: String,
    /// Its lines.
    pub series: Vec<Series>,
}

/// A whole page.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// Title.
    pub title: String,
    /// One paragraph under the title.
    pub intro: String,
    /// The tables.
    pub tables: Vec<Table>,
    /// The figures.
    pub figures: Vec<Figure>,
    /// The settings, shown as JSON.
    pub settings: Value,
}

/// How the page gets plotly.js.
#[derive(Debug, Clone, PartialEq)]
pub enum Script {
    /// `plotly.min.js` beside the page.
    Beside,
    /// The script's text inside the page.
    Inline(String),
    /// Not available: the reason, shown where the figures would be.
    Missing(String),
}

/// plotly.js: `$IES_PLOTLY_JS`, else
/// `web/node_modules/plotly.js-basic-dist-min/plotly-basic.min.js`
/// in the source tree.
pub fn plotly_js() -> Result<PathBuf, String> {
    let path = std::env::var_os("IES_PLOTLY_JS").map_or_else(
        || {
            crate::locate::workspace_root()
                .join("web/node_modules/plotly.js-basic-dist-min")
                .join(PLOTLY_FILE)
        },
        PathBuf::from,
    );
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!(
            "{} is missing (bash tests/setup-system.sh installs it)",
            path.display()
        ))
    }
}

/// The script for a served page: plotly.js inside it.
pub fn inline_script() -> Script {
    match plotly_js()
        .and_then(|p| std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display())))
    {
        Ok(text) => Script::Inline(text),
        Err(e) => Script::Missing(e),
    }
}

/// Writes `page` as `dir/index.html` with plotly.js beside it (each file written whole:
/// to a temporary name, then renamed).
pub fn write(dir: &Path, page: &Page) -> std::io::Result<PathBuf> {
    let script = match plotly_js() {
        Ok(src) => {
            let dst = dir.join(PLOTLY_FILE);
            let tmp = dir.join(format!(".{PLOTLY_FILE}.tmp"));
            std::fs::copy(&src, &tmp)?;
            std::fs::rename(&tmp, &dst)?;
            Script::Beside
        }
        Err(e) => {
            eprintln!("warning: the results page has no figures: {e}");
            Script::Missing(e)
        }
    };
    let path = dir.join("index.html");
    let tmp = dir.join(".index.html.tmp");
    std::fs::write(&tmp, render(page, &script))?;
    std::fs::rename(&tmp, &path)?;
    Ok(path)
}

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// JSON safe inside a `<script>` element.
fn script_json(v: &impl Serialize) -> String {
    serde_json::to_string(v)
        .unwrap_or_else(|_| "null".into())
        .replace("</", "<\\/")
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1200px;color:#222}\
table{border-collapse:collapse;margin:0.5em 0 1.5em}\
th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}\
th:first-child,td:first-child{text-align:left}th{background:#eee}\
.figure{height:420px;margin-bottom:1em}.missing{border:1px dashed #b00;color:#b00;padding:1em}\
pre{background:#f6f6f6;padding:1em;overflow:auto;max-height:30em}";

/// Draws each figure of `#figure-data` into `#figure-<i>` (zoom and pan, unified hover,
/// legend clicks switch series on and off).
const DRAW: &str = r#"
(function () {
  var figures = JSON.parse(document.getElementById('figure-data').textContent);
  var palette = ['#0072B2', '#D55E00', '#009E73', '#CC79A7', '#E69F00', '#56B4E9', '#777777'];
  figures.forEach(function (f, i) {
    var el = document.getElementById('figure-' + i);
    if (typeof Plotly === 'undefined') { return; }
    var traces = f.series.map(function (s, j) {
      return { x: s.x, y: s.y, name: s.name, type: 'scatter', mode: 'lines',
               line: { color: palette[j % palette.length], dash: s.dashed ? 'dash' : 'solid', width: 1.5 } };
    });
    var layout = { title: { text: f.title }, hovermode: 'x unified', margin: { t: 50, r: 20 },
                   xaxis: { title: { text: f.x_title } }, yaxis: { title: { text: f.y_title } },
                   legend: { orientation: 'h', y: -0.2 } };
    Plotly.newPlot(el, traces, layout, { responsive: true, displaylogo: false })
      .then(function () { el.setAttribute('data-drawn', 'true'); });
  });
})();
"#;

/// The page's HTML.
pub fn render(page: &Page, script: &Script) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n", escape(&page.title)));
    h.push_str(&format!("<style>{STYLE}</style>\n"));
    match script {
        Script::Beside => h.push_str(&format!("<script src=\"{PLOTLY_FILE}\"></script>\n")),
        Script::Inline(text) => {
            h.push_str("<script>");
            h.push_str(&text.replace("</script", "<\\/script"));
            h.push_str("</script>\n");
        }
        Script::Missing(_) => {}
    }
    h.push_str("</head>\n<body>\n");
    h.push_str(&format!(
        "<h1>{}</h1>\n<p>{}</p>\n",
        escape(&page.title),
        escape(&page.intro)
    ));
    for t in &page.tables {
        h.push_str(&format!("<h2>{}</h2>\n<table>\n<tr>", escape(&t.title)));
        for c in &t.header {
            h.push_str(&format!("<th>{}</th>", escape(c)));
        }
        h.push_str("</tr>\n");
        for r in &t.rows {
            h.push_str("<tr>");
            for c in r {
                h.push_str(&format!("<td>{}</td>", escape(c)));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
    if !page.figures.is_empty() {
        h.push_str("<h2>Figures</h2>\n");
    }
    for (i, f) in page.figures.iter().enumerate() {
        match script {
            Script::Missing(why) => h.push_str(&format!(
                "<div class=\"missing\" id=\"figure-{i}\">{}: not drawn, plotly.js is missing: {}</div>\n",
                escape(&f.title),
                escape(why)
            )),
            _ => h.push_str(&format!("<div class=\"figure\" id=\"figure-{i}\"></div>\n")),
        }
    }
    h.push_str("<h2>Settings</h2>\n<pre>");
    h.push_str(&escape(
        &serde_json::to_string_pretty(&page.settings).unwrap_or_default(),
    ));
    h.push_str("</pre>\n");
    h.push_str(&format!(
        "<script type=\"application/json\" id=\"figure-data\">{}</script>\n",
        script_json(&page.figures)
    ));
    h.push_str(&format!("<script>{DRAW}</script>\n</body>\n</html>\n"));
    h
}

/// A number for a table cell.
pub fn cell(x: f64, decimals: usize) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else {
        "-".into()
    }
}
