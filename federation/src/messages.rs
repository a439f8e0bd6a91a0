//! The federation's messages, one per publication, as bytes ([`crate::wire`]):
//!
//! | key | from | to | content |
//! |---|---|---|---|
//! | `ies/<site>/measurement` | plant | every agent | the measurement at t_k and the action applied before it |
//! | `ies/<site>/slow` | slow EMPC | fast agents | the slow decision at a slow sample and its solve's figures |
//! | `ies/<site>/fast<j>` | fast agent j | the other agents | agent j's trajectory after round c |
//! | `ies/<site>/action` | first fast agent | plant | the sample's action and [`Decision`] |
//!
//! Every message starts with a magic, its kind and its sample time t_k (s since 00:00), so that
//! a message of another kind, sample or round is told apart from the expected one.

use controllers::closed_loop::{Action, Decision, Measurement};
use controllers::dempc::{AgentRound, AgentShape, SlowDecision, SlowSolve};
use mpc::Plan;
use plant_model::{NU, NW, NX, NY, NZ};

use crate::wire::{Reader, WireError, Writer};

const MAGIC: &[u8; 4] = b"IESF";

/// The kinds of message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Plant to agents.
    Measurement = 1,
    /// Slow EMPC to fast agents.
    Slow = 2,
    /// Fast agent to fast agents.
    Round = 3,
    /// Fast agents to plant.
    Action = 4,
    /// Site plant to aggregator: the site's offered regulation capacity.
    Offer = 5,
    /// Aggregator to site plant: the site's share of the grid instruction.
    Split = 6,
    /// Site plant to aggregator: the site's run, at its end.
    Report = 7,
    /// Supervisory upper layer to the lower trackers: the plan of a 60 s sample.
    Plan = 8,
    /// Supervisory lower tracker to the first one: its step.
    Lower = 9,
}

pub(crate) fn header(kind: Kind, t: f64) -> Writer {
    let mut w = Writer::default();
    w.bytes(MAGIC);
    w.bytes(&[kind as u8]);
    w.f64(t);
    w
}

/// Reads a message's header: its kind must be `kind`; returns the reader after it and t_k.
pub(crate) fn open(bytes: &[u8], kind: Kind) -> Result<(Reader<'_>, f64), WireError> {
    let mut r = Reader::new(bytes);
    let magic = r.take("magic", 4)?;
    if magic != MAGIC {
        return Err(WireError::Invalid {
            what: "magic",
            why: format!("{magic:02x?} is not an IES federation message"),
        });
    }
    let k = r.take("kind", 1)?[0];
    if k != kind as u8 {
        return Err(WireError::Invalid {
            what: "kind",
            why: format!("message kind {k}, expected {kind:?} ({})", kind as u8),
        });
    }
    let t = r.f64("time")?;
    if !t.is_finite() {
        return Err(WireError::Invalid {
            what: "time",
            why: format!("{t}"),
        });
    }
    Ok((r, t))
}

fn put_action(w: &mut Writer, a: &Action) {
    w.f64s(&a.u);
    for &z in &a.z {
        w.i32(z);
    }
}

fn get_action(r: &mut Reader<'_>) -> Result<Action, WireError> {
    let u = r.f64_array::<NU>("u")?;
    let mut z = [0; NZ];
    for v in &mut z {
        *v = r.i32("z")?;
        if !matches!(*v, 0 | 1) {
            return Err(WireError::Invalid {
                what: "z",
                why: format!("mode {v} is not 0 or 1"),
            });
        }
    }
    Ok(Action { u, z })
}

/// The plant's message at t_k.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementMsg {
    /// What the plant measured.
    pub m: Measurement,
    /// The action applied over the interval before t_k (none at the first point).
    pub applied: Option<Action>,
}

impl MeasurementMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Measurement, self.m.t);
        w.f64s(&self.m.x);
        w.f64s(&self.m.y);
        w.f64s(&self.m.w);
        w.f64(self.m.xi);
        w.bool(self.applied.is_some());
        if let Some(a) = &self.applied {
            put_action(&mut w, a);
        }
        w.into_bytes()
    }

    /// Parses `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, t) = open(bytes, Kind::Measurement)?;
        let m = Measurement {
            t,
            x: r.f64_array::<NX>("x")?,
            y: r.f64_array::<NY>("y")?,
            w: r.f64_array::<NW>("w")?,
            xi: r.f64("xi")?,
        };
        let applied = if r.bool("applied")? {
            Some(get_action(&mut r)?)
        } else {
            None
        };
        r.finish()?;
        Ok(Self { m, applied })
    }
}

/// The slow EMPC's message at a slow sample t_k.
#[derive(Debug, Clone, PartialEq)]
pub struct SlowMsg {
    /// Sample time, s.
    pub t: f64,
    /// The decision held until the next slow sample.
    pub decision: SlowDecision,
    /// The solve's figures.
    pub solve: SlowSolve,
}

impl SlowMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Slow, self.t);
        let d = &self.decision;
        w.f64s(&d.u);
        w.f64s(&d.x);
        w.f64(d.y_sp);
        w.f64(d.p_sl);
        w.f64(self.solve.solve_time);
        w.bool(self.solve.fallback);
        w.f64(self.solve.cost);
        w.u32(self.solve.qp_fallbacks);
        w.into_bytes()
    }

    /// Parses `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, t) = open(bytes, Kind::Slow)?;
        let decision = SlowDecision {
            u: r.f64_array::<NU>("u")?,
            x: r.f64_array::<NX>("x")?,
            y_sp: r.f64("y_sp")?,
            p_sl: r.f64("p_sl")?,
        };
        let solve = SlowSolve {
            solve_time: r.f64("solve time")?,
            fallback: r.bool("fallback")?,
            cost: r.f64("cost")?,
            qp_fallbacks: r.u32("QP fallbacks")?,
        };
        r.finish()?;
        Ok(Self { t, decision, solve })
    }
}

/// A fast agent's message after round `round` of the sample at t_k.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundMsg {
    /// Sample time, s.
    pub t: f64,
    /// Round c (0-based).
    pub round: u32,
    /// Agent index j.
    pub agent: u32,
    /// The round's outcome.
    pub result: AgentRound,
}

impl RoundMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Round, self.t);
        w.u32(self.round);
        w.u32(self.agent);
        let p = &self.result.plan;
        w.rows(&p.x);
        w.rows(&p.u);
        w.rows(&p.slack);
        w.f64(p.cost);
        w.f64(p.defect);
        w.f64(self.result.cost);
        w.bool(self.result.settled);
        w.f64(self.result.solve_time);
        w.bool(self.result.fallback);
        w.u32(self.result.qp_fallbacks);
        w.into_bytes()
    }

    /// Parses `bytes` from agent `agent` of `shape`.
    pub fn decode(bytes: &[u8], agent: usize, shape: AgentShape) -> Result<Self, WireError> {
        let (mut r, t) = open(bytes, Kind::Round)?;
        let round = r.u32("round")?;
        let from = r.u32("agent")?;
        if from as usize != agent {
            return Err(WireError::Invalid {
                what: "agent",
                why: format!("agent {from} on agent {agent}'s publication"),
            });
        }
        let plan = Plan {
            x: r.rows("plan x", shape.horizon + 1, shape.states)?,
            u: r.rows("plan u", shape.horizon, shape.inputs)?,
            slack: r.any_rows("plan slack", shape.horizon + 1)?,
            cost: r.f64("plan cost")?,
            defect: r.f64("plan defect")?,
        };
        let result = AgentRound {
            plan,
            cost: r.f64("cost")?,
            settled: r.bool("settled")?,
            solve_time: r.f64("solve time")?,
            fallback: r.bool("fallback")?,
            qp_fallbacks: r.u32("QP fallbacks")?,
        };
        r.finish()?;
        Ok(Self {
            t,
            round,
            agent: from,
            result,
        })
    }
}

/// The action for the interval from t_k, and the sample's decision.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionMsg {
    /// Sample time, s.
    pub t: f64,
    /// The action.
    pub action: Action,
    /// What the controller reports for the sample.
    pub decision: Decision,
}

const MAX_NAMED: usize = 64;
const MAX_NAME: usize = 128;

fn put_named(w: &mut Writer, v: &[(String, f64)]) {
    w.len(v.len());
    for (name, x) in v {
        w.str(name);
        w.f64(*x);
    }
}

fn get_named(r: &mut Reader<'_>, what: &'static str) -> Result<Vec<(String, f64)>, WireError> {
    let n = r.len(what, MAX_NAMED)?;
    (0..n)
        .map(|_| Ok((r.str(what, MAX_NAME)?, r.f64(what)?)))
        .collect()
}

impl ActionMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Action, self.t);
        put_action(&mut w, &self.action);
        let d = &self.decision;
        w.u32(d.iterations);
        put_named(&mut w, &d.solve_times);
        w.u32(d.fallbacks);
        put_named(&mut w, &d.metrics);
        w.into_bytes()
    }

    /// Parses `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, t) = open(bytes, Kind::Action)?;
        let action = get_action(&mut r)?;
        let decision = Decision {
            iterations: r.u32("iterations")?,
            solve_times: get_named(&mut r, "solve times")?,
            fallbacks: r.u32("fallbacks")?,
            metrics: get_named(&mut r, "metrics")?,
        };
        r.finish()?;
        Ok(Self {
            t,
            action,
            decision,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(shape: AgentShape) -> Plan {
        Plan {
            x: (0..=shape.horizon)
                .map(|k| {
                    (0..shape.states)
                        .map(|s| k as f64 + s as f64 / 7.0)
                        .collect()
                })
                .collect(),
            u: (0..shape.horizon)
                .map(|k| {
                    (0..shape.inputs)
                        .map(|s| -(k as f64) / 3.0 - s as f64)
                        .collect()
                })
                .collect(),
            slack: Vec::new(),
            cost: 1.0 / 3.0,
            defect: 1e-17,
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn every_message_round_trips_bit_for_bit() {
        let m = Measurement {
            t: 47_000.0,
            x: std::array::from_fn(|i| (i as f64).sqrt() / 3.0),
            y: [123.456_789, 22.1],
            w: [30.0, 0.7, 211.0, 55.5],
            xi: -0.123_456_789,
        };
        let a = Action {
            u: std::array::from_fn(|i| 0.1 * i as f64 + 1e-13),
            z: [1, 0, 1, 1],
        };
        let msg = MeasurementMsg {
            m,
            applied: Some(a),
        };
        let back = MeasurementMsg::decode(&msg.encode()).unwrap();
        assert_eq!(back, msg);
        assert_eq!(bits(&back.m.x), bits(&m.x));
        let first = MeasurementMsg { m, applied: None };
        assert_eq!(MeasurementMsg::decode(&first.encode()).unwrap(), first);

        let slow = SlowMsg {
            t: 47_000.0,
            decision: SlowDecision {
                u: a.u,
                x: m.x,
                y_sp: 22.5,
                p_sl: 180.25,
            },
            solve: SlowSolve {
                solve_time: 0.25,
                fallback: true,
                cost: -3.5,
                qp_fallbacks: 2,
            },
        };
        assert_eq!(SlowMsg::decode(&slow.encode()).unwrap(), slow);

        let shape = AgentShape {
            horizon: 10,
            states: 7,
            inputs: 2,
        };
        let round = RoundMsg {
            t: 47_000.0,
            round: 3,
            agent: 1,
            result: AgentRound {
                plan: plan(shape),
                cost: f64::NAN,
                settled: false,
                solve_time: 0.004,
                fallback: false,
                qp_fallbacks: 1,
            },
        };
        let back = RoundMsg::decode(&round.encode(), 1, shape).unwrap();
        assert_eq!(back.result.plan, round.result.plan);
        assert_eq!(back.result.qp_fallbacks, 1);
        assert!(back.result.cost.is_nan());
        // The wrong agent's publication, or another shape, is refused.
        assert!(RoundMsg::decode(&round.encode(), 2, shape).is_err());
        let other = AgentShape {
            horizon: 12,
            ..shape
        };
        assert!(RoundMsg::decode(&round.encode(), 1, other).is_err());

        let action = ActionMsg {
            t: 47_000.0,
            action: a,
            decision: Decision {
                iterations: 4,
                solve_times: vec![("slow".into(), 0.3), ("fast1".into(), 0.01)],
                fallbacks: 1,
                metrics: vec![("y_sp degC".into(), 22.5)],
            },
        };
        assert_eq!(ActionMsg::decode(&action.encode()).unwrap(), action);
    }

    #[test]
    fn garbage_and_the_wrong_kind_are_errors() {
        assert!(MeasurementMsg::decode(crate::fault::GARBAGE).is_err());
        assert!(MeasurementMsg::decode(&[]).is_err());
        let a = ActionMsg {
            t: 5.0,
            action: Action {
                u: [0.0; NU],
                z: [0; NZ],
            },
            decision: Decision::default(),
        };
        let bytes = a.encode();
        let err = MeasurementMsg::decode(&bytes).unwrap_err();
        assert!(err.to_string().contains("kind"), "{err}");
        let mut bad_mode = bytes.clone();
        // The first z after the header (4 + 1 + 8) and u (7 * 8).
        bad_mode[13 + 56] = 2;
        assert!(ActionMsg::decode(&bad_mode).is_err());
        let mut longer = bytes;
        longer.push(0);
        assert!(matches!(
            ActionMsg::decode(&longer),
            Err(WireError::Trailing(1))
        ));
    }
}
