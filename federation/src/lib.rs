//! The IES plant and every DEMPC agent as HELICS federates, in separate processes and on
//! separate machines.
//!
//! ```text
//!                         HELICS broker (zmq, tcp://HOST:23405)
//!              +-------------------+-------------------+-----------------+
//!              |                   |                   |                 |
//!   plant (ies.fmu, master)   slow EMPC (60 s)    fast1 .. fast3 (5 s, rounds in slots)
//!      |  measurement ------------> | --------------> fast j
//!      |                            |  slow --------> fast j
//!      |                            |                 fast j <--> fast l  (trajectories/round)
//!      |  <----------------------------------------- fast1: action + decision
//! ```
//!
//! - [`helics`]: the safe layer over HELICS's C API (loaded with libloading), every blocking
//!   call with a timeout;
//! - [`wire`] and [`messages`]: the messages as bytes (f64 bit for bit);
//! - [`clock`]: where in HELICS time each federate acts (the rounds' sub-sample slots);
//! - [`agents`]: the slow EMPC and the fast agents as federates, with the DEMPC's own steps;
//! - [`supervisory`]: the baselines P2 to P4's upper layer and lower trackers as federates,
//!   with the supervisory controller's own steps;
//! - [`plan`]: the day-ahead plan as bytes, computed once for every federate;
//! - [`plant`]: the plant side, a controller for the harness's closed-loop master;
//! - [`late`]: what an agent does with a message that missed its slot (a counted fallback);
//! - [`launch`]: a broker and every federate as its own process on one machine;
//! - [`ports`]: the ports of one federation, reserved so that federations side by side never
//!   share one;
//! - [`grid`]: many sites under one grid operator, the aggregator federate;
//! - [`site`], [`role`], [`fault`], [`agent_io`]: what every federate builds alike, the roles,
//!   test faults, what every agent federate shares.

#![warn(missing_docs)]

pub mod agent_io;
pub mod agents;
pub mod clock;
pub mod fault;
pub mod grid;
pub mod helics;
pub mod late;
pub mod launch;
pub mod messages;
pub mod plan;
pub mod plant;
pub mod ports;
pub mod role;
pub mod site;
pub mod supervisory;
pub mod wire;
