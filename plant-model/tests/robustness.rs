//! Bad input gets a typed error, and the plant stays finite and physical in every mode.

#![allow(clippy::needless_range_loop)] // index loops over several parallel arrays read best
use plant_model::{Integrator, ModelError, OperatingPoint, Plant, NX};

#[test]
fn bad_input_gets_a_typed_error() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let eval = |x: [f64; NX], u, z, w| plant.derivatives(&x, &u, &z, &w);

    let mut u = op.u;
    u[0] = f64::NAN;
    assert!(matches!(
        eval(op.x, u, op.z, op.w),
        Err(ModelError::NonFinite { name: "G_ff", .. })
    ));
    let mut u = op.u;
    u[4] = -0.1;
    assert!(matches!(
        eval(op.x, u, op.z, op.w),
        Err(ModelError::Negative { name: "G_ec", .. })
    ));
    let mut z = op.z;
    z[2] = 2;
    assert!(matches!(
        eval(op.x, op.u, z, op.w),
        Err(ModelError::InvalidMode {
            name: "z_ec",
            value: 2
        })
    ));
    let mut w = op.w;
    w[0] = f64::INFINITY;
    assert!(matches!(
        eval(op.x, op.u, op.z, w),
        Err(ModelError::NonFinite { name: "t_a", .. })
    ));
    let mut w = op.w;
    w[1] = -1.0;
    assert!(matches!(
        eval(op.x, op.u, op.z, w),
        Err(ModelError::Negative { name: "S_ra", .. })
    ));
    let mut x = op.x;
    x[18] = 1.0;
    assert!(matches!(
        eval(x, op.u, op.z, op.w),
        Err(ModelError::OutOfDomain { name: "C_sot", .. })
    ));
    let mut x = op.x;
    x[4] = f64::NAN;
    assert!(matches!(
        eval(x, op.u, op.z, op.w),
        Err(ModelError::NonFinite { name: "p_H2", .. })
    ));
    // The integrator refuses the same input and leaves the state untouched.
    let mut integrator = Integrator::for_plant(&plant, 1e-8).unwrap();
    let mut x = op.x;
    let mut u = op.u;
    u[2] = -1.0;
    assert!(integrator
        .integrate(&plant, &mut x, &u, &op.z, &op.w, 0.0, 5.0)
        .is_err());
    assert_eq!(x, op.x);
    assert!(integrator
        .integrate(&plant, &mut x, &op.u, &op.z, &op.w, 5.0, 0.0)
        .is_err());
}

fn run(plant: &Plant, op: &OperatingPoint, seconds: f64) -> Vec<[f64; NX]> {
    let mut integrator = Integrator::for_plant(plant, 1e-8).unwrap();
    let mut x = op.x;
    let mut out = vec![x];
    let h = 5.0;
    let steps = (seconds / h) as usize;
    for k in 0..steps {
        integrator
            .integrate(
                plant,
                &mut x,
                &op.u,
                &op.z,
                &op.w,
                k as f64 * h,
                (k + 1) as f64 * h,
            )
            .unwrap_or_else(|e| panic!("step {k}: {e}"));
        let ev = plant.evaluate_checked(&x, &op.u, &op.z, &op.w).unwrap();
        assert!(ev.q.values().iter().all(|v| v.is_finite()));
        out.push(x);
    }
    out
}

/// Every mode the spec lists, for one simulated hour (more for the storage guard).
#[test]
fn every_mode_stays_finite_and_physical() {
    let plant = Plant::default();
    let nominal = plant.nominal().unwrap();
    let mode = |f: &dyn Fn(&mut OperatingPoint)| {
        let mut op = nominal.clone();
        f(&mut op);
        op
    };
    let cases: Vec<(&str, OperatingPoint)> = vec![
        (
            "FC off",
            mode(&|op| {
                op.z[0] = 0;
                op.u[0] = 0.0;
            }),
        ),
        (
            "MT+AB off",
            mode(&|op| {
                op.z[1] = 0;
                op.u[1] = 0.0;
                op.u[2] = 0.0;
            }),
        ),
        (
            "EC off",
            mode(&|op| {
                op.z[2] = 0;
                op.u[3] = 0.0;
                op.u[4] = 0.0;
            }),
        ),
        (
            "both chillers off, CS discharging",
            mode(&|op| {
                op.z[1] = 0;
                op.z[2] = 0;
                op.u[1] = 0.0;
                op.u[2] = 0.0;
                op.u[3] = 0.0;
                op.u[4] = 0.0;
                op.z[3] = 1;
                op.u[5] = 1.0;
            }),
        ),
        (
            "CS discharging at full flow",
            mode(&|op| {
                op.z[3] = 1;
                op.u[5] = 1.0;
            }),
        ),
        (
            "CS charging at full flow",
            mode(&|op| {
                op.z[3] = 0;
                op.u[5] = 1.0;
            }),
        ),
        ("battery +40 kW", mode(&|op| op.u[6] = 40.0)),
        ("battery -40 kW", mode(&|op| op.u[6] = -40.0)),
        ("night", mode(&|op| op.w[1] = 0.0)),
    ];
    for (name, op) in &cases {
        let traj = run(&plant, op, 3600.0);
        let last = traj.last().unwrap();
        assert!(
            last.iter().all(|v| v.is_finite()),
            "{name}: non-finite state"
        );
        assert!(
            last[18] > 0.0 && last[18] < 1.0,
            "{name}: C_sot {}",
            last[18]
        );
        // Building temperature stays in a physical range.
        assert!(
            (10.0..45.0).contains(&last[22]),
            "{name}: t_br {}",
            last[22]
        );
    }
    // Spec section 7: CS discharge at 1 kg/s moves C_sot from 0.5 to about 0.3 in an hour, a
    // charge to about 0.7; the battery at +-40 kW moves C_soc by about 0.24.
    let soc = |name: &str, i: usize| {
        let op = &cases.iter().find(|(n, _)| *n == name).unwrap().1;
        run(&plant, op, 3600.0).last().unwrap()[i]
    };
    assert!((soc("CS discharging at full flow", 18) - 0.3).abs() < 0.001);
    assert!((soc("CS charging at full flow", 18) - 0.7).abs() < 0.001);
    assert!((soc("battery +40 kW", 16) - 0.252).abs() < 0.005);
    assert!((soc("battery -40 kW", 16) - 0.736).abs() < 0.005);
}

/// A 4 h discharge would drive C_sot below zero without the plant guard (spec section 7);
/// with it, C_sot stops at the guard and stays inside (0, 1).
#[test]
fn storage_guard_holds_c_sot_inside_the_unit_interval() {
    let plant = Plant::default();
    let mut op = plant.nominal().unwrap();
    op.z[3] = 1;
    op.u[5] = 1.0;
    let traj = run(&plant, &op, 4.0 * 3600.0);
    let min = traj.iter().map(|x| x[18]).fold(1.0, f64::min);
    assert!(min > 0.0 && min <= 0.021, "minimum C_sot {min}");
    let last = traj.last().unwrap()[18];
    assert!((last - min).abs() < 1e-9, "C_sot stays at the guard");
    op.z[3] = 0;
    op.x = *traj.last().unwrap();
    op.x[18] = 0.9;
    let traj = run(&plant, &op, 1.0 * 3600.0);
    let max = traj.iter().map(|x| x[18]).fold(0.0, f64::max);
    assert!((0.979..1.0).contains(&max), "maximum C_sot {max}");
}

/// The adaptive integrator's error against a much tighter reference over one hour of
/// time-varying inputs at 5 s communication steps, with mode switches.
#[test]
fn integrator_error_against_a_tight_reference() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let mut loose = Integrator::for_plant(&plant, 1e-9).unwrap();
    let mut tight = Integrator::for_plant(&plant, 1e-13).unwrap();
    let (mut xa, mut xb) = (op.x, op.x);
    let h = 5.0;
    let mut worst: f64 = 0.0;
    let typical = plant.typical_magnitudes(&op);
    for k in 0..720 {
        let t = k as f64 * h;
        let mut u = op.u;
        u[0] *= 1.0 + 0.15 * (t / 300.0).sin();
        u[1] *= 1.0 + 0.1 * (t / 500.0).cos();
        u[3] *= 1.0 + 0.1 * (t / 200.0).sin();
        u[6] = 30.0 * (t / 900.0).sin();
        let mut z = op.z;
        if k > 360 {
            z[3] = 0;
            u[5] = 0.5;
        }
        loose
            .integrate(&plant, &mut xa, &u, &z, &op.w, t, t + h)
            .unwrap();
        tight
            .integrate(&plant, &mut xb, &u, &z, &op.w, t, t + h)
            .unwrap();
        for i in 0..NX {
            let err = (xa[i] - xb[i]).abs() / xb[i].abs().max(typical[i]);
            worst = worst.max(err);
        }
    }
    assert!(worst < 1e-6, "worst state-wise relative error {worst:e}");
}

/// `evaluate_at` (disturbances as data) gives bit-identical values and state derivatives to
/// `evaluate` with constant dual disturbances.
#[test]
fn evaluate_at_equals_evaluate_with_constant_disturbances() {
    use num_dual::Dual64;
    let plant = plant_model::Plant::default();
    let op = plant.nominal().unwrap();
    let mut x = op.x.map(Dual64::from);
    x[0].eps = 1.0;
    let u = op.u.map(Dual64::from);
    let a = plant.evaluate(&x, &u, &op.z, &op.w.map(Dual64::from));
    let b = plant.evaluate_at(&x, &u, &op.z, &op.w);
    for i in 0..plant_model::NX {
        assert_eq!(a.dx[i].re.to_bits(), b.dx[i].re.to_bits(), "dx{i}");
        assert_eq!(
            a.dx[i].eps.to_bits(),
            b.dx[i].eps.to_bits(),
            "d dx{i} / d x1"
        );
    }
    assert_eq!(a.y[0].re.to_bits(), b.y[0].re.to_bits());
}
