//! Warm starts: the previous plan shifted by one stage, a caller's guess, or the held input, made
//! a start of this call (measured state, inputs clamped, slacks fitted).

use super::{Guess, Sqp};
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::QpSolver;

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// The warm start: the previous plan shifted by one stage (last input held, last state
    /// predicted), the measured initial state, inputs clamped into this call's bounds; or, on the
    /// first call, the held input and its simulated trajectory.
    pub(super) fn initial_point(&mut self, input: &StageInput, same_sample: bool) -> Vec<f64> {
        match self.guess.take() {
            Some(g) => self.guess_point(&g, input),
            None => self.start_point(input, same_sample),
        }
    }

    /// The primal point of a guess set by the caller.
    pub(super) fn guess_point(&self, guess: &Guess, input: &StageInput) -> Vec<f64> {
        let l = self.layout;
        match guess {
            Guess::Inputs(u) => {
                let mut w = vec![0.0; l.n];
                for (k, u) in u.iter().enumerate() {
                    w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(u);
                }
                self.simulate_from(&w, input)
            }
            Guess::Point(point) => self.anchored(point.clone(), input),
        }
    }

    /// The warm start: the previous plan (shifted by one stage unless `same_sample`), or the
    /// input held at `u_prev` with its simulated states before the first call.
    pub(super) fn start_point(&self, input: &StageInput, same_sample: bool) -> Vec<f64> {
        let l = self.layout;
        let n = self.ocp.horizon;
        let mut w = vec![0.0; l.n];
        match &self.w {
            Some(prev) if same_sample => self.anchored(prev.clone(), input),
            Some(prev) => {
                for k in 0..n {
                    let src = (k + 1).min(n - 1);
                    w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(&prev[l.iu(src)..l.iu(src) + l.nu]);
                    w[l.ix(k)..l.ix(k) + l.nx]
                        .copy_from_slice(&prev[l.ix(k + 1)..l.ix(k + 1) + l.nx]);
                }
                let mut xn = vec![0.0; l.nx];
                self.ocp.dynamics.step(
                    &prev[l.ix(n)..l.ix(n) + l.nx],
                    &prev[l.iu(n - 1)..l.iu(n - 1) + l.nu],
                    &input.params[n],
                    &mut xn,
                );
                if xn.iter().all(|v| v.is_finite()) {
                    w[l.ix(n)..l.ix(n) + l.nx].copy_from_slice(&xn);
                } else {
                    w[l.ix(n)..l.ix(n) + l.nx].copy_from_slice(&prev[l.ix(n)..l.ix(n) + l.nx]);
                }
                self.anchored(w, input)
            }
            None => {
                for k in 0..n {
                    w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(&input.u_prev);
                }
                self.simulate_from(&w, input)
            }
        }
    }

    /// A primal point made a start of this call: the measured stage-0 state, the inputs
    /// clamped into the call's bounds, the slacks fitted to the soft bounds.
    pub(super) fn anchored(&self, mut w: Vec<f64>, input: &StageInput) -> Vec<f64> {
        w[..self.layout.nx].copy_from_slice(&input.x0);
        self.clamp_inputs(&mut w, input);
        self.fit_slacks(&mut w, input);
        w
    }

    pub(super) fn shifted_multipliers(&self) -> Vec<f64> {
        let nx = self.layout.nx;
        let n = self.ocp.horizon;
        let mut lam = vec![0.0; n * nx];
        for k in 0..n {
            let src = (k + 1).min(n - 1);
            lam[k * nx..(k + 1) * nx].copy_from_slice(&self.lam[src * nx..(src + 1) * nx]);
        }
        lam
    }

    /// Clamps inputs into bounds, simulates the states from `x_hat`, and sets the slacks.
    pub(super) fn simulate_from(&self, w: &[f64], input: &StageInput) -> Vec<f64> {
        let l = self.layout;
        let mut w = w.to_vec();
        self.clamp_inputs(&mut w, input);
        w[..l.nx].copy_from_slice(&input.x0);
        let mut xn = vec![0.0; l.nx];
        for k in 0..self.ocp.horizon {
            self.ocp.dynamics.step(
                &w[l.ix(k)..l.ix(k) + l.nx],
                &w[l.iu(k)..l.iu(k) + l.nu],
                &input.params[k],
                &mut xn,
            );
            if xn.iter().any(|v| !v.is_finite()) {
                // Keep the previous state: the solve will report the non-finite model.
                let prev = w[l.ix(k)..l.ix(k) + l.nx].to_vec();
                w[l.ix(k + 1)..l.ix(k + 1) + l.nx].copy_from_slice(&prev);
            } else {
                w[l.ix(k + 1)..l.ix(k + 1) + l.nx].copy_from_slice(&xn);
            }
        }
        self.fit_slacks(&mut w, input);
        w
    }

    pub(super) fn clamp_inputs(&self, w: &mut [f64], input: &StageInput) {
        let l = self.layout;
        for k in 0..self.ocp.horizon {
            let (lo, hi) = (input.u_lo(&self.ocp, k), input.u_hi(&self.ocp, k));
            for i in 0..l.nu {
                let v = &mut w[l.iu(k) + i];
                *v = v.clamp(lo[i], hi[i]);
            }
        }
    }

    pub(super) fn fit_slacks(&self, w: &mut [f64], input: &StageInput) {
        let l = self.layout;
        for k in 1..=self.ocp.horizon {
            for (j, b) in self.ocp.constraints.state_bounds.iter().enumerate() {
                let (lo, hi) = input.x_bound(&self.ocp, k, j);
                let x = w[l.ix(k) + b.index];
                w[l.is(k) + j] = (lo - x).max(x - hi).max(0.0);
            }
        }
    }
}
