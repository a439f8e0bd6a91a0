//! Golden closed loops (issue 17, item 6): a short P1 and P2 window of Case 1 through the real
//! `ies.fmu`, its final indices of eq. (14) and a few of its samples compared with the values
//! committed in `tests/golden/closed_loop.json`.
//!
//! A change that moves a controller's behaviour fails here even when every shape test passes.
//! The tolerance is relative, [`REL_TOL`] (absolute below one unit): far below any change of
//! behaviour, above the rounding a reordered floating-point sum may bring. When a change of
//! behaviour is intended, regenerate the snapshot with
//! `IES_UPDATE_GOLDEN=1 cargo test -p harness --test golden` and give the reason in the
//! commit message.
//!
//! Needs the packed FMU, found as `ies run` finds it: `$IES_FMU`, else
//! `<target dir>/fmu/ies.fmu` (`cargo xtask fmu`; `tests/run-all.sh` builds it first).

use std::path::PathBuf;

use controllers::problems::{build, Problem, Setup};
use fmi_import::Fmu;
use harness::closed_loop::{run, RunInputs, RunOutput, RunSettings};
use harness::locate::locate_fmu;
use plant_model::index::{u, x};
use plant_model::Plant;
use scenario::Scenario;
use schedule::{plan_day, ScheduleSettings};
use serde_json::{json, Value};

/// Relative tolerance of every compared value (absolute for values below 1).
const REL_TOL: f64 = 1e-6;
/// The window: Case 1 (25 % capacity) from 13:00, two minutes at 5 s steps.
const T0_S: f64 = 13.0 * 3600.0;
const DURATION_S: f64 = 120.0;
const CAPACITY: f64 = 0.25;
/// The samples compared besides the final indices.
const SAMPLES: [usize; 4] = [1, 6, 12, 24];

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/closed_loop.json")
}

/// `problem` on the window through `fmu`.
fn closed_loop(fmu: &Fmu, problem: Problem) -> RunOutput {
    let plant = Plant::default();
    let day = Scenario::default_day().unwrap();
    let realization = day.realize(CAPACITY).unwrap();
    let plan = plan_day(&plant, &day, &ScheduleSettings::for_capacity(CAPACITY)).unwrap();
    let setup = Setup::new(plant, day.clone(), realization.clone(), plan.clone()).unwrap();
    let mut controller = build(problem, &setup).unwrap();
    let settings = RunSettings {
        t0: T0_S,
        duration: DURATION_S,
        step: 5.0,
    };
    run(
        RunInputs::new(fmu, &day, &realization, &plan),
        controller.as_mut(),
        &settings,
        |_, _, _| {},
    )
    .unwrap()
}

/// What is compared of a run: the final indices and, at each of [`SAMPLES`], the measured
/// P_sl, T_br, C_soc and C_sot and the applied G_ff, G_ec and P_bar.
fn snapshot(out: &RunOutput) -> Value {
    let samples: Vec<Value> = SAMPLES
        .iter()
        .map(|&k| {
            let r = &out.records[k];
            json!({
                "k": k,
                "time": r.time,
                "p_sl": r.p_sl,
                "T_br": r.x[x::T_BR],
                "C_soc": r.x[x::C_SOC],
                "C_sot": r.x[x::C_SOT],
                "G_ff": r.u[u::G_FF],
                "G_ec": r.u[u::G_EC],
                "P_bar": r.u[u::P_BAR],
            })
        })
        .collect();
    json!({
        "records": out.records.len(),
        "kpis": serde_json::to_value(out.kpis).unwrap(),
        "samples": samples,
    })
}

/// Every number of `got` within [`REL_TOL`] of `want`, every other value equal; the paths of
/// the differences.
fn differences(path: &str, want: &Value, got: &Value, out: &mut Vec<String>) {
    match (want, got) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            if (a - b).abs() > REL_TOL * a.abs().max(1.0) {
                out.push(format!("{path}: committed {a}, now {b}"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                match b.get(k) {
                    Some(vb) => differences(&format!("{path}.{k}"), va, vb, out),
                    None => out.push(format!("{path}.{k}: missing")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                out.push(format!("{path}.{k}: not in the snapshot"));
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                differences(&format!("{path}[{i}]"), va, vb, out);
            }
        }
        _ if want == got => {}
        _ => out.push(format!("{path}: committed {want}, now {got}")),
    }
}

#[test]
fn p1_and_p2_closed_loops_match_the_committed_snapshot() {
    let fmu = Fmu::open(locate_fmu(None).expect("ies.fmu")).expect("open ies.fmu");
    let got = json!({
        "window": {"t0_s": T0_S, "duration_s": DURATION_S, "capacity": CAPACITY},
        "P1": snapshot(&closed_loop(&fmu, Problem::P1)),
        "P2": snapshot(&closed_loop(&fmu, Problem::P2)),
    });
    let path = golden_path();
    if std::env::var_os("IES_UPDATE_GOLDEN").is_some() {
        let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
        std::fs::write(&path, text).expect("write the snapshot");
        return;
    }
    let text = std::fs::read_to_string(&path).expect("read tests/golden/closed_loop.json");
    let want: Value = serde_json::from_str(&text).expect("the snapshot is JSON");
    let mut diffs = Vec::new();
    differences("", &want, &got, &mut diffs);
    assert!(
        diffs.is_empty(),
        "the closed loops moved from the committed snapshot (relative tolerance {REL_TOL}):\n{}",
        diffs.join("\n")
    );
}

#[test]
fn the_comparison_sees_a_moved_value() {
    let want = json!({"kpis": {"E_glb": 2127.0}, "samples": [{"p_sl": 0.5}]});
    let mut diffs = Vec::new();
    differences("", &want, &want, &mut diffs);
    assert!(diffs.is_empty());
    let moved = json!({"kpis": {"E_glb": 2127.01}, "samples": [{"p_sl": 0.5}]});
    differences("", &want, &moved, &mut diffs);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    let within = json!({"kpis": {"E_glb": 2127.0 * (1.0 + 1e-8)}, "samples": [{"p_sl": 0.5}]});
    let mut none = Vec::new();
    differences("", &want, &within, &mut none);
    assert!(none.is_empty(), "{none:?}");
}
