//! Nothing to build: the build dependencies in Cargo.toml only set the features the host's syn
//! is compiled with.
fn main() {}
