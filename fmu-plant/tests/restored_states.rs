//! FMU states cannot bypass the checks of the live calls, and no step can hang: crafted
//! serialized states (edited tolerances, step-size memory, inputs, disturbances, states) are
//! refused or run in well under a second; physical bounds on disturbances and states; the
//! communication-step limit. Through the built cdylib, as an importer sees it.
#![allow(unsafe_code)]

mod common;

use std::ffi::{c_char, c_void};
use std::time::{Duration, Instant};

use common::{vr, Fmu, Instance, DISCARD, ERROR, OK};

const NX: usize = 23;
const NU: usize = 7;
const NZ: usize = 4;

/// Byte offsets of the serialized format (version 2, `fmu-plant/src/snapshot.rs`).
mod at {
    pub const HEADER: usize = 8 + 4 * 5;
    pub const TOLERANCE_FLAG: usize = HEADER + 8 * 4;
    pub const TOLERANCE: usize = HEADER + 8 * 5;
    pub const STEP_HINT: usize = HEADER + 8 * 7;
    pub const X: usize = HEADER + 8 * 8 + 8 * 3;
    pub const U: usize = X + 8 * super::NX;
    pub const W: usize = U + 8 * super::NU + 4 * super::NZ;
    /// The parameters, in `PARAMETERS` order (N0, T_fc, E0, U_opt, ...).
    pub const P: usize = W + 8 * 4;
}

/// A serialized state of an instance that stepped 10 s from the nominal point.
fn serialized(fmu: &Fmu) -> Vec<c_char> {
    let inst = Instance::cs(fmu);
    inst.initialize(None);
    assert_eq!(inst.step(0.0, 5.0), OK);
    assert_eq!(inst.step(5.0, 5.0), OK);
    let mut state: *mut c_void = std::ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: live instance and FMU state, buffer of the reported size.
    unsafe {
        assert_eq!((fmu.get_fmu_state)(inst.c, &mut state), OK);
        assert_eq!((fmu.serialized_size)(inst.c, state, &mut size), OK);
        let mut bytes = vec![0 as c_char; size];
        assert_eq!((fmu.serialize)(inst.c, state, bytes.as_mut_ptr(), size), OK);
        bytes
    }
}

fn put(bytes: &mut [c_char], offset: usize, value: f64) {
    for (b, v) in bytes[offset..offset + 8]
        .iter_mut()
        .zip(value.to_le_bytes())
    {
        *b = v as c_char;
    }
}

/// Deserializes `bytes` into a fresh instance; the status, and the instance if it worked.
fn restore<'f>(fmu: &'f Fmu, bytes: &[c_char]) -> (i32, Instance<'f>) {
    let inst = Instance::cs(fmu);
    let mut state: *mut c_void = std::ptr::null_mut();
    // SAFETY: live instance, buffer of `bytes.len()` bytes.
    let s = unsafe { (fmu.deserialize)(inst.c, bytes.as_ptr(), bytes.len(), &mut state) };
    if s == OK {
        // SAFETY: a state this instance just created.
        unsafe { assert_eq!((fmu.set_fmu_state)(inst.c, state), OK) };
    } else {
        assert!(state.is_null());
    }
    (s, inst)
}

#[test]
fn an_unedited_state_still_restores_and_steps() {
    let fmu = Fmu::load();
    let (s, inst) = restore(&fmu, &serialized(&fmu));
    assert_eq!(s, OK, "{}", inst.log.dump());
    assert_eq!(inst.step(10.0, 5.0), OK);
}

#[test]
fn crafted_states_that_used_to_hang_or_bypass_bounds_are_refused() {
    let fmu = Fmu::load();
    let good = serialized(&fmu);
    let cases: [(&str, usize, f64, &str); 9] = [
        ("tolerance 0", at::TOLERANCE, 0.0, "tolerance"),
        ("negative tolerance", at::TOLERANCE, -1e-3, "tolerance"),
        ("step-size memory 0", at::STEP_HINT, 0.0, "step-size memory"),
        ("G_ff = 1.0", at::U, 1.0, "G_ff = 1"),
        ("t_a = -1000", at::W, -1000.0, "t_a = -1000"),
        ("Q_o = -1e6", at::W + 3 * 8, -1e6, "Q_o = -1000000"),
        ("t_br = -2154", at::X + 22 * 8, -2154.0, "t_br = -2154"),
        (
            "U_opt = 1.5",
            at::P + 3 * 8,
            1.5,
            "parameter U_opt = 1.5 must be in (0, 1]",
        ),
        (
            "N0 = 154.5",
            at::P,
            154.5,
            "parameter N0 = 154.5 must be a whole number >= 1",
        ),
    ];
    for (what, offset, value, needle) in cases {
        let mut bytes = good.clone();
        if offset == at::TOLERANCE {
            put(&mut bytes, at::TOLERANCE_FLAG, 1.0);
        }
        put(&mut bytes, offset, value);
        let started = Instant::now();
        let (s, inst) = restore(&fmu, &bytes);
        assert_eq!(s, ERROR, "{what}: {}", inst.log.dump());
        assert!(
            inst.log.contains(ERROR, needle),
            "{what}: {}",
            inst.log.dump()
        );
        assert!(started.elapsed() < Duration::from_secs(1), "{what}");
    }
}

#[test]
fn a_tiny_step_size_memory_does_not_slow_the_next_step() {
    let fmu = Fmu::load();
    let mut bytes = serialized(&fmu);
    put(&mut bytes, at::STEP_HINT, 1e-300);
    let (s, inst) = restore(&fmu, &bytes);
    assert_eq!(s, OK, "{}", inst.log.dump());
    let started = Instant::now();
    assert_eq!(inst.step(10.0, 5.0), OK, "{}", inst.log.dump());
    assert!(started.elapsed() < Duration::from_secs(1));
}

#[test]
fn disturbances_outside_their_physical_range_are_refused() {
    let fmu = Fmu::load();
    for (name, vr, value) in [
        ("t_a", vr::T_A, -1000.0),
        ("t_a", vr::T_A, 75.0),
        ("S_ra", vr::S_RA, -3.0),
        ("S_ra", vr::S_RA, 5000.0),
        ("P_d", vr::T_A + 2, -5.0),
        ("Q_o", vr::T_A + 3, -1e6),
        ("Q_o", vr::T_A + 3, 1e6),
    ] {
        let inst = Instance::cs(&fmu);
        inst.initialize(None);
        assert_eq!(inst.set(&[vr], &[value]), ERROR, "{name} = {value}");
        assert!(
            inst.log.contains(ERROR, &format!("{name} = {value}"))
                && inst.log.contains(ERROR, "value rejected"),
            "{}",
            inst.log.dump()
        );
    }
}

#[test]
fn a_state_leaving_its_physical_range_ends_the_step_with_discard() {
    let fmu = Fmu::load();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    // The largest cooling load with every chiller off: the building heats without bound.
    assert_eq!(inst.set(&[vr::T_A + 3], &[2000.0]), OK);
    assert_eq!(inst.set(&[vr::T_A], &[60.0]), OK);
    assert_eq!(inst.set_int(&[vr::Z_FC, 12, 13], &[0, 0, 0]), OK);
    assert_eq!(
        inst.set(
            &[vr::G_FF, vr::G_FM, vr::G_AB, vr::N_EC, vr::G_EC],
            &[0.0; 5]
        ),
        OK
    );
    let mut t = 0.0;
    let mut status = OK;
    for _ in 0..24 * 30 {
        status = inst.step(t, 3600.0);
        if status != OK {
            break;
        }
        t += 3600.0;
    }
    assert_eq!(status, DISCARD, "{}", inst.log.dump());
    assert!(
        inst.log.contains(DISCARD, "left its physical range"),
        "{}",
        inst.log.dump()
    );
    // The state stays at the communication point of the failed step.
    let mut last = 0.0;
    // SAFETY: live instance, valid out pointer.
    unsafe { assert_eq!((fmu.get_real_status)(inst.c, 2, &mut last), OK) };
    assert_eq!(last, t);
}

#[test]
fn a_step_longer_than_an_hour_is_refused_at_once() {
    let fmu = Fmu::load();
    let inst = Instance::cs(&fmu);
    inst.initialize(None);
    assert_eq!(inst.step(0.0, 3600.0), OK, "{}", inst.log.dump());
    let started = Instant::now();
    assert_eq!(inst.step(3600.0, 1e9), ERROR);
    assert!(started.elapsed() < Duration::from_secs(1));
    assert!(
        inst.log
            .contains(ERROR, "longer than this FMU's limit of 3600 s"),
        "{}",
        inst.log.dump()
    );
}
