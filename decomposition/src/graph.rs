//! The directed graph of a dynamic system (paper section 3.1).
//!
//! Nodes are the variables of `dx/dt = f(x, u_g)`, `y = h(x, u_g)` with `u_g = [u; w]`, in the
//! order of the paper's Algorithm 1: `v = [x_1..x_nx, u_1..u_nu, w_1..w_nd, y_1..y_ny]`.
//! A directed edge `j -> i` exists when `∂f_i/∂v_j` (or `∂h_i/∂v_j`) is non-zero at the
//! operating point, so the augmented adjacency matrix of the paper (the equation before its
//! Fig. 4) has row = influenced variable and column = influencing variable, exactly like
//! the augmented Jacobian `Ã_e = [Ã B̃ 0; 0 0 0; C̃ D̃ 0]`. Self-loops are never stored.

use std::collections::BTreeSet;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::DecompositionError;

/// The role of a variable in `dx/dt = f(x, u, w)`, `y = h(x, u, w)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NodeKind {
    /// A state `x_i`.
    State,
    /// A manipulated (continuous) input `u_i`.
    Input,
    /// A disturbance (uncontrollable input) `w_i`.
    Disturbance,
    /// A controlled output `y_i`.
    Output,
}

impl NodeKind {
    /// The paper's symbol letter: x, u, w (the paper's ω) or y.
    pub fn letter(self) -> char {
        match self {
            NodeKind::State => 'x',
            NodeKind::Input => 'u',
            NodeKind::Disturbance => 'w',
            NodeKind::Output => 'y',
        }
    }
}

/// One variable of the system.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Node {
    /// The paper's symbol with its 1-based index within its kind: "x1", "u7", "w2", "y1".
    pub id: String,
    /// The variable's own name ("I_f", "G_ff"); equal to `id` when none is known.
    pub name: String,
    /// Its role.
    pub kind: NodeKind,
}

/// A directed edge `from -> to` ("from directly influences the value or dynamics of to").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Edge {
    /// Index of the influencing node.
    pub from: usize,
    /// Index of the influenced node.
    pub to: usize,
}

/// An unweighted directed graph over named nodes, without self-loops or parallel edges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Graph {
    nodes: Vec<Node>,
    /// Sorted by `(from, to)`, unique, `from != to`.
    edges: Vec<Edge>,
}

impl Graph {
    /// A graph from nodes and edges. Self-loops are dropped (the paper's rule (b)) and
    /// duplicate edges merged; an edge naming a node that does not exist is an error, and
    /// so are two nodes with the same id.
    pub fn new(
        nodes: Vec<Node>,
        edges: impl IntoIterator<Item = Edge>,
    ) -> Result<Self, DecompositionError> {
        let mut ids = BTreeSet::new();
        for node in &nodes {
            if !ids.insert(node.id.as_str()) {
                return Err(DecompositionError::DuplicateNode(node.id.clone()));
            }
        }
        let n = nodes.len();
        let mut set = BTreeSet::new();
        for e in edges {
            if e.from >= n || e.to >= n {
                return Err(DecompositionError::EdgeOutOfRange {
                    from: e.from,
                    to: e.to,
                    nodes: n,
                });
            }
            if e.from != e.to {
                set.insert(e);
            }
        }
        Ok(Self {
            nodes,
            edges: set.into_iter().collect(),
        })
    }

    /// The nodes, in the order of the paper's node vector `v`.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The edges, sorted by `(from, to)`.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Number of nodes `n_v`.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of edges `m` of eq. 6.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Index of the node with this id ("x17") or name ("C_soc").
    pub fn find(&self, key: &str) -> Option<usize> {
        self.nodes
            .iter()
            .position(|n| n.id == key)
            .or_else(|| self.nodes.iter().position(|n| n.name == key))
    }

    /// Indices of the nodes of one kind, in order.
    pub fn nodes_of(&self, kind: NodeKind) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| self.nodes[i].kind == kind)
            .collect()
    }

    /// Whether the edge `from -> to` exists.
    pub fn has_edge(&self, from: usize, to: usize) -> bool {
        self.edges.binary_search(&Edge { from, to }).is_ok()
    }

    /// In-degree `k^in` and out-degree `k^out` of every node.
    pub fn degrees(&self) -> (Vec<usize>, Vec<usize>) {
        let mut k_in = vec![0; self.nodes.len()];
        let mut k_out = vec![0; self.nodes.len()];
        for e in &self.edges {
            k_out[e.from] += 1;
            k_in[e.to] += 1;
        }
        (k_in, k_out)
    }

    /// The nodes without any edge (isolated); they do not change the modularity and are
    /// reported apart from the communities.
    pub fn isolated(&self) -> Vec<usize> {
        let (k_in, k_out) = self.degrees();
        (0..self.nodes.len())
            .filter(|&i| k_in[i] == 0 && k_out[i] == 0)
            .collect()
    }

    /// Direct predecessors of `i` (the variables its function depends on).
    pub fn predecessors(&self, i: usize) -> Vec<usize> {
        self.edges
            .iter()
            .filter(|e| e.to == i)
            .map(|e| e.from)
            .collect()
    }

    /// Direct successors of `i` (the variables it influences).
    pub fn successors(&self, i: usize) -> Vec<usize> {
        self.edges
            .iter()
            .filter(|e| e.from == i)
            .map(|e| e.to)
            .collect()
    }

    /// The adjacency matrix of the paper: `a_ij = 1` when there is an edge `j -> i`
    /// (row = influenced variable, column = influencing one), zero diagonal.
    pub fn adjacency_matrix(&self) -> DMatrix<u8> {
        let n = self.nodes.len();
        let mut a = DMatrix::zeros(n, n);
        for e in &self.edges {
            a[(e.to, e.from)] = 1;
        }
        a
    }

    /// The same nodes with only the edges for which `keep` is true (the paper's `A_f` is
    /// `A_e` with the rows of the slow variables zeroed: `keep = |e| !slow[e.to]`).
    pub fn retain_edges(&self, mut keep: impl FnMut(&Edge) -> bool) -> Graph {
        Graph {
            nodes: self.nodes.clone(),
            edges: self.edges.iter().copied().filter(|e| keep(e)).collect(),
        }
    }

    /// The subgraph induced by `members` (node order kept), with the map from new to old
    /// indices.
    pub fn induced(&self, members: &[usize]) -> (Graph, Vec<usize>) {
        let mut sorted: Vec<usize> = members.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        let mut new_index = vec![usize::MAX; self.nodes.len()];
        for (k, &i) in sorted.iter().enumerate() {
            new_index[i] = k;
        }
        let nodes = sorted.iter().map(|&i| self.nodes[i].clone()).collect();
        let edges = self
            .edges
            .iter()
            .filter(|e| new_index[e.from] != usize::MAX && new_index[e.to] != usize::MAX)
            .map(|e| Edge {
                from: new_index[e.from],
                to: new_index[e.to],
            })
            .collect();
        (Graph { nodes, edges }, sorted)
    }

    /// Reads a graph from JSON: `{"nodes": [{"id", "name"?, "kind"?}...], "edges":
    /// [{"from": id, "to": id}...]}` with node ids (or indices) as endpoints. A missing
    /// kind is guessed from the id's first letter (x, u, w, y; anything else is a state).
    pub fn from_json_str(text: &str) -> Result<Self, DecompositionError> {
        #[derive(Deserialize)]
        struct NodeIn {
            id: String,
            name: Option<String>,
            kind: Option<NodeKind>,
        }
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum End {
            Index(usize),
            Id(String),
        }
        #[derive(Deserialize)]
        struct EdgeIn {
            from: End,
            to: End,
        }
        #[derive(Deserialize)]
        struct GraphIn {
            nodes: Vec<NodeIn>,
            edges: Vec<EdgeIn>,
        }
        let parsed: GraphIn = serde_json::from_str(text)
            .map_err(|e| DecompositionError::Parse(format!("graph JSON: {e}")))?;
        let nodes: Vec<Node> = parsed
            .nodes
            .into_iter()
            .map(|n| Node {
                kind: n.kind.unwrap_or_else(|| kind_from_id(&n.id)),
                name: n.name.unwrap_or_else(|| n.id.clone()),
                id: n.id,
            })
            .collect();
        let lookup = |end: &End| -> Result<usize, DecompositionError> {
            match end {
                End::Index(i) => Ok(*i),
                End::Id(id) => nodes
                    .iter()
                    .position(|n| &n.id == id)
                    .ok_or_else(|| DecompositionError::UnknownNode(id.clone())),
            }
        };
        let mut edges = Vec::with_capacity(parsed.edges.len());
        for e in &parsed.edges {
            edges.push(Edge {
                from: lookup(&e.from)?,
                to: lookup(&e.to)?,
            });
        }
        Graph::new(nodes, edges)
    }

    /// Reads a whitespace- or comma-separated edge list, one `from to` pair of node ids a
    /// line (`#` starts a comment; a header line `from,to` is skipped). Nodes are created in
    /// order of first appearance, their kind guessed from the id's first letter.
    pub fn from_edge_list(text: &str) -> Result<Self, DecompositionError> {
        let mut nodes: Vec<Node> = Vec::new();
        let mut index = std::collections::HashMap::new();
        let mut edges = Vec::new();
        for (line_no, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let parts: Vec<&str> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .collect();
            if parts.len() < 2 {
                return Err(DecompositionError::Parse(format!(
                    "edge list line {}: expected `from to`, got {raw:?}",
                    line_no + 1
                )));
            }
            if line_no == 0 && parts[0] == "from" && parts[1] == "to" {
                continue;
            }
            let mut ends = [0usize; 2];
            for (k, id) in parts[..2].iter().enumerate() {
                let next = nodes.len();
                let i = *index.entry((*id).to_string()).or_insert(next);
                if i == next {
                    nodes.push(Node {
                        id: (*id).to_string(),
                        name: (*id).to_string(),
                        kind: kind_from_id(id),
                    });
                }
                ends[k] = i;
            }
            edges.push(Edge {
                from: ends[0],
                to: ends[1],
            });
        }
        Graph::new(nodes, edges)
    }
}

fn kind_from_id(id: &str) -> NodeKind {
    match id.chars().next() {
        Some('u') => NodeKind::Input,
        Some('w') | Some('d') => NodeKind::Disturbance,
        Some('y') => NodeKind::Output,
        _ => NodeKind::State,
    }
}

/// Names of the variables of a system, in the paper's order.
#[derive(Clone, Debug, Default)]
pub struct VariableNames {
    /// State names (x).
    pub states: Vec<String>,
    /// Manipulated input names (u).
    pub inputs: Vec<String>,
    /// Disturbance names (w).
    pub disturbances: Vec<String>,
    /// Output names (y).
    pub outputs: Vec<String>,
}

impl VariableNames {
    /// Nodes `[x.., u.., w.., y..]` with ids "x1".. and these names.
    pub fn nodes(&self) -> Vec<Node> {
        let mut nodes = Vec::new();
        for (kind, names) in [
            (NodeKind::State, &self.states),
            (NodeKind::Input, &self.inputs),
            (NodeKind::Disturbance, &self.disturbances),
            (NodeKind::Output, &self.outputs),
        ] {
            for (k, name) in names.iter().enumerate() {
                nodes.push(Node {
                    id: format!("{}{}", kind.letter(), k + 1),
                    name: name.clone(),
                    kind,
                });
            }
        }
        nodes
    }
}

/// The Jacobians of the system at an operating point, `u_g = [u; w]` as in the paper:
/// `a = ∂f/∂x` (nx × nx), `b = ∂f/∂u_g` (nx × ng), `c = ∂h/∂x` (ny × nx), `d = ∂h/∂u_g`.
#[derive(Clone, Debug)]
pub struct JacobianBlocks {
    /// `Ã`.
    pub a: DMatrix<f64>,
    /// `B̃`.
    pub b: DMatrix<f64>,
    /// `C̃`.
    pub c: DMatrix<f64>,
    /// `D̃`.
    pub d: DMatrix<f64>,
}

/// The sparsity rule of plant-model.md section 6.1: column `j` is scaled by a typical
/// magnitude `s_j` of variable `j`; the entry `(i, j)` is an edge when `J_ij != 0` and
/// `|J_ij| s_j > rel_threshold · max_k |J_ik| s_k` over the row of `[A B]` (or `[C D]`).
#[derive(Clone, Debug)]
pub struct SparsityRule {
    /// Typical magnitudes of the columns `[x; u; w]` (length nx + ng); must be positive.
    pub column_scales: Vec<f64>,
    /// Relative threshold, 1e-6 in the spec.
    pub rel_threshold: f64,
}

impl SparsityRule {
    /// The spec's threshold with the given scales.
    pub fn new(column_scales: Vec<f64>) -> Self {
        Self {
            column_scales,
            rel_threshold: 1e-6,
        }
    }

    /// Scales from nominal values: `|v_j|`, or `fallback[j]` when `v_j` is zero (or
    /// not finite). The spec's fallbacks for zero-nominal variables are typical ranges.
    pub fn from_nominal(nominal: &[f64], fallback: &[f64]) -> Self {
        let scales = nominal
            .iter()
            .zip(fallback)
            .map(|(&v, &f)| {
                if v.is_finite() && v != 0.0 {
                    v.abs()
                } else {
                    f
                }
            })
            .collect();
        Self::new(scales)
    }
}

/// Builds the graph of `Ã_e` from the Jacobian blocks with the sparsity rule.
pub fn graph_from_jacobians(
    names: &VariableNames,
    n_u: usize,
    jac: &JacobianBlocks,
    rule: &SparsityRule,
) -> Result<Graph, DecompositionError> {
    let nx = names.states.len();
    let ng = names.inputs.len() + names.disturbances.len();
    let ny = names.outputs.len();
    if n_u != names.inputs.len() {
        return Err(DecompositionError::Shape(format!(
            "n_u = {n_u} but {} input names",
            names.inputs.len()
        )));
    }
    let expect = |m: &DMatrix<f64>, r: usize, c: usize, what: &str| {
        if m.nrows() == r && m.ncols() == c {
            Ok(())
        } else {
            Err(DecompositionError::Shape(format!(
                "{what} is {}x{}, expected {r}x{c}",
                m.nrows(),
                m.ncols()
            )))
        }
    };
    expect(&jac.a, nx, nx, "A")?;
    expect(&jac.b, nx, ng, "B")?;
    expect(&jac.c, ny, nx, "C")?;
    expect(&jac.d, ny, ng, "D")?;
    if rule.column_scales.len() != nx + ng {
        return Err(DecompositionError::Shape(format!(
            "{} column scales, expected {}",
            rule.column_scales.len(),
            nx + ng
        )));
    }
    if let Some(bad) = rule
        .column_scales
        .iter()
        .position(|s| !(s.is_finite() && *s > 0.0))
    {
        return Err(DecompositionError::Shape(format!(
            "column scale {bad} is {}, must be positive",
            rule.column_scales[bad]
        )));
    }
    for (what, m) in [("A", &jac.a), ("B", &jac.b), ("C", &jac.c), ("D", &jac.d)] {
        if let Some(k) = m.iter().position(|v| !v.is_finite()) {
            return Err(DecompositionError::Shape(format!(
                "{what} has a non-finite entry at ({}, {})",
                k % m.nrows(),
                k / m.nrows()
            )));
        }
    }
    // Column j of [x; u_g] is node j; row i of [A B] is node i, row i of [C D] is node nx+ng+i.
    let mut edges = Vec::new();
    let mut scan =
        |left: &DMatrix<f64>, right: &DMatrix<f64>, row_node: &dyn Fn(usize) -> usize| {
            for i in 0..left.nrows() {
                let entry = |j: usize| {
                    if j < nx {
                        left[(i, j)]
                    } else {
                        right[(i, j - nx)]
                    }
                };
                let scaled = |j: usize| entry(j).abs() * rule.column_scales[j];
                let row_max = (0..nx + ng).map(scaled).fold(0.0, f64::max);
                for j in 0..nx + ng {
                    let v = entry(j);
                    if v != 0.0 && scaled(j) > rule.rel_threshold * row_max {
                        edges.push(Edge {
                            from: j,
                            to: row_node(i),
                        });
                    }
                }
            }
        };
    scan(&jac.a, &jac.b, &|i| i);
    scan(&jac.c, &jac.d, &|i| nx + ng + i);
    Graph::new(names.nodes(), edges)
}
