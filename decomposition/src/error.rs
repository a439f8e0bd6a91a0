//! The errors of the decomposition tools.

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
