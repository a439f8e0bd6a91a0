//! The same runs through this importer and through the `fmi` crate (feature `fmi-crate`):
//! identical trajectories (1e-12) on the C test FMU and on the project's `ies.fmu`.
#![cfg(feature = "fmi-crate")]

mod common;

use std::path::PathBuf;

use fmi_import::cross_check::{run_fmi_crate, run_fmi_import, FixedRun, Trajectory};
use fmi_import::{Causality, Fmu, VarType};

fn assert_same(a: &Trajectory, b: &Trajectory) {
    assert_eq!(a.len(), b.len());
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "step {k}, output {j}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn lag_fmu_gives_identical_trajectories() {
    let path = common::lag_fmu("fmi-crate");
    let run = FixedRun {
        start_time: 0.0,
        step: 0.1,
        steps: 50,
        real_inputs: vec![("u".into(), 3.0)],
        real_outputs: vec!["x".into(), "u".into()],
    };
    let ours = run_fmi_import(&path, &run).unwrap();
    let theirs = run_fmi_crate(&path, &run).unwrap();
    assert_eq!(ours.len(), 51);
    // x(5 s) ≈ 3 − 2 e^(−5/2) = 2.836 for tau = 2 s.
    assert!((ours[50][0] - 2.836).abs() < 0.01, "x(5) = {}", ours[50][0]);
    assert_same(&ours, &theirs);
}

/// `ies.fmu`: `$IES_FMU`, else `<target dir>/fmu/ies.fmu` (built by `cargo xtask fmu`).
fn ies_fmu() -> PathBuf {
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

#[test]
fn ies_fmu_gives_identical_trajectories() {
    let path = ies_fmu();
    let md = Fmu::open(&path).unwrap().model_description().clone();
    // Every Real input at 0.9 × its start value (a move away from the nominal point), one hour
    // in 60 s steps, all Real outputs recorded.
    let real_inputs: Vec<(String, f64)> = md
        .inputs()
        .filter(|v| v.var_type() == VarType::Real)
        .filter_map(|v| match v.start() {
            Some(fmi_import::Value::Real(s)) => Some((v.name.clone(), 0.9 * s)),
            _ => None,
        })
        .collect();
    let real_outputs: Vec<String> = md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.var_type() == VarType::Real)
        .map(|v| v.name.clone())
        .collect();
    assert!(!real_inputs.is_empty() && !real_outputs.is_empty());
    let run = FixedRun {
        start_time: 0.0,
        step: 60.0,
        steps: 60,
        real_inputs,
        real_outputs,
    };
    let ours = run_fmi_import(&path, &run).unwrap();
    let theirs = run_fmi_crate(&path, &run).unwrap();
    assert!(ours[0] != ours[60], "the plant moved");
    assert_same(&ours, &theirs);
}
