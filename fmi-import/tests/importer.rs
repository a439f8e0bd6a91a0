//! The importer against a real foreign FMU (a C model compiled by the test, see
//! `tests/fixtures/lag.c`) and against deliberately broken FMUs.

mod common;

use std::sync::{Mutex, OnceLock};

use common::{lag_fmu, model_description, scratch, zip_entries, GUID};
use fmi_import::{CommunicationGrid, Error, Fmu, Phase, Status, Value};

/// Captures every log record so tests can check that FMU messages arrive formatted.
struct Capture(Mutex<Vec<String>>);

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata<'_>) -> bool {
        true
    }
    fn log(&self, record: &log::Record<'_>) {
        if record.target() == fmi_import::LOG_TARGET {
            self.0.lock().unwrap().push(record.args().to_string());
        }
    }
    fn flush(&self) {}
}

fn captured() -> &'static Capture {
    static CAPTURE: OnceLock<&'static Capture> = OnceLock::new();
    CAPTURE.get_or_init(|| {
        let c: &'static Capture = Box::leak(Box::new(Capture(Mutex::new(Vec::new()))));
        log::set_logger(c).unwrap();
        log::set_max_level(log::LevelFilter::Trace);
        c
    })
}

/// The lag model's explicit Euler, computed here independently of the FMU.
fn euler_reference(x0: f64, u: f64, tau: f64, h: f64, steps: usize) -> f64 {
    let nsub = ((h / 0.01) - 1e-9).ceil().max(1.0) as usize;
    let dt = h / nsub as f64;
    let mut x = x0;
    for _ in 0..steps {
        for _ in 0..nsub {
            x += dt * (u - x) / tau;
        }
    }
    x
}

fn initialized(fmu: &Fmu, name: &str) -> fmi_import::Instance {
    let mut inst = fmu.instantiate(name, false).unwrap();
    inst.setup_experiment(None, 0.0, Some(100.0)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst
}

#[test]
fn simulates_and_matches_an_independent_euler() {
    let fmu = Fmu::open(lag_fmu("simulate")).unwrap();
    assert_eq!(fmu.binary_version(), "2.0");
    assert_eq!(fmu.types_platform(), "default");
    let md = fmu.model_description();
    assert_eq!(md.guid, GUID);
    assert_eq!(md.variable("u").unwrap().unit(), Some("kW"));
    let mut inst = fmu.instantiate("sim", false).unwrap();
    inst.setup_experiment(None, 0.0, Some(2.0)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real_by_name("tau", 0.5).unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.set_real_by_name("u", 3.0).unwrap();
    let grid = CommunicationGrid::new(0.0, 0.1).unwrap();
    assert_eq!(grid.steps_until(2.0), 20);
    for k in 0..20 {
        assert_eq!(inst.do_grid_step(&grid, k).unwrap(), Status::Ok);
    }
    let x = inst.get_real_by_name("x").unwrap();
    let reference = euler_reference(1.0, 3.0, 0.5, 0.1, 20);
    assert!((x - reference).abs() < 1e-12, "{x} vs {reference}");
    assert_eq!(inst.get_integer_by_name("n").unwrap(), 20);
    inst.terminate().unwrap();
    assert_eq!(inst.phase(), Phase::Terminated);
}

#[test]
fn grid_points_are_not_accumulated() {
    let grid = CommunicationGrid::new(0.0, 0.1).unwrap();
    let mut accumulated = 0.0_f64;
    for _ in 0..1_000_000 {
        accumulated += 0.1;
    }
    assert_eq!(grid.time(1_000_000), 100_000.0);
    assert!(
        (accumulated - 100_000.0).abs() > 1e-7,
        "accumulation drifts"
    );
    assert!(CommunicationGrid::new(0.0, 0.0).is_err());
    assert!(CommunicationGrid::new(f64::NAN, 0.1).is_err());
    // A long run stays within the FMU's 1e-9 relative time check.
    let fmu = Fmu::open(lag_fmu("grid")).unwrap();
    let mut inst = initialized(&fmu, "grid");
    let grid = CommunicationGrid::new(0.0, 0.001).unwrap();
    for k in 0..grid.steps_until(20.0) {
        inst.do_grid_step(&grid, k).unwrap();
    }
    assert_eq!(inst.get_integer_by_name("n").unwrap(), 20_000);
}

#[test]
fn get_and_set_every_type_by_name_and_reference() {
    let fmu = Fmu::open(lag_fmu("types")).unwrap();
    let mut inst = initialized(&fmu, "types");
    inst.set_integer_by_name("bias", 4).unwrap();
    assert_eq!(inst.get_integer_by_name("bias").unwrap(), 4);
    inst.set_boolean_by_name("on", false).unwrap();
    assert!(!inst.get_boolean_by_name("on").unwrap());
    inst.set_string_by_name("label", "zone 1 ✓").unwrap();
    assert_eq!(inst.get_string_by_name("label").unwrap(), "zone 1 ✓");
    inst.set_real(&[0, 3], &[1.5, 7.0]).unwrap();
    let mut v = [0.0; 2];
    inst.get_real(&[3, 0], &mut v).unwrap();
    assert_eq!(v, [7.0, 1.5]);
    inst.set("u", &Value::Real(2.5)).unwrap();
    assert_eq!(inst.get("u").unwrap(), Value::Real(2.5));
    assert_eq!(inst.get("label").unwrap(), Value::String("zone 1 ✓".into()));
    // `on` is false: a step leaves x unchanged.
    inst.do_step(0.0, 0.5).unwrap();
    assert_eq!(inst.get_real_by_name("x").unwrap(), 1.0);

    assert!(matches!(
        inst.get_real_by_name("nope"),
        Err(Error::UnknownVariable { name }) if name == "nope"
    ));
    assert!(matches!(
        inst.set_real_by_name("bias", 1.0),
        Err(Error::TypeMismatch {
            actual: "Integer",
            requested: "Real",
            ..
        })
    ));
    assert!(matches!(
        inst.set_real(&[0, 1], &[1.0]),
        Err(Error::LengthMismatch {
            references: 2,
            values: 1
        })
    ));
    assert!(matches!(
        inst.set_string_by_name("label", "a\0b"),
        Err(Error::InvalidValue(_))
    ));
}

#[test]
fn instances_are_independent_and_move_between_threads() {
    let fmu = Fmu::open(lag_fmu("threads")).unwrap();
    let mut a = initialized(&fmu, "a");
    let mut b = initialized(&fmu, "b");
    a.set_real_by_name("u", 10.0).unwrap();
    b.set_real_by_name("u", -10.0).unwrap();
    // The Fmu handle may go: the library stays loaded while instances live.
    drop(fmu);
    let handle = std::thread::spawn(move || {
        for k in 0..10u32 {
            a.do_step(f64::from(k) * 0.1, 0.1).unwrap();
        }
        a
    });
    for k in 0..10u32 {
        b.do_step(f64::from(k) * 0.1, 0.1).unwrap();
    }
    let mut a = handle.join().unwrap();
    let xa = a.get_real_by_name("x").unwrap();
    let xb = b.get_real_by_name("x").unwrap();
    assert!((xa - euler_reference(1.0, 10.0, 2.0, 0.1, 10)).abs() < 1e-12);
    assert!((xb - euler_reference(1.0, -10.0, 2.0, 0.1, 10)).abs() < 1e-12);
}

#[test]
fn the_same_file_opened_twice_is_extracted_twice() {
    let path = lag_fmu("twice");
    let one = Fmu::open(&path).unwrap();
    let two = Fmu::open(&path).unwrap();
    assert_ne!(one.unpacked_dir(), two.unpacked_dir());
    let dir = one.unpacked_dir().to_path_buf();
    assert!(dir.join("resources/readme.txt").is_file());
    drop(one);
    assert!(
        !dir.exists(),
        "the extraction folder is removed with the last user"
    );
}

#[test]
fn fmu_state_save_restore_serialize() {
    let fmu = Fmu::open(lag_fmu("state")).unwrap();
    let mut inst = initialized(&fmu, "state");
    inst.set_real_by_name("u", 2.0).unwrap();
    inst.do_step(0.0, 0.3).unwrap();
    let saved = inst.save_state().unwrap();
    let x_saved = inst.get_real_by_name("x").unwrap();
    inst.do_step(0.3, 0.2).unwrap();
    assert_ne!(inst.get_real_by_name("x").unwrap(), x_saved);
    inst.restore_state(&saved).unwrap();
    assert_eq!(inst.get_real_by_name("x").unwrap(), x_saved);
    // The restored time is 0.3: stepping from there is legal again.
    inst.do_step(0.3, 0.2).unwrap();

    let bytes = inst.serialize_state(&saved).unwrap();
    let mut other = initialized(&fmu, "other");
    let restored = other.deserialize_state(&bytes).unwrap();
    other.restore_state(&restored).unwrap();
    assert_eq!(other.get_real_by_name("x").unwrap(), x_saved);
    assert!(matches!(
        other.deserialize_state(&bytes[..3]),
        Err(Error::Call { function: "fmi2DeSerializeFMUstate", status: Status::Error, last_message: Some(m), .. })
            if m.contains("expected")
    ));

    // A handle is bound to its instance and dies when freed.
    assert!(matches!(
        other.restore_state(&saved),
        Err(Error::InvalidState)
    ));
    assert_eq!(inst.get_integer_by_name("live_states").unwrap(), 1);
    inst.free_state(saved).unwrap();
    assert_eq!(inst.get_integer_by_name("live_states").unwrap(), 0);
}

#[test]
fn state_reuse_does_not_grow_memory_over_100k_cycles() {
    let fmu = Fmu::open(lag_fmu("rss")).unwrap();
    let mut inst = initialized(&fmu, "rss");
    let state = inst.save_state().unwrap();
    // Warm up allocator and page tables.
    for _ in 0..1_000 {
        inst.update_state(&state).unwrap();
        inst.restore_state(&state).unwrap();
    }
    let before = common::rss_bytes();
    for _ in 0..100_000 {
        inst.update_state(&state).unwrap();
        inst.restore_state(&state).unwrap();
    }
    let after = common::rss_bytes();
    assert_eq!(inst.get_integer_by_name("live_states").unwrap(), 1);
    let growth = after.saturating_sub(before);
    eprintln!("RSS over 100k update/restore cycles: {before} -> {after} bytes (+{growth})");
    assert!(growth < 256 * 1024, "RSS grew by {growth} bytes");

    // Fresh save + free each time does not leak either.
    let before = common::rss_bytes();
    for _ in 0..100_000 {
        let s = inst.save_state().unwrap();
        inst.free_state(s).unwrap();
    }
    let after = common::rss_bytes();
    assert_eq!(inst.get_integer_by_name("live_states").unwrap(), 1);
    let growth = after.saturating_sub(before);
    eprintln!("RSS over 100k save/free cycles: {before} -> {after} bytes (+{growth})");
    assert!(growth < 256 * 1024, "RSS grew by {growth} bytes");
}

#[test]
fn states_are_freed_when_the_instance_is_dropped() {
    let fmu = Fmu::open(lag_fmu("drop-states")).unwrap();
    let mut inst = initialized(&fmu, "drop-states");
    let _a = inst.save_state().unwrap();
    let _b = inst.save_state().unwrap();
    assert_eq!(inst.get_integer_by_name("live_states").unwrap(), 2);
    drop(inst); // frees both (the FMU's own counter is gone with it; no crash is the check here)
    let mut again = initialized(&fmu, "again");
    assert_eq!(again.get_integer_by_name("live_states").unwrap(), 0);
}

#[test]
fn discard_reports_the_last_successful_time() {
    let fmu = Fmu::open(lag_fmu("discard")).unwrap();
    let mut inst = initialized(&fmu, "discard");
    inst.set_real_by_name("discard_at", 0.25).unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    inst.do_step(0.1, 0.1).unwrap();
    let err = inst.do_step(0.2, 0.1).unwrap_err();
    match &err {
        Error::Call {
            function: "fmi2DoStep",
            status: Status::Discard,
            last_successful_time: Some(t),
            last_message: Some(m),
        } => {
            assert!((t - 0.2).abs() < 1e-15, "{t}");
            assert!(m.contains("discard_at=0.25"), "{m}");
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("last successful time 0.2"));
    assert_eq!(inst.boolean_status_terminated(), Some(false));
    // Discard does not make the instance unusable: a smaller step goes through.
    inst.do_step(0.2, 0.05).unwrap();
}

#[test]
fn error_status_makes_the_instance_unusable_until_restored() {
    let fmu = Fmu::open(lag_fmu("error")).unwrap();
    let mut inst = initialized(&fmu, "error");
    let good = inst.save_state().unwrap();
    let err = inst.do_step(5.0, 0.1).unwrap_err();
    assert!(matches!(
        &err,
        Error::Call { function: "fmi2DoStep", status: Status::Error, last_message: Some(m), .. }
            if m.contains("is not the FMU time")
    ));
    assert_eq!(inst.phase(), Phase::Error);
    assert!(matches!(
        inst.do_step(0.0, 0.1),
        Err(Error::Unusable(Status::Error))
    ));
    // Getting values and rolling back remain allowed (FMI 2.0.5 §2.1.3).
    assert_eq!(inst.get_real_by_name("x").unwrap(), 1.0);
    inst.restore_state(&good).unwrap();
    inst.do_step(0.0, 0.1).unwrap();
}

#[test]
fn fmu_log_messages_reach_the_log_crate_formatted() {
    let capture = captured();
    let fmu = Fmu::open(lag_fmu("log")).unwrap();
    let inst = fmu.instantiate("logged-instance", true).unwrap();
    let lines = capture.0.lock().unwrap().clone();
    let line = lines
        .iter()
        .find(|l| l.contains("[logged-instance]"))
        .unwrap_or_else(|| panic!("no message in {lines:?}"));
    assert!(
        line.contains("instantiated logged-instance at 100% (resources file:///"),
        "{line}"
    );
    assert!(line.contains("n=42"), "{line}");
    drop(inst);
}

#[test]
fn guid_mismatch_is_reported_with_the_fmus_reason() {
    let path = scratch("fmu").join("guid.fmu");
    zip_entries(
        &path,
        &[
            (
                "modelDescription.xml",
                model_description("{not-the-binary}", "2.0", "lag").into_bytes(),
            ),
            (
                "binaries/linux64/lag.so",
                std::fs::read(common::lag_binary()).unwrap(),
            ),
        ],
    );
    let fmu = Fmu::open(&path).unwrap();
    let err = fmu.instantiate("g", false).unwrap_err();
    assert!(
        matches!(
            &err,
            Error::InstantiationFailed { guid, last_message: Some(m), .. }
                if guid == "{not-the-binary}" && m.contains("does not match")
        ),
        "{err}"
    );
}

#[test]
fn missing_symbol_is_named() {
    let path = common::lag_variant_fmu("nostep", &["-DOMIT_DOSTEP"]);
    assert!(matches!(
        Fmu::open(&path),
        Err(Error::MissingSymbol {
            symbol: "fmi2DoStep"
        })
    ));
}

#[test]
fn broken_archives_give_typed_errors() {
    let dir = scratch("broken");
    let binary = std::fs::read(common::lag_binary()).unwrap();
    let md = |v: &str| model_description(GUID, v, "lag").into_bytes();

    assert!(matches!(
        Fmu::open(dir.join("does-not-exist.fmu")),
        Err(Error::FileNotFound { .. })
    ));

    let not_zip = dir.join("not-zip.fmu");
    std::fs::write(&not_zip, b"this is not a zip archive").unwrap();
    assert!(matches!(Fmu::open(&not_zip), Err(Error::NotAZip { .. })));

    let no_md = dir.join("no-md.fmu");
    zip_entries(&no_md, &[("binaries/linux64/lag.so", binary.clone())]);
    assert!(matches!(
        Fmu::open(&no_md),
        Err(Error::NoModelDescription { .. })
    ));

    let malformed = dir.join("malformed.fmu");
    let mut cut = md("2.0");
    cut.truncate(cut.len() - 40);
    zip_entries(&malformed, &[("modelDescription.xml", cut)]);
    assert!(matches!(Fmu::open(&malformed), Err(Error::MalformedXml(_))));

    let v3 = dir.join("v3.fmu");
    zip_entries(&v3, &[("modelDescription.xml", md("3.0"))]);
    assert!(matches!(
        Fmu::open(&v3),
        Err(Error::UnsupportedVersion { found }) if found == "3.0"
    ));

    let me_only = dir.join("me-only.fmu");
    let xml = model_description(GUID, "2.0", "lag").replace("<CoSimulation", "<ModelExchange");
    zip_entries(&me_only, &[("modelDescription.xml", xml.into_bytes())]);
    assert!(matches!(Fmu::open(&me_only), Err(Error::NoCoSimulation)));

    let wrong_platform = dir.join("wrong-platform.fmu");
    zip_entries(
        &wrong_platform,
        &[
            ("modelDescription.xml", md("2.0")),
            ("binaries/x86_64-linux/lag.so", binary.clone()),
        ],
    );
    match Fmu::open(&wrong_platform) {
        Err(Error::NoBinary { expected }) => {
            assert!(
                expected.ends_with("binaries/linux64/lag.so"),
                "{expected:?}"
            );
        }
        other => panic!("unexpected {other:?}"),
    }

    let not_elf = dir.join("not-elf.fmu");
    zip_entries(
        &not_elf,
        &[
            ("modelDescription.xml", md("2.0")),
            ("binaries/linux64/lag.so", b"not a shared library".to_vec()),
        ],
    );
    assert!(matches!(Fmu::open(&not_elf), Err(Error::Load { .. })));
}

#[test]
fn simulate_follows_fmpy_rules_for_grid_events_and_inputs() {
    use fmi_import::{simulate, InputTable, SimulationOptions};
    let fmu = Fmu::open(lag_fmu("simulate-fmpy")).unwrap();
    // u ramps 0 → 2 over [0, 1]; bias (discrete) steps to 3 at t = 0.55, off the 0.1 grid.
    let input = InputTable::new(
        vec![0.0, 0.55, 1.0],
        vec!["u".into(), "bias".into()],
        vec![vec![0.0, 1.1, 2.0], vec![0.0, 3.0, 3.0]],
    )
    .unwrap();
    let options = SimulationOptions {
        stop_time: Some(1.0),
        output_interval: Some(0.1),
        start_values: vec![("tau".into(), "0.5".into()), ("label".into(), "run".into())],
        input: Some(input),
        ..SimulationOptions::default()
    };
    let mut calls = 0;
    let result = simulate(&fmu, &options, &mut |_| calls += 1).unwrap();
    assert_eq!(result.names, vec!["x", "n", "live_states"]);
    // 0, 0.1 … 0.5, the event 0.55, 0.6 … 1.0: 12 samples, 11 steps.
    assert_eq!(result.time.len(), 12);
    assert_eq!(calls, 11);
    assert!((result.time[6] - 0.55).abs() < 1e-12);
    assert!((result.time[7] - 0.6).abs() < 1e-12);
    // Replay by hand with the same inputs: u applied at the start of each step (linear),
    // bias after the event.
    let mut x = 1.0;
    for k in 0..11 {
        let (t0, t1) = (result.time[k], result.time[k + 1]);
        let u = if t0 <= 0.55 {
            t0 / 0.55 * 1.1
        } else {
            1.1 + (t0 - 0.55) / 0.45 * 0.9
        };
        let bias = if t0 >= 0.55 - 1e-12 { 3.0 } else { 0.0 };
        let h = t1 - t0;
        let nsub = ((h / 0.01) - 1e-9).ceil().max(1.0) as usize;
        for _ in 0..nsub {
            x += h / nsub as f64 * (u + bias - x) / 0.5;
        }
        assert_eq!(result.rows[k + 1][1], Value::Integer(k as i32 + 1));
        match result.rows[k + 1][0] {
            Value::Real(xr) => assert!((xr - x).abs() < 1e-12, "t = {t1}: {xr} vs {x}"),
            ref other => panic!("{other:?}"),
        }
    }
    // A start value for a variable that does not exist is an error, not ignored.
    let bad = SimulationOptions {
        start_values: vec![("nope".into(), "1".into())],
        ..SimulationOptions::default()
    };
    assert!(matches!(
        simulate(&fmu, &bad, &mut |_| {}),
        Err(Error::UnknownVariable { .. })
    ));
}

#[test]
fn a_step_within_its_limit_equals_a_plain_step() {
    let fmu = Fmu::open(lag_fmu("within")).unwrap();
    let (mut plain, mut limited) = (initialized(&fmu, "plain"), initialized(&fmu, "limited"));
    for inst in [&mut plain, &mut limited] {
        inst.set_real_by_name("u", 3.0).unwrap();
    }
    let limit = std::time::Duration::from_secs(30);
    for k in 0..10 {
        let t = f64::from(k) * 0.1;
        assert_eq!(plain.do_step(t, 0.1).unwrap(), Status::Ok);
        assert_eq!(limited.do_step_within(t, 0.1, limit).unwrap(), Status::Ok);
    }
    assert_eq!(
        plain.get_real_by_name("x").unwrap().to_bits(),
        limited.get_real_by_name("x").unwrap().to_bits()
    );
    // Errors of the FMU arrive as from a plain step: a communication point off the FMU's time.
    let e = limited.do_step_within(5.0, 0.1, limit).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Call {
                function: "fmi2DoStep",
                status: Status::Error,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(limited.phase(), Phase::Error);
}

#[test]
fn a_step_that_never_returns_abandons_its_instance_at_the_limit() {
    let fmu = Fmu::open(common::lag_variant_fmu("hang", &["-DHANG_PAST_DISCARD"])).unwrap();
    let mut inst = initialized(&fmu, "hang");
    inst.set_real_by_name("discard_at", 0.25).unwrap();
    let limit = std::time::Duration::from_millis(200);
    assert_eq!(inst.do_step_within(0.0, 0.1, limit).unwrap(), Status::Ok);
    let before = fmi_import::abandoned_instances();
    let start = std::time::Instant::now();
    let e = inst.do_step_within(0.1, 0.2, limit).unwrap_err();
    let waited = start.elapsed();
    assert!(
        matches!(e, Error::StepTimedOut { time, step, .. } if time == 0.1 && step == 0.2),
        "{e}"
    );
    assert!(e.to_string().contains("did not return within 0.2 s"), "{e}");
    // It waited for the limit, not for the step (which never ends).
    assert!(waited >= limit, "{waited:?}");
    assert!(waited < std::time::Duration::from_secs(20), "{waited:?}");
    assert_eq!(inst.phase(), Phase::Abandoned);
    assert!(fmi_import::abandoned_instances() > before);
    // Nothing may be called on it any more, not even a query.
    let e = inst.get_real_by_name("x").unwrap_err();
    assert!(matches!(e, Error::Abandoned { .. }), "{e}");
    let e = inst.do_step(0.1, 0.2).unwrap_err();
    assert!(matches!(e, Error::Abandoned { .. }), "{e}");
    // Dropping it and the FMU frees nothing under the running call: another instance of the
    // same binary still works afterwards.
    drop(inst);
    let dir = fmu.unpacked_dir().to_path_buf();
    drop(fmu);
    assert!(dir.is_dir(), "the running step's FMU stays extracted");
    let again = Fmu::open(common::lag_variant_fmu("hang", &["-DHANG_PAST_DISCARD"])).unwrap();
    let mut other = initialized(&again, "after");
    assert_eq!(other.do_step(0.0, 0.1).unwrap(), Status::Ok);
    // The stuck step's folder is the caller's to remove before it exits.
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dropping_an_instance_terminates_it_only_while_stepping() {
    // fmi2Terminate is allowed while stepping, not in initialization mode; the fixture logs
    // each call ("terminated ..." or "illegal call sequence"), so the log shows what Drop did.
    let capture = captured();
    let fmu = Fmu::open(lag_fmu("drop-terminate")).unwrap();
    let lines_of = |name: &str| -> Vec<String> {
        let tag = format!("[{name}]");
        let lines = capture.0.lock().unwrap();
        lines.iter().filter(|l| l.contains(&tag)).cloned().collect()
    };
    let terminations = |name: &str| -> Vec<String> {
        lines_of(name)
            .into_iter()
            .filter(|l| l.contains(": terminated ") || l.contains("fmi2Terminate:"))
            .collect()
    };

    // The fixture refuses a terminate in initialization mode, so the case below can fail.
    let mut probe = fmu.instantiate("drop-probe", true).unwrap();
    probe.setup_experiment(None, 0.0, None).unwrap();
    probe.enter_initialization_mode().unwrap();
    assert!(probe.terminate().is_err());
    assert!(
        terminations("drop-probe")
            .iter()
            .any(|l| l.contains("fmi2Terminate: illegal call sequence")),
        "{:?}",
        lines_of("drop-probe")
    );
    drop(probe);

    // Dropped in initialization mode (a run refused before its first step): no terminate.
    let mut init = fmu.instantiate("drop-in-init", true).unwrap();
    init.setup_experiment(None, 0.0, None).unwrap();
    init.enter_initialization_mode().unwrap();
    assert_eq!(init.phase(), Phase::Initialization);
    drop(init);
    assert!(
        terminations("drop-in-init").is_empty(),
        "{:?}",
        lines_of("drop-in-init")
    );

    // Dropped after instantiation only: no terminate either.
    drop(fmu.instantiate("drop-instantiated", true).unwrap());
    assert!(terminations("drop-instantiated").is_empty());

    // Dropped while stepping: terminated once, at the time reached.
    let mut stepping = fmu.instantiate("drop-stepping", true).unwrap();
    stepping.setup_experiment(None, 0.0, None).unwrap();
    stepping.enter_initialization_mode().unwrap();
    stepping.exit_initialization_mode().unwrap();
    stepping.do_step(0.0, 0.25).unwrap();
    drop(stepping);
    assert_eq!(
        terminations("drop-stepping"),
        ["[drop-stepping] logAll: terminated drop-stepping at t = 0.25".to_owned()]
    );

    // Terminated by the caller, then dropped: not terminated a second time.
    let mut done = fmu.instantiate("drop-terminated", true).unwrap();
    done.setup_experiment(None, 0.0, None).unwrap();
    done.enter_initialization_mode().unwrap();
    done.exit_initialization_mode().unwrap();
    done.do_step(0.0, 0.1).unwrap();
    done.terminate().unwrap();
    drop(done);
    assert_eq!(
        terminations("drop-terminated").len(),
        1,
        "{:?}",
        lines_of("drop-terminated")
    );
}

#[test]
fn a_fractional_value_for_an_integer_or_boolean_input_is_refused_with_its_row_and_time() {
    use fmi_import::simulation::check_inputs;
    use fmi_import::{simulate, InputTable, SimulationOptions};
    let fmu = Fmu::open(lag_fmu("fractional")).unwrap();
    // bias is an Integer input, on a Boolean one; u (Real) may take any value.
    for (column, values, row, time, value, kind) in [
        ("bias", [0.0, 3.0, 0.5], 2, 1.0, 0.5, "Integer"),
        ("bias", [0.0, -2.25, 1.0], 1, 0.5, -2.25, "Integer"),
        ("on", [1.0, 0.999, 1.0], 1, 0.5, 0.999, "Boolean"),
        ("bias", [0.0, 3e10, 1.0], 1, 0.5, 3e10, "Integer"),
    ] {
        let table = || {
            InputTable::new(
                vec![0.0, 0.5, 1.0],
                vec!["u".into(), column.into()],
                vec![vec![0.25, 0.5, 0.75], values.to_vec()],
            )
            .unwrap()
        };
        let check = |e: Error| match e {
            Error::FractionalInput {
                name,
                kind: k,
                row: r,
                time: t,
                value: v,
            } => {
                assert_eq!((name.as_str(), k, r, t), (column, kind, row, time));
                assert_eq!(v, value);
            }
            other => panic!("{column} {values:?}: {other:?}"),
        };
        check(check_inputs(fmu.model_description(), &table()).expect_err("fractional"));
        // simulate refuses it before any step (nothing truncated, nothing run).
        let options = SimulationOptions {
            stop_time: Some(1.0),
            output_interval: Some(0.5),
            input: Some(table()),
            ..SimulationOptions::default()
        };
        let mut steps = 0;
        check(simulate(&fmu, &options, &mut |_| steps += 1).expect_err("fractional"));
        assert_eq!(steps, 0);
    }
    // Whole numbers in the same columns are accepted.
    let whole = InputTable::new(
        vec![0.0, 0.5, 1.0],
        vec!["u".into(), "bias".into(), "on".into()],
        vec![
            vec![0.1, 0.2, 0.3],
            vec![0.0, -2.0, 3.0],
            vec![1.0, 0.0, 1.0],
        ],
    )
    .unwrap();
    check_inputs(fmu.model_description(), &whole).unwrap();
}
