//! The 23-state grid-connected integrated energy system (IES) of Wu, Yin, Pan & Liu,
//! *Distributed economic predictive control of integrated energy systems for enhanced synergy
//! and grid response*, as reconstructed in the project's plant specification
//! (`shared/design/plant-model.md`).
//!
//! The plant is the nonlinear state-space model of the paper's eq. (1):
//!
//! ```text
//! dx/dtau = f(x, u, z, w),   y = h(x, u, z, w)
//! x in R^23, u in R^7, z in {0,1}^4, w in R^4, y = [P_sl, t_br]
//! ```
//!
//! The physics is written once ([`model::evaluate`], one module per unit in [`units`]),
//! generic over [`Scalar`], so the same code yields values (f64), exact Jacobians
//! ([`Plant::jacobians`], forward-mode AD with `num-dual`) and the sensitivities the MPC needs.
//! [`variables`] is the single table of names, units and bounds from which the FMU's
//! modelDescription and the controller's indices are built. This crate does no I/O and has
//! no unsafe code.
//!
//! ```
//! use plant_model::Plant;
//! let plant = Plant::default();
//! let op = plant.nominal().unwrap();
//! let ev = plant.evaluate_checked(&op.x, &op.u, &op.z, &op.w).unwrap();
//! assert!((ev.y[0] - 80.0).abs() < 1e-3); // P_sl = 80 kW at the nominal point (Table 1)
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
mod blocks;
pub mod dims;
pub mod error;
pub mod index;
pub mod integrate;
pub mod model;
pub mod params;
pub mod partial;
pub mod pattern;
pub mod plant;
mod scalar;
pub mod units;
pub mod variables;

pub use dims::{NG, NU, NW, NX, NY, NZ};
pub use error::ModelError;
pub use integrate::Integrator;
pub use model::{Evaluation, Quantities, NQ, QUANTITIES};
pub use params::{NominalSettings, Params};
pub use partial::Units;
pub use plant::{Jacobians, OperatingPoint, Plant};
pub use scalar::Scalar;
pub use variables::VarSpec;
