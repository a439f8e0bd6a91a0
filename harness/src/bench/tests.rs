//! Checks of the instances against the controllers they come from.

use plant_model::index::x::C_SOC;
use plant_model::{Plant, NU, NX};
use scenario::Scenario;
use schedule::{plan_day, ScheduleSettings};

use super::instances::{
    fast_instances, on_ocp, slow_instance, upper_instance, BenchInstance, Layers, Nlp,
};
use super::ours::{median, percentile};
use super::*;

#[test]
fn percentiles_are_nearest_rank() {
    let v: Vec<f64> = (1..=20).map(f64::from).rev().collect();
    assert_eq!(median(&v), 10.5);
    assert_eq!(percentile(&v, 0.95), 19.0);
    assert_eq!(percentile(&v, 1.0), 20.0);
    assert_eq!(percentile(&[3.0], 0.95), 3.0);
}

#[test]
fn fast_instances_follow_the_decomposition() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let scenario = Scenario::default_day().unwrap();
    let real = scenario.realize(CASE1_CAPACITY).unwrap();
    let inst = fast_instances(&plant, &op, &scenario, &real, 43_200.0, None).unwrap();
    let n: Vec<usize> = inst.iter().map(BenchInstance::horizon).collect();
    assert_eq!(n, [10, 12, 10]);
    // Table 3: fast subsystem 1 is the fuel cell and the battery (x1..x5, x16, x18; u1, u7).
    let Nlp::Fast(ocp) = &inst[0].nlp else {
        panic!("not a fast agent");
    };
    assert_eq!(ocp.objective.model.states(), &[0, 1, 2, 3, 4, 15, 17]);
    assert_eq!(ocp.objective.model.inputs(), &[0, 6]);
    for i in &inst {
        on_ocp!(&i.nlp, o => i.input.validate(o).unwrap());
    }
    assert!(peak_rss_mb().is_some_and(|m| m > 1.0));
}

#[test]
fn upper_and_slow_instances_are_the_controllers_problems() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let scenario = Scenario::default_day().unwrap();
    let real = scenario.realize(CASE1_CAPACITY).unwrap();
    let schedule = plan_day(
        &plant,
        &scenario,
        &ScheduleSettings::for_capacity(real.capacity),
    )
    .unwrap();
    let t = 13.5 * 3600.0;
    let band = scenario.comfort.band(t);
    let at = Layers {
        plant: &plant,
        op: &op,
        scenario: &scenario,
        realization: &real,
        schedule: &schedule,
        t,
        horizon: None,
    };
    let up = upper_instance(&at).unwrap();
    let slow = slow_instance(&Layers {
        horizon: Some(3),
        ..at
    })
    .unwrap();
    assert_eq!((up.horizon(), slow.horizon()), (12, 3));
    for inst in [&up, &slow] {
        on_ocp!(&inst.nlp, o => inst.input.validate(o).unwrap());
        // Decisions: the 7 inputs and y_sp within the comfort band.
        let (lo, hi) = (
            inst.input.u_min.as_ref().unwrap(),
            inst.input.u_max.as_ref().unwrap(),
        );
        assert_eq!((lo[0][NU], hi[0][NU]), (band[0], band[1]), "{}", inst.kind);
    }
    let Nlp::Upper(ocp) = &up.nlp else { panic!() };
    assert_eq!((ocp.nx(), ocp.nu()), (NX, NU + 1));
    // The measured state holds the storage at the plan's references.
    assert_eq!(up.input.x0[C_SOC], schedule.soc_ref_at(t));
    let Nlp::Slow(ocp) = &slow.nlp else { panic!() };
    assert_eq!(ocp.dynamics.slow(), &[16, 18, 19, 20, 22]);
    assert_eq!(slow.input.x0[0], up.input.x0[C_SOC]);
    assert_eq!(up.variables(), 13 * NX + 12 * (NU + 1 + ocp_bounds(&up)));
}

fn ocp_bounds(inst: &BenchInstance) -> usize {
    on_ocp!(&inst.nlp, o => o.constraints.state_bounds.len())
}
