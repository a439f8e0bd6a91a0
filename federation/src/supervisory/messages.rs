//! The supervisory baselines' messages, as bytes ([`crate::wire`]):
//!
//! | key | from | to | content |
//! |---|---|---|---|
//! | `ies/<site>/plan` | upper layer | every lower tracker | the upper plan of a 60 s sample (refined at the 5 s instants) and its solve's figures |
//! | `ies/<site>/lower<i>` | lower tracker i > 1 | lower tracker 1 | the tracker's first inputs and its solve's figures |
//!
//! The measurement and the action travel as P1's ([`crate::messages`]): the plant publishes the
//! measurement, lower tracker 1 the action.

use controllers::supervisory::upper::UpperPlan;
use controllers::supervisory::{LowerStep, UpperSolve};
use plant_model::{NU, NX};

use crate::messages::{header, open, Kind};
use crate::wire::{Reader, WireError, Writer};

/// Points of a plan at most (a refined plan of N = 12 at 5 s has 145).
const MAX_POINTS: usize = 1 << 14;

fn put_points<const N: usize>(w: &mut Writer, v: &[[f64; N]]) {
    w.len(v.len());
    for p in v {
        w.f64s(p);
    }
}

fn get_points<const N: usize>(
    r: &mut Reader<'_>,
    what: &'static str,
) -> Result<Vec<[f64; N]>, WireError> {
    let n = r.len(what, MAX_POINTS)?;
    (0..n).map(|_| r.f64_array::<N>(what)).collect()
}

fn invalid(what: &'static str, why: String) -> WireError {
    WireError::Invalid { what, why }
}

/// The upper layer's message at one of its samples t_k.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanMsg {
    /// Sample time, s.
    pub t: f64,
    /// The plan, held until the next upper sample.
    pub plan: UpperPlan,
    /// The solve's figures.
    pub solve: UpperSolve,
}

impl PlanMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Plan, self.t);
        let p = &self.plan;
        w.f64(p.t0);
        w.f64(p.dt);
        put_points(&mut w, &p.x);
        put_points(&mut w, &p.u);
        w.len(p.y_sp.len());
        w.f64s(&p.y_sp);
        put_points(&mut w, &p.fine);
        w.f64(p.fine_dt);
        let s = &self.solve;
        w.f64(s.solve_time);
        w.bool(s.fallback);
        w.u32(s.iterations);
        w.bool(s.converged);
        w.bool(s.refined);
        w.u32(s.qp_fallbacks);
        w.into_bytes()
    }

    /// Parses `bytes`: a plan of `N >= 1` inputs, `N + 1` states and `N` set-points.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, t) = open(bytes, Kind::Plan)?;
        let t0 = r.f64("plan t0")?;
        let dt = r.f64("plan dt")?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(invalid("plan dt", format!("{dt} s is not a positive step")));
        }
        let x = get_points::<NX>(&mut r, "plan x")?;
        let u = get_points::<NU>(&mut r, "plan u")?;
        if u.is_empty() || x.len() != u.len() + 1 {
            return Err(invalid(
                "plan",
                format!(
                    "{} states for {} inputs (N + 1 for N >= 1)",
                    x.len(),
                    u.len()
                ),
            ));
        }
        let n = r.len("plan y_sp", MAX_POINTS)?;
        if n != u.len() {
            return Err(invalid(
                "plan y_sp",
                format!("{n} set-points for {} inputs", u.len()),
            ));
        }
        let y_sp = (0..n)
            .map(|_| r.f64("plan y_sp"))
            .collect::<Result<_, _>>()?;
        let fine = get_points::<NX>(&mut r, "plan fine")?;
        let fine_dt = r.f64("plan fine_dt")?;
        if !(fine_dt > 0.0 && fine_dt.is_finite()) {
            return Err(invalid(
                "plan fine_dt",
                format!("{fine_dt} s is not a positive step"),
            ));
        }
        let solve = UpperSolve {
            solve_time: r.f64("solve time")?,
            fallback: r.bool("fallback")?,
            iterations: r.u32("iterations")?,
            converged: r.bool("converged")?,
            refined: r.bool("refined")?,
            qp_fallbacks: r.u32("QP fallbacks")?,
        };
        r.finish()?;
        Ok(Self {
            t,
            plan: UpperPlan {
                t0,
                dt,
                x,
                u,
                y_sp,
                fine,
                fine_dt,
            },
            solve,
        })
    }
}

/// A lower tracker's message at a sample t_k.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerMsg {
    /// Sample time, s.
    pub t: f64,
    /// Tracker index i (0-based).
    pub tracker: u32,
    /// Its step.
    pub step: LowerStep,
}

impl LowerMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Lower, self.t);
        w.u32(self.tracker);
        w.len(self.step.inputs.len());
        w.f64s(&self.step.inputs);
        w.f64(self.step.solve_time);
        w.bool(self.step.fallback);
        w.u32(self.step.qp_fallbacks);
        w.into_bytes()
    }

    /// Parses `bytes` from tracker `tracker`, which has `inputs` own inputs.
    pub fn decode(bytes: &[u8], tracker: usize, inputs: usize) -> Result<Self, WireError> {
        let (mut r, t) = open(bytes, Kind::Lower)?;
        let from = r.u32("tracker")?;
        if from as usize != tracker {
            return Err(invalid(
                "tracker",
                format!("tracker {from} on tracker {tracker}'s publication"),
            ));
        }
        let n = r.len("inputs", NU)?;
        if n != inputs {
            return Err(invalid(
                "inputs",
                format!("{n} inputs, the tracker has {inputs}"),
            ));
        }
        let inputs = (0..n).map(|_| r.f64("inputs")).collect::<Result<_, _>>()?;
        let step = LowerStep {
            inputs,
            solve_time: r.f64("solve time")?,
            fallback: r.bool("fallback")?,
            qp_fallbacks: r.u32("QP fallbacks")?,
        };
        r.finish()?;
        Ok(Self {
            t,
            tracker: from,
            step,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> UpperPlan {
        let n = 3;
        UpperPlan {
            t0: 46_800.0,
            dt: 60.0,
            x: (0..=n)
                .map(|k| std::array::from_fn(|i| (k * NX + i) as f64 / 7.0))
                .collect(),
            u: (0..n)
                .map(|k| std::array::from_fn(|i| -((k * NU + i) as f64) / 3.0))
                .collect(),
            y_sp: vec![22.1, 22.2, 1.0 / 3.0],
            fine: (0..=n * 12)
                .map(|k| std::array::from_fn(|i| (k + i) as f64 * 1e-13))
                .collect(),
            fine_dt: 5.0,
        }
    }

    #[test]
    fn the_plan_and_a_lower_step_round_trip_bit_for_bit() {
        let msg = PlanMsg {
            t: 46_800.0,
            plan: plan(),
            solve: UpperSolve {
                solve_time: 0.7,
                fallback: false,
                iterations: 17,
                converged: true,
                refined: true,
                qp_fallbacks: 3,
            },
        };
        let back = PlanMsg::decode(&msg.encode()).unwrap();
        assert_eq!(back, msg);
        let bits =
            |v: &[[f64; NX]]| -> Vec<u64> { v.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(bits(&back.plan.fine), bits(&msg.plan.fine));

        let lower = LowerMsg {
            t: 46_805.0,
            tracker: 2,
            step: LowerStep {
                inputs: vec![0.1, 1.0 / 3.0],
                solve_time: 0.01,
                fallback: true,
                qp_fallbacks: 2,
            },
        };
        assert_eq!(LowerMsg::decode(&lower.encode(), 2, 2).unwrap(), lower);
        // Another tracker's publication, or another number of inputs, is refused.
        assert!(LowerMsg::decode(&lower.encode(), 1, 2).is_err());
        assert!(LowerMsg::decode(&lower.encode(), 2, 3).is_err());
    }

    #[test]
    fn a_malformed_plan_is_refused_with_the_field() {
        let mut p = plan();
        p.x.pop();
        let msg = PlanMsg {
            t: 46_800.0,
            plan: p,
            solve: UpperSolve {
                solve_time: 0.0,
                fallback: false,
                iterations: 0,
                converged: false,
                refined: false,
                qp_fallbacks: 0,
            },
        };
        let e = PlanMsg::decode(&msg.encode()).unwrap_err().to_string();
        assert!(e.contains("3 states for 3 inputs"), "{e}");
        assert!(PlanMsg::decode(crate::fault::GARBAGE).is_err());
        let lower = LowerMsg {
            t: 5.0,
            tracker: 0,
            step: LowerStep {
                inputs: vec![],
                solve_time: 0.0,
                fallback: false,
                qp_fallbacks: 0,
            },
        };
        let e = PlanMsg::decode(&lower.encode()).unwrap_err().to_string();
        assert!(e.contains("kind"), "{e}");
    }
}
