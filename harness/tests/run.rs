//! `ies run` end to end through the real `ies.fmu`: a short closed loop of every controller,
//! its summary.json (the realization's and the study's statistics), its CSV columns against
//! the FMU's variables, its tables and figures.
//!
//! Needs the packed FMU: `$IES_FMU`, else `<target dir>/fmu/ies.fmu` (`tests/run-all.sh`
//! builds it first; [`harness::run::locate_fmu`] builds it if missing).

use std::path::PathBuf;

use harness::run::{execute, parse_kinds, Study};
use harness::stats::INDICES;
use scenario::{Case, Scenario};

/// Simulated time of the test runs, s. Every problem runs its real controller through the FMU
/// for this long (the full day is the main job, not a test).
const DURATION_S: f64 = 600.0;

/// The controllers of the test study.
const NAMES: [&str; 6] = ["schedule", "P1", "P1-paper", "P2", "P3", "P4"];

/// `$IES_FMU`, else `<target>/fmu/ies.fmu` (built by `cargo xtask fmu` if missing).
fn fmu_path() -> PathBuf {
    harness::run::locate_fmu(None).expect("ies.fmu")
}

#[test]
fn every_controller_for_ten_minutes_through_the_fmu() {
    let out = tempfile::tempdir().unwrap();
    let scenario = Scenario::default_day().unwrap();
    let seed = scenario.generator.seed;
    let study = Study::new(
        Case::One,
        parse_kinds("schedule,P1,P1-paper,P2,P3,P4").unwrap(),
        vec![seed],
        DURATION_S,
        fmu_path(),
        out.path().to_path_buf(),
    );
    let result = execute(&study).expect("every run succeeds");
    let aggregate = result.aggregate.expect("a whole study is aggregated");
    assert_eq!(aggregate.realizations.len(), 1);
    let dir = &aggregate.realizations[0].dir;
    assert_eq!(dir, &out.path().join(format!("seed_{seed}")));

    // The study's summary.json with one seed: every statistic with n = 1, std 0.
    let top: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(top["seeds"], serde_json::json!([seed]));
    assert_eq!(top["complete"], true);
    for name in NAMES {
        for (index, _) in INDICES {
            // Coordination rounds are P1's alone (Table 7).
            if index == "iterations" && !name.starts_with("P1") {
                assert!(top["problems"][name].get(index).is_none(), "{name}");
                continue;
            }
            let s = &top["problems"][name][index];
            for key in ["mean", "std", "min", "max"] {
                assert!(s[key].is_number(), "problems.{name}.{index}.{key}: {s}");
            }
            assert_eq!(s["n"], 1);
            assert_eq!(s["std"], 0.0);
            assert_eq!(s["min"], s["max"]);
        }
    }
    let paired = &top["paired"]["P1-P2"]["E_p"];
    assert!(paired["mean"].is_number());
    assert_eq!(paired["ci95"], serde_json::json!([null, null]));
    assert_eq!(top["runs"].as_array().unwrap().len(), NAMES.len());
    for r in top["runs"].as_array().unwrap() {
        assert_eq!(r["seed"], seed);
        assert_eq!(r["preview"], "forecast");
        assert!(r["controller"].is_string());
        assert_eq!(r["complete"], true);
    }

    // summary.json: the keys, values consistent with the runs.
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["case"], 1);
    assert_eq!(s["capacity"], 0.25);
    assert_eq!(s["seed"], seed);
    assert_eq!(s["complete"], true);
    let fmu = fmi_import::Fmu::open(fmu_path()).unwrap();
    let md = fmu.model_description();
    assert_eq!(s["fmu_guid"], md.guid.as_str());
    let steps = (DURATION_S / 5.0) as u64;
    let p4_glb = s["problems"]["P4"]["E_glb"].as_f64().unwrap();
    for name in NAMES {
        let p = &s["problems"][name];
        let get = |k: &str| {
            p[k].as_f64()
                .unwrap_or_else(|| panic!("{name}: {k} missing"))
        };
        let (e_p, e_t, e_e, e_glb) = (get("E_p"), get("E_t"), get("E_e"), get("E_glb"));
        assert!(e_p > 0.0 && e_t >= 0.0, "{name}: E_p {e_p}, E_t {e_t}");
        assert!((e_glb - (0.05 * e_p + 3.5 * e_t - 10.0 * e_e)).abs() < 1e-9);
        assert!((get("percent_of_p4") - 100.0 * e_glb / p4_glb).abs() < 1e-9);
        assert_eq!(p["steps"], steps);
        for k in ["mean", "min", "max", "calls"] {
            assert!(p["iterations"][k].is_number(), "{name}: iterations.{k}");
        }
        assert!(p["fallbacks"].is_u64());
        // The summary is the run's: its E_p is the sum over the CSV's samples.
        let csv_text = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
        let mut rd = csv::Reader::from_reader(csv_text.as_bytes());
        let header: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
        let col = |c: &str| header.iter().position(|h| h == c).unwrap();
        let (p_sl, instr) = (col("P_sl"), col("instruction"));
        let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
        assert_eq!(rows.len() as u64, steps + 1);
        let sum: f64 = rows[1..]
            .iter()
            .map(|r| (r[p_sl].parse::<f64>().unwrap() - r[instr].parse::<f64>().unwrap()).abs())
            .sum();
        assert!(
            (sum - e_p).abs() <= 1e-9 * e_p,
            "{name}: CSV {sum} vs summary {e_p}"
        );
        // E_e fines the squared deviation (eq. 5c), E_e_linear_fine the undelivered energy:
        // their difference is sum p_pn (d^2 - d) dt over the samples.
        let time = col("time");
        let fine_gap: f64 = rows[1..]
            .iter()
            .map(|r| {
                let t: f64 = r[time].parse().unwrap();
                let d = (r[p_sl].parse::<f64>().unwrap() - r[instr].parse::<f64>().unwrap()).abs();
                scenario.prices.p_pn(t) * (d * d - d) * 5.0 / 3.6e6
            })
            .sum();
        let linear = get("E_e_linear_fine");
        assert!(
            (linear - e_e - fine_gap).abs() <= 1e-9 * (1.0 + fine_gap.abs()),
            "{name}: E_e {e_e}, linear {linear}, gap {fine_gap}"
        );
        let profit: f64 = rows.last().unwrap()[col("profit_CAD")].parse().unwrap();
        assert!((profit + get("delta_c_es") - e_e).abs() < 1e-9);
        // Columns: time, then every FMU input and output by its own name.
        assert_eq!(header[0], "time");
        for v in md.variables.iter().filter(|v| {
            matches!(
                v.causality,
                fmi_import::Causality::Input | fmi_import::Causality::Output
            )
        }) {
            assert!(header.contains(&v.name), "{name}.csv lacks {}", v.name);
        }
        let end = col("xi");
        for h in &header[1..end] {
            assert!(md.variable(h).is_ok(), "{h} is not an FMU variable");
        }
        for k in [
            "E_p",
            "E_t",
            "profit_CAD",
            "instruction",
            "C_soc_ref",
            "C_sot_ref",
        ] {
            col(k);
        }
    }
    // P1 iterates its cooperating agents and reports solve times.
    let p1 = &s["problems"]["P1"];
    assert!(p1["iterations"]["calls"].as_u64().unwrap() > 0);
    assert!(p1["iterations"]["min"].as_u64().unwrap() >= 1);
    let timings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("timings.json")).unwrap()).unwrap();
    assert!(!timings["P1"]["solve_times"].as_object().unwrap().is_empty());
    assert!(timings["P1"]["wall_time_s"].as_f64().unwrap() > 0.0);
    assert!(p1.get("wall_time_s").is_none() && p1.get("solve_times").is_none());
    assert_eq!(s["problems"]["schedule"]["iterations"]["calls"], 0);

    // Tables and figures.
    let tables = std::fs::read_to_string(dir.join("tables.md")).unwrap();
    for name in NAMES {
        assert!(
            tables.contains(&format!("| {name} |")),
            "tables.md lacks {name}"
        );
    }
    // Case 1: the paper's Figures 10 to 15, and one power panel per controller.
    for f in [
        "fig10_disturbances.png",
        "fig11_price.png",
        "fig12_regulation_factor.png",
        "fig13_power_and_temperature.png",
        "fig14_units.png",
        "fig14_units_zoom.png",
        "fig15_storage.png",
        "power.png",
    ] {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f} is a PNG");
    }
    let settings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("settings.json")).unwrap()).unwrap();
    assert_eq!(settings["fmu"]["guid"], md.guid.as_str());
    assert_eq!(settings["run"]["step"], 5.0);
    assert_eq!(settings["study"]["preview"], "forecast");
    // The supervisory upper layers solved to their tolerance at every 60 s sample after the
    // first (a cold start, which may reach the iteration limit).
    for name in ["P2", "P3", "P4"] {
        let u = &s["problems"][name]["upper_layer"];
        let solves = DURATION_S as u64 / 60;
        assert_eq!(u["solves"], solves, "{name}: {u}");
        assert!(
            u["converged"].as_u64().unwrap() >= solves - 1,
            "{name}: {u}"
        );
        assert!(u["mean_iterations"].as_f64().unwrap() >= 1.0);
    }
    assert!(s["problems"]["P1"]["upper_layer"].is_null());
    assert!(tables.contains("P1-paper each round solves"));
    assert!(settings["versions"]["ies"].is_string());
}

#[test]
fn unknown_controller_names_are_rejected() {
    assert!(parse_kinds("P1,P5").is_err());
    assert!(parse_kinds(",").is_err());
    assert_eq!(parse_kinds("p2, schedule,P2").unwrap().len(), 2);
}
