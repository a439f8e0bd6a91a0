//! The integrated energy system's controllers: P1, the cooperative distributed economic MPC of
//! section 4 ([`dempc`]), and P2 to P4, the supervisory baselines of section 5.1
//! ([`supervisory`]), built on the generic engine of the `mpc` crate, with the plant's
//! prediction models ([`prediction`]), the factory behind one constructor ([`problems`]), the
//! `Controller` trait and an in-process loop ([`closed_loop`]), and the export of their solve
//! calls for other solver stacks ([`export`]).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod closed_loop;
pub mod dempc;
pub mod export;
pub mod prediction;
pub mod problems;
pub mod shared;
pub mod supervisory;

#[cfg(test)]
mod preview_tests;
