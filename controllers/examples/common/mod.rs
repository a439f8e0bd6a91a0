//! What the examples share: Case 1 of the default day (c = 0.25) and a start of its closed loop.

use controllers::closed_loop::Action;
use controllers::problems::Setup;
use plant_model::{Plant, NX};
use scenario::Scenario;
use schedule::{plan_day, ScheduleSettings};

/// The default day's set-up and a loop of `steps` samples of `step` s from `t0`: the plant at the equilibrium of
/// the day-ahead inputs with the battery's state of charge (and the cold tank's, with
/// `cold_tank_at_plan`) at the plan's reference, and those inputs as the action before `t0`.
pub struct DayStart {
    pub plant: Plant,
    pub setup: Setup,
    pub x0: [f64; NX],
    pub before: Action,
    pub t0: f64,
    pub step: f64,
    pub steps: usize,
}

/// See [`DayStart`]: from `start_h` for `hours`, 5 s samples.
pub fn default_day(
    start_h: f64,
    hours: f64,
    cold_tank_at_plan: bool,
) -> Result<DayStart, Box<dyn std::error::Error>> {
    let step = 5.0;
    let t0 = start_h * 3600.0;
    let steps = (hours * 3600.0 / step).round() as usize;
    let plant = Plant::default();
    let day = Scenario::default_day()?;
    let capacity = 0.25;
    let realization = day.realize(capacity)?;
    let schedule = plan_day(&plant, &day, &ScheduleSettings::for_capacity(capacity))?;
    let setup = Setup::new(plant.clone(), day, realization, schedule)?;
    let mut x = plant.nominal()?.x;
    x[16] = setup.schedule.soc_ref_at(t0);
    if cold_tank_at_plan {
        x[18] = setup.schedule.sot_ref_at(t0);
    }
    let before = Action {
        u: setup.schedule.inputs_at(t0),
        z: setup.schedule.z_at(t0),
    };
    let x0 = plant
        .equilibrium(x, before.u, before.z, setup.realization.disturbance(t0))?
        .x;
    Ok(DayStart {
        plant,
        setup,
        x0,
        before,
        t0,
        step,
        steps,
    })
}
