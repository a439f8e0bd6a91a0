//! Directed-graph representation and the vertical-horizontal decomposition (paper section 3).
//!
//! * [`graph`]: the directed graph over inputs, disturbances, states and outputs, built from
//!   the Jacobian blocks `[A B; C D]` (the augmented adjacency matrix of section 3.1), from a
//!   JSON file or from an edge list.
//! * [`modularity`]: the directed modularity of eq. 6; [`csr`]: the weighted working graph of
//!   the community search in compressed sparse rows.
//! * [`community`]: Algorithm 1 (fast unfolding with directed modularity) and an exhaustive
//!   reference for small graphs; [`louvain`]: the fast unfolding itself, also as one run on
//!   graphs of millions of edges.
//! * [`planted`]: LFR-like directed graphs with planted communities and the normalized mutual
//!   information, for the benchmark.
//! * [`vertical`]: the slow/fast split by time constants and the classification of inputs
//!   and outputs by adjacency (section 3.2); `A_f` (section 3.3.2).
//! * [`subsystem`], [`pipeline`]: the subsystems of eq. 3 and eq. 9 (Table 3), both orders
//!   of decomposition and their comparison (Figs. 5, 6).
//! * [`export`]: JSON, CSV, DOT and an SVG picture of the adjacency matrix (Fig. 4).
//! * [`plant`]: the plant's graph from its exact Jacobians.
//!
//! Only [`plant`] knows the plant: everything else works on any system's graph.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod community;
pub mod csr;
pub mod export;
pub mod graph;
pub mod louvain;
pub mod modularity;
pub mod pipeline;
pub mod plant;
pub mod planted;
mod search;
pub mod subsystem;
pub mod vertical;

#[cfg(test)]
mod tests;

pub use community::{algorithm1, exhaustive_partition, Algorithm1Params, CommunityResult};
pub use csr::WGraph;
pub use graph::{
    graph_from_jacobians, Edge, Graph, JacobianBlocks, Node, NodeKind, SparsityRule, VariableNames,
};
pub use louvain::{louvain, LouvainParams, LouvainResult};
pub use modularity::{modularity, modularity_eq6};
pub use pipeline::{decompose, Comparison, Decomposition, DecompositionParams};
pub use plant::{plant_system, PlantSystem, TimeConstantMethod};
pub use planted::{normalized_mutual_information, planted_graph, PlantedGraph, PlantedParams};
pub use subsystem::{OrderSummary, Subsystem};
pub use vertical::{vertical_split, TimeScale, VerticalParams, VerticalSplit};

/// Errors of the decomposition tools.
#[derive(Debug, thiserror::Error)]
pub enum DecompositionError {
    /// Two nodes share an id.
    #[error("duplicate node id {0:?}")]
    DuplicateNode(String),
    /// An edge endpoint is not a node.
    #[error("edge {from} -> {to} names a node outside 0..{nodes}")]
    EdgeOutOfRange {
        /// Source index.
        from: usize,
        /// Target index.
        to: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// A node id that the graph does not have.
    #[error("unknown node {0:?}")]
    UnknownNode(String),
    /// Matrix or vector dimensions that do not fit together.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// A file that could not be parsed.
    #[error("parse error: {0}")]
    Parse(String),
    /// An invalid parameter.
    #[error("invalid parameter: {0}")]
    Parameter(String),
    /// A problem too large for an exhaustive method.
    #[error("{nodes} nodes are too many for the {what}")]
    TooLarge {
        /// Number of nodes.
        nodes: usize,
        /// The method.
        what: &'static str,
    },
    /// Writing an export failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing the adjacency picture failed.
    #[error("plotting failed: {0}")]
    Plot(String),
    /// The plant model failed.
    #[error("plant model: {0}")]
    Plant(String),
}
