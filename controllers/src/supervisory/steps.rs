//! The supervisory controller's public steps, so that its two layers can run in one process
//! ([`Controller::act`](crate::closed_loop::Controller::act) calls them in turn) or in many
//! (the federation: the upper layer and each lower tracker a federate of its own):
//!
//! 1. [`Supervisory::upper_sample`] (when [`Supervisory::upper_due`]): the upper layer's solve at
//!    the measurement, its plan refined at the lower instants and held; its figures in an
//!    [`UpperSolve`]. A process that does not solve the upper layer takes the plan with
//!    [`Supervisory::hold_plan`].
//! 2. [`Supervisory::lower_sample`] for each subsystem `i`: that tracker's solve at the
//!    measurement and the held plan; its own inputs in a [`LowerStep`]. The trackers do not
//!    communicate: each reads only the measurement and the plan.
//! 3. [`Supervisory::finish_sample`]: the union of the trackers' inputs, the modes of the
//!    schedule and the sample's [`Decision`] (metrics in the order of the in-process call).
//!
//! What was applied before (the rate limits' `u_prev`) is what the last
//! [`Supervisory::finish_sample`] returned, or what [`Supervisory::record_applied`] was given
//! by a process that does not finish samples itself.

use plant_model::NU;

use super::{lower, Supervisory};
use crate::closed_loop::{
    Action, ControlError, Decision, Measurement, QP_FALLBACKS_METRIC, UPPER_AGENT,
    UPPER_CONVERGED_METRIC, UPPER_ITERATIONS_METRIC, UPPER_PLAN_METRIC,
};
use crate::shared::input_bounds;
use mpc::{QpPath, SolveStatus};

/// A count as the steps' data carry it (saturating).
fn count(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

use super::step_data::{LowerStep, UpperSolve};
use super::upper::UpperPlan;

impl Supervisory {
    /// Whether the upper layer re-plans at `t`: no plan yet, or its 60 s sample has elapsed.
    pub fn upper_due(&self, t: f64) -> bool {
        match &self.plan {
            None => true,
            Some(p) => t >= p.t0 + p.dt - 1e-6,
        }
    }

    /// The upper layer's step at `m`: solves, holds the refined plan ([`Supervisory::plan`])
    /// and returns the solve's figures. The caller asks [`Supervisory::upper_due`] first.
    pub fn upper_sample(&mut self, m: &Measurement) -> Result<UpperSolve, ControlError> {
        let first = self.last.is_none();
        let prev = self.last.unwrap_or_else(|| self.before(m.t));
        let (report, refined) = self.solve_upper(m, &prev, first)?;
        Ok(UpperSolve {
            solve_time: report.stats.total_time,
            fallback: report.is_fallback(),
            iterations: count(report.stats.sqp_iterations),
            converged: report.status == SolveStatus::Converged,
            refined,
            qp_fallbacks: count(report.stats.qp_fallbacks),
        })
    }

    /// The upper plan held now.
    pub fn plan(&self) -> Option<&UpperPlan> {
        self.plan.as_ref()
    }

    /// Holds `plan`, the upper layer's plan solved in another process.
    pub fn hold_plan(&mut self, plan: UpperPlan) {
        self.plan = Some(plan);
    }

    /// The action applied over the last interval (`u_prev` of the next solves), for a process
    /// that does not finish samples itself (it takes it from the plant).
    pub fn record_applied(&mut self, action: &Action) {
        self.last = Some(*action);
    }

    /// Names of the lower layer's subsystems, in the configuration's order.
    pub fn lower_names(&self) -> Vec<String> {
        self.lowers.iter().map(|a| a.spec.name.clone()).collect()
    }

    /// Own inputs of lower tracker `i` (the length of its [`LowerStep::inputs`]).
    pub fn lower_inputs(&self, i: usize) -> Option<usize> {
        self.lowers.get(i).map(|a| a.spec.inputs.len())
    }

    /// Lower tracker `i`'s step at `m` on the held plan.
    pub fn lower_sample(&mut self, i: usize, m: &Measurement) -> Result<LowerStep, ControlError> {
        let n = self.lowers.len();
        let first = self.last.is_none();
        let prev = self.last.unwrap_or_else(|| self.before(m.t));
        let plan = self
            .plan
            .as_ref()
            .ok_or_else(|| self.fail("no upper plan"))?;
        let z = self.schedule.z_at(m.t);
        let bounds = input_bounds(&z);
        let (schedule, predictor, now) = (&self.schedule, &self.predictor, m.now());
        let z_at = |t: f64| schedule.z_at(t);
        let w_at = |t: f64| predictor.disturbance(&now, t);
        let Some(agent) = self.lowers.get_mut(i) else {
            return Err(ControlError::Failed {
                controller: self.name.clone(),
                message: format!("lower tracker {i} of {n}"),
            });
        };
        let input = lower::lower_input(
            agent.sqp.ocp(),
            plan,
            m.t,
            &m.x,
            &prev.u,
            (!first).then_some(prev.z),
            &z_at,
            &w_at,
        )
        .map_err(|e| ControlError::step(self.name.clone(), "lower-layer input", e))?;
        let report = agent
            .sqp
            .solve(&input)
            .map_err(|e| ControlError::step(self.name.clone(), "lower-layer solve", e))?;
        // The interior-point QP meets its bounds to its tolerance only: clamp into
        // z_r u_min..z_r u_max so that an off unit gets exactly 0 and no flow is negative.
        let inputs = agent
            .spec
            .inputs
            .iter()
            .zip(report.u0())
            .map(|(&i, &v)| v.clamp(bounds[i][0], bounds[i][1]))
            .collect();
        Ok(LowerStep {
            inputs,
            solve_time: report.stats.total_time,
            fallback: report.is_fallback(),
            qp_fallbacks: count(report.stats.qp_fallbacks),
        })
    }

    /// The sample's action and decision from the upper layer's solve at this sample (`None`
    /// when it was not due) and every lower tracker's step, in the configuration's order.
    pub fn finish_sample(
        &mut self,
        m: &Measurement,
        upper: Option<UpperSolve>,
        lowers: &[LowerStep],
    ) -> Result<(Action, Decision), ControlError> {
        if lowers.len() != self.lowers.len()
            || lowers
                .iter()
                .zip(&self.lowers)
                .any(|(s, a)| s.inputs.len() != a.spec.inputs.len())
        {
            return Err(self.fail(format!(
                "{} lower steps for {} trackers, or a step of another subsystem",
                lowers.len(),
                self.lowers.len()
            )));
        }
        let plan = self
            .plan
            .as_ref()
            .ok_or_else(|| self.fail("no upper plan"))?;
        let mut decision = Decision::default();
        // Per-step metrics with stable names: 0 iterations and no fallback when the upper layer
        // did not run at this call.
        let (mut upper_iterations, mut upper_fallback, mut upper_converged) = (0.0, 0.0, 0.0);
        let mut unrefined = 0.0;
        let mut qp_fallbacks = lowers.iter().map(|s| s.qp_fallbacks).sum::<u32>();
        if let Some(s) = upper {
            qp_fallbacks += s.qp_fallbacks;
            unrefined = f64::from(u8::from(!s.refined));
            decision
                .solve_times
                .push((UPPER_AGENT.into(), s.solve_time));
            decision.fallbacks += u32::from(s.fallback);
            upper_iterations = f64::from(s.iterations);
            upper_fallback = f64::from(u8::from(s.fallback));
            upper_converged = f64::from(u8::from(s.converged));
        }
        decision
            .metrics
            .push((UPPER_ITERATIONS_METRIC.into(), upper_iterations));
        decision
            .metrics
            .push(("fallback upper".into(), upper_fallback));
        decision
            .metrics
            .push((UPPER_CONVERGED_METRIC.into(), upper_converged));
        decision
            .metrics
            .push(("upper plan unrefined".into(), unrefined));
        let z = self.schedule.z_at(m.t);
        let mut u = [0.0; NU];
        for (agent, step) in self.lowers.iter().zip(lowers) {
            decision
                .solve_times
                .push((agent.time_name.clone(), step.solve_time));
            decision.fallbacks += u32::from(step.fallback);
            decision.metrics.push((
                agent.fallback_name.clone(),
                f64::from(u8::from(step.fallback)),
            ));
            for (&i, &v) in agent.spec.inputs.iter().zip(&step.inputs) {
                u[i] = v;
            }
        }
        let (x_ref, u_ref) = (plan.x_at(m.t), plan.u_at(m.t));
        for agent in &self.lowers {
            let e = lower::tracking_error(&agent.spec, &self.magnitudes, &m.x, &u, &x_ref, &u_ref);
            decision.metrics.push((agent.track_name.clone(), e));
        }
        let ev = self.plant.evaluate(&x_ref, &u_ref, &z, &m.w);
        decision.metrics.push((UPPER_PLAN_METRIC.into(), ev.y[0]));
        decision.metrics.push((
            "upper t_br plan degC".into(),
            x_ref[plant_model::index::x::T_BR],
        ));
        decision
            .metrics
            .push(("upper y_sp degC".into(), plan.y_sp_at(m.t)));
        let paths = [&self.settings.upper_sqp, &self.settings.lower_sqp].map(|s| s.qp_path);
        if paths.contains(&QpPath::Condensed) {
            decision
                .metrics
                .push((QP_FALLBACKS_METRIC.into(), f64::from(qp_fallbacks)));
        }
        let action = Action { u, z };
        self.last = Some(action);
        Ok((action, decision))
    }
}
