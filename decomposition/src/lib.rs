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
mod error;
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
pub use error::DecompositionError;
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
