//! The operating units of the IES, one module each (plant-model spec section 2).
//!
//! Each module holds the unit's parameters (with their calibrated defaults and sources) and
//! its equations as functions generic over [`crate::Scalar`]. The evaluation order that joins
//! them is in [`crate::model`].

/// Specific heat capacity of water c_w, kJ/(kg K) [asm]: the heat every water loop carries.
pub const C_W: f64 = 4.18;

pub mod battery;
pub mod building;
pub mod chiller;
pub mod mtab;
pub mod network;
pub mod pump;
pub mod pv;
pub mod sofc;
pub mod storage;
