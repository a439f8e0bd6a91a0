//! `ies decompose --graph FILE`: the graph and the states' time constants of a graph file.
//!
//! A JSON file's nodes may carry `"tau"`: a time constant in s (a number) or `null` (an
//! integrator). The time constants are read through a typed structure, so a malformed value is
//! refused with serde_json's line and column in the file, the node and the value itself.

use std::fmt;
use std::path::Path;

use decomposition::{Graph, NodeKind};
use serde::de::{Error as _, IgnoredAny, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

use super::Error;

/// The part of a JSON graph file that carries time constants.
#[derive(Deserialize)]
struct TauFile {
    nodes: Vec<TauNode>,
}

/// One node's id and, if the file gives one, its time constant (`Some(None)`: an integrator).
struct TauNode {
    id: String,
    tau: Option<Option<f64>>,
}

impl<'de> Deserialize<'de> for TauNode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = TauNode;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a node object with an \"id\"")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TauNode, A::Error> {
        let mut id: Option<String> = None;
        let mut tau = None;
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "id" => id = Some(map.next_value()?),
                "tau" => {
                    // Read as any JSON value, so that the message can show what stands there;
                    // the error raised here carries the position just after the value.
                    let value: serde_json::Value = map.next_value()?;
                    tau = Some(match value {
                        serde_json::Value::Null => None,
                        serde_json::Value::Number(x) => x.as_f64(),
                        other => {
                            let node = id
                                .as_deref()
                                .map_or(String::new(), |id| format!("node {id:?} has "));
                            return Err(A::Error::custom(format!(
                                "{node}\"tau\": {other}, expected a time constant in s (a \
                                 number) or null (an integrator)"
                            )));
                        }
                    });
                }
                _ => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        let id = id.ok_or_else(|| A::Error::missing_field("id"))?;
        Ok(TauNode { id, tau })
    }
}

/// Reads a graph file and the states' time constants it may carry (every state 1 s, fast,
/// where the file gives none).
pub(super) fn read_graph(path: &Path) -> Result<(Graph, Vec<Option<f64>>), Error> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| Error::ReadGraph {
        path: shown.clone(),
        source,
    })?;
    let is_json = path.extension().is_some_and(|e| e == "json");
    let graph = if is_json {
        Graph::from_json_str(&text)
    } else {
        Graph::from_edge_list(&text)
    }
    .map_err(|source| Error::ParseGraph {
        path: shown.clone(),
        source,
    })?;
    let states = graph.nodes_of(NodeKind::State);
    let mut tau: Vec<Option<f64>> = vec![Some(1.0); states.len()];
    if is_json {
        let file: TauFile = serde_json::from_str(&text).map_err(|source| Error::GraphTau {
            path: shown,
            source,
        })?;
        for node in file.nodes {
            let (Some(value), Some(i)) = (node.tau, graph.find(&node.id)) else {
                continue;
            };
            if let Some(k) = states.iter().position(|&s| s == i) {
                tau[k] = value;
            }
        }
    }
    Ok((graph, tau))
}

#[cfg(test)]
mod tests {
    use super::*;
    use harness::error::error_chain;

    fn read(text: &str) -> Result<(Graph, Vec<Option<f64>>), Error> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.json");
        std::fs::write(&path, text).unwrap();
        read_graph(&path)
    }

    const EDGES: &str = r#""edges": [{"from": "u1", "to": "x1"}, {"from": "x1", "to": "x2"}]"#;

    #[test]
    fn a_tau_that_is_no_number_is_refused_with_the_file_the_line_the_node_and_the_value() {
        for (value, shown) in [
            (r#""abc""#, r#""tau": "abc""#),
            ("true", r#""tau": true"#),
            ("[1]", r#""tau": [1]"#),
            (r#"{"s": 2}"#, r#""tau": {"s":2}"#),
        ] {
            // The bad value stands on line 4 of the file.
            let text = format!(
                "{{\"nodes\": [\n  {{\"id\": \"x1\", \"tau\": 2.0}},\n  {{\"id\": \"u1\"}},\n  \
                 {{\"id\": \"x2\", \"tau\": {value}}}\n],\n{EDGES}}}"
            );
            let err = read(&text).expect_err(value);
            let Error::GraphTau { path, source } = &err else {
                panic!("{value}: {err:?}")
            };
            assert!(path.ends_with("g.json"), "{path}");
            assert_eq!(source.line(), 4, "{value}: {source}");
            // The column is within the value (it starts at column 23) or just after it.
            let start = 23;
            assert!(
                (start..=start + value.len()).contains(&source.column()),
                "{value}: {source}"
            );
            let text = error_chain(&err);
            assert!(text.contains("g.json"), "{text}");
            assert!(text.contains("at line 4 column"), "{text}");
            assert!(text.contains(&format!("node \"x2\" has {shown}")), "{text}");
        }
    }

    #[test]
    fn numbers_null_and_absent_taus_are_read_per_state() {
        let text = r#"{"nodes": [{"id": "x2", "tau": null}, {"id": "x1", "tau": 120},
            {"id": "x3", "name": "third"}, {"id": "u1", "tau": 5.0}], "edges": [
            {"from": "u1", "to": "x1"}, {"from": "x1", "to": "x2"}, {"from": "x2", "to": "x3"}]}"#;
        let (graph, tau) = read(text).unwrap();
        let states = graph.nodes_of(NodeKind::State);
        let of = |id: &str| {
            let i = graph.find(id).unwrap();
            tau[states.iter().position(|&s| s == i).unwrap()]
        };
        assert_eq!(of("x1"), Some(120.0));
        assert_eq!(of("x2"), None);
        assert_eq!(of("x3"), Some(1.0));
        assert_eq!(tau.len(), 3);
    }
}
