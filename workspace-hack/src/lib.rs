//! No code. See this crate's Cargo.toml: it exists so that the builds of single packages the
//! test command makes (`fmu-plant`, `xtask`) compile their dependencies with the features the
//! whole workspace's build gives them, and cargo compiles each of those dependencies once.
