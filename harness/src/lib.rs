//! The harness library behind the `ies` command: closed-loop building blocks that the
//! subcommands share (performance indices, records, reports).

pub mod bench;
pub mod closed_loop;
pub mod federate;
pub mod kpi;
pub mod page;
pub mod plots;
pub mod report;
pub mod run;
pub mod tables;
pub mod testcase;
