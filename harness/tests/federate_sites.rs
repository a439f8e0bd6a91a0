//! `ies federate --local --sites 2`: two IES sites (each a plant and its four agents, five
//! processes) and an aggregator, eleven processes around a broker on 127.0.0.1. One grid
//! instruction is split between the sites: both get the same regulation factor (same
//! capacity, the rule of `federation::grid`), their own disturbances (their own seeds), and
//! site 0, which has the base seed, runs exactly the single-site study (its CSV equals the
//! in-process P1's, every column but the solve times). The fleet's figures add up. A fault
//! sent to one site (a late round message at site 1) stays there.

use std::path::Path;
use std::process::Command;

use harness::run::{execute, parse_kinds, Study};
use scenario::{Case, Scenario};

const START_HOUR: f64 = 13.0;
/// Three simulated minutes: 36 fast samples, 3 slow samples.
const HOURS: f64 = 0.05;
/// When site 1's fast2 sends a round message late, s after the start.
const LATE_S: f64 = 30.0;

fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let header = rd.headers().unwrap().iter().map(str::to_string).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn two_sites_under_one_aggregator() {
    let root = tempfile::tempdir().unwrap();
    let fleet = root.path().join("fleet");
    let out = Command::new(env!("CARGO_BIN_EXE_ies"))
        .env("RAYON_NUM_THREADS", "1")
        .args(["federate", "--local", "--sites", "2", "--case", "1"])
        .args(["--start-hour", &START_HOUR.to_string()])
        .args(["--hours", &HOURS.to_string()])
        .args(["--out", fleet.to_str().unwrap()])
        // Site 1's fast2 misses one round message: a fallback counted at site 1 only.
        .args(["--fault", &format!("site1_fast2:late@{LATE_S}")])
        .output()
        .expect("ies runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "ies federate --sites 2 failed:\n{stderr}"
    );
    assert!(stderr.contains("11 federates"), "{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("| fleet |"), "{stdout}");

    let (h0, r0) = rows(&fleet.join("site0").join("P1.csv"));
    let (h1, r1) = rows(&fleet.join("site1").join("P1.csv"));
    assert_eq!(h0, h1);
    assert_eq!(r0.len(), 37);
    let col = |name: &str| h0.iter().position(|c| c == name).unwrap();
    // One instruction: the same xi at both sites; their own disturbances.
    let (xi, p_d) = (col("xi"), col("P_d"));
    assert!(r0.iter().zip(&r1).all(|(a, b)| a[xi] == b[xi]));
    assert!(r0.iter().any(|r| r[xi].parse::<f64>().unwrap() != 0.0));
    assert!(r0.iter().zip(&r1).any(|(a, b)| a[p_d] != b[p_d]));

    // The late message reached site 1's fallbacks; site 0, equal to the in-process run below
    // in every column (its fallbacks included), did not see it.
    let fallbacks = col("fallbacks");
    let late_t = START_HOUR * 3600.0 + LATE_S;
    let count = |r: &[Vec<String>], after: bool| {
        r.iter()
            .filter(|row| (row[col("time")].parse::<f64>().unwrap() >= late_t) == after)
            .map(|row| row[fallbacks].parse::<u32>().unwrap())
            .max()
            .unwrap()
    };
    assert!(
        count(&r1, true) > count(&r1, false),
        "site 1: fallbacks {} from the late sample, {} before",
        count(&r1, true),
        count(&r1, false)
    );

    // Site 0 is the single-site study.
    let seed = Scenario::default_day().unwrap().generator.seed;
    let local = root.path().join("in_process");
    execute(&Study {
        start_s: START_HOUR * 3600.0,
        ..Study::new(
            Case::One,
            parse_kinds("P1").unwrap(),
            vec![seed],
            HOURS * 3600.0,
            harness::run::locate_fmu(None).unwrap(),
            local.clone(),
        )
    })
    .unwrap();
    let (h_in, r_in) = rows(&local.join(format!("seed_{seed}")).join("P1.csv"));
    assert_eq!(h_in, h0);
    for (k, (a, b)) in r0.iter().zip(&r_in).enumerate() {
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            if !h0[c].starts_with("solve_time_s:") {
                assert_eq!(x, y, "row {k}, column {}", h0[c]);
            }
        }
    }

    // The fleet adds up.
    let f = json(&fleet.join("fleet.json"));
    let sites = f["sites"].as_array().unwrap();
    assert_eq!(sites.len(), 2);
    assert_eq!(sites[0]["seed"].as_u64(), Some(seed));
    assert_ne!(sites[1]["seed"].as_u64(), Some(seed));
    for key in ["E_p", "E_t", "E_e", "E_glb"] {
        let own: f64 = (0..2)
            .map(|i| {
                json(&fleet.join(format!("site{i}")).join("kpis.json"))["kpis"][key]
                    .as_f64()
                    .unwrap()
            })
            .sum();
        let fleet_sum = f["fleet"][key].as_f64().unwrap();
        assert!(
            (own - fleet_sum).abs() <= 1e-9 * (1.0 + own.abs()),
            "{key}: {own} vs {fleet_sum}"
        );
    }
    let tracking = f["grid_tracking_error_kw"].as_f64().unwrap();
    assert!(tracking > 0.0 && tracking <= f["fleet"]["E_p"].as_f64().unwrap() + 1e-9);
    assert_eq!(f["samples"].as_u64(), Some(36));
}
