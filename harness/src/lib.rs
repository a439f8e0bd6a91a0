//! The harness library behind the `ies` command: closed-loop building blocks that the
//! subcommands share (performance indices, records, reports, the study's folder, statistics,
//! shards).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod aggregate;
pub mod bench;
pub mod closed_loop;
pub mod controller_name;
pub mod count_arg;
pub mod error;
pub mod federate;
pub mod interrupt;
pub mod kpi;
pub mod layout;
pub mod locate;
pub mod outdir;
pub mod page;
pub mod plots;
pub mod progress;
pub mod report;
pub mod results;
pub mod run;
mod settings_file;
pub mod shard;
pub mod stats;
pub mod tables;
pub mod testcase;
pub mod window;
