//! Decomposition, day-ahead scheduling and economic MPC for the integrated energy system.

pub mod closed_loop;
pub mod decomposition;
pub mod dempc;
pub mod mpc;
pub mod problems;
pub mod schedule;
pub mod supervisory;
