//! The scalar type the model is generic over.
//!
//! Every equation of the plant is written once, for any `T: Scalar`. With `T = f64` it gives
//! values; with a forward-mode dual number of [`num_dual`] (`Dual64`, `DualSVec64<N>`) the same
//! code gives exact first derivatives, which is how the Jacobians of the paper's section 3.1
//! and the MPC sensitivities are computed.

use num_dual::DualNum;

/// A real scalar or a forward-mode dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}

impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// A constant lifted into the scalar type.
#[inline]
pub(crate) fn k<T: Scalar>(v: f64) -> T {
    T::from(v)
}

/// `max(a, floor)` on the real part; the derivative is that of the branch taken.
#[inline]
pub(crate) fn floor_at<T: Scalar>(a: T, floor: f64) -> T {
    if a.re() < floor {
        k(floor)
    } else {
        a
    }
}
