//! The closed-loop master through the real `ies.fmu`: the open-loop day-ahead plan for one hour.
//!
//! Needs the packed FMU (`cargo xtask fmu`; `tests/run-all.sh` builds it first). Its location
//! is `$IES_FMU`, else `<target dir>/fmu/ies.fmu`.

use std::path::PathBuf;

use controllers::closed_loop::SchedulePlayback;
use fmi_import::Fmu;
use harness::closed_loop::{run, RunInputs, RunOutput, RunSettings};
use plant_model::{Integrator, Plant};
use scenario::Scenario;
use schedule::Schedule;
use schedule::{plan_day, ScheduleSettings};

fn fmu_path() -> PathBuf {
    if let Some(p) = std::env::var_os("IES_FMU") {
        return PathBuf::from(p);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"));
    let path = target.join("fmu/ies.fmu");
    assert!(
        path.is_file(),
        "{} is missing: build it with `cargo xtask fmu` (tests/run-all.sh does)",
        path.display()
    );
    path
}

/// The open-loop day-ahead plan for capacity `capacity`, played through `ies.fmu` from `t0`
/// for `duration` s at 5 s steps, counting the progress callbacks.
fn play_plan(capacity: f64, t0: f64, duration: f64) -> (Fmu, Schedule, RunOutput, usize) {
    let fmu = Fmu::open(fmu_path()).expect("open ies.fmu");
    let day = Scenario::default_day().unwrap();
    let realization = day.realize(capacity).unwrap();
    let plan = plan_day(
        &Plant::default(),
        &day,
        &ScheduleSettings::for_capacity(capacity),
    )
    .unwrap();
    let mut controller = SchedulePlayback::new(plan.clone());
    let settings = RunSettings {
        t0,
        duration,
        step: 5.0,
    };
    let mut calls = 0;
    let out = run(
        RunInputs::new(&fmu, &day, &realization, &plan),
        &mut controller,
        &settings,
        |_, _, _| calls += 1,
    )
    .expect("closed-loop run");
    (fmu, plan, out, calls)
}

#[test]
fn schedule_playback_for_an_hour_through_the_fmu() {
    let plant = Plant::default();
    let (_fmu, plan, out, calls) = play_plan(0.25, 0.0, 3600.0);
    assert_eq!(out.records.len(), 721);
    assert_eq!(calls, 721);
    for (k, r) in out.records.iter().enumerate() {
        assert_eq!(r.time, k as f64 * 5.0, "communication points are t0 + k h");
    }

    // The indices are the sums of their samples (every point after the first).
    let e_p: f64 = out.records[1..]
        .iter()
        .map(|r| (r.p_sl - r.instruction_kw).abs())
        .sum();
    assert!((out.kpis.e_p - e_p).abs() <= 1e-9 * e_p.max(1.0));
    assert_eq!(out.records.last().unwrap().kpis.samples, 720);
    let f = out.kpis;
    assert!((f.e_glb - (0.05 * f.e_p + 3.5 * f.e_t - 10.0 * f.e_e)).abs() < 1e-9);

    // The FMU's trajectory is the plant model's: integrating the recorded inputs in-process
    // from the FMU's initial state reproduces every recorded state.
    let mut integrator = Integrator::for_plant(&plant, 1e-10).unwrap();
    let mut x = out.records[0].x;
    let typical = plant.typical_magnitudes(&plant.nominal().unwrap());
    let mut worst: f64 = 0.0;
    for pair in out.records.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        integrator
            .integrate(&plant, &mut x, &a.u, &a.z, &a.w, a.time, b.time)
            .unwrap();
        for i in 0..x.len() {
            worst = worst.max((x[i] - b.x[i]).abs() / b.x[i].abs().max(typical[i]));
        }
    }
    assert!(
        worst < 1e-6,
        "FMU vs in-process plant: worst relative error {worst:e}"
    );
    // The applied inputs are the plan's.
    for r in &out.records[..720] {
        assert_eq!(r.u, plan.inputs_at(r.time));
        assert_eq!(r.z, plan.z_at(r.time));
    }
}

#[test]
fn time_series_csv_names_columns_as_the_fmu() {
    let (fmu, _plan, out, _) = play_plan(0.0, 43_200.0, 60.0);
    let mut bytes = Vec::new();
    harness::report::write_csv(&out, &mut bytes).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    let md = fmu.model_description();
    // Every column between `time` and the instruction block is an FMU variable.
    let end = header.iter().position(|h| *h == "xi").unwrap();
    for name in &header[1..end] {
        assert!(md.variable(name).is_ok(), "{name} is not an FMU variable");
    }
    assert_eq!(lines.count(), 13);
    assert_eq!(
        text.lines().nth(1).unwrap().split(',').next(),
        Some("43200")
    );
}
