use super::config::{from_decomposition, from_toml, ConfigError, CONFIG_TOML};
use super::*;
use crate::closed_loop::{run_on_plant, LoopRecord, UPPER_CONVERGED_METRIC};
use crate::shared::paper_decomposition;
use crate::shared::settings_check::first_refused;
use mpc::DiscreteDynamics;
use plant_model::variables::{state_index, INPUTS, STATES};
use plant_model::{NU, NX};
use schedule::{plan_day, ScheduleSettings};

fn covers_once(c: &Configuration) {
    let mut states = vec![0; NX];
    let mut inputs = vec![0; NU];
    for s in &c.subsystems {
        s.states.iter().for_each(|&i| states[i] += 1);
        s.inputs.iter().for_each(|&i| inputs[i] += 1);
        assert!(!s.inputs.is_empty() && s.horizon > 0, "{}", s.name);
    }
    assert!(states.iter().all(|&n| n == 1), "{}: {states:?}", c.name);
    assert!(inputs.iter().all(|&n| n == 1), "{}: {inputs:?}", c.name);
}

fn owner<'a>(c: &'a Configuration, state: &str) -> &'a str {
    let i = state_index(state).unwrap();
    &c.subsystems
        .iter()
        .find(|s| s.states.contains(&i))
        .unwrap()
        .name
}

#[test]
fn p3_and_p4_parse_and_cover_every_variable_once() {
    let p3 = from_toml(CONFIG_TOML, "P3").unwrap();
    let p4 = from_toml(CONFIG_TOML, "P4").unwrap();
    covers_once(&p3);
    covers_once(&p4);
    assert_eq!(p3.subsystems.len(), 5);
    assert_eq!(p4.subsystems.len(), 2);
    // The documented choice: the building goes with the cold storage / the cooling side.
    assert_eq!(owner(&p3, "t_br"), "cold storage");
    assert_eq!(owner(&p3, "t_re"), "cold storage");
    assert_eq!(owner(&p4, "t_br"), "cooling");
    assert_eq!(owner(&p4, "P_mtf"), "electricity");
    assert_eq!(owner(&p4, "t_abf"), "cooling");
}

#[test]
fn p2_is_the_decomposition_with_the_fast_empcs_horizons() {
    let plant = Plant::default();
    let d = paper_decomposition(&plant).unwrap();
    let p2 = from_decomposition("P2", &d).unwrap();
    covers_once(&p2);
    assert_eq!(p2.subsystems.len(), 4, "slow + three fast");
    let horizons: Vec<usize> = p2.subsystems.iter().map(|s| s.horizon).collect();
    assert_eq!(horizons, vec![config::SLOW_HORIZON, 10, 12, 10]);
    // Table 3's fast subsystem 1: the fuel cell and the battery's fast states, u1 and u7.
    let f1 = p2
        .subsystems
        .iter()
        .find(|s| s.inputs.contains(&0))
        .unwrap();
    assert_eq!(f1.inputs, vec![0, 6]);
    assert_eq!(f1.states, vec![0, 1, 2, 3, 4, 15, 17]);
    // The storage capacity states and the building are slow.
    for x in ["C_soc", "C_sot", "t_br"] {
        assert_eq!(owner(&p2, x), p2.subsystems[0].name, "{x}");
    }
}

#[test]
fn configuration_errors_are_typed() {
    let base = |states: &str, inputs: &str| {
        format!(
            "[[X.subsystems]]\nname = \"a\"\nstates = [{states}]\ninputs = [{inputs}]\nhorizon = 10\n"
        )
    };
    let all_states: Vec<String> = STATES.iter().map(|v| format!("\"{}\"", v.name)).collect();
    let all_inputs: Vec<String> = INPUTS.iter().map(|v| format!("\"{}\"", v.name)).collect();
    let ok = base(&all_states.join(","), &all_inputs.join(","));
    assert!(from_toml(&ok, "X").is_ok());
    assert!(matches!(from_toml(&ok, "Y"), Err(ConfigError::Missing(_))));
    let unknown = base(&(all_states.join(",") + ",\"t_xx\""), &all_inputs.join(","));
    assert!(matches!(
        from_toml(&unknown, "X"),
        Err(ConfigError::UnknownName { kind: "state", ref name, .. }) if name == "t_xx"
    ));
    let twice = base(&(all_states.join(",") + ",\"t_br\""), &all_inputs.join(","));
    assert!(matches!(
        from_toml(&twice, "X"),
        Err(ConfigError::Overlap { name: "t_br", .. })
    ));
    let missing = base(&all_states[1..].join(","), &all_inputs.join(","));
    assert!(matches!(
        from_toml(&missing, "X"),
        Err(ConfigError::Uncovered { kind: "state", ref names, .. }) if names == &["I_f"]
    ));
    let no_inputs = base(&all_states.join(","), "");
    assert!(matches!(
        from_toml(&no_inputs, "X"),
        Err(ConfigError::Invalid { .. })
    ));
    // Overlap across two subsystems names both.
    let two = ok.clone()
        + "[[X.subsystems]]\nname = \"b\"\nstates = [\"t_br\"]\ninputs = [\"G_ff\"]\nhorizon = 10\n";
    match from_toml(&two, "X") {
        Err(ConfigError::Overlap { first, second, .. }) => {
            assert_eq!((first.as_str(), second.as_str()), ("a", "b"));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        from_toml("[[X.subsystems]]\nname = 3", "X"),
        Err(ConfigError::Parse(_))
    ));
}

#[test]
fn off_units_have_their_inputs_at_zero() {
    let b = crate::shared::input_bounds(&[0, 1, 0, 1]);
    assert_eq!(b[0], [0.0, 0.0]);
    assert_eq!(b[1], [INPUTS[1].min, INPUTS[1].max]);
    assert_eq!(b[3], [0.0, 0.0]);
    assert_eq!(b[4], [0.0, 0.0]);
    assert_eq!(b[6], [INPUTS[6].min, INPUTS[6].max]);
}

/// Case 1 (c = 0.25) of the default day with the day-ahead plan.
pub(super) fn case1_setup() -> Setup {
    let plant = Plant::default();
    let day = Scenario::default_day().unwrap();
    let realization = day.realize(0.25).unwrap();
    let schedule = plan_day(&plant, &day, &ScheduleSettings::for_capacity(0.25)).unwrap();
    Setup::new(plant, day, realization, schedule).unwrap()
}

/// The plant's state at `t0` as the closed loops start it: the equilibrium of the day-ahead
/// plan's inputs and modes under the forecast at `t0`, with the storage at its references.
pub(super) fn initial_state(setup: &Setup, t0: f64) -> ([f64; NX], Action) {
    let plant = &setup.plant;
    let mut x = plant.nominal().unwrap().x;
    x[plant_model::index::x::C_SOC] = setup.schedule.soc_ref_at(t0);
    let before = Action {
        u: setup.schedule.inputs_at(t0),
        z: setup.schedule.z_at(t0),
    };
    let w = setup.realization.disturbance(t0);
    let op = plant.equilibrium(x, before.u, before.z, w).unwrap();
    (op.x, before)
}

/// Runs `problem` on the plant model from `t0` for `steps` 5 s steps.
pub(super) fn closed_loop(
    setup: &Setup,
    problem: Problem,
    t0: f64,
    steps: usize,
) -> Vec<LoopRecord> {
    let mut c = Supervisory::for_problem(problem, setup).unwrap();
    let (x0, before) = initial_state(setup, t0);
    run_on_plant(
        &setup.plant,
        &setup.realization,
        x0,
        before,
        &mut c,
        t0,
        steps,
        5.0,
    )
    .unwrap()
}

/// The measurement of the state `x` at `t` (the realized disturbances and xi).
fn measured(setup: &Setup, t: f64, x: [f64; NX]) -> Measurement {
    Measurement {
        t,
        x,
        y: [0.0, x[plant_model::index::x::T_BR]],
        w: setup.realization.disturbance(t),
        xi: setup.realization.xi(t),
    }
}

fn metric(r: &LoopRecord, name: &str) -> f64 {
    r.decision
        .metrics
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| *v)
        .unwrap_or_else(|| panic!("no metric {name}"))
}

#[test]
fn a_short_closed_loop_of_each_configuration_follows_the_instruction() {
    let setup = case1_setup();
    // 14:00, the first full hour of the day-ahead plan's sales (y_e^b = 115 kW), while the grid's
    // instruction moves every minute.
    let t0 = 14.0 * 3600.0;
    let y_eb = setup.schedule.baseline_at(t0);
    assert!(y_eb > 50.0, "the plan sells at 14:00 ({y_eb} kW)");
    for problem in [Problem::P2, Problem::P3, Problem::P4] {
        // Two minutes: three upper samples, each re-planned from the measurement.
        let records = closed_loop(&setup, problem, t0, 25);
        let n_lower = configuration(problem, &setup).unwrap().subsystems.len();
        let fallbacks: u32 = records.iter().map(|r| r.decision.fallbacks).sum();
        let mut deviation = 0.0;
        for (k, r) in records.iter().enumerate() {
            let upper = r.decision.solve_times.iter().any(|(n, _)| n == "upper");
            assert_eq!(upper, k % 12 == 0, "{problem}: upper layer every 60 s");
            assert_eq!(
                r.decision.solve_times.len(),
                n_lower + usize::from(upper),
                "{problem}"
            );
            for s in configuration(problem, &setup).unwrap().subsystems {
                assert!(metric(r, &format!("track_err {}", s.name)).is_finite());
            }
            let band = setup.scenario.comfort.band(r.t);
            let y_sp = metric(r, "upper y_sp degC");
            assert!(y_sp >= band[0] - 1e-6 && y_sp <= band[1] + 1e-6);
            assert!(metric(r, "upper P_sl plan kW").is_finite());
            // The modes are the day-ahead plan's; units that are off get no input.
            assert_eq!(r.action.z, setup.schedule.z_at(r.t));
            let b = crate::shared::input_bounds(&r.action.z);
            for (u, b) in r.action.u.iter().zip(b) {
                assert!(*u >= b[0] && *u <= b[1], "{problem}: {u} outside {b:?}");
            }
            let target = (1.0 + setup.realization.xi(r.t)) * setup.schedule.baseline_at(r.t);
            if k > 0 {
                deviation += (r.y[0] - target).abs() / (records.len() - 1) as f64;
            }
        }
        eprintln!("{problem}: mean |P_sl - instruction| {deviation:.2} kW, fallbacks {fallbacks}");
        assert_eq!(fallbacks, 0, "{problem}");
        assert!(
            deviation < 0.1 * y_eb,
            "{problem}: mean deviation {deviation} kW from the instruction"
        );
    }
}

#[test]
fn build_makes_p2_to_p4_and_refuses_p1() {
    let setup = case1_setup();
    for p in [Problem::P2, Problem::P3, Problem::P4] {
        let c = crate::problems::build(p, &setup).unwrap();
        assert_eq!(c.name(), p.name());
    }
    assert!(matches!(
        Supervisory::for_problem(Problem::P1, &setup),
        Err(SupervisoryError::NotSupervisory(Problem::P1))
    ));
}

#[test]
fn the_next_upper_call_is_the_closed_loops_without_solving_it() {
    let setup = case1_setup();
    let t0 = 14.0 * 3600.0;
    let (x0, before) = initial_state(&setup, t0);
    let mut c = Supervisory::for_problem(Problem::P2, &setup).unwrap();
    let m = |t: f64, x: [f64; NX]| Measurement {
        t,
        x,
        y: [0.0, x[plant_model::index::x::T_BR]],
        w: setup.realization.disturbance(t),
        xi: setup.realization.xi(t),
    };
    // Before the first call: the cold start, the plan's inputs held over the horizon.
    let cold = c.next_upper_call(&m(t0, x0)).unwrap();
    cold.input.validate(c.upper_solver().ocp()).unwrap();
    let b = crate::shared::input_bounds(&before.z);
    for u in &cold.warm_start.u {
        for i in 0..NU {
            assert_eq!(u[i], before.u[i].clamp(b[i][0], b[i][1]));
        }
    }
    c.act(&m(t0, x0)).unwrap();
    let plan = c.plan.clone().unwrap();
    // One upper sample later: the shifted plan from the new measurement, and asking twice
    // changes nothing.
    let mut x1 = plan.x[1];
    x1[plant_model::index::x::T_BR] += 0.05;
    let warm = c.next_upper_call(&m(t0 + 60.0, x1)).unwrap();
    let again = c.next_upper_call(&m(t0 + 60.0, x1)).unwrap();
    assert_eq!(warm.warm_start, again.warm_start);
    assert_eq!(warm.input.x0, x1.to_vec());
    assert_eq!(warm.warm_start.x[0], x1.to_vec());
    let n = c.upper_solver().ocp().horizon;
    for k in 0..n - 1 {
        for i in 0..NU {
            let (got, want) = (warm.warm_start.u[k][i], plan.u[k + 1][i]);
            assert!(
                (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "stage {k}, u{i}: {got} vs {want}"
            );
        }
        assert_eq!(warm.warm_start.u[k][NU], plan.y_sp[k + 1]);
    }
}

#[test]
fn the_default_settings_are_valid_and_a_bad_one_is_named_in_its_layer() {
    assert_eq!(SupervisorySettings::default().validate(), Ok(()));
    let bad =
        |change: fn(&mut SupervisorySettings)| first_refused(SupervisorySettings::validate, change);
    assert_eq!(bad(|s| s.upper.horizon = 0), "upper.horizon");
    assert_eq!(bad(|s| s.upper.alpha_3 = f64::NAN), "upper.alpha_3");
    assert_eq!(bad(|s| s.lower.dt = -5.0), "lower.dt");
    assert_eq!(bad(|s| s.lower.rate_fraction = 2.0), "lower.rate_fraction");
    assert_eq!(bad(|s| s.upper.dt = 62.0), "upper.dt");
    assert_eq!(
        bad(|s| s.upper_sqp.hessian.regularization = -1.0),
        "upper_sqp.hessian.regularization"
    );
    assert_eq!(bad(|s| s.lower_sqp.tol_step = 0.0), "lower_sqp.tol_step");
    let setup = case1_setup();
    let config = configuration(Problem::P2, &setup).unwrap();
    let settings = SupervisorySettings {
        upper: UpperSettings {
            substep_factor: 0,
            ..UpperSettings::default()
        },
        ..SupervisorySettings::default()
    };
    let err = Supervisory::new(&config, &setup, settings).unwrap_err();
    assert!(
        matches!(&err, SupervisoryError::Settings(e) if e.setting == "upper.substep_factor"),
        "{err}"
    );
}

#[test]
fn the_upper_layer_converges_every_sample_and_the_lower_layer_tracks_its_own_prediction() {
    let setup = case1_setup();
    let t0 = 14.0 * 3600.0;
    // Four upper samples after the first (steps 12 to 48) and the lower steps between them.
    // The first call starts cold (the day-ahead inputs held over the horizon) and may reach the
    // iteration limit, which the metric reports; every warm-started sample after it converges.
    let records = closed_loop(&setup, Problem::P2, t0, 49);
    for (k, r) in records.iter().enumerate() {
        let iterations = metric(r, "upper sqp_iterations");
        if k % 12 == 0 {
            let converged = metric(r, UPPER_CONVERGED_METRIC);
            eprintln!(
                "upper layer at step {k}: {iterations} SQP iterations, converged {converged}"
            );
            assert!(iterations >= 1.0 && iterations <= UPPER_SQP_MAX_ITER as f64);
            assert_eq!(
                converged,
                f64::from(u8::from(iterations < UPPER_SQP_MAX_ITER as f64))
            );
            if k > 0 {
                assert_eq!(converged, 1.0, "step {k}");
            }
            assert_eq!(metric(r, "upper plan unrefined"), 0.0, "step {k}");
        } else {
            assert_eq!(
                metric(r, UPPER_CONVERGED_METRIC),
                0.0,
                "not due at step {k}"
            );
            assert_eq!(iterations, 0.0);
        }
    }
    // The plan read at the lower instants is its own prediction: every 5 s point of the
    // horizon, the plan's own points at the 60 s instants.
    let (x0, _) = initial_state(&setup, t0);
    let mut c = Supervisory::for_problem(Problem::P2, &setup).unwrap();
    let m = measured(&setup, t0, x0);
    c.act(&m).unwrap();
    let plan = c.plan.clone().unwrap();
    let n = plan.u.len();
    assert_eq!(plan.fine.len(), 12 * n + 1);
    assert_eq!(plan.fine_dt, 5.0);
    for k in 0..=n {
        assert_eq!(plan.fine[12 * k], plan.x[k]);
        assert_eq!(plan.x_at(t0 + 60.0 * k as f64), plan.x[k]);
    }
    // Between the plan's points the reference is the plant's response to the held input,
    // not the straight line: some fast state leaves the chord within the first minute.
    let linear = |i: usize| plan.x[0][i] + (plan.x[1][i] - plan.x[0][i]) * 5.0 / 60.0;
    let mag = setup
        .plant
        .typical_magnitudes(&setup.plant.nominal().unwrap());
    let off_chord = (0..NX)
        .map(|i| (plan.x_at(t0 + 5.0)[i] - linear(i)).abs() / mag[i])
        .fold(0.0, f64::max);
    eprintln!("largest scaled distance of the 5 s reference from the chord: {off_chord:.2e}");
    assert!(off_chord > 1e-6);
}

/// The upper layer's stage Jacobians by the chain rule through RK4's stages with the plant's
/// compressed Jacobians are forward mode's through the whole step: at the stages of a closed
/// loop's call and of its warm start, the same values and the same derivatives to rounding.
#[test]
fn the_upper_layers_compressed_sensitivities_are_forward_modes() {
    let setup = case1_setup();
    let t0 = 13.5 * 3600.0;
    let (x0, _) = initial_state(&setup, t0);
    let c = Supervisory::for_problem(Problem::P2, &setup).unwrap();
    let m = measured(&setup, t0, x0);
    let call = c.next_upper_call(&m).unwrap();
    let dynamics = &c.upper_solver().ocp().dynamics;
    assert!(dynamics.compresses());
    let m_cols = NX + NU + 1;
    for k in 0..call.warm_start.u.len() {
        let (x, u, p) = (
            &call.warm_start.x[k],
            &call.warm_start.u[k],
            &call.input.params[k],
        );
        let (mut v0, mut v1) = (vec![0.0; NX], vec![0.0; NX]);
        let (mut j0, mut j1) = (
            nalgebra::DMatrix::zeros(NX, m_cols),
            nalgebra::DMatrix::zeros(NX, m_cols),
        );
        mpc::problem::forward_step_jacobian(dynamics, x, u, p, &mut v0, &mut j0);
        dynamics.step_jacobian(x, u, p, &mut v1, &mut j1);
        assert_eq!(v0, v1, "stage {k}");
        for r in 0..NX {
            let scale = j0.row(r).amax().max(1e-300);
            let diff = (j0.row(r) - j1.row(r)).amax();
            assert!(
                diff <= 1e-12 * scale,
                "stage {k}, row {r}: {diff:e} of {scale:e}"
            );
        }
    }
}
