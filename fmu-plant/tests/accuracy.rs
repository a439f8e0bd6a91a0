//! `fmi2DoStep` accuracy across the plant's stiffness ratio (time constants 0.8 s to 18000 s):
//! one hour at 5 s communication steps with time-varying inputs and z switching at
//! communication points, against a reference of much tighter tolerance (rtol 1e-12, the same
//! zero-order-hold inputs read back from the FMU).
#![allow(unsafe_code)]

mod common;

use common::{vr, Fmu, Instance, OK};
use plant_model::{Integrator, Plant, NX};

#[test]
fn one_hour_at_5_s_steps_matches_a_tight_reference_to_1e_6() {
    let fmu = Fmu::load();
    let inst = Instance::cs(&fmu);
    inst.initialize(Some(3600.0));
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let typical = plant.typical_magnitudes(&op);
    let mut reference = Integrator::for_plant(&plant, 1e-12).unwrap();
    let mut x_ref = op.x;
    let h = 5.0;
    let u_vrs: Vec<u32> = (0..7).collect();
    let w_vrs: Vec<u32> = (7..11).collect();
    let mut worst: (f64, usize, f64) = (0.0, 0, 0.0);
    for k in 0..720u32 {
        let t = f64::from(k) * h;
        // Time-varying inputs: every u and w moves; z_st switches from discharging to charging
        // at 1800 s and the electric chiller goes off (with its inputs) from 2400 s to 3000 s.
        let s = |period: f64, phase: f64| (2.0 * std::f64::consts::PI * t / period + phase).sin();
        let ec_on = !(2400.0..3000.0).contains(&t);
        let mut u: Vec<f64> = (0..7)
            .map(|i| op.u[i] * (1.0 + 0.04 * s(900.0, i as f64)))
            .collect();
        u[5] = 0.3 + 0.2 * s(1200.0, 0.0);
        u[6] = 20.0 * s(1800.0, 1.0);
        if !ec_on {
            u[3] = 0.0;
            u[4] = 0.0;
        }
        let w: Vec<f64> = (0..4)
            .map(|i| op.w[i] * (1.0 + 0.03 * s(3600.0, i as f64)))
            .collect();
        let z = [1, 1, i32::from(ec_on), i32::from(t < 1800.0)];
        assert_eq!(inst.set(&u_vrs, &u), OK, "{}", inst.log.dump());
        assert_eq!(inst.set(&w_vrs, &w), OK);
        assert_eq!(inst.set_int(&[11, 12, 13, 14], &z), OK);
        // The reference integrates the inputs as the FMU holds them.
        let u_held: [f64; 7] = inst.get(&u_vrs).1.try_into().unwrap();
        let w_held: [f64; 4] = inst.get(&w_vrs).1.try_into().unwrap();
        assert_eq!(inst.step(t, h), OK, "{}", inst.log.dump());
        reference
            .integrate(&plant, &mut x_ref, &u_held, &z, &w_held, t, t + h)
            .unwrap();
        let x = inst.get(&vr::states()).1;
        for i in 0..NX {
            let err = (x[i] - x_ref[i]).abs() / x_ref[i].abs().max(typical[i]);
            if err > worst.0 {
                worst = (err, i, t + h);
            }
        }
    }
    eprintln!(
        "worst state-wise relative error {:.3e} in {} at t = {} s",
        worst.0,
        plant_model::variables::STATES[worst.1].name,
        worst.2
    );
    assert!(
        worst.0 < 1e-6,
        "relative error {:e} in state {} at t = {}",
        worst.0,
        worst.1,
        worst.2
    );
    // The run really exercised the slow and the switched dynamics.
    let x = inst.get(&vr::states()).1;
    assert!((x[18] - op.x[18]).abs() > 1e-3, "C_sot moved: {}", x[18]);
    assert!((x[16] - op.x[16]).abs() > 1e-4, "C_soc moved: {}", x[16]);
}
