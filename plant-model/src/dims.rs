//! The plant's dimensions: how many states, inputs, disturbances and outputs eq. (1) has
//! (re-exported at the crate root as `plant_model::NX` and so on).

/// Number of states.
pub const NX: usize = 23;
/// Number of continuous manipulated inputs.
pub const NU: usize = 7;
/// Number of integer inputs.
pub const NZ: usize = 4;
/// Number of disturbances.
pub const NW: usize = 4;
/// Number of controlled outputs.
pub const NY: usize = 2;
/// Size of the paper's augmented input u_g = [u; w].
pub const NG: usize = NU + NW;
