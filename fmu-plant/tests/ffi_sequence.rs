//! The built cdylib loaded with libloading: the legal call sequences of CS and ME, and every
//! class of illegal call (wrong order, bad values, NULL pointers, wrong GUID, wrong
//! communication point), each answered with the right status and a log message naming the
//! variable or call.
#![allow(unsafe_code)]

mod common;

use std::ffi::{c_char, c_int, c_void, CString};

use common::{vr, Fmu, Instance, DISCARD, ERROR, OK, WARNING};

fn fmu() -> Fmu {
    Fmu::load()
}

#[test]
fn legal_cs_sequence_runs_and_holds_the_equilibrium() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(Some(3600.0));
    let (s, y0) = inst.get(&[vr::P_SL, vr::T_BR]);
    assert_eq!(s, OK);
    assert!((y0[0] - 80.0).abs() < 1e-3, "P_sl at nominal = {}", y0[0]);
    for k in 0..12 {
        assert_eq!(
            inst.step(f64::from(k) * 5.0, 5.0),
            OK,
            "{}",
            inst.log.dump()
        );
    }
    let (_, y) = inst.get(&[vr::P_SL, vr::T_BR]);
    // The start values are an equilibrium: a minute of stepping does not move the outputs.
    assert!(
        (y[0] - y0[0]).abs() < 1e-6 && (y[1] - y0[1]).abs() < 1e-9,
        "{y:?} vs {y0:?}"
    );
    // A real input change moves the plant.
    assert_eq!(inst.set(&[vr::P_BAR], &[20.0]), OK);
    assert_eq!(inst.step(60.0, 30.0), OK);
    let (_, y) = inst.get(&[vr::P_SL]);
    assert!(y[0] > 95.0, "battery discharge should raise P_sl: {}", y[0]);
    let mut t = 0.0;
    // SAFETY: live instance, valid out pointer.
    unsafe {
        assert_eq!((fmu.get_real_status)(inst.c, 2, &mut t), OK);
        assert_eq!((fmu.terminate)(inst.c), OK);
    }
    assert_eq!(t, 90.0);
}

#[test]
fn wrong_guid_empty_name_bad_type_and_null_callbacks_give_null() {
    let fmu = fmu();
    let (inst, log) = Instance::try_new(&fmu, "x", 1, "{00000000-0000-0000-0000-000000000000}");
    assert!(inst.is_none());
    assert!(
        log.contains(ERROR, "does not match this binary's GUID"),
        "{}",
        log.dump()
    );
    let (inst, log) = Instance::try_new(&fmu, "", 1, &common::guid());
    assert!(inst.is_none());
    assert!(
        log.contains(ERROR, "instanceName must not be empty"),
        "{}",
        log.dump()
    );
    let (inst, log) = Instance::try_new(&fmu, "x", 7, &common::guid());
    assert!(inst.is_none());
    assert!(log.contains(ERROR, "fmuType = 7"), "{}", log.dump());
    let name = CString::new("x").unwrap();
    let guid = CString::new(common::guid()).unwrap();
    // SAFETY: NULL callbacks are an error the FMU must survive.
    let c = unsafe {
        (fmu.instantiate)(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn null_instance_and_null_arrays_are_errors() {
    let fmu = fmu();
    let vrs = [vr::P_SL];
    let mut v = [0.0];
    // SAFETY: exercising the NULL checks.
    unsafe {
        assert_eq!(
            (fmu.get_real)(std::ptr::null_mut(), vrs.as_ptr(), 1, v.as_mut_ptr()),
            ERROR
        );
        assert_eq!((fmu.do_step)(std::ptr::null_mut(), 0.0, 1.0, 0), ERROR);
        (fmu.free_instance)(std::ptr::null_mut());
    }
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    // SAFETY: NULL value array with nvr = 1 must be refused, not dereferenced.
    let s = unsafe { (fmu.get_real)(inst.c, vrs.as_ptr(), 1, std::ptr::null_mut()) };
    assert_eq!(s, ERROR);
    assert!(
        inst.log.contains(ERROR, "fmi2GetReal: value is NULL"),
        "{}",
        inst.log.dump()
    );
    // nvr = 0 with NULL arrays is a no-op.
    let inst2 = Instance::cs(&fmu);
    inst2.initialize(None);
    // SAFETY: zero-length arrays may be NULL.
    let s = unsafe { (fmu.get_real)(inst2.c, std::ptr::null(), 0, std::ptr::null_mut()) };
    assert_eq!(s, OK);
    let mut state: *mut c_void = std::ptr::null_mut();
    // SAFETY: NULL FMU state pointers must be refused.
    unsafe {
        assert_eq!((fmu.get_fmu_state)(inst2.c, std::ptr::null_mut()), ERROR);
        assert_eq!(
            (fmu.free_fmu_state)(inst2.c, &mut state),
            OK,
            "NULL *FMUstate is a no-op"
        );
    }
}

#[test]
fn illegal_call_sequences_are_refused_and_logged() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    // DoStep before initialization.
    assert_eq!(inst.step(0.0, 1.0), ERROR);
    assert!(
        inst.log
            .contains(ERROR, "fmi2DoStep: illegal call sequence"),
        "{}",
        inst.log.dump()
    );
    // In the error state even legal-looking calls are refused until reset.
    // SAFETY: live instance.
    unsafe {
        assert_eq!((fmu.enter_init)(inst.c), ERROR);
        assert_eq!((fmu.reset)(inst.c), OK);
        assert_eq!((fmu.exit_init)(inst.c), ERROR, "ExitInit from Instantiated");
        assert!(inst
            .log
            .contains(ERROR, "fmi2ExitInitializationMode: illegal call sequence"));
        assert_eq!((fmu.reset)(inst.c), OK);
    }
    inst.initialize(None);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(
            (fmu.setup)(inst.c, 0, 0.0, 0.0, 0, 0.0),
            ERROR,
            "setup after init"
        );
        assert_eq!((fmu.reset)(inst.c), OK);
    }
    inst.initialize(None);
    // SAFETY: live instance.
    unsafe {
        assert_eq!((fmu.cancel_step)(inst.c), ERROR);
        assert!(inst
            .log
            .contains(ERROR, "fmi2CancelStep: illegal call sequence"));
        assert_eq!((fmu.reset)(inst.c), OK);
    }
    inst.initialize(None);
    // A Model Exchange function on a Co-Simulation instance.
    // SAFETY: live instance.
    unsafe {
        assert_eq!((fmu.set_time)(inst.c, 1.0), ERROR);
    }
    assert!(inst.log.contains(
        ERROR,
        "fmi2SetTime: not available for a Co-Simulation instance"
    ));
}

#[test]
fn bad_values_are_rejected_or_clamped_with_the_variable_named() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    // Out of range: clamped with a warning, the instance stays usable.
    assert_eq!(inst.set(&[vr::G_FF], &[5.0]), WARNING);
    assert!(
        inst.log.contains(WARNING, "G_ff = 5 is above the maximum"),
        "{}",
        inst.log.dump()
    );
    assert_eq!(inst.get(&[vr::G_FF]).1[0], 0.0018);
    // A rounding-level excess is the bound itself, without a warning; a small real one warns.
    let warnings = inst.log.dump().matches("clamped").count();
    assert_eq!(inst.set(&[vr::G_FF], &[0.0018 * (1.0 + 1e-12)]), OK);
    assert_eq!(inst.get(&[vr::G_FF]).1[0], 0.0018);
    assert_eq!(inst.set(&[vr::S_RA], &[-1e-11]), OK);
    assert_eq!(inst.get(&[vr::S_RA]).1[0], 0.0);
    assert_eq!(inst.log.dump().matches("clamped").count(), warnings);
    assert_eq!(inst.set(&[vr::G_FF], &[0.0018 + 1e-7]), WARNING);
    assert_eq!(inst.step(0.0, 5.0), OK);
    // NaN: rejected, error state.
    assert_eq!(inst.set(&[vr::T_A], &[f64::NAN]), ERROR);
    assert!(
        inst.log.contains(ERROR, "t_a = NaN is not a finite number"),
        "{}",
        inst.log.dump()
    );
    assert_eq!(inst.step(5.0, 5.0), ERROR, "no step after an error");
    // SAFETY: live instance.
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    assert_eq!(inst.set(&[vr::P_BAR], &[f64::INFINITY]), ERROR);
    // SAFETY: live instance.
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    // Integer inputs: 0 or 1 only.
    assert_eq!(inst.set_int(&[vr::Z_FC], &[2]), ERROR);
    assert!(
        inst.log.contains(ERROR, "z_fc = 2 must be 0 or 1"),
        "{}",
        inst.log.dump()
    );
    // SAFETY: live instance.
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    // Unknown value references, wrong types, calculated variables, fixed parameters.
    assert_eq!(inst.set(&[9999], &[1.0]), ERROR);
    assert!(inst.log.contains(ERROR, "unknown value reference 9999"));
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    assert_eq!(inst.get(&[77]).0, ERROR);
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    assert_eq!(inst.set(&[vr::P_SL], &[1.0]), ERROR);
    assert!(inst
        .log
        .contains(ERROR, "P_sl (vr 200) is calculated by the FMU"));
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    assert_eq!(inst.set(&[vr::PARAM0], &[150.0]), ERROR);
    assert!(
        inst.log.contains(ERROR, "parameter N0 is fixed"),
        "{}",
        inst.log.dump()
    );
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    assert_eq!(inst.set(&[vr::STATE0], &[300.0]), ERROR);
    assert!(inst.log.contains(ERROR, "state I_f can only be set before"));
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    let mut b = [0 as c_int];
    // SAFETY: live instance.
    let s = unsafe { (fmu.get_boolean)(inst.c, [0u32].as_ptr(), 1, b.as_mut_ptr()) };
    assert_eq!(s, ERROR);
    assert!(inst.log.contains(ERROR, "not a Boolean variable"));
}

#[test]
fn states_and_parameters_are_settable_before_initialization() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    assert_eq!(
        inst.set(&[vr::T_BR, vr::PARAM0 + 20], &[25.0, 2.0e5]),
        OK,
        "{}",
        inst.log.dump()
    );
    inst.initialize(None);
    let (_, v) = inst.get(&[vr::T_BR, vr::PARAM0 + 20]);
    assert_eq!(v, vec![25.0, 2.0e5]);
    // Parameters must lie in their physical domains (positive; counts whole numbers; fractions
    // at most 1; the SOFC's temperature in its operating window); a cold-tank fraction outside
    // (0, 1) fails at init.
    let refused = [
        (3, -1.0, "parameter U_opt = -1 must be in (0, 1]"),
        (3, 1.2, "parameter U_opt = 1.2 must be in (0, 1]"),
        (0, 154.5, "parameter N0 = 154.5 must be a whole number >= 1"),
        (
            1,
            300.0,
            "parameter T_fc = 300 must be in [773.15, 1373.15]",
        ),
        (20, 0.0, "parameter C_br = 0 must be finite and positive"),
    ];
    for (i, value, message) in refused {
        let inst = Instance::cs(&fmu);
        assert_eq!(inst.set(&[vr::PARAM0 + i], &[value]), ERROR, "{message}");
        assert!(inst.log.contains(ERROR, message), "{}", inst.log.dump());
    }
    let inst = Instance::cs(&fmu);
    assert_eq!(inst.set(&[vr::PARAM0 + 3, vr::PARAM0], &[1.0, 200.0]), OK);
    // A state outside its physical range is refused when set; at its edge it is accepted,
    // and the model's stricter domain 0 < C_sot < 1 fails at init.
    let inst = Instance::cs(&fmu);
    assert_eq!(inst.set(&[vr::STATE0 + 18], &[1.5]), ERROR);
    assert!(
        inst.log
            .contains(ERROR, "C_sot = 1.5 is above the maximum 1; value rejected"),
        "{}",
        inst.log.dump()
    );
    let inst = Instance::cs(&fmu);
    assert_eq!(inst.set(&[vr::STATE0 + 18], &[1.0]), OK);
    // SAFETY: live instance.
    unsafe {
        assert_eq!((fmu.enter_init)(inst.c), OK);
        assert_eq!((fmu.exit_init)(inst.c), ERROR);
    }
    assert!(
        inst.log
            .contains(ERROR, "C_sot = 1 is outside the model's domain"),
        "{}",
        inst.log.dump()
    );
}

#[test]
fn communication_point_step_size_and_stop_time_are_checked() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(Some(20.0));
    assert_eq!(inst.step(0.0, 5.0), OK);
    // fmpy-style rounding is tolerated ...
    assert_eq!(inst.step(5.000_000_000_000_001, 5.0), OK);
    // ... a different point is not.
    assert_eq!(inst.step(11.0, 5.0), ERROR);
    assert!(
        inst.log.contains(
            ERROR,
            "currentCommunicationPoint = 11 does not match the FMU's time 10"
        ),
        "{}",
        inst.log.dump()
    );
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(Some(20.0));
    assert_eq!(inst.step(0.0, -1.0), ERROR);
    assert!(inst.log.contains(ERROR, "positive step"));
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(Some(20.0));
    assert_eq!(inst.step(0.0, 25.0), ERROR);
    assert!(inst.log.contains(ERROR, "would pass stopTime = 20"));
}

#[test]
fn a_step_that_cannot_be_completed_is_discarded_and_rolled_back() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    // A fan coil with almost no heat capacity (C_fc, parameter 18) makes the t_re mode far too
    // stiff for the integrator's smallest step; start off equilibrium so the mode is excited.
    assert_eq!(
        inst.set(&[vr::PARAM0 + 18, vr::STATE0 + 21], &[1e-9, 20.0]),
        OK
    );
    inst.initialize(None);
    let (_, before) = inst.get(&vr::states());
    assert_eq!(inst.step(0.0, 5.0), DISCARD, "{}", inst.log.dump());
    let (_, after) = inst.get(&vr::states());
    assert_eq!(before, after, "state must stay at the communication point");
    let mut t = f64::NAN;
    // SAFETY: live instance.
    unsafe { assert_eq!((fmu.get_real_status)(inst.c, 2, &mut t), OK) };
    assert_eq!(t, 0.0);
    assert!(
        inst.log.contains(DISCARD, "could not be completed"),
        "{}",
        inst.log.dump()
    );
    // After a discard no further step is possible; a reset recovers.
    assert_eq!(inst.step(0.0, 5.0), ERROR);
    unsafe { assert_eq!((fmu.reset)(inst.c), OK) };
    inst.initialize(None);
    assert_eq!(inst.step(0.0, 5.0), OK);
}

#[test]
fn fmu_state_get_set_and_serialize_repeat_a_step_exactly() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    assert_eq!(inst.step(0.0, 5.0), OK);
    let mut state: *mut c_void = std::ptr::null_mut();
    // SAFETY: live instance and FMU state.
    unsafe { assert_eq!((fmu.get_fmu_state)(inst.c, &mut state), OK) };
    assert_eq!(inst.set(&[vr::G_FM, vr::P_BAR], &[6.0e-3, -15.0]), OK);
    assert_eq!(inst.set_int(&[vr::Z_ST], &[0]), OK);
    assert_eq!(inst.step(5.0, 5.0), OK);
    assert_eq!(inst.step(10.0, 7.5), OK);
    let (_, a) = inst.get(&vr::states());
    // Roll back and repeat.
    unsafe { assert_eq!((fmu.set_fmu_state)(inst.c, state), OK) };
    assert_eq!(inst.set(&[vr::G_FM, vr::P_BAR], &[6.0e-3, -15.0]), OK);
    assert_eq!(inst.set_int(&[vr::Z_ST], &[0]), OK);
    assert_eq!(inst.step(5.0, 5.0), OK);
    assert_eq!(inst.step(10.0, 7.5), OK);
    let (_, b) = inst.get(&vr::states());
    assert_eq!(a, b, "get/set FMU state must repeat the run bit for bit");
    // Serialize, deserialize into another instance, repeat there.
    let mut size = 0usize;
    unsafe { assert_eq!((fmu.serialized_size)(inst.c, state, &mut size), OK) };
    let mut bytes = vec![0 as c_char; size];
    unsafe { assert_eq!((fmu.serialize)(inst.c, state, bytes.as_mut_ptr(), size), OK) };
    let other = Instance::cs(&fmu);
    let mut restored: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            (fmu.deserialize)(other.c, bytes.as_ptr(), size, &mut restored),
            OK
        );
        assert_eq!((fmu.set_fmu_state)(other.c, restored), OK);
    }
    assert_eq!(other.set(&[vr::G_FM, vr::P_BAR], &[6.0e-3, -15.0]), OK);
    assert_eq!(other.set_int(&[vr::Z_ST], &[0]), OK);
    assert_eq!(other.step(5.0, 5.0), OK);
    assert_eq!(other.step(10.0, 7.5), OK);
    let (_, c) = other.get(&vr::states());
    assert_eq!(
        a, c,
        "serialize/deserialize must repeat the run bit for bit"
    );
    // A snapshot restores an instance from the error state.
    assert_eq!(inst.set(&[vr::T_A], &[f64::NAN]), ERROR);
    unsafe { assert_eq!((fmu.set_fmu_state)(inst.c, state), OK) };
    assert_eq!(inst.step(5.0, 5.0), OK);
    // Corrupt bytes are refused.
    bytes[0] = b'X' as c_char;
    let mut bad: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            (fmu.deserialize)(other.c, bytes.as_ptr(), size, &mut bad),
            ERROR
        );
        assert_eq!(
            (fmu.deserialize)(inst.c, bytes.as_ptr(), size - 1, &mut bad),
            ERROR
        );
    }
    assert!(
        other.log.contains(ERROR, "magic bytes"),
        "{}",
        other.log.dump()
    );
    assert!(bad.is_null());
    unsafe {
        assert_eq!((fmu.free_fmu_state)(inst.c, &mut state), OK);
        assert_eq!((fmu.free_fmu_state)(other.c, &mut restored), OK);
    }
    assert!(state.is_null() && restored.is_null());
}

#[test]
fn get_fmu_state_reuses_the_given_state() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    let mut state: *mut c_void = std::ptr::null_mut();
    unsafe { assert_eq!((fmu.get_fmu_state)(inst.c, &mut state), OK) };
    let first = state;
    assert_eq!(inst.step(0.0, 5.0), OK);
    unsafe { assert_eq!((fmu.get_fmu_state)(inst.c, &mut state), OK) };
    assert_eq!(
        state, first,
        "the existing state must be overwritten, not leaked"
    );
    let (_, a) = inst.get(&vr::states());
    assert_eq!(inst.step(5.0, 5.0), OK);
    unsafe { assert_eq!((fmu.set_fmu_state)(inst.c, state), OK) };
    assert_eq!(inst.get(&vr::states()).1, a);
    // A state belongs to the instance that made it: another instance refuses it without
    // dereferencing it, and so does a second free.
    let other = Instance::cs(&fmu);
    other.initialize(None);
    unsafe { assert_eq!((fmu.set_fmu_state)(other.c, state), ERROR) };
    assert!(
        other
            .log
            .contains(ERROR, "was not created by this instance"),
        "{}",
        other.log.dump()
    );
    let stale = state;
    unsafe { assert_eq!((fmu.free_fmu_state)(inst.c, &mut state), OK) };
    assert!(state.is_null());
    unsafe { assert_eq!((fmu.set_fmu_state)(inst.c, stale), ERROR) };
    assert!(inst.log.contains(ERROR, "already freed"));
    // States the importer never frees are released with the instance.
    let spare = Instance::cs(&fmu);
    let mut leftover: *mut c_void = std::ptr::null_mut();
    spare.initialize(None);
    unsafe { assert_eq!((fmu.get_fmu_state)(spare.c, &mut leftover), OK) };
    drop(spare);
}

#[test]
fn instances_are_independent_across_threads() {
    let fmu = fmu();
    let run = |p_bar: f64| {
        let inst = Instance::cs(&fmu);
        inst.initialize(None);
        assert_eq!(inst.set(&[vr::P_BAR], &[p_bar]), OK);
        for k in 0..60 {
            assert_eq!(inst.step(f64::from(k) * 5.0, 5.0), OK);
        }
        inst.get(&vr::states()).1
    };
    let sequential = [run(10.0), run(-10.0)];
    let parallel = std::thread::scope(|s| {
        let a = s.spawn(|| run(10.0));
        let b = s.spawn(|| run(-10.0));
        [a.join().unwrap(), b.join().unwrap()]
    });
    assert_eq!(sequential, parallel);
    assert_ne!(sequential[0], sequential[1]);
}

#[test]
fn directional_derivatives_match_central_differences() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    assert_eq!(inst.set(&[vr::P_BAR], &[12.0]), OK);
    assert_eq!(inst.step(0.0, 5.0), OK);
    let unknowns = [vr::P_SL, vr::DER0 + 22, vr::DER0 + 17, 300];
    for known in [
        vr::G_FM,
        vr::N_EC,
        vr::T_A,
        vr::STATE0 + 17,
        vr::STATE0 + 21,
    ] {
        let mut d = [0.0; 4];
        // SAFETY: live instance, matching lengths.
        let s = unsafe {
            (fmu.directional)(
                inst.c,
                unknowns.as_ptr(),
                4,
                [known].as_ptr(),
                1,
                [1.0].as_ptr(),
                d.as_mut_ptr(),
            )
        };
        assert_eq!(s, OK, "{}", inst.log.dump());
        // Central differences through a second instance in the same state.
        let mut state: *mut c_void = std::ptr::null_mut();
        unsafe { assert_eq!((fmu.get_fmu_state)(inst.c, &mut state), OK) };
        // FMU states belong to their instance: move it to the probe in serialized form.
        let probe = Instance::cs(&fmu);
        let mut size = 0usize;
        unsafe { assert_eq!((fmu.serialized_size)(inst.c, state, &mut size), OK) };
        let mut bytes = vec![0 as c_char; size];
        let mut copy: *mut c_void = std::ptr::null_mut();
        unsafe {
            assert_eq!((fmu.serialize)(inst.c, state, bytes.as_mut_ptr(), size), OK);
            assert_eq!(
                (fmu.deserialize)(probe.c, bytes.as_ptr(), size, &mut copy),
                OK
            );
            assert_eq!((fmu.set_fmu_state)(probe.c, copy), OK);
        }
        let base = probe.get(&[known]).1[0];
        let h = 1e-6 * base.abs().max(1e-3);
        let eval = |x: f64| -> Vec<f64> {
            if (vr::STATE0..vr::STATE0 + 23).contains(&known) {
                // States cannot be set after init: evaluate through the ME interface instead.
                let me = Instance::me(&fmu);
                let mut x_all = probe.get(&vr::states()).1;
                x_all[(known - vr::STATE0) as usize] = x;
                let (_, u) = probe.get(&(0..11).collect::<Vec<u32>>());
                me.initialize(None);
                assert_eq!(me.set(&(0..11).collect::<Vec<u32>>(), &u), OK);
                unsafe {
                    assert_eq!((fmu.enter_continuous_time_mode)(me.c), OK);
                    assert_eq!((fmu.set_states)(me.c, x_all.as_ptr(), 23), OK);
                }
                me.get(&unknowns).1
            } else {
                assert_eq!(probe.set(&[known], &[x]), OK);
                probe.get(&unknowns).1
            }
        };
        let (plus, minus) = (eval(base + h), eval(base - h));
        for i in 0..4 {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            let tol = 1e-5 * fd.abs().max(d[i].abs()) + 1e-9;
            assert!(
                (fd - d[i]).abs() <= tol,
                "d unknown {} / d vr {known}: AD {} vs FD {fd}",
                unknowns[i],
                d[i]
            );
        }
        unsafe { assert_eq!((fmu.free_fmu_state)(inst.c, &mut state), OK) };
    }
    // Integer inputs and parameters are not differentiable knowns.
    let mut d = [0.0];
    let s = unsafe {
        (fmu.directional)(
            inst.c,
            [vr::P_SL].as_ptr(),
            1,
            [vr::Z_FC].as_ptr(),
            1,
            [1.0].as_ptr(),
            d.as_mut_ptr(),
        )
    };
    assert_eq!(s, ERROR);
    assert!(inst.log.contains(ERROR, "z_fc (vr 11) cannot be a known"));
}

#[test]
fn model_exchange_sequence_matches_plant_model() {
    let fmu = fmu();
    let inst = Instance::me(&fmu);
    inst.initialize(None);
    let plant = plant_model::Plant::default();
    let op = plant.nominal().unwrap();
    let mut x = op.x;
    x[22] = 25.5;
    x[5] = 3.0;
    let mut dx = [0.0; 23];
    let mut nominals = [0.0; 23];
    let (mut enter, mut term) = (1, 1);
    // SAFETY: live instance, arrays of length 23.
    unsafe {
        assert_eq!(
            (fmu.set_integer)(inst.c, [vr::Z_ST].as_ptr(), 1, [0].as_ptr()),
            OK
        );
        assert_eq!((fmu.enter_continuous_time_mode)(inst.c), OK);
        assert_eq!((fmu.set_time)(inst.c, 12.5), OK);
        assert_eq!((fmu.set_states)(inst.c, x.as_ptr(), 23), OK);
        assert_eq!((fmu.get_derivatives)(inst.c, dx.as_mut_ptr(), 23), OK);
        assert_eq!((fmu.get_nominals)(inst.c, nominals.as_mut_ptr(), 23), OK);
        assert_eq!(
            (fmu.completed_integrator_step)(inst.c, 1, &mut enter, &mut term),
            OK
        );
        assert_eq!((enter, term), (0, 0));
        // In Model Exchange, states may also be set by value reference (CasADi does this).
        let mut x_back = [0.0; 23];
        assert_eq!(inst.set(&[vr::T_BR], &[26.0]), OK, "{}", inst.log.dump());
        assert_eq!((fmu.get_states)(inst.c, x_back.as_mut_ptr(), 23), OK);
        assert_eq!(x_back[22], 26.0);
        assert_eq!(inst.set(&[vr::T_BR], &[x[22]]), OK);
        // Wrong length and an integer change outside event mode are refused.
        assert_eq!((fmu.get_derivatives)(inst.c, dx.as_mut_ptr(), 22), ERROR);
    }
    let mut z = op.z;
    z[3] = 0;
    let expected = plant.derivatives(&x, &op.u, &z, &op.w).unwrap();
    assert_eq!(dx, expected);
    assert!(nominals.iter().all(|n| *n > 0.0));
    assert!(inst
        .log
        .contains(ERROR, "fmi2GetDerivatives: nx = 22, but the FMU has 23"));
    unsafe {
        assert_eq!((fmu.reset)(inst.c), OK);
    }
    inst.initialize(None);
    unsafe {
        assert_eq!((fmu.enter_continuous_time_mode)(inst.c), OK);
        assert_eq!(
            (fmu.set_integer)(inst.c, [vr::Z_ST].as_ptr(), 1, [0].as_ptr()),
            ERROR
        );
        assert_eq!((fmu.reset)(inst.c), OK);
    }
    inst.initialize(None);
    unsafe { assert_eq!((fmu.do_step)(inst.c, 0.0, 1.0, 0), ERROR) };
    assert!(inst.log.contains(
        ERROR,
        "fmi2DoStep: not available for a Model Exchange instance"
    ));
}

#[test]
fn log_messages_escape_percent_and_name_the_call() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    let cat = CString::new("100%").unwrap();
    let cats = [cat.as_ptr()];
    // SAFETY: live instance, one category string.
    let s = unsafe { (fmu.set_debug_logging)(inst.c, 1, 1, cats.as_ptr()) };
    assert_eq!(s, ERROR);
    assert!(
        inst.log
            .contains(ERROR, "fmi2SetDebugLogging: unknown log category 100%%"),
        "{}",
        inst.log.dump()
    );
}

#[test]
fn debug_logging_traces_calls_only_when_on() {
    let fmu = fmu();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    assert_eq!(inst.step(0.0, 5.0), OK);
    assert!(!inst.log.contains(OK, "fmi2DoStep"), "{}", inst.log.dump());
    let cat = CString::new("logEvents").unwrap();
    // SAFETY: live instance, one category string.
    unsafe {
        assert_eq!(
            (fmu.set_debug_logging)(inst.c, 1, 1, [cat.as_ptr()].as_ptr()),
            OK
        )
    };
    assert_eq!(inst.step(5.0, 5.0), OK);
    assert!(
        inst.log
            .contains(OK, "fmi2DoStep -> Ok (t = 10 s, state StepComplete)"),
        "{}",
        inst.log.dump()
    );
}
