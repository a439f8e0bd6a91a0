//! [`Plant`]: the validated entry point to the model.

use nalgebra::{DMatrix, DVector, SVector};
use num_dual::{jacobian, DualVec};
use serde::Serialize;

use crate::error::ModelError;
use crate::index::x::{C_STC, C_STH};
use crate::model::{evaluate, Evaluation};
use crate::params::Params;
use crate::partial::Units;
use crate::units::C_W;
use crate::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, INTEGRATING_STATES, OUTPUTS, STATES};
use crate::{Scalar, NG, NU, NW, NX, NY, NZ};

/// A complete operating point (x, u, z, w).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OperatingPoint {
    /// States x1..x23.
    pub x: [f64; NX],
    /// Continuous inputs u1..u7.
    pub u: [f64; NU],
    /// Integer inputs z1..z4.
    pub z: [i32; NZ],
    /// Disturbances w1..w4.
    pub w: [f64; NW],
}

/// Exact Jacobians of f and h at an operating point (paper section 3.1).
///
/// `b` and `d` are taken with respect to the augmented input u_g = [u; w] of the paper.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Jacobians {
    /// df/dx, NX x NX, 1/s.
    pub a: DMatrix<f64>,
    /// df/du_g, NX x (NU + NW).
    pub b: DMatrix<f64>,
    /// dh/dx, NY x NX.
    pub c: DMatrix<f64>,
    /// dh/du_g, NY x (NU + NW).
    pub d: DMatrix<f64>,
}

/// The plant: parameters plus validated evaluation, Jacobians and the nominal equilibrium.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Plant {
    /// All parameters.
    pub params: Params,
}

impl Plant {
    /// A plant with the given parameters.
    pub fn new(params: Params) -> Self {
        Self { params }
    }

    /// Evaluates f, h and the unit quantities for any scalar type, without checks.
    ///
    /// This is the one implementation of the physics; the FMU, the controller's prediction
    /// models and the Jacobians all come through here.
    pub fn evaluate<T: Scalar>(
        &self,
        x: &[T; NX],
        u: &[T; NU],
        z: &[i32; NZ],
        w: &[T; NW],
    ) -> Evaluation<T> {
        evaluate(&self.params, x, u, z, w)
    }

    /// [`Self::evaluate`] with the disturbances as plain data (not differentiated): the same
    /// values, but the PV array's maximum power point, a function of t_a and S_ra only, is
    /// found in `f64` instead of the caller's dual numbers. Prediction models, whose
    /// disturbances are forecasts rather than decisions, evaluate through here.
    pub fn evaluate_at<T: Scalar>(
        &self,
        x: &[T; NX],
        u: &[T; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
    ) -> Evaluation<T> {
        self.evaluate_with_pv(x, u, z, w, self.pv_power(w))
    }

    /// The PV array's power at its maximum power point under disturbances `w`, kW (paper
    /// eq. 1): a function of t_a and S_ra only, so a caller that evaluates the plant many times
    /// under the same `w` finds it once.
    pub fn pv_power(&self, w: &[f64; NW]) -> f64 {
        crate::units::pv::array_power(&self.params.pv, w[0], w[1])
    }

    /// [`Self::evaluate_at`] with the PV power given: `p_pv` must be [`Self::pv_power`]`(w)`
    /// for the values to be the plant's (bit-identical to [`Self::evaluate_at`] then).
    pub fn evaluate_with_pv<T: Scalar>(
        &self,
        x: &[T; NX],
        u: &[T; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        p_pv: f64,
    ) -> Evaluation<T> {
        crate::model::evaluate_with_pv(&self.params, x, u, z, &w.map(T::from), T::from(p_pv))
    }

    /// The derivatives of the states of `units` only, with the disturbances as plain data
    /// (the other entries are zero): each computed entry equals [`Self::evaluate_at`]'s `dx`.
    /// A subsystem's prediction model evaluates through here, at the cost of its own units.
    pub fn derivatives_of<T: Scalar>(
        &self,
        x: &[T; NX],
        u: &[T; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        units: Units,
    ) -> [T; NX] {
        crate::partial::derivatives_of(&self.params, x, u, z, &w.map(T::from), units)
    }

    /// The grid power `P_sl`, kW, with the PV power given (`p_pv` as in
    /// [`Self::evaluate_with_pv`]): equals that evaluation's `y[0]`, at the cost of the unit
    /// powers alone.
    pub fn grid_power<T: Scalar>(
        &self,
        x: &[T; NX],
        u: &[T; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        p_pv: f64,
    ) -> T {
        crate::partial::grid_power(&self.params, x, u, z, &w.map(T::from), T::from(p_pv))
    }

    /// Checks that (x, u, z, w) is inside the model's domain.
    ///
    /// Rejects NaN and infinities, negative flows, speeds and irradiance, integer inputs other
    /// than 0 and 1, and a cold-tank fraction outside (0, 1) where the tank temperatures are
    /// undefined.
    pub fn validate(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
    ) -> Result<(), ModelError> {
        let finite = |spec: &crate::VarSpec, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(ModelError::NonFinite {
                    name: spec.name,
                    value,
                })
            }
        };
        for (spec, &value) in STATES.iter().zip(x) {
            finite(spec, value)?;
        }
        for (spec, &value) in INPUTS.iter().zip(u) {
            finite(spec, value)?;
        }
        for (spec, &value) in DISTURBANCES.iter().zip(w) {
            finite(spec, value)?;
        }
        // G_ff, G_fm, G_ab, N_ec, G_ec, G_stu are flows or speeds; P_bar has both signs.
        for (spec, &value) in INPUTS.iter().zip(u).take(6) {
            if value < 0.0 {
                return Err(ModelError::Negative {
                    name: spec.name,
                    value,
                });
            }
        }
        if w[1] < 0.0 {
            return Err(ModelError::Negative {
                name: DISTURBANCES[1].name,
                value: w[1],
            });
        }
        for (spec, &value) in INTEGER_INPUTS.iter().zip(z) {
            if value != 0 && value != 1 {
                return Err(ModelError::InvalidMode {
                    name: spec.name,
                    value,
                });
            }
        }
        let c_sot = x[18];
        if c_sot <= 0.0 || c_sot >= 1.0 {
            return Err(ModelError::OutOfDomain {
                name: STATES[18].name,
                value: c_sot,
                expected: "0 < C_sot < 1",
            });
        }
        Ok(())
    }

    /// Validated evaluation in `f64`; a non-finite result is an error, never a silent NaN.
    pub fn evaluate_checked(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
    ) -> Result<Evaluation<f64>, ModelError> {
        self.validate(x, u, z, w)?;
        let ev = self.evaluate(x, u, z, w);
        for (spec, value) in STATES.iter().zip(&ev.dx) {
            if !value.is_finite() {
                return Err(ModelError::NonFiniteResult { name: spec.name });
            }
        }
        for (spec, value) in OUTPUTS.iter().zip(&ev.y) {
            if !value.is_finite() {
                return Err(ModelError::NonFiniteResult { name: spec.name });
            }
        }
        Ok(ev)
    }

    /// State derivatives f(x, u, z, w), validated.
    pub fn derivatives(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
    ) -> Result<[f64; NX], ModelError> {
        Ok(self.evaluate_checked(x, u, z, w)?.dx)
    }

    /// Outputs h(x, u, z, w) = [P_sl, t_br], validated.
    pub fn outputs(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
    ) -> Result<[f64; NY], ModelError> {
        Ok(self.evaluate_checked(x, u, z, w)?.y)
    }

    /// Exact Jacobians A, B, C, D at `op` by forward-mode automatic differentiation.
    pub fn jacobians(&self, op: &OperatingPoint) -> Jacobians {
        const NV: usize = NX + NG;
        let mut v0 = SVector::<f64, NV>::zeros();
        v0.as_mut_slice()[..NX].copy_from_slice(&op.x);
        v0.as_mut_slice()[NX..NX + NU].copy_from_slice(&op.u);
        v0.as_mut_slice()[NX + NU..].copy_from_slice(&op.w);
        let (_, jac) = jacobian(
            |v: SVector<DualVec<f64, nalgebra::Const<NV>>, NV>| {
                let x: [_; NX] = std::array::from_fn(|i| v[i]);
                let u: [_; NU] = std::array::from_fn(|i| v[NX + i]);
                let w: [_; NW] = std::array::from_fn(|i| v[NX + NU + i]);
                let ev = self.evaluate(&x, &u, &op.z, &w);
                SVector::<_, { NX + NY }>::from_fn(
                    |i, _| {
                        if i < NX {
                            ev.dx[i]
                        } else {
                            ev.y[i - NX]
                        }
                    },
                )
            },
            &v0,
        );
        let jac = DMatrix::from_fn(NX + NY, NV, |i, j| jac[(i, j)]);
        Jacobians {
            a: jac.view((0, 0), (NX, NX)).into_owned(),
            b: jac.view((0, NX), (NX, NG)).into_owned(),
            c: jac.view((NX, 0), (NY, NX)).into_owned(),
            d: jac.view((NX, NX), (NY, NG)).into_owned(),
        }
    }

    /// The nominal equilibrium, solved by damped Newton on f = 0.
    ///
    /// Inputs, disturbances and the integrating states (state of charge, cold-tank fraction and
    /// the tank enthalpies, which f leaves free when G_stu = 0 and I_ba = 0) come from
    /// [`crate::NominalSettings`]; the other 19 states are solved from a rough start that knows
    /// nothing of the answer.
    ///
    /// # Errors
    /// Settings that fail [`crate::NominalSettings::validate`]; [`ModelError::NoConvergence`]
    /// when Newton's method fails.
    pub fn nominal(&self) -> Result<OperatingPoint, ModelError> {
        let n = &self.params.nominal;
        n.validate()?;
        let m_st = self.params.st.m_st;
        let mut x = [
            250.0, 0.25, 0.1, 2.0, 0.1, 0.0, 0.0, 0.0, 0.0, 40.0, 35.0, 32.0, 5.0, 8.0, 10.0, 0.0,
            n.c_soc, 0.0, n.c_sot, 0.0, 0.0, 14.0, 22.0,
        ];
        x[C_STC] = C_W * m_st * n.c_sot * n.t_stc;
        x[C_STH] = C_W * m_st * (1.0 - n.c_sot) * n.t_sth;
        self.equilibrium(x, n.u, n.z, n.w)
    }

    /// Solves f(x, u, z, w) = 0 for the non-integrating states, starting from `x`.
    pub fn equilibrium(
        &self,
        mut x: [f64; NX],
        u: [f64; NU],
        z: [i32; NZ],
        w: [f64; NW],
    ) -> Result<OperatingPoint, ModelError> {
        let free: Vec<usize> = (0..NX)
            .filter(|i| !INTEGRATING_STATES.contains(i))
            .collect();
        let residual = |x: &[f64; NX]| -> Result<(DVector<f64>, f64), ModelError> {
            let dx = self.derivatives(x, &u, &z, &w)?;
            let r = DVector::from_iterator(free.len(), free.iter().map(|&i| dx[i]));
            let scaled = free
                .iter()
                .map(|&i| dx[i].abs() / x[i].abs().max(1.0))
                .fold(0.0, f64::max);
            Ok((r, scaled))
        };
        let (mut r, mut norm) = residual(&x)?;
        const MAX_ITER: usize = 100;
        for _ in 0..MAX_ITER {
            let op = OperatingPoint { x, u, z, w };
            let a = self.jacobians(&op).a;
            let j = DMatrix::from_fn(free.len(), free.len(), |r, c| a[(free[r], free[c])]);
            let step = j.lu().solve(&(-&r)).ok_or(ModelError::NoConvergence {
                what: "equilibrium (singular Jacobian)",
                iterations: 0,
                residual: norm,
            })?;
            let step_norm = free
                .iter()
                .enumerate()
                .map(|(k, &i)| step[k].abs() / x[i].abs().max(1.0))
                .fold(0.0, f64::max);
            if step_norm < 1e-14 {
                for (k, &i) in free.iter().enumerate() {
                    x[i] += step[k];
                }
                return Ok(OperatingPoint { x, u, z, w });
            }
            // Backtracking on the residual norm keeps Newton from running away.
            let mut alpha = 1.0;
            loop {
                let mut trial = x;
                for (k, &i) in free.iter().enumerate() {
                    trial[i] += alpha * step[k];
                }
                if let Ok((r_t, _)) = residual(&trial) {
                    if r_t.norm() < r.norm() || alpha < 1e-4 {
                        x = trial;
                        break;
                    }
                }
                alpha *= 0.5;
                if alpha < 1e-6 {
                    return Err(ModelError::NoConvergence {
                        what: "equilibrium (line search)",
                        iterations: 0,
                        residual: norm,
                    });
                }
            }
            (r, norm) = residual(&x)?;
        }
        Err(ModelError::NoConvergence {
            what: "equilibrium",
            iterations: MAX_ITER,
            residual: norm,
        })
    }

    /// Characteristic times of the integrating states (spec section 5 (c)), s; `None` for
    /// the others.
    pub fn characteristic_times(&self) -> [Option<f64>; NX] {
        let mut t = [None; NX];
        t[16] = Some(self.params.ba.soc_characteristic_time());
        let t_st = self.params.st.characteristic_time();
        t[18] = Some(t_st);
        t[19] = Some(t_st);
        t[20] = Some(t_st);
        t
    }

    /// Typical magnitudes of [x; u; w] at `op` for scaling (spec section 6.1): the table's
    /// typical value for the variables whose nominal value is zero, |nominal| for the others.
    pub fn typical_magnitudes(&self, op: &OperatingPoint) -> Vec<f64> {
        // Variables with a table magnitude are those whose nominal is zero; a solved nominal of
        // 1e-10 there is rounding, not a scale.
        let pick = |spec: &crate::VarSpec, value: f64| match spec.typical {
            Some(t) => t,
            None if value != 0.0 => value.abs(),
            None => 1.0,
        };
        STATES
            .iter()
            .zip(op.x)
            .chain(INPUTS.iter().zip(op.u))
            .chain(DISTURBANCES.iter().zip(op.w))
            .map(|(s, v)| pick(s, v))
            .collect()
    }
}
