//! A panic inside the FMU goes to the instance's logger, never to the host's panic hook (whose
//! default prints to stderr); panics of the host still reach the host's hook. One test in its
//! own binary: panic hooks are process-wide.

mod common;

use std::ffi::c_void;
use std::sync::Mutex;

use common::{Log, ERROR};
use ies::ffi::guard_instance;
use ies::instance::PlantInstance;
use ies::logger::Logger;
use ies::state_machine::Function;
use ies::types::{InterfaceType, Status};

static HOST: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn instance(log: &Log) -> PlantInstance {
    let env = std::ptr::from_ref::<Log>(log).cast_mut().cast::<c_void>();
    let logger = Logger::new(Some(common::logger()), env, "panics", false);
    PlantInstance::new(
        "panics",
        InterfaceType::CoSimulation,
        &common::guid(),
        logger,
    )
    .expect("instance")
}

#[test]
fn fmu_panics_reach_the_logger_and_host_panics_the_host_hook() {
    std::panic::set_hook(Box::new(|info| {
        // Also printed, so that a failing assertion of this test shows.
        eprintln!("host hook: {info}");
        HOST.lock().unwrap().push(info.to_string());
    }));
    let log = Log::default();
    let mut inst = instance(&log);
    let status = guard_instance(&mut inst, Function::SetReal, |_| {
        panic!("deliberate panic inside the FMU")
    });
    assert_eq!(status, Status::Error);
    assert!(
        log.contains(ERROR, "deliberate panic inside the FMU")
            && log.contains(ERROR, "panic_hook.rs"),
        "the logger gets the message and its location: {}",
        log.dump()
    );
    // The same on another thread.
    let log2 = Log::default();
    std::thread::scope(|s| {
        s.spawn(|| {
            let mut other = instance(&log2);
            let status = guard_instance(&mut other, Function::SetReal, |_| {
                panic!("second panic inside the FMU")
            });
            assert_eq!(status, Status::Error);
        });
    });
    assert!(log2.contains(ERROR, "second panic inside the FMU"));
    assert!(
        HOST.lock().unwrap().is_empty(),
        "the host hook saw an FMU panic: {:?}",
        HOST.lock().unwrap()
    );

    // The host's own panics still go to its hook, which is still installed (chained).
    let r = std::panic::catch_unwind(|| panic!("the host's own panic"));
    assert!(r.is_err());
    let seen = HOST.lock().unwrap().clone();
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert!(seen[0].contains("the host's own panic"), "{seen:?}");
}
