//! The supervisory MPC baselines P2, P3, P4 of the paper (section 5.1, Figure 9), on the same
//! MPC engine ([`mpc`]) as P1.
//!
//! Two layers:
//!
//! - [`upper`]: a real-time economic MPC over the whole plant, 60 s sampling, N = 12, minimizing
//!   the global objective of eq. (5) with the day-ahead storage references; it plans the
//!   references `x^r`, `u^r` of every subsystem (and the building set-point `y_sp,t`).
//! - [`lower`]: one tracking MPC per subsystem, 5 s sampling, N = 10 or 12, without
//!   communication between them.
//!
//! Which subsystems the lower layer has is data ([`config`]): (a) P2 the decomposition's slow
//! and fast subsystems, (b) P3 one per operating unit, (c) P4 electricity and cooling.
//!
//! [`Supervisory`] is the [`Controller`]: at every call (the master's 5 s step) each lower MPC
//! solves once; the upper layer re-plans when its 60 s sample has elapsed. The applied input is
//! the union of the lower MPCs' first inputs, the modes come from the day-ahead schedule.

pub mod config;
pub mod lower;
mod step_data;
mod steps;
pub mod upper;

pub use step_data::{LowerStep, UpperSolve};

#[cfg(test)]
mod tests;

use std::sync::Arc;

use plant_model::{Integrator, ModelError, Plant};
use scenario::{Predictor, Scenario};

use crate::closed_loop::{Action, ControlError, Controller, Decision, Measurement};
use crate::shared::settings_check::{check_fields, multiple_of, sqp_settings};
use crate::shared::{input_bounds, whole_plant_sqp_settings, Problem, SettingsError, Setup};
use mpc::{
    Convexity, HessianOptions, Mode, NextCall, ProblemError, QpPath, Rk4, SolveReport, Sqp,
    SqpSettings, StageInput,
};
use schedule::Schedule;

use config::{ConfigError, Configuration, SubsystemSpec};
use lower::{LowerOcp, LowerSettings, TrackingObjective};
use upper::{UpperModel, UpperObjective, UpperPlan, UpperSettings, UpperStage};

/// Why a supervisory controller could not be built or could not act.
#[derive(Debug, thiserror::Error)]
pub enum SupervisoryError {
    /// The subsystem configuration is wrong.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A problem description or solve input is malformed (a bug, not a failed solve).
    #[error("MPC problem: {0}")]
    Problem(#[from] ProblemError),
    /// The plant's nominal point could not be computed.
    #[error("plant model: {0}")]
    Model(#[from] ModelError),
    /// Not a supervisory problem.
    #[error("{0} is not a supervisory problem (P2, P3, P4)")]
    NotSupervisory(Problem),
    /// A setting outside its range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
}

/// Iteration limit of the upper layer's SQP: a safety net, not a truncation (converged solves
/// from the shifted plan take tens of iterations); a solve that reaches it is reported
/// (`upper converged` 0).
pub const UPPER_SQP_MAX_ITER: usize = 200;

/// Stationarity and complementarity tolerance of the upper layer's KKT test
/// ([`SqpSettings::tol_stationarity`]), the order of its step tolerance.
pub const UPPER_KKT_TOL: f64 = 1e-6;

/// Relative tolerance of the integration of the upper plan's own prediction at the lower
/// layer's instants ([`upper::UpperPlan::refine`]).
const REFINE_RTOL: f64 = 1e-6;

/// The upper layer's Hessian regularization per squared typical magnitude: far below the
/// objective's own curvature (the pull toward the day-ahead inputs weighs 1e-3), and enough to
/// keep the condensed path's warm starts short (the 13:30 call's QPs: 159 working-set changes
/// warm, 762 cold; at 1e-8, 2171 warm, 839 cold).
pub const UPPER_REGULARIZATION: f64 = 1e-6;

/// The curvature per squared typical magnitude on the upper layer's inputs on their bounds
/// once a condensed QP of a solve was not convex without it
/// ([`mpc::HessianOptions::bound_curvature`]). The afternoon's condensed QPs are not convex
/// with the economic terms' curvature as it is, and at their solutions that curvature is
/// negative only along inputs held at their bounds (calls of a 24 h P2 at 13:00 to 16:20: 11
/// or 12 negative eigenvalues of the condensed Hessian over all inputs, none on the null
/// space of the active rows). Those calls went on without the curvature: 23, 64, 200 and 114
/// SQP iterations at 13:00, 13:30, 15:10 and 16:20; with it 10, 7, 83 and 6, the same costs
/// to 1e-10 but at 13:30, where the two end at different local minima (2e-5 apart). The 24 h
/// P2 through ies.fmu: upper SQP iterations mean 25.3 to 13.7, median 7 to 6, solves at the
/// 200 limit 41 to 11 (15:00-16:00: mean 131 to 53), user CPU 474 to 265 s, E_p within 5e-4
/// (P3: limit 40 to 18, 523 to 291 s; P4: 86 to 17, 693 to 399 s).
pub const UPPER_BOUND_CURVATURE: f64 = 1.0;

/// The first proximal curvature per squared typical magnitude of an upper-layer QP still not
/// convex with the bound curvature ([`mpc::HessianOptions::proximal_curvature`]): the 15:25
/// call of a 24 h P2, 200 SQP iterations without the curvature (at the limit), 114 with it.
pub const UPPER_PROXIMAL_CURVATURE: f64 = 1e-2;

/// The upper layer's SQP: converged at every 60 s sample from the shifted plan; the KKT test at
/// the step test's 1e-6 (P2 15:00-15:30: KPIs equal to 1e-8 relative to the step test alone);
/// the Hessian's regularization per squared typical magnitude ([`UPPER_REGULARIZATION`],
/// [`mpc::HessianOptions::scaled_regularization`]): 1e-8 per unit squared weighs 900 per
/// squared magnitude on the heat contents, a proximal term that held the night's solves at a
/// linear rate (P2 00:10-00:30: 29 iterations median, 5 with it); the exact curvature of the
/// economic terms as it is ([`Convexity::Condensed`]): without it the steps overshoot and the
/// active set toggles between iterations, clipped per stage the saddles of the grid power (a
/// voltage times a current, a compressor's speed times its condensing temperature) get
/// curvature they do not have and the steps crawl (the calls of a 24 h P2 at 09:10 and 00:08:
/// 81 and 107 iterations without, 200 and 200 clipped, 8 and 14 as it is, the same cost to
/// 2e-12). From about 11:50 to 16:50 the condensed QP is not convex with it (the electric
/// chiller runs): it is built again with curvature on the inputs on their bounds
/// ([`UPPER_BOUND_CURVATURE`]), then with a proximal curvature ([`UPPER_PROXIMAL_CURVATURE`]),
/// and only then without the curvature.
pub fn upper_sqp_settings() -> SqpSettings {
    let base = whole_plant_sqp_settings(UPPER_SQP_MAX_ITER, QpPath::Condensed);
    SqpSettings {
        tol_stationarity: UPPER_KKT_TOL,
        tol_complementarity: UPPER_KKT_TOL,
        hessian: HessianOptions {
            scaled_regularization: true,
            regularization: UPPER_REGULARIZATION,
            economic_exact: true,
            convexity: Convexity::Condensed,
            bound_curvature: UPPER_BOUND_CURVATURE,
            proximal_curvature: UPPER_PROXIMAL_CURVATURE,
            ..base.hessian
        },
        ..base
    }
}

/// Settings of both layers.
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorySettings {
    /// Upper layer.
    pub upper: UpperSettings,
    /// SQP of the upper layer.
    pub upper_sqp: SqpSettings,
    /// Lower layer.
    pub lower: LowerSettings,
    /// SQP of the lower MPCs.
    pub lower_sqp: SqpSettings,
}

impl Default for SupervisorySettings {
    fn default() -> Self {
        Self {
            upper: UpperSettings::default(),
            upper_sqp: upper_sqp_settings(),
            lower: LowerSettings::default(),
            // Tracking problems are nearly quadratic: a few Gauss-Newton steps converge. The
            // tolerances are in typical magnitudes (a step below 1e-4 of each variable's size).
            lower_sqp: SqpSettings {
                mode: Mode::Converged,
                max_iter: 4,
                tol_step: 1e-4,
                tol_feas: 1e-4,
                qp_tol: mpc::CONTROLLER_QP_TOL,
                qp_path: QpPath::Condensed,
                ..SqpSettings::default()
            },
        }
    }
}

impl SupervisorySettings {
    /// These settings with every MPC of both layers (the upper layer and the lower trackers)
    /// on `qp_path`.
    pub fn on_qp_path(mut self, qp_path: QpPath) -> Self {
        self.upper_sqp.qp_path = qp_path;
        self.lower_sqp.qp_path = qp_path;
        self
    }

    /// Checks both layers' ranges: sample times positive and the upper one a whole multiple of
    /// the lower one, the horizon and the substep factors at least 1, the weights finite and not
    /// negative, the rate fractions in `(0, 1]`, and both SQPs' settings
    /// ([`SqpSettings::validate`]). [`Supervisory::new`] builds only from settings that pass.
    ///
    /// # Errors
    /// The first setting outside its range, named inside its layer (`upper.dt`,
    /// `upper_sqp.hessian.regularization`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        let (u, l) = (&self.upper, &self.lower);
        let upper = || {
            check_fields!(u;
                positive: [dt],
                at_least_one: [horizon, substep_factor],
                non_negative: [alpha_1, alpha_2, alpha_3, w_storage, r_day_ahead],
                fraction: [rate_fraction],
            )
        };
        let lower = || {
            check_fields!(l;
                positive: [dt],
                fraction: [rate_fraction],
                at_least_one: [substep_factor],
            )
        };
        upper().map_err(|e| e.within("upper"))?;
        lower().map_err(|e| e.within("lower"))?;
        sqp_settings(&self.upper_sqp).map_err(|e| e.within("upper_sqp"))?;
        sqp_settings(&self.lower_sqp).map_err(|e| e.within("lower_sqp"))?;
        multiple_of("dt", u.dt, l.dt).map_err(|e| e.within("upper"))
    }
}

/// The configuration of a supervisory problem: P2 from the decomposition of `setup`, P3 and P4
/// from [`config::CONFIG_TOML`].
pub fn configuration(problem: Problem, setup: &Setup) -> Result<Configuration, SupervisoryError> {
    match problem {
        Problem::P2 => Ok(config::from_decomposition("P2", &setup.decomposition)?),
        Problem::P3 | Problem::P4 => Ok(config::from_toml(config::CONFIG_TOML, problem.name())?),
        Problem::P1 | Problem::P1Paper => Err(SupervisoryError::NotSupervisory(problem)),
    }
}

struct LowerAgent {
    spec: SubsystemSpec,
    sqp: Sqp<Rk4<crate::prediction::PlantSubsystem>, TrackingObjective>,
    track_name: String,
    time_name: String,
    fallback_name: String,
}

/// The two-layer supervisory MPC of one configuration.
pub struct Supervisory {
    name: String,
    plant: Plant,
    scenario: Arc<Scenario>,
    predictor: Arc<Predictor>,
    schedule: Arc<Schedule>,
    settings: SupervisorySettings,
    magnitudes: Vec<f64>,
    upper: Sqp<Rk4<UpperModel>, UpperObjective>,
    lowers: Vec<LowerAgent>,
    /// Integrates the upper plan's own prediction at the lower layer's instants.
    integrator: Integrator,
    plan: Option<UpperPlan>,
    last: Option<Action>,
}

impl std::fmt::Debug for Supervisory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Supervisory")
            .field("name", &self.name)
            .field("subsystems", &self.lowers.len())
            .finish_non_exhaustive()
    }
}

impl Supervisory {
    /// The controller of `problem` (P2, P3 or P4) on `setup` with the default settings.
    pub fn for_problem(problem: Problem, setup: &Setup) -> Result<Self, SupervisoryError> {
        let config = configuration(problem, setup)?;
        Self::new(&config, setup, SupervisorySettings::default())
    }

    /// The controller of any checked configuration.
    pub fn new(
        config: &Configuration,
        setup: &Setup,
        settings: SupervisorySettings,
    ) -> Result<Self, SupervisoryError> {
        settings.validate()?;
        let plant = setup.plant.clone();
        let op = plant.nominal()?;
        let upper_ocp = upper::upper_ocp(&plant, &op, &settings.upper)?;
        let upper = Sqp::new(upper_ocp, settings.upper_sqp).map_err(ProblemError::from)?;
        let lowers = config
            .subsystems
            .iter()
            .map(|spec| {
                let ocp: LowerOcp = lower::lower_ocp(&plant, &op, spec, &settings.lower)?;
                Ok(LowerAgent {
                    spec: spec.clone(),
                    sqp: Sqp::new(ocp, settings.lower_sqp).map_err(ProblemError::from)?,
                    track_name: format!("track_err {}", spec.name),
                    time_name: format!("lower {}", spec.name),
                    fallback_name: format!("fallback {}", spec.name),
                })
            })
            .collect::<Result<Vec<_>, SupervisoryError>>()?;
        Ok(Self {
            name: config.name.clone(),
            integrator: Integrator::for_plant(&plant, REFINE_RTOL)?,
            magnitudes: plant.typical_magnitudes(&op),
            plant,
            scenario: setup.scenario.clone(),
            predictor: setup.predictor.clone(),
            schedule: setup.schedule.clone(),
            settings,
            upper,
            lowers,
            plan: None,
            last: None,
        })
    }

    /// The lower layer's subsystems.
    pub fn subsystems(&self) -> impl Iterator<Item = &SubsystemSpec> {
        self.lowers.iter().map(|a| &a.spec)
    }

    /// RK4 substeps per sample of the upper layer and of each lower MPC.
    pub fn substeps(&self) -> (usize, Vec<usize>) {
        (
            self.upper.ocp().dynamics.substeps(),
            self.lowers
                .iter()
                .map(|a| a.sqp.ocp().dynamics.substeps())
                .collect(),
        )
    }

    fn fail_at(&self, step: &str, e: ProblemError) -> ControlError {
        ControlError::step(self.name.clone(), step, e)
    }

    fn fail(&self, e: impl std::fmt::Display) -> ControlError {
        ControlError::Failed {
            controller: self.name.clone(),
            message: e.to_string(),
        }
    }

    /// The input assumed applied before the first call: the day-ahead plan's, within the
    /// bounds of the current modes.
    fn before(&self, t: f64) -> Action {
        let z = self.schedule.z_at(t);
        let b = input_bounds(&z);
        let u = self.schedule.inputs_at(t);
        Action {
            u: std::array::from_fn(|i| u[i].clamp(b[i][0], b[i][1])),
            z,
        }
    }

    /// The stages and the solve call of the upper layer at `m`, `prev` applied before.
    fn upper_call(
        &self,
        m: &Measurement,
        prev: &Action,
        first: bool,
    ) -> Result<(Vec<UpperStage>, StageInput), ControlError> {
        let dt = self.settings.upper.dt;
        let n = self.upper.ocp().horizon;
        let now = m.now();
        let stages: Vec<UpperStage> = (0..=n)
            .map(|k| {
                let t = m.t + k as f64 * dt;
                UpperStage::new(
                    &self.scenario,
                    &self.schedule,
                    t,
                    self.predictor.disturbance(&now, t),
                    self.predictor.xi(&now, t),
                )
            })
            .collect();
        let input = upper::upper_input(
            self.upper.ocp().dynamics.model(),
            &stages,
            &m.x,
            &prev.u,
            (!first).then_some(prev.z),
        )
        .map_err(|e| self.fail_at("upper-layer input", e))?;
        Ok((stages, input))
    }

    /// The upper layer's solver (its problem and settings).
    pub fn upper_solver(&self) -> &Sqp<Rk4<UpperModel>, UpperObjective> {
        &self.upper
    }

    /// The upper layer's solve call at `m` as the next [`Controller::act`] would make it (if the
    /// layer is due then), with the solver's warm start, without solving: one call of a closed
    /// loop, for handing to another solver (`ies bench`).
    pub fn next_upper_call(&self, m: &Measurement) -> Result<NextCall, ControlError> {
        let first = self.last.is_none();
        let prev = self.last.unwrap_or_else(|| self.before(m.t));
        let (_, input) = self.upper_call(m, &prev, first)?;
        let warm_start = self
            .upper
            .warm_start(&input)
            .map_err(|e| self.fail_at("upper-layer warm start", e))?;
        Ok(NextCall { input, warm_start })
    }

    /// The upper layer's solve at `m` and its plan, refined at the lower instants (`false`
    /// when the refinement failed and the plan is read linearly between its points).
    fn solve_upper(
        &mut self,
        m: &Measurement,
        prev: &Action,
        first: bool,
    ) -> Result<(SolveReport, bool), ControlError> {
        let dt = self.settings.upper.dt;
        let (stages, input) = self.upper_call(m, prev, first)?;
        let report = self
            .upper
            .solve(&input)
            .map_err(|e| self.fail_at("upper-layer solve", e))?;
        let mut plan = upper::to_plan(m.t, dt, &report.plan.x, &report.plan.u);
        // As for the applied inputs: the references are exactly within z_r u_min..z_r u_max.
        for (u, s) in plan.u.iter_mut().zip(&stages) {
            let b = input_bounds(&s.z);
            for (v, b) in u.iter_mut().zip(b) {
                *v = v.clamp(b[0], b[1]);
            }
        }
        // A plan the plant model refuses to integrate (a state outside its domain) keeps the
        // linear interpolation between its points; the step reports it.
        let refined = plan
            .refine(
                &self.plant,
                &mut self.integrator,
                &stages,
                self.settings.lower.dt,
            )
            .is_ok();
        if !refined {
            plan.fine.clear();
        }
        self.plan = Some(plan);
        Ok((report, refined))
    }
}

impl Controller for Supervisory {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        // The public steps in turn (the federation runs them in separate processes).
        let upper = if self.upper_due(m.t) {
            Some(self.upper_sample(m)?)
        } else {
            None
        };
        let lowers = (0..self.lowers.len())
            .map(|i| self.lower_sample(i, m))
            .collect::<Result<Vec<_>, _>>()?;
        self.finish_sample(m, upper, &lowers)
    }
}

/// The controller of `problem` with every MPC on `qp_path` (`None`: the default settings'
/// path, condensed), for [`crate::problems::build_on`].
pub fn build(
    problem: Problem,
    setup: &Setup,
    qp_path: Option<QpPath>,
) -> Result<Box<dyn Controller>, ControlError> {
    let defaults = SupervisorySettings::default();
    let settings = match qp_path {
        Some(p) => defaults.on_qp_path(p),
        None => defaults,
    };
    configuration(problem, setup)
        .and_then(|config| Supervisory::new(&config, setup, settings))
        .map(|c| Box::new(c) as Box<dyn Controller>)
        .map_err(|e| ControlError::step(problem.name(), "construction", e))
}
