//! The supervisory baselines P2 to P4 as federates: the upper layer and each lower tracker in
//! its own process, each running its part of a sample with the same code as the in-process
//! controller (the public steps of [`Supervisory`]), at the slots of [`Clock`] with one round:
//!
//! ```text
//!  k h            plant: publishes the measurement (and the action applied before)
//!  k h + 1 delta  upper layer (only at its samples, every 60 s: multi-rate): solves, publishes
//!                 its plan refined at the 5 s instants (`ies/<site>/plan`)
//!  k h + 2 delta  lower tracker i: takes the plan when one was due, solves its subsystem;
//!                 trackers 2.. publish their inputs (`ies/<site>/lower<i>`)
//!  k h + 3 delta  lower tracker 1: gathers the trackers' inputs, publishes the action and the
//!                 sample's decision (`ies/<site>/action`)
//!  k h + 4 delta  plant: reads the action, steps the FMU to (k+1) h
//! ```
//!
//! The trackers do not communicate with each other (section 5.1): the only exchange between
//! them is the first tracker gathering their inputs into the plant's action, which the
//! in-process controller does in the same call. A missing or malformed message, or a HELICS
//! timeout, is an error that is reported to the whole federation and ends it.

pub mod messages;

use controllers::closed_loop::Measurement;
use controllers::supervisory::{LowerStep, Supervisory, UpperSolve};

use crate::agent_io::{
    garbage, measurement, need, of_sample, protocol, send_action, slow_rate_loop, wire,
    AgentSummary, FederateError, Run, SlowRateAgent,
};
use crate::clock::Clock;
use crate::fault::GARBAGE;
use crate::helics::{Federate, InputId};
use crate::role::Role;

use messages::{LowerMsg, PlanMsg};

/// The upper layer's federate: at each of its samples, the measurement, the solve and the
/// plan to the trackers.
pub fn upper_loop(
    fed: &mut Federate,
    sup: &mut Supervisory,
    clock: &Clock,
    run: &Run,
) -> Result<AgentSummary, FederateError> {
    let agent = SlowRateAgent {
        controller: sup,
        due: Supervisory::upper_due,
        record_applied: Supervisory::record_applied,
        sample: plan_message,
    };
    slow_rate_loop(fed, agent, clock, run, "plan")
}

/// The upper layer's solve at its sample `t`, as the message of the plan to the trackers.
fn plan_message(
    sup: &mut Supervisory,
    fed: &Federate,
    m: &Measurement,
    t: f64,
) -> Result<Vec<u8>, FederateError> {
    let solve = sup.upper_sample(m)?;
    let plan = sup
        .plan()
        .cloned()
        .ok_or_else(|| protocol(fed, format!("no upper plan after the solve at t = {t} s")))?;
    Ok(PlanMsg { t, plan, solve }.encode())
}

/// The upper plan of sample `t` when one is due (held for the tracker's solve), with its
/// solve's figures.
fn plan_of(
    fed: &mut Federate,
    sup: &mut Supervisory,
    input: InputId,
    t: f64,
) -> Result<Option<UpperSolve>, FederateError> {
    if !sup.upper_due(t) {
        return Ok(None);
    }
    let bytes = need(fed, input, "upper plan", t)?;
    let msg = PlanMsg::decode(&bytes).map_err(wire(fed, "upper plan", t))?;
    of_sample(fed, "upper plan", msg.t, t)?;
    sup.hold_plan(msg.plan);
    Ok(Some(msg.solve))
}

/// Lower tracker `i`'s federate: at every sample, the measurement, the plan when one is due and
/// the tracker's solve; tracker 1 (`i = 0`) then gathers every tracker's inputs into the action.
pub fn lower_loop(
    fed: &mut Federate,
    sup: &mut Supervisory,
    clock: &Clock,
    run: &Run,
    i: usize,
) -> Result<AgentSummary, FederateError> {
    let n = sup.lower_names().len();
    if i >= n {
        return Err(protocol(
            fed,
            format!(
                "{} has {n} lower trackers, not {}",
                run.problem.name(),
                i + 1
            ),
        ));
    }
    let meas = fed.subscribe(&run.site.key("measurement"))?;
    let plan_in = fed.subscribe(&run.site.key("plan"))?;
    // Tracker 1 hears every other tracker; the others publish to it.
    let mut others = Vec::new();
    let mut mine = None;
    let mut action_out = None;
    if i == 0 {
        for l in 1..n {
            let inputs = sup.lower_inputs(l).unwrap_or(0);
            others.push((
                l,
                inputs,
                fed.subscribe(&run.site.key(&Role::Lower(l).to_string()))?,
            ));
        }
        action_out = Some(fed.publish(&run.site.key("action"))?);
    } else {
        mine = Some(fed.publish(&run.site.key(&Role::Lower(i).to_string()))?);
    }
    fed.enter_executing()?;
    let mut summary = AgentSummary::default();
    for k in 0..clock.samples {
        let t = clock.time(k);
        if let Some(f) = &run.fault {
            f.commit_fatal(t - clock.t0, clock.step);
        }
        fed.request_time(clock.round(k, 0))?;
        let msg = measurement(fed, meas, t)?;
        let m: Measurement = msg.m;
        if let Some(a) = &msg.applied {
            sup.record_applied(a);
        }
        let upper = plan_of(fed, sup, plan_in, t)?;
        let step = sup.lower_sample(i, &m)?;
        summary.rounds += 1;
        if let Some(out) = action_out {
            fed.request_time(clock.round(k, 1))?;
            let mut steps: Vec<LowerStep> = Vec::with_capacity(n);
            steps.push(step);
            for &(l, inputs, input) in &others {
                let what = format!("step of {}", Role::Lower(l));
                let bytes = need(fed, input, &what, t)?;
                let msg = LowerMsg::decode(&bytes, l, inputs).map_err(wire(fed, &what, t))?;
                of_sample(fed, &what, msg.t, t)?;
                steps.push(msg.step);
            }
            let (action, decision) = sup.finish_sample(&m, upper, &steps)?;
            send_action(fed, out, t, action, decision)?;
        } else if let Some(out) = mine {
            let bytes = if garbage(run, clock, t) {
                GARBAGE.to_vec()
            } else {
                LowerMsg {
                    t,
                    tracker: i as u32,
                    step,
                }
                .encode()
            };
            fed.send(out, &bytes)?;
        }
        summary.samples += 1;
    }
    Ok(summary)
}
