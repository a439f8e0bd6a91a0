//! The closed-loop master: steps an FMU of the plant through the FMI interface under a
//! [`Controller`], on one realization of a scenario day, and records every communication point.
//!
//! Communication points are t_k = t0 + k h (never accumulated). At each t_k the master reads the
//! measured states and outputs from the FMU, the disturbances and the grid's regulation factor
//! from the scenario, asks the controller for the action, sets inputs and disturbances, and
//! calls `fmi2DoStep(t_k, h)`. The indices of eq. (14) are sampled at t_{k+1}, after the step,
//! against the instruction valid at t_{k+1} (see [`crate::kpi`] for units). A controller call
//! that fails is replaced ([`fallback`]) and counted; [`injected`] fails calls on purpose.

pub mod fallback;
pub mod injected;

use std::ops::ControlFlow;

use controllers::closed_loop::{Action, ControlError, Controller, Decision, Measurement};
use fmi_import::{CommunicationGrid, Fmu, Instance, ModelDescription, VarType};
use plant_model::index::x::{C_SOC, C_SOT, T_BR};
use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, STATES};
use plant_model::{Params, NU, NW, NX, NZ, QUANTITIES};
use scenario::{Realization, Scenario};
use schedule::Schedule;
use serde::Serialize;

use crate::kpi::{FinalKpis, Kpis, Normalization, Sample};
use fallback::Fallbacks;

/// Errors of a closed-loop run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The FMU failed or is not the plant this master expects.
    #[error("FMU: {0}")]
    Fmu(#[from] fmi_import::Error),
    /// The controller failed.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    /// A setting outside its range ([`RunSettings::validate`]).
    #[error("setting {setting} = {value} must be {rule}")]
    Settings {
        /// The setting, as its field is named.
        setting: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must be.
        rule: &'static str,
    },
    /// The run ended before its first communication point was recorded.
    #[error("no communication point ran")]
    NothingRecorded,
    /// The FMU returned a value that is not a finite number.
    #[error("the FMU's {variable} is {value}")]
    NonFinite {
        /// The variable's name.
        variable: &'static str,
        /// Its value.
        value: f64,
    },
}

/// How a run of [`run_with`] ended.
#[derive(Debug)]
pub enum RunEnd {
    /// Every step ran.
    Complete,
    /// The caller stopped it (its progress callback returned `ControlFlow::Break`) after the
    /// step that ended at `time`.
    Stopped {
        /// Last recorded time, s.
        time: f64,
    },
    /// A step failed at `time`: the records before it are kept.
    Failed {
        /// Time of the communication point that failed, s.
        time: f64,
        /// What failed.
        error: RunError,
    },
}

/// The value references of the plant's variables in an FMU, resolved once by name.
#[derive(Debug, Clone)]
pub struct PlantIo {
    u: [u32; NU],
    z: [u32; NZ],
    w: [u32; NW],
    x: [u32; NX],
    p_sl: u32,
    /// Unit quantities the FMU publishes, by name.
    quantities: Vec<(&'static str, u32)>,
}

impl PlantIo {
    /// Resolves every plant variable by its name in `md`; a missing one is an error.
    pub fn resolve(md: &ModelDescription) -> Result<Self, RunError> {
        let real = |name: &str| md.value_reference(name, VarType::Real);
        fn resolve_all<const N: usize>(
            specs: &[plant_model::VarSpec; N],
            lookup: impl Fn(&str) -> Result<u32, fmi_import::Error>,
        ) -> Result<[u32; N], fmi_import::Error> {
            let mut vrs = [0; N];
            for (vr, spec) in vrs.iter_mut().zip(specs) {
                *vr = lookup(spec.name)?;
            }
            Ok(vrs)
        }
        let quantities = QUANTITIES
            .iter()
            .filter_map(|s| real(s.name).ok().map(|vr| (s.name, vr)))
            .collect();
        Ok(Self {
            u: resolve_all(&INPUTS, real)?,
            z: resolve_all(&INTEGER_INPUTS, |n| md.value_reference(n, VarType::Integer))?,
            w: resolve_all(&DISTURBANCES, real)?,
            x: resolve_all(&STATES, real)?,
            p_sl: real("P_sl")?,
            quantities,
        })
    }

    /// Names of the unit quantities recorded, in record order.
    pub fn quantity_names(&self) -> Vec<&'static str> {
        self.quantities.iter().map(|(n, _)| *n).collect()
    }

    /// Reads the states, P_sl and the unit quantities.
    pub fn measure(&self, fmu: &mut Instance) -> Result<([f64; NX], f64, Vec<f64>), RunError> {
        let mut x = [0.0; NX];
        fmu.get_real(&self.x, &mut x)?;
        let mut p_sl = [0.0];
        fmu.get_real(&[self.p_sl], &mut p_sl)?;
        let named = STATES
            .iter()
            .map(|s| s.name)
            .zip(x)
            .chain([("P_sl", p_sl[0])]);
        for (variable, value) in named {
            if !value.is_finite() {
                return Err(RunError::NonFinite { variable, value });
            }
        }
        let vrs: Vec<u32> = self.quantities.iter().map(|(_, vr)| *vr).collect();
        let mut q = vec![0.0; vrs.len()];
        fmu.get_real(&vrs, &mut q)?;
        Ok((x, p_sl[0], q))
    }

    /// Sets the inputs, modes and disturbances.
    pub fn apply(&self, fmu: &mut Instance, a: &Action, w: &[f64; NW]) -> Result<(), RunError> {
        fmu.set_real(&self.u, &a.u)?;
        fmu.set_integer(&self.z, &a.z)?;
        fmu.set_real(&self.w, w)?;
        Ok(())
    }
}

/// Settings of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunSettings {
    /// Start time, s since 00:00.
    pub t0: f64,
    /// Duration, s.
    pub duration: f64,
    /// Communication step h, s.
    pub step: f64,
}

impl RunSettings {
    /// Checks the ranges: the start time finite, the step and the duration finite and above
    /// zero. [`run_with`] runs only with settings that pass.
    ///
    /// # Errors
    /// [`RunError::Settings`] for the first setting outside its range (NaN included).
    pub fn validate(&self) -> Result<(), RunError> {
        let finite = [("t0", self.t0, self.t0.is_finite(), "finite")];
        let positive = [("step", self.step), ("duration", self.duration)]
            .map(|(setting, v)| (setting, v, v.is_finite() && v > 0.0, "finite and above 0 s"));
        match finite
            .into_iter()
            .chain(positive)
            .find(|&(_, _, ok, _)| !ok)
        {
            Some((setting, value, _, rule)) => Err(RunError::Settings {
                setting,
                value,
                rule,
            }),
            None => Ok(()),
        }
    }
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            t0: 0.0,
            duration: scenario::DAY_S,
            step: 5.0,
        }
    }
}

/// One communication point of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// Time, s.
    pub time: f64,
    /// Inputs applied from this point on.
    pub u: [f64; NU],
    /// Modes applied from this point on.
    pub z: [i32; NZ],
    /// Disturbances at this point.
    pub w: [f64; NW],
    /// Measured states.
    pub x: [f64; NX],
    /// Measured P_sl, kW.
    pub p_sl: f64,
    /// Unit quantities, in [`PlantIo::quantity_names`] order.
    pub q: Vec<f64>,
    /// Real-time regulation factor.
    pub xi: f64,
    /// Baseline y_e^b, kW.
    pub baseline_kw: f64,
    /// Instruction (1 + xi) y_e^b, kW.
    pub instruction_kw: f64,
    /// C_soc and C_sot references of the day-ahead plan.
    pub storage_ref: [f64; 2],
    /// Running sums of the indices up to this point.
    pub kpis: Kpis,
    /// What the controller reported at this point.
    pub decision: Decision,
}

/// The outcome of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunOutput {
    /// Controller name.
    pub controller: String,
    /// The records, one per communication point (the last one has no action).
    pub records: Vec<Record>,
    /// The final indices of eq. (14).
    pub kpis: FinalKpis,
    /// Unit quantity names of [`Record::q`].
    pub quantity_names: Vec<&'static str>,
    /// The controller's calls that failed and were replaced ([`fallback`]).
    pub fallbacks: Fallbacks,
}

/// End-of-day value of the energy left in the storages, CAD (the Delta C_es of eq. 14c):
/// the change of stored electricity (battery) and of stored cooling turned into the electricity
/// the electric chiller would need for it at its nominal COP, valued at the day's mean
/// wholesale price.
pub fn storage_correction(
    params: &Params,
    scenario: &Scenario,
    soc: (f64, f64),
    sot: (f64, f64),
) -> f64 {
    let ba = &params.ba;
    let battery_kwh =
        ba.n_sb * ba.n_pb * ba.q_cell * plant_model::units::battery::e_m(0.5) / 1000.0;
    let n = &params.nominal;
    let cooling_kwh = params.st.m_st * plant_model::units::C_W * (n.t_sth - n.t_stc) / 3600.0;
    let cop_nominal = 50.0 / 12.6;
    let mean_p_se = (0..24)
        .map(|h| scenario.prices.p_se(h as f64 * 3600.0 + 1800.0))
        .sum::<f64>()
        / 24.0;
    let kwh_e = (soc.1 - soc.0) * battery_kwh + (sot.1 - sot.0) * cooling_kwh / cop_nominal;
    kwh_e * mean_p_se / 1000.0
}

/// What a closed-loop run plays: the plant's FMU, the scenario's day, one realization of it
/// (the real-time curves) and the day-ahead plan.
#[derive(Debug, Clone, Copy)]
pub struct RunInputs<'a> {
    /// The plant.
    pub fmu: &'a Fmu,
    /// The day: prices, comfort band, forecasts.
    pub scenario: &'a Scenario,
    /// The disturbances and the grid's regulation factor as they happen.
    pub realization: &'a Realization,
    /// The day-ahead plan.
    pub schedule: &'a Schedule,
}

impl<'a> RunInputs<'a> {
    /// The run of `realization` of `scenario` on `fmu` under `schedule`.
    pub fn new(
        fmu: &'a Fmu,
        scenario: &'a Scenario,
        realization: &'a Realization,
        schedule: &'a Schedule,
    ) -> Self {
        Self {
            fmu,
            scenario,
            realization,
            schedule,
        }
    }
}

/// Runs `controller` on the inputs' FMU over their realization of the scenario.
pub fn run(
    inputs: RunInputs<'_>,
    controller: &mut dyn Controller,
    settings: &RunSettings,
    mut progress: impl FnMut(u64, u64, &Kpis),
) -> Result<RunOutput, RunError> {
    let (out, end) = run_with(inputs, controller, settings, None, |k, steps, kpis| {
        progress(k, steps, kpis);
        ControlFlow::Continue(())
    })?;
    match end {
        RunEnd::Failed { error, .. } => Err(error),
        RunEnd::Complete | RunEnd::Stopped { .. } => Ok(out),
    }
}

/// [`run`] that keeps what was computed: after the set-up (errors there are `Err`), a failed
/// step or a `ControlFlow::Break` of `progress` ends the run with the records up to it and the
/// indices over them ([`RunEnd`] says how it ended).
///
/// With `step_limit`, a step of the FMU that has not returned within it ends the run as failed
/// at its time ([`fmi_import::Instance::do_step_within`]: the instance is abandoned, and the
/// program should end as [`fmi_import::abandoned_instances`] says).
pub fn run_with(
    inputs: RunInputs<'_>,
    controller: &mut dyn Controller,
    settings: &RunSettings,
    step_limit: Option<std::time::Duration>,
    mut progress: impl FnMut(u64, u64, &Kpis) -> ControlFlow<()>,
) -> Result<(RunOutput, RunEnd), RunError> {
    settings.validate()?;
    let RunInputs {
        fmu,
        scenario,
        realization,
        schedule,
    } = inputs;
    let io = PlantIo::resolve(fmu.model_description())?;
    let grid = CommunicationGrid::new(settings.t0, settings.step)?;
    let t_end = settings.t0 + settings.duration;
    let steps = grid.steps_until(t_end);
    let mut inst = fmu.instantiate(controller.name(), false)?;
    inst.setup_experiment(None, settings.t0, Some(t_end))?;
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()?;

    let norm = Normalization::default();
    let mut kpis = Kpis::default();
    let mut records = Vec::with_capacity(steps as usize + 1);
    let mut end = RunEnd::Complete;
    let mut fallbacks = Fallbacks::default();
    for k in 0..=steps {
        let t = grid.time(k);
        let mut step = || -> Result<ControlFlow<()>, RunError> {
            let (x, p_sl, q) = io.measure(&mut inst)?;
            let w = realization.disturbance(t);
            let xi = realization.xi(t);
            let baseline = schedule.baseline_at(t);
            let m = Measurement {
                t,
                x,
                y: [p_sl, x[T_BR]],
                w,
                xi,
            };
            if k > 0 {
                let prev_u = records.last().map_or([0.0; NU], |r: &Record| r.u);
                kpis.add(&Sample {
                    dt_s: settings.step,
                    p_sl_kw: p_sl,
                    t_br_degc: x[T_BR],
                    xi,
                    baseline_kw: baseline,
                    comfort_degc: {
                        let [lo, hi] = scenario.comfort.band(t);
                        (lo, hi)
                    },
                    p_d_kw: w[2],
                    fuel_kg_s: prev_u[0] + prev_u[1],
                    p_mg: scenario.prices.p_mg,
                    p_se: scenario.prices.p_se(t),
                    p_cm: scenario.prices.p_cm(t),
                    p_pn: scenario.prices.p_pn(t),
                    p_f: scenario.prices.p_f,
                });
            }
            let (action, decision) = if k < steps {
                let (a, d) = match controller.act(&m) {
                    Ok(answer) => {
                        fallbacks.succeeded();
                        answer
                    }
                    Err(error) => {
                        let last = records.last().map(|r: &Record| Action { u: r.u, z: r.z });
                        let a = fallbacks.replace(t, settings.step, error, last, schedule)?;
                        (a, Decision::default())
                    }
                };
                io.apply(&mut inst, &a, &w)?;
                (a, d)
            } else {
                let last = records.last().map_or(
                    Action {
                        u: [0.0; NU],
                        z: [0; NZ],
                    },
                    |r: &Record| Action { u: r.u, z: r.z },
                );
                (last, Decision::default())
            };
            records.push(Record {
                time: t,
                u: action.u,
                z: action.z,
                w,
                x,
                p_sl,
                q,
                xi,
                baseline_kw: baseline,
                instruction_kw: (1.0 + xi) * baseline,
                storage_ref: [schedule.soc_ref_at(t), schedule.sot_ref_at(t)],
                kpis,
                decision,
            });
            if k < steps {
                let (t, h) = grid.step(k);
                match step_limit {
                    Some(limit) => inst.do_step_within(t, h, limit)?,
                    None => inst.do_step(t, h)?,
                };
            }
            Ok(progress(k, steps, &kpis))
        };
        match step() {
            Ok(ControlFlow::Continue(())) => {}
            Ok(ControlFlow::Break(())) => {
                end = RunEnd::Stopped { time: t };
                break;
            }
            Err(error) => {
                end = RunEnd::Failed { time: t, error };
                break;
            }
        }
    }
    if matches!(end, RunEnd::Complete) {
        inst.terminate()?;
    }
    if records.is_empty() {
        // Failed before the first record: nothing to keep.
        return match end {
            RunEnd::Failed { error, .. } => Err(error),
            _ => Err(RunError::NothingRecorded),
        };
    }
    // x(t0) first, the last measured state last.
    let (first, last) = (records[0].x, records[records.len() - 1].x);
    let params = Params::default();
    let delta = storage_correction(
        &params,
        scenario,
        (first[C_SOC], last[C_SOC]),
        (first[C_SOT], last[C_SOT]),
    );
    let out = RunOutput {
        controller: controller.name().to_string(),
        quantity_names: io.quantity_names(),
        records,
        kpis: kpis.finish(delta, &norm),
        fallbacks,
    };
    Ok((out, end))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_run_settings_are_valid_and_each_bad_one_is_named() {
        assert!(RunSettings::default().validate().is_ok());
        let refused = |change: fn(&mut RunSettings)| {
            let mut s = RunSettings::default();
            change(&mut s);
            match s.validate() {
                Err(RunError::Settings { setting, .. }) => setting,
                other => panic!("{other:?}"),
            }
        };
        assert_eq!(refused(|s| s.t0 = f64::NAN), "t0");
        assert_eq!(refused(|s| s.step = 0.0), "step");
        assert_eq!(refused(|s| s.step = f64::INFINITY), "step");
        assert_eq!(refused(|s| s.duration = -5.0), "duration");
        assert_eq!(refused(|s| s.duration = f64::NAN), "duration");
        let e = RunSettings {
            step: -1.0,
            ..RunSettings::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "setting step = -1 must be finite and above 0 s"
        );
    }
}
