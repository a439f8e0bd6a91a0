//! The faults of the fault-injection build (`ies::fault`), injected in-process: a step that
//! fails (fmi2Discard or fmi2Error), NaN outputs with fmi2OK, a step that stalls once, a panic
//! reported as fmi2Error; all at the chosen time and not before.

mod common;

use std::ffi::c_void;
use std::time::{Duration, Instant};

use common::{Log, DISCARD, ERROR};
use ies::fault::Fault;
use ies::ffi::guard_instance;
use ies::instance::PlantInstance;
use ies::logger::Logger;
use ies::state_machine::Function;
use ies::types::{InterfaceType, Status};
use ies::variables::vr;

fn initialized(log: &Log, fault: &str) -> PlantInstance {
    let env = std::ptr::from_ref::<Log>(log).cast_mut().cast::<c_void>();
    let logger = Logger::new(Some(common::logger()), env, "faulty", false);
    let mut inst = PlantInstance::new(
        "faulty",
        InterfaceType::CoSimulation,
        &common::guid(),
        logger,
    )
    .expect("instance");
    inst.inject_fault(Fault::parse(fault).expect("fault"));
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

fn step(inst: &mut PlantInstance, t: f64) -> Status {
    guard_instance(inst, Function::DoStep, |i| i.do_step(t, 5.0))
}

fn p_sl(inst: &mut PlantInstance) -> (Status, f64) {
    let mut v = [0.0];
    let s = inst.get_real(&[vr::P_SL], &mut v);
    (s, v[0])
}

#[test]
fn a_step_fails_with_discard_or_error_at_the_chosen_time() {
    for (spec, status, raw) in [
        ("discard@10", Status::Discard, DISCARD),
        ("error@10", Status::Error, ERROR),
    ] {
        let log = Log::default();
        let mut inst = initialized(&log, spec);
        assert_eq!(step(&mut inst, 0.0), Status::Ok);
        assert_eq!(
            step(&mut inst, 5.0),
            Status::Ok,
            "the step ending at 10 s is fine"
        );
        assert_eq!(step(&mut inst, 10.0), status, "{spec}");
        assert!(
            log.contains(raw, "injected fault") && log.contains(raw, "at t = 10 s"),
            "{spec}: {}",
            log.dump()
        );
        assert_eq!(inst.core().time, 10.0);
    }
}

#[test]
fn outputs_read_nan_with_ok_from_the_chosen_time() {
    let log = Log::default();
    let mut inst = initialized(&log, "nan@10");
    assert_eq!(step(&mut inst, 0.0), Status::Ok);
    let (s, before) = p_sl(&mut inst);
    assert_eq!(s, Status::Ok);
    assert!(before.is_finite());
    assert_eq!(step(&mut inst, 5.0), Status::Ok);
    let (s, after) = p_sl(&mut inst);
    assert_eq!(s, Status::Ok, "a silent NaN, as a broken FMU returns it");
    assert!(after.is_nan());
    // Other outputs stay finite.
    let mut t_br = [0.0];
    assert_eq!(inst.get_real(&[vr::STATE + 22], &mut t_br), Status::Ok);
    assert!(t_br[0].is_finite());
}

#[test]
fn a_step_stalls_once_at_the_chosen_time() {
    let log = Log::default();
    let mut inst = initialized(&log, "stall@5:0.3");
    let timed = |inst: &mut PlantInstance, t: f64| {
        let started = Instant::now();
        assert_eq!(step(inst, t), Status::Ok);
        started.elapsed()
    };
    assert!(timed(&mut inst, 0.0) < Duration::from_millis(250));
    assert!(timed(&mut inst, 5.0) >= Duration::from_millis(300));
    assert!(timed(&mut inst, 10.0) < Duration::from_millis(250));
}

#[test]
fn a_panic_at_the_chosen_time_is_reported_as_fmi2_error() {
    let log = Log::default();
    let mut inst = initialized(&log, "panic@5");
    assert_eq!(step(&mut inst, 0.0), Status::Ok);
    assert_eq!(step(&mut inst, 5.0), Status::Error);
    assert!(
        log.contains(
            ERROR,
            "internal error (panic: fmi2DoStep: injected fault Panic"
        ),
        "{}",
        log.dump()
    );
}
