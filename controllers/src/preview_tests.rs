//! The controllers' forecasts never read the realized future: two realizations that agree up
//! to `t` and differ after it give the same action at `t` under [`Preview::Forecast`], and
//! (so that the check can fail) different actions under [`Preview::Perfect`].

use plant_model::Plant;
use scenario::{Curve, Preview, Realization, Scenario, MINUTES};

use crate::closed_loop::Measurement;
use crate::problems::{build, Problem, Setup};
use schedule::{plan_day, ScheduleSettings};

/// `r` with every curve changed from minute `from` on (w by +5 %, xi mirrored).
fn changed_after(r: &Realization, from: usize) -> Realization {
    let change = |c: &Curve, f: &dyn Fn(f64) -> f64| {
        let v = c
            .values()
            .iter()
            .enumerate()
            .map(|(m, &x)| if m >= from { f(x) } else { x })
            .collect();
        Curve::per_minute(v).unwrap()
    };
    let more = |x: f64| 1.05 * x;
    Realization {
        t_a: change(&r.t_a, &more),
        s_ra: change(&r.s_ra, &more),
        p_d: change(&r.p_d, &more),
        q_o: change(&r.q_o, &more),
        xi: change(&r.xi, &|x: f64| -x),
        ..r.clone()
    }
}

#[test]
fn the_action_at_t_does_not_depend_on_the_realization_after_t() {
    let plant = Plant::default();
    let day = Scenario::default_day().unwrap();
    let schedule = plan_day(&plant, &day, &ScheduleSettings::for_capacity(0.25)).unwrap();
    let a = day.realize(0.25).unwrap();
    // t in minute 14:05; the second realization differs from 14:06 on.
    let minute = 14 * 60 + 5;
    let t = 60.0 * minute as f64 + 30.0;
    let b = changed_after(&a, minute + 1);
    assert_eq!(b.p_d.values().len(), MINUTES);
    assert_eq!(a.disturbance(t), b.disturbance(t));
    assert_ne!(a.disturbance(t + 60.0), b.disturbance(t + 60.0));

    let u = schedule.inputs_at(t);
    let z = schedule.z_at(t);
    let mut x0 = plant.nominal().unwrap().x;
    x0[16] = schedule.soc_ref_at(t);
    x0[18] = schedule.sot_ref_at(t);
    let x = plant.equilibrium(x0, u, z, a.disturbance(t)).unwrap().x;
    let y = plant.outputs(&x, &u, &z, &a.disturbance(t)).unwrap();
    let m = Measurement {
        t,
        x,
        y,
        w: a.disturbance(t),
        xi: a.xi(t),
    };
    let base = Setup::new(plant.clone(), day, a.clone(), schedule).unwrap();
    let act = |problem: Problem, realization: &Realization, preview: Preview| {
        let setup = Setup {
            realization: std::sync::Arc::new(realization.clone()),
            ..base.clone()
        }
        .with_preview(preview);
        let mut c = build(problem, &setup).unwrap();
        c.act(&m).unwrap().0
    };
    for problem in [Problem::P1, Problem::P2] {
        assert_eq!(
            act(problem, &a, Preview::Forecast),
            act(problem, &b, Preview::Forecast),
            "{problem} with forecasts"
        );
        assert_ne!(
            act(problem, &a, Preview::Perfect),
            act(problem, &b, Preview::Perfect),
            "{problem} with perfect preview sees the changed future"
        );
    }
}
