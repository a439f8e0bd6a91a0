//! The integrator cannot loop without progress: bad settings are refused before any step, a
//! collapsing step size and an excessive number of steps end the call with a typed error.

use std::time::{Duration, Instant};

use plant_model::integrate::{MAX_STEPS_PER_CALL, MIN_STEP_FLOOR};
use plant_model::{Integrator, ModelError, Plant};

fn setup() -> (Plant, Integrator, plant_model::OperatingPoint) {
    let plant = Plant::default();
    let op = plant.nominal().expect("nominal point");
    let integrator = Integrator::for_plant(&plant, 1e-9).expect("integrator");
    (plant, integrator, op)
}

/// A named edit of the integrator's settings.
type Edit = (&'static str, fn(&mut Integrator));

#[test]
fn settings_that_cannot_progress_are_refused_before_any_step() {
    let (plant, good, op) = setup();
    let edits: [Edit; 7] = [
        ("step hint 0", |i| i.step_hint = 0.0),
        ("step hint 1e-300 with min step 0", |i| {
            i.step_hint = 1e-300;
            i.min_step = 0.0;
        }),
        ("tolerance 0", |i| i.rtol = 0.0),
        ("negative tolerance", |i| i.rtol = -1e-3),
        ("absolute tolerance 0", |i| i.atol[3] = 0.0),
        ("min step above max step", |i| i.min_step = 2.0 * i.max_step),
        ("max step of a year", |i| i.max_step = 3.15e7),
    ];
    for (what, edit) in edits {
        let mut integrator = good.clone();
        edit(&mut integrator);
        let mut x = op.x;
        let started = Instant::now();
        let r = integrator.integrate(&plant, &mut x, &op.u, &op.z, &op.w, 0.0, 5.0);
        assert!(
            matches!(r, Err(ModelError::InvalidArgument(_))),
            "{what}: {r:?}"
        );
        assert!(started.elapsed() < Duration::from_secs(1), "{what}");
        assert_eq!(x, op.x, "{what}: the state must stay where it was");
        assert_eq!(integrator.stats.accepted, 0, "{what}");
    }
    assert!(good.check().is_ok());
}

#[test]
fn a_call_that_needs_too_many_steps_fails_within_a_second() {
    let (plant, mut integrator, op) = setup();
    // Legal but absurd: the smallest allowed steps, so a 1 s interval would need 1e12 of them.
    integrator.min_step = MIN_STEP_FLOOR;
    integrator.max_step = MIN_STEP_FLOOR;
    integrator.step_hint = MIN_STEP_FLOOR;
    let mut x = op.x;
    let started = Instant::now();
    let r = integrator.integrate(&plant, &mut x, &op.u, &op.z, &op.w, 0.0, 1.0);
    assert!(
        matches!(r, Err(ModelError::TooManySteps { limit, .. }) if limit == MAX_STEPS_PER_CALL),
        "{r:?}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(1),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(x, op.x);
}

#[test]
fn a_step_that_no_longer_advances_time_fails() {
    let (plant, mut integrator, op) = setup();
    integrator.min_step = MIN_STEP_FLOOR;
    integrator.step_hint = MIN_STEP_FLOOR;
    integrator.max_step = MIN_STEP_FLOOR;
    let mut x = op.x;
    // At t = 1e6 s a step of 1e-12 s is below the spacing of f64 (about 1.2e-10 s there).
    let r = integrator.integrate(&plant, &mut x, &op.u, &op.z, &op.w, 1e6, 1e6 + 1.0);
    assert!(
        matches!(r, Err(ModelError::StepSizeTooSmall { .. })),
        "{r:?}"
    );
}
