//! The classical Runge-Kutta discretization of a continuous model ([`Rk4`]): the prediction
//! model of every MPC of the project, with its sensitivities by forward mode through the step
//! or, when the model gives its Jacobian's pattern, by the chain rule through the stages
//! ([`crate::sensitivity`]).

use nalgebra::DMatrix;

use crate::derivatives::{dense_width, Compression, CHUNK};
use crate::problem::{
    forward_step_jacobian, invalid, ContinuousDynamics, DiscreteDynamics, ProblemError,
};
use crate::Scalar;

/// Fixed-step classical Runge-Kutta discretization of a [`ContinuousDynamics`] over the sample
/// time `dt` with `substeps` equal steps (inputs and parameters held over the sample).
#[derive(Debug, Clone)]
pub struct Rk4<M> {
    model: M,
    dt: f64,
    substeps: usize,
    /// The model's Jacobians by column compression, when it gives its pattern and the
    /// compression takes fewer passes than the dense forward mode ([`crate::sensitivity`]).
    compression: Option<Compression>,
}

impl<M: ContinuousDynamics> Rk4<M> {
    /// Discretizes `model` over `dt` seconds with `substeps` RK4 steps (step `dt / substeps`; pick
    /// it below the fastest time constant of the subsystem for accuracy and stability).
    pub fn new(model: M, dt: f64, substeps: usize) -> Result<Self, ProblemError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid(
                "Rk4 dt",
                format!("must be positive and finite, got {dt}"),
            ));
        }
        if substeps == 0 {
            return Err(invalid("Rk4 substeps", "must be at least 1"));
        }
        let cols = model.nx() + model.nu();
        let compression = match model.jacobian_pattern() {
            Some(rows) if rows.len() == model.nx() => {
                Some(Compression::new(rows, cols).ok_or_else(|| {
                    invalid("Rk4 model's Jacobian pattern", "a column out of range")
                })?)
            }
            Some(rows) => {
                return Err(invalid(
                    "Rk4 model's Jacobian pattern",
                    format!("{} rows for {} states", rows.len(), model.nx()),
                ))
            }
            None => None,
        }
        .filter(|c| passes(c.directions(), CHUNK) < passes(cols, dense_width(cols)));
        Ok(Self {
            model,
            dt,
            substeps,
            compression,
        })
    }

    /// The continuous model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The sample time in seconds.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The number of RK4 steps per sample.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Whether the sensitivities go by the chain rule through the stages with compressed
    /// Jacobians of the model ([`crate::sensitivity`]) rather than by forward mode through
    /// the whole step.
    pub fn compresses(&self) -> bool {
        self.compression.is_some()
    }
}

/// Forward passes of `width` directions for `directions` directions.
fn passes(directions: usize, width: usize) -> usize {
    directions.div_ceil(width)
}

impl<M: ContinuousDynamics> DiscreteDynamics for Rk4<M> {
    fn nx(&self) -> usize {
        self.model.nx()
    }
    fn nu(&self) -> usize {
        self.model.nu()
    }
    fn np(&self) -> usize {
        self.model.np()
    }

    fn step<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], x_next: &mut [T]) {
        let nx = x.len();
        let h = self.dt / self.substeps as f64;
        // One buffer for the four slopes and the trial point (one allocation per step).
        let mut buffer = vec![T::zero(); 5 * nx];
        let (k1, rest) = buffer.split_at_mut(nx);
        let (k2, rest) = rest.split_at_mut(nx);
        let (k3, rest) = rest.split_at_mut(nx);
        let (k4, xt) = rest.split_at_mut(nx);
        x_next.copy_from_slice(x);
        for _ in 0..self.substeps {
            self.model.rhs(x_next, u, p, k1);
            for i in 0..nx {
                xt[i] = x_next[i] + k1[i] * (0.5 * h);
            }
            self.model.rhs(xt, u, p, k2);
            for i in 0..nx {
                xt[i] = x_next[i] + k2[i] * (0.5 * h);
            }
            self.model.rhs(xt, u, p, k3);
            for i in 0..nx {
                xt[i] = x_next[i] + k3[i] * h;
            }
            self.model.rhs(xt, u, p, k4);
            for i in 0..nx {
                x_next[i] += (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
            }
        }
    }

    fn step_jacobian(
        &self,
        x: &[f64],
        u: &[f64],
        p: &[f64],
        value: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) {
        match &self.compression {
            Some(c) => crate::sensitivity::rk4_step_jacobian(
                &self.model,
                c,
                self.dt,
                self.substeps,
                x,
                u,
                p,
                value,
                jac,
            ),
            None => forward_step_jacobian(self, x, u, p, value, jac),
        }
    }
}
