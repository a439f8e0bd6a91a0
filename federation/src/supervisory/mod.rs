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
//! in-process controller does in the same call. A plan or a tracker's step missing in its slot
//! is late: a counted fallback ([`crate::late`]); a malformed message, a missing measurement, a
//! sender taken as gone, or a HELICS timeout is an error that is reported to the whole
//! federation and ends it.

pub mod messages;

use controllers::closed_loop::Measurement;
use controllers::shared::input_bounds;
use controllers::supervisory::{LowerStep, Supervisory, UpperSolve};
use schedule::Schedule;

use crate::agent_io::{
    garbage, measurement, protocol, send_action, slow_rate_loop, wire, AgentSummary, FederateError,
    Run, SlowRateAgent,
};
use crate::agent_io::{late, late_slot};
use crate::clock::Clock;
use crate::fault::GARBAGE;
use crate::helics::{Federate, InputId};
use crate::late::SlowRateInput;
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
/// solve's figures; when it came late, the plan held so far stays (read at `t`: the shifted
/// previous plan) and the figures are a fallback's ([`crate::late`]). The third value tells
/// whether it was late.
fn plan_of(
    fed: &mut Federate,
    sup: &mut Supervisory,
    input: &mut SlowRateInput<PlanMsg>,
    t: f64,
) -> Result<(Option<UpperSolve>, bool), FederateError> {
    if let Some(msg) = input.overdue(fed, t)? {
        // Late, not lost: held from now on, as the upper layer holds it.
        sup.hold_plan(msg.plan);
    }
    if !sup.upper_due(t) {
        return Ok((None, false));
    }
    if let Some(msg) = input.due(fed, t)? {
        sup.hold_plan(msg.plan);
        return Ok((Some(msg.solve), false));
    }
    if sup.plan().is_none() {
        return Err(protocol(
            fed,
            format!("no upper plan for t = {t} s in its slot, and none held to fall back on"),
        ));
    }
    let fallback = UpperSolve {
        solve_time: 0.0,
        fallback: true,
        iterations: 0,
        converged: false,
        refined: true,
        qp_fallbacks: 0,
    };
    Ok((Some(fallback), true))
}

/// The other trackers as the first one hears them: each one's subscription, input count, the
/// plant inputs it sets, its last step's inputs and the samples in a row it has been silent.
struct Tracker {
    index: usize,
    inputs: usize,
    input: InputId,
    plant_inputs: Vec<usize>,
    last: Option<Vec<f64>>,
    silent: u32,
}

/// Tracker `tr`'s step of sample `t`; when it is late, its last step's inputs within the
/// bounds of the modes at `t`, a counted fallback (the second value is true).
fn step_of(
    fed: &mut Federate,
    tr: &mut Tracker,
    schedule: &Schedule,
    t: f64,
) -> Result<(LowerStep, bool), FederateError> {
    let role = Role::Lower(tr.index);
    let what = format!("step of {role}");
    let mut heard = false;
    if let Some(bytes) = fed.receive(tr.input)? {
        let msg = LowerMsg::decode(&bytes, tr.index, tr.inputs).map_err(wire(fed, &what, t))?;
        heard = true;
        tr.silent = 0;
        if msg.t == t {
            tr.last = Some(msg.step.inputs.clone());
            return Ok((msg.step, false));
        }
        if msg.t > t {
            return Err(protocol(
                fed,
                format!("the {what} of t = {} s came at t = {t} s", msg.t),
            ));
        }
        // A step of an earlier sample, sent late: a sign of life, not this sample's step.
    }
    if !heard {
        tr.silent += 1;
        if tr.silent >= 2 {
            return Err(protocol(
                fed,
                format!(
                    "no step from {role} at two samples in a row, the last at t = {t} s (it died or left the federation)"
                ),
            ));
        }
    }
    let Some(last) = &tr.last else {
        return Err(protocol(
            fed,
            format!("no {what} for t = {t} s in its slot, and none before to fall back on"),
        ));
    };
    let bounds = input_bounds(&schedule.z_at(t));
    let inputs = tr
        .plant_inputs
        .iter()
        .zip(last)
        .map(|(&i, &v)| v.clamp(bounds[i][0], bounds[i][1]))
        .collect();
    Ok((
        LowerStep {
            inputs,
            solve_time: 0.0,
            fallback: true,
            qp_fallbacks: 0,
        },
        true,
    ))
}

/// Lower tracker `i`'s federate: at every sample, the measurement, the plan when one is due and
/// the tracker's solve; tracker 1 (`i = 0`) then gathers every tracker's inputs into the action.
pub fn lower_loop(
    fed: &mut Federate,
    sup: &mut Supervisory,
    schedule: &Schedule,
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
    let mut plan_in = SlowRateInput::new(
        fed.subscribe(&run.site.key("plan"))?,
        "upper plan",
        PlanMsg::decode,
        |m| m.t,
    );
    // Tracker 1 hears every other tracker; the others publish to it.
    let mut others = Vec::new();
    let mut mine = None;
    let mut action_out = None;
    if i == 0 {
        let specs: Vec<Vec<usize>> = sup.subsystems().map(|s| s.inputs.clone()).collect();
        for (l, plant_inputs) in specs.into_iter().enumerate().skip(1) {
            others.push(Tracker {
                index: l,
                inputs: plant_inputs.len(),
                input: fed.subscribe(&run.site.key(&Role::Lower(l).to_string()))?,
                plant_inputs,
                last: None,
                silent: 0,
            });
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
        let (upper, upper_late) = plan_of(fed, sup, &mut plan_in, t)?;
        summary.late += u64::from(upper_late);
        let step = sup.lower_sample(i, &m)?;
        summary.rounds += 1;
        if let Some(out) = action_out {
            fed.request_time(clock.round(k, 1))?;
            let mut steps: Vec<LowerStep> = Vec::with_capacity(n);
            steps.push(step);
            for tr in &mut others {
                let (step, was_late) = step_of(fed, tr, schedule, t)?;
                summary.late += u64::from(was_late);
                steps.push(step);
            }
            let (action, decision) = sup.finish_sample(&m, upper, &steps)?;
            send_action(fed, out, t, action, decision)?;
        } else if let Some(out) = mine {
            if late(run, clock, t) {
                fed.request_time(late_slot(clock, k))?;
            }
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
