//! Exports of graphs and decompositions: JSON, CSV (nodes, edges), Graphviz DOT, and an SVG
//! picture of the adjacency matrix in the style of the paper's Fig. 4.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde_json::{json, Value};

use super::community::CommunityResult;
use super::graph::{Graph, NodeKind};
use super::pipeline::Decomposition;
use super::subsystem::Subsystem;
use super::vertical::TimeScale;
use super::DecompositionError;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> DecompositionError + '_ {
    move |source| DecompositionError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Edges as `{"from": id, "to": id}` objects.
pub fn edges_json(graph: &Graph) -> Value {
    Value::Array(
        graph
            .edges()
            .iter()
            .map(|e| json!({"from": graph.nodes()[e.from].id, "to": graph.nodes()[e.to].id}))
            .collect(),
    )
}

/// A graph as JSON (`nodes`, `edges`), readable back by [`Graph::from_json_str`].
pub fn graph_json(graph: &Graph) -> Value {
    json!({"nodes": graph.nodes(), "edges": edges_json(graph)})
}

fn ids(graph: &Graph, nodes: &[usize]) -> Vec<String> {
    Subsystem::ids(graph, nodes)
}

fn communities_json(graph: &Graph, r: &CommunityResult) -> Value {
    json!({
        "communities": r.communities.iter().map(|c| ids(graph, c)).collect::<Vec<_>>(),
        "isolated": ids(graph, &r.isolated),
        "modularity": r.modularity,
        "loops": r.loops,
        "recurrences": r.recurrences,
        "hit_loop_cap": r.hit_loop_cap,
        "step_2_2_modularity": r.unconstrained_modularity,
        "step_2_2_communities": r.unconstrained_communities,
    })
}

fn subsystem_json(graph: &Graph, s: &Subsystem) -> Value {
    json!({
        "name": s.name,
        "scale": s.scale,
        "states": ids(graph, &s.states),
        "inputs": ids(graph, &s.inputs),
        "disturbances": ids(graph, &s.disturbances),
        "outputs": ids(graph, &s.outputs),
        "coupled_states": ids(graph, &s.coupled_states),
        "coupled_inputs": ids(graph, &s.coupled_inputs),
        "coupled_disturbances": ids(graph, &s.coupled_disturbances),
        "neighbours": s.neighbours,
    })
}

/// The decomposition report. Top-level keys: `nodes`, `edges` (those of `A_f`, the graph
/// the horizontal split ran on), `edges_full` (`A_e`), `time_constants`, `epsilon`, `slow`,
/// `fast` (node ids), `inputs` / `outputs` by time scale, `communities`, `modularity`,
/// `isolated`, `subsystems`, `horizontal_first`, `comparison`; `extra_time_constants`
/// (e.g. the eigen-based ones) are reported beside the ones the split used.
pub fn report_json(
    d: &Decomposition,
    extra_time_constants: Option<(&str, &[Option<f64>])>,
) -> Value {
    let g = &d.graph;
    let v = &d.vertical;
    let community = |i: usize| d.horizontal.community_of(i);
    let nodes: Vec<Value> = g
        .nodes()
        .iter()
        .enumerate()
        .map(|(i, n)| {
            json!({"id": n.id, "name": n.name, "kind": n.kind, "scale": v.scale[i],
                   "community": community(i)})
        })
        .collect();
    let tcs: Vec<Value> = v
        .time_constants
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let mut o = json!({"id": t.id, "name": g.nodes()[t.node].name, "tau": t.tau,
                               "scale": t.scale});
            if let Some((key, extra)) = extra_time_constants {
                o[key] = json!(extra.get(k).copied().flatten());
            }
            o
        })
        .collect();
    let of = |s: TimeScale| -> Vec<String> {
        (0..g.node_count())
            .filter(|&i| v.scale[i] == s)
            .map(|i| g.nodes()[i].id.clone())
            .collect()
    };
    json!({
        "nodes": nodes,
        "edges": edges_json(&d.fast_graph),
        "edges_full": edges_json(g),
        "time_constants": tcs,
        "gap": v.gap,
        "tau_fast": v.tau_fast.map(|(i, t)| json!({"id": g.nodes()[i].id, "tau": t})),
        "tau_slow": v.tau_slow.map(|(i, t)| json!({"id": g.nodes()[i].id, "tau": t})),
        "epsilon": v.epsilon,
        "slow": of(TimeScale::Slow),
        "fast": of(TimeScale::Fast),
        "slow_states": ids(g, &v.slow_states),
        "fast_states": ids(g, &v.fast_states),
        "slow_inputs": ids(g, &v.slow_inputs),
        "fast_inputs": ids(g, &v.fast_inputs),
        "slow_outputs": ids(g, &v.slow_outputs),
        "fast_outputs": ids(g, &v.fast_outputs),
        "communities": d.horizontal.communities.iter().map(|c| ids(g, c)).collect::<Vec<_>>(),
        "modularity": d.horizontal.modularity,
        "isolated": ids(g, &d.horizontal.isolated),
        "horizontal": communities_json(&d.fast_graph, &d.horizontal),
        "horizontal_seconds": d.horizontal_seconds,
        "subsystems": d.subsystems.iter().map(|s| subsystem_json(g, s)).collect::<Vec<_>>(),
        "horizontal_first": {
            "result": communities_json(g, &d.horizontal_first),
            "subsystems": d.horizontal_first_subsystems.iter().map(|s| subsystem_json(g, s)).collect::<Vec<_>>(),
        },
        "comparison": d.comparison,
    })
}

/// Writes `<prefix>nodes.csv` (index, id, name, kind) and `<prefix>edges.csv` (from, to as
/// ids) into `dir`.
pub fn write_csv(graph: &Graph, dir: &Path, prefix: &str) -> Result<(), DecompositionError> {
    let csv_err = |path: &Path| {
        let p = path.display().to_string();
        move |e: csv::Error| DecompositionError::Io {
            path: p.clone(),
            source: std::io::Error::other(e.to_string()),
        }
    };
    let path = dir.join(format!("{prefix}nodes.csv"));
    let mut w = csv::Writer::from_path(&path).map_err(csv_err(&path))?;
    w.write_record(["index", "id", "name", "kind"])
        .map_err(csv_err(&path))?;
    for (i, n) in graph.nodes().iter().enumerate() {
        let kind = format!("{:?}", n.kind).to_lowercase();
        w.write_record([i.to_string().as_str(), &n.id, &n.name, &kind])
            .map_err(csv_err(&path))?;
    }
    w.flush().map_err(io_err(&path))?;
    let path = dir.join(format!("{prefix}edges.csv"));
    let mut w = csv::Writer::from_path(&path).map_err(csv_err(&path))?;
    w.write_record(["from", "to"]).map_err(csv_err(&path))?;
    for e in graph.edges() {
        w.write_record([&graph.nodes()[e.from].id, &graph.nodes()[e.to].id])
            .map_err(csv_err(&path))?;
    }
    w.flush().map_err(io_err(&path))?;
    Ok(())
}

/// Graphviz DOT; with `communities`, one cluster per community.
pub fn to_dot(graph: &Graph, communities: Option<&CommunityResult>) -> String {
    let mut s = String::from("digraph ies {\n  rankdir=LR;\n  node [fontname=\"Helvetica\"];\n");
    let node_line = |s: &mut String, i: usize, indent: &str| {
        let n = &graph.nodes()[i];
        let shape = match n.kind {
            NodeKind::State => "ellipse",
            NodeKind::Input => "box",
            NodeKind::Disturbance => "diamond",
            NodeKind::Output => "doubleoctagon",
        };
        let _ = writeln!(
            s,
            "{indent}\"{}\" [label=\"{}\\n{}\", shape={shape}];",
            n.id, n.id, n.name
        );
    };
    match communities {
        Some(r) => {
            for (c, members) in r.communities.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "  subgraph cluster_{c} {{\n    label=\"community {}\";",
                    c + 1
                );
                for &i in members {
                    node_line(&mut s, i, "    ");
                }
                s.push_str("  }\n");
            }
            for &i in &r.isolated {
                node_line(&mut s, i, "  ");
            }
        }
        None => (0..graph.node_count()).for_each(|i| node_line(&mut s, i, "  ")),
    }
    for e in graph.edges() {
        let _ = writeln!(
            s,
            "  \"{}\" -> \"{}\";",
            graph.nodes()[e.from].id,
            graph.nodes()[e.to].id
        );
    }
    s.push_str("}\n");
    s
}

/// Draws the adjacency matrix (row = influenced variable, column = influencing one, as
/// `Ã_e`) as an SVG: a filled cell for each edge, coloured by the time scale of the row's
/// variable when `scale` is given, with lines between the blocks x | u | w | y.
pub fn write_adjacency_svg(
    graph: &Graph,
    scale: Option<&[TimeScale]>,
    title: &str,
    path: &Path,
) -> Result<(), DecompositionError> {
    let n = graph.node_count() as i32;
    let cell = 16i32;
    let margin = 48i32;
    let top = 40i32;
    let side = margin + n * cell + 12;
    let size = (side as u32, (top + margin + n * cell + 12) as u32);
    let plot_err = |e: &dyn std::fmt::Display| DecompositionError::Plot(e.to_string());
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let font = ("sans-serif", 10).into_font();
    let title_style =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    root.draw(&Text::new(title.to_string(), (side / 2, 8), title_style))
        .map_err(|e| plot_err(&e))?;
    let x0 = margin;
    let y0 = top + margin;
    let slow_fill = RGBColor(91, 44, 131);
    let fast_fill = RGBColor(170, 140, 205);
    let io_fill = RGBColor(230, 126, 34);
    for e in graph.edges() {
        let (r, c) = (e.to as i32, e.from as i32);
        let fill = match (scale, graph.nodes()[e.to].kind) {
            (_, NodeKind::Output) | (None, _) => io_fill,
            (Some(s), _) if s[e.to] == TimeScale::Slow => slow_fill,
            _ => fast_fill,
        };
        root.draw(&Rectangle::new(
            [
                (x0 + c * cell + 1, y0 + r * cell + 1),
                (x0 + (c + 1) * cell - 1, y0 + (r + 1) * cell - 1),
            ],
            fill.filled(),
        ))
        .map_err(|e| plot_err(&e))?;
    }
    let grid = RGBColor(220, 220, 220);
    let block = RGBColor(60, 60, 60);
    let kinds: Vec<NodeKind> = graph.nodes().iter().map(|n| n.kind).collect();
    for k in 0..=n {
        let boundary = k == 0 || k == n || kinds[(k - 1) as usize] != kinds[k as usize];
        let style = if boundary { block } else { grid };
        let p = k * cell;
        root.draw(&PathElement::new(
            vec![(x0 + p, y0), (x0 + p, y0 + n * cell)],
            style,
        ))
        .map_err(|e| plot_err(&e))?;
        root.draw(&PathElement::new(
            vec![(x0, y0 + p), (x0 + n * cell, y0 + p)],
            style,
        ))
        .map_err(|e| plot_err(&e))?;
    }
    let row_style = TextStyle::from(font.clone()).pos(Pos::new(HPos::Right, VPos::Center));
    let col_style = TextStyle::from(font.transform(FontTransform::Rotate270))
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (i, node) in graph.nodes().iter().enumerate() {
        let p = i as i32 * cell + cell / 2;
        root.draw(&Text::new(
            node.id.clone(),
            (x0 - 4, y0 + p),
            row_style.clone(),
        ))
        .map_err(|e| plot_err(&e))?;
        root.draw(&Text::new(
            node.id.clone(),
            (x0 + p, y0 - 4),
            col_style.clone(),
        ))
        .map_err(|e| plot_err(&e))?;
    }
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}

/// Writes every export of a decomposition into `dir`: `decomposition.json`, `graph.json`
/// (`A_e`), `nodes.csv` / `edges.csv` (`A_e`), `fast_edges.csv` (`A_f`), `graph.dot` (`A_e`
/// clustered by the horizontal-first communities), `fast_graph.dot` (`A_f` clustered by the
/// fast communities), `adjacency.svg` (`A_e`, Fig. 4) and `fast_adjacency.svg` (`A_f`).
pub fn write_all(
    d: &Decomposition,
    report: &Value,
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>, DecompositionError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut written = Vec::new();
    let mut put = |name: &str, text: String| -> Result<(), DecompositionError> {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(io_err(&path))?;
        written.push(path);
        Ok(())
    };
    let pretty = |v: &Value| serde_json::to_string_pretty(v).unwrap_or_else(|_| v.to_string());
    put("decomposition.json", pretty(report))?;
    put("graph.json", pretty(&graph_json(&d.graph)))?;
    put("graph.dot", to_dot(&d.graph, Some(&d.horizontal_first)))?;
    put("fast_graph.dot", to_dot(&d.fast_graph, Some(&d.horizontal)))?;
    write_csv(&d.graph, dir, "")?;
    write_csv(&d.fast_graph, dir, "fast_")?;
    std::fs::remove_file(dir.join("fast_nodes.csv")).map_err(io_err(dir))?;
    written.push(dir.join("nodes.csv"));
    written.push(dir.join("edges.csv"));
    written.push(dir.join("fast_edges.csv"));
    let svg = dir.join("adjacency.svg");
    write_adjacency_svg(
        &d.graph,
        Some(&d.vertical.scale),
        "Adjacency matrix A_e (row <- column)",
        &svg,
    )?;
    written.push(svg);
    let svg = dir.join("fast_adjacency.svg");
    write_adjacency_svg(
        &d.fast_graph,
        Some(&d.vertical.scale),
        "Fast adjacency matrix A_f",
        &svg,
    )?;
    written.push(svg);
    Ok(written)
}
