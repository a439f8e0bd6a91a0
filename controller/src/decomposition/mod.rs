//! Directed-graph representation and the vertical-horizontal decomposition (paper section 3).
