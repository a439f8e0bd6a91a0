//! The horizon of one solve call as the slow EMPC and each fast agent build it: every stage's
//! time, the day-ahead plan's z, the disturbance (measured at stage 0, predicted after) and the
//! predicted regulation factor ([`stages`]); and the call collected stage by stage
//! ([`CallBuilder`]).

use mpc::problem::StageInput;
use plant_model::{NW, NZ};

use crate::closed_loop::Measurement;
use crate::shared::Setup;

/// One stage of a call's horizon.
#[derive(Debug, Clone, Copy)]
pub(super) struct Stage {
    /// Index, 0 at the measurement.
    pub k: usize,
    /// Time, s since 00:00.
    pub t: f64,
    /// The day-ahead plan's integer inputs at `t`.
    pub z: [i32; NZ],
    /// The disturbance: measured at stage 0, the predictor's after.
    pub w: [f64; NW],
    /// The predicted regulation factor at `t`.
    pub xi: f64,
}

/// Stages 0 to `n` of a call at `m` with sample time `dt`.
pub(super) fn stages<'a>(
    setup: &'a Setup,
    m: &'a Measurement,
    n: usize,
    dt: f64,
) -> impl Iterator<Item = Stage> + 'a {
    let now = m.now();
    (0..=n).map(move |k| {
        let t = m.t + k as f64 * dt;
        let w = if k == 0 {
            m.w
        } else {
            setup.predictor.disturbance(&now, t)
        };
        Stage {
            k,
            t,
            z: setup.schedule.z_at(t),
            w,
            xi: setup.predictor.xi(&now, t),
        }
    })
}

/// A solve call collected stage by stage: the parameters of every stage, and for each stage
/// with an input its bounds and whether its rate limit is lifted (z changes from the stage
/// before it).
#[derive(Debug)]
pub(super) struct CallBuilder {
    params: Vec<Vec<f64>>,
    lo: Vec<Vec<f64>>,
    hi: Vec<Vec<f64>>,
    bypass: Vec<bool>,
    z_prev: [i32; NZ],
}

impl CallBuilder {
    /// A call of `n` input stages after inputs applied with `z_prev`.
    pub fn new(n: usize, z_prev: [i32; NZ]) -> Self {
        Self {
            params: Vec::with_capacity(n + 1),
            lo: Vec::with_capacity(n),
            hi: Vec::with_capacity(n),
            bypass: Vec::with_capacity(n),
            z_prev,
        }
    }

    /// The next stage's parameters.
    pub fn params(&mut self, p: Vec<f64>) {
        self.params.push(p);
    }

    /// The next input stage's bounds, under `z`.
    pub fn bounds(&mut self, z: [i32; NZ], lo: Vec<f64>, hi: Vec<f64>) {
        self.lo.push(lo);
        self.hi.push(hi);
        self.bypass.push(z != self.z_prev);
        self.z_prev = z;
    }

    /// The call from the measured (own) state `x0` and the inputs applied before it.
    pub fn finish(self, x0: Vec<f64>, u_prev: Vec<f64>) -> StageInput {
        let mut input = StageInput::new(x0, u_prev, self.params);
        input.u_min = Some(self.lo);
        input.u_max = Some(self.hi);
        input.bypass_rate = self.bypass;
        input
    }
}
