//! Checks of the day-ahead schedule against its own constraints and the full plant model.

use std::sync::OnceLock;

use plant_model::variables::{INPUTS, STATES};

use super::steady::{C_SOC, C_SOT, T_BR};
use super::*;

struct Fixture {
    plant: Plant,
    day: Scenario,
    model: SteadyModel,
    case1: Schedule,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let plant = Plant::default();
        let day = Scenario::default_day().unwrap();
        let model = SteadyModel::sample(&plant).unwrap();
        let case1 =
            plan_with_model(&plant, &model, &day, &ScheduleSettings::for_capacity(0.25)).unwrap();
        Fixture {
            plant,
            day,
            model,
            case1,
        }
    })
}

#[test]
fn report_solve() {
    let f = fixture();
    let p = &f.case1;
    eprintln!("{:?}", p.stats);
    eprintln!("profit {:.2} CAD", p.profit_cad);
    for h in 0..HOURS {
        eprintln!(
            "{h:2} y_b {:7.2} z {:?} u {:?} soc {:.3} sot {:.3} t_br {:.2} pred {:.2} steady {:.2}",
            p.baseline_kw[h],
            p.z[h],
            p.u[h].map(|v| (v * 1e4).round() / 1e4),
            p.soc_ref[h],
            p.sot_ref[h],
            p.t_br_plan[h + 1],
            p.predicted_p_sl_kw[h],
            p.steady_p_sl_kw[h]
        );
    }
    assert_eq!(p.stats.status, "Optimal");
    assert_eq!(p.stats.binaries, 120);
}

#[test]
fn sampled_maps_reproduce_the_plant() {
    let f = fixture();
    let m = &f.model;
    let op = f.plant.nominal().unwrap();
    // P_fc between breakpoints: the interpolant is within 0.1 kW of the plant.
    for i in 0..m.p_fc.g.len() - 1 {
        let g = 0.5 * (m.p_fc.g[i] + m.p_fc.g[i + 1]);
        let mut u = op.u;
        u[0] = g;
        let s = quasi_steady(&f.plant, op.x, u, op.z, op.w).unwrap();
        assert!((s.ev.q.p_fc - m.p_fc.at(g)).abs() < 0.1, "G_ff {g}");
    }
    // P_pmp depends on G_all only: another split of the same flow gives the same power.
    let mut u = op.u;
    u[2] = 2.0;
    u[4] = 2.5;
    u[5] = 0.5;
    let ev = f.plant.evaluate_checked(&op.x, &u, &op.z, &op.w).unwrap();
    assert!(
        (ev.q.p_pmp - m.p_pmp.at(5.0)).abs() < 0.05,
        "{}",
        ev.q.p_pmp
    );
    // Nominal point: the fitted cooling and compressor maps are close to Table 1.
    let t_re = op.x[21];
    let q_ab = m.q_ab.at(&[op.u[1], op.u[2], t_re]);
    let q_ec = m.q_ec.at(&[op.u[3], op.u[4], t_re]);
    let p_cp = m.p_cp.at(&[op.u[3], op.u[4], t_re]);
    assert!((q_ab - 75.0).abs() < 8.0, "Q_ab {q_ab}");
    assert!((q_ec - 50.0).abs() < 2.0, "Q_ec {q_ec}");
    assert!((p_cp - 12.6).abs() < 0.5, "P_cp {p_cp}");
    assert!(m.p_cp.max_error < 1.0 && m.q_ec.max_error < 5.0);
    // Fan coil: t_re = t_br - Q_sl / UA_fc with UA_fc = 10.4167 kW/K (spec section 2.8).
    assert!((m.t_re.coef[2] + 1.0 / 10.416_666_67).abs() < 1e-6);
    // Building time constant 12652 s (Table 2) from the plant's Jacobian.
    assert!((-1.0 / m.building[0] - 12_652.0).abs() < 1.0);
}

#[test]
fn plan_satisfies_its_constraints_and_closes_the_day() {
    let f = fixture();
    let p = &f.case1;
    let rule = &f.day.storage;
    for h in 0..HOURS {
        for (i, spec) in INPUTS.iter().enumerate().take(5) {
            let z = match i {
                0 => p.z[h][0],
                1 | 2 => p.z[h][1],
                _ => p.z[h][2],
            };
            let u = p.u[h][i];
            if z == 1 {
                assert!((spec.min..=spec.max).contains(&u), "hour {h} {}", spec.name);
            } else {
                assert_eq!(u, 0.0, "hour {h} {} with the unit off", spec.name);
            }
        }
        assert!((0.0..=1.0).contains(&p.u[h][5]));
        assert!((-40.0..=40.0).contains(&p.u[h][6]));
        if p.z[h][3] == 0 && p.u[h][5] > 0.0 {
            assert!(
                p.u[h][5] <= p.u[h][2] + p.u[h][4] + 1e-9,
                "charging needs chiller water"
            );
        }
        assert!(p.baseline_kw[h] >= -1e-9);
        for (refs, k) in [(&p.soc_ref, C_SOC), (&p.sot_ref, C_SOT)] {
            assert!(
                refs[h] >= STATES[k].min - 1e-9 && refs[h] <= STATES[k].max + 1e-9,
                "hour {h} {}",
                STATES[k].name
            );
        }
        // The building stays in the comfort band at every hour boundary.
        let band = f.day.comfort.band_of_hour((h + 1) % HOURS);
        let t = p.t_br_plan[h + 1];
        assert!(
            t >= band[0] - 1e-6 && t <= band[1] + 1e-6,
            "hour {h}: t_br {t}"
        );
        // Planned delivery is (1 + xi_da) y_b.
        let xi = p.xi_day_ahead[h];
        assert!((p.predicted_p_sl_kw[h] - (1.0 + xi) * p.baseline_kw[h]).abs() < 1e-9);
    }
    let [lo, hi] = rule.final_interval(rule.c_soc_initial);
    assert!(
        p.soc_ref[23] >= lo - 1e-9 && p.soc_ref[23] <= hi + 1e-9,
        "{}",
        p.soc_ref[23]
    );
    let [lo, hi] = rule.final_interval(rule.c_sot_initial);
    assert!(
        p.sot_ref[23] >= lo - 1e-9 && p.sot_ref[23] <= hi + 1e-9,
        "{}",
        p.sot_ref[23]
    );
    // Interpolated references start at the initial values and hit the hourly ones.
    assert_eq!(p.soc_ref_at(0.0), rule.c_soc_initial);
    assert!((p.soc_ref_at(7200.0) - p.soc_ref[1]).abs() < 1e-12);
    assert!((p.sot_ref_at(5400.0) - 0.5 * (p.sot_ref[0] + p.sot_ref[1])).abs() < 1e-12);
    assert_eq!(p.baseline_at(13.5 * 3600.0), p.baseline_kw[13]);
    // The plan does sell power and does use the storages: not a trivial schedule.
    assert!(p.baseline_kw.iter().any(|&b| b > 50.0));
    assert!(p.soc_ref.iter().any(|&s| (s - 0.5).abs() > 0.1));
}

#[test]
fn regulation_headroom_holds_in_the_plant() {
    // With the hour's units on, pushing G_ff, G_fm and P_bar to their limits must move the
    // plant's steady P_sl to at least (1 + c) y_b and at most (1 - c) y_b.
    let f = fixture();
    let p = &f.case1;
    let op = f.plant.nominal().unwrap();
    let c = p.capacity;
    for h in 0..HOURS {
        let xi = p.xi_day_ahead[h];
        assert!(
            p.headroom_up_kw[h] >= (c - xi) * p.baseline_kw[h] - 1e-6,
            "hour {h}"
        );
        assert!(
            p.headroom_down_kw[h] >= (c + xi) * p.baseline_kw[h] - 1e-6,
            "hour {h}"
        );
        let y_b = p.baseline_kw[h];
        if y_b < 1.0 {
            continue;
        }
        let w = f.day.day_ahead.hour(h);
        let mut x = op.x;
        x[T_BR] = 0.5 * (p.t_br_plan[h] + p.t_br_plan[h + 1]);
        let z = p.z[h];
        let push = |up: bool| {
            let mut u = p.u[h];
            let pick = |i: usize| if up { INPUTS[i].max } else { INPUTS[i].min };
            if z[0] == 1 {
                u[0] = pick(0);
            }
            if z[1] == 1 {
                u[1] = pick(1);
            }
            u[6] = pick(6);
            quasi_steady(&f.plant, x, u, z, w).unwrap().ev.y[0]
        };
        // 1.5 % of y_b covers the steady-state model's error in P_cp and P_pmp.
        let tol = 0.015 * y_b;
        assert!(
            push(true) >= (1.0 + c) * y_b - tol,
            "hour {h}: up {} < {}",
            push(true),
            (1.0 + c) * y_b
        );
        assert!(
            push(false) <= (1.0 - c) * y_b + tol,
            "hour {h}: down {} > {}",
            push(false),
            (1.0 - c) * y_b
        );
    }
}

#[test]
fn planned_power_matches_the_nonlinear_plant_within_two_percent() {
    // The tolerance is 2 % of the larger of |P_sl| and the plant's nominal 80 kW.
    let f = fixture();
    let p = &f.case1;
    let mut worst: f64 = 0.0;
    for h in 0..HOURS {
        let planned = p.predicted_p_sl_kw[h];
        let plant = p.steady_p_sl_kw[h];
        let scale = planned.abs().max(80.0);
        worst = worst.max((plant - planned).abs() / scale);
        assert!(
            (plant - planned).abs() <= 0.02 * scale,
            "hour {h}: plan {planned} plant {plant}"
        );
    }
    eprintln!(
        "worst P_sl mismatch: {:.3} % of max(|P_sl|, 80 kW)",
        100.0 * worst
    );
}

#[test]
fn plan_beats_constant_nominal_operation() {
    let f = fixture();
    let p = &f.case1;
    let op = f.plant.nominal().unwrap();
    let t_mid: Vec<f64> = (0..HOURS)
        .map(|h| 0.5 * (p.t_br_plan[h] + p.t_br_plan[h + 1]))
        .collect();
    let planned = steady_profit(&f.plant, &f.day, 0.25, &p.u, &p.z, &t_mid).unwrap();
    let nominal = steady_profit(
        &f.plant,
        &f.day,
        0.25,
        &[op.u; HOURS],
        &[op.z; HOURS],
        &[op.x[T_BR]; HOURS],
    )
    .unwrap();
    eprintln!("profit: plan {planned:.2} CAD, constant nominal {nominal:.2} CAD");
    assert!(planned > nominal, "{planned} <= {nominal}");
    // The MILP's own profit agrees with the plant-evaluated one to within 1 % (of at least
    // 10 CAD: the default day's contract leaves a small daily profit).
    assert!(
        (planned - p.profit_cad).abs() < 0.01 * p.profit_cad.abs().max(10.0),
        "{planned} vs {}",
        p.profit_cad
    );
}

#[test]
fn solve_is_deterministic_and_case_two_plans() {
    let f = fixture();
    let again = plan_with_model(
        &f.plant,
        &f.model,
        &f.day,
        &ScheduleSettings::for_capacity(0.25),
    )
    .unwrap();
    assert_eq!(again.baseline_kw, f.case1.baseline_kw);
    assert_eq!(again.z, f.case1.z);
    assert_eq!(again.soc_ref, f.case1.soc_ref);
    let case2 = plan_with_model(
        &f.plant,
        &f.model,
        &f.day,
        &ScheduleSettings::for_capacity(0.0),
    )
    .unwrap();
    assert!(case2.xi_day_ahead.iter().all(|&x| x == 0.0));
    assert!((0..HOURS).all(|h| (case2.predicted_p_sl_kw[h] - case2.baseline_kw[h]).abs() < 1e-9));
    // Without a regulation offer there is no compensation, so the plan earns less.
    assert!(case2.profit_cad <= f.case1.profit_cad + 1e-6);
    // The JSON carries the keys the harness prints, each a list of 24.
    let json = serde_json::to_value(&case2).unwrap();
    for key in ["baseline_kw", "z", "soc_ref", "sot_ref"] {
        assert_eq!(json[key].as_array().map(Vec::len), Some(24), "{key}");
    }
}

#[test]
fn bad_capacity_is_rejected() {
    let f = fixture();
    let err = plan_with_model(
        &f.plant,
        &f.model,
        &f.day,
        &ScheduleSettings::for_capacity(1.5),
    );
    assert!(matches!(
        err,
        Err(ScheduleError::Settings {
            setting: "capacity",
            ..
        })
    ));
}

#[test]
fn the_default_settings_are_valid_and_a_bad_one_is_named() {
    assert!(ScheduleSettings::for_capacity(0.25).validate().is_ok());
    let bad = |change: fn(&mut ScheduleSettings)| {
        let mut s = ScheduleSettings::for_capacity(0.25);
        change(&mut s);
        match s.validate() {
            Err(ScheduleError::Settings { setting, .. }) => setting,
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(bad(|s| s.capacity = f64::NAN), "capacity");
    assert_eq!(bad(|s| s.t_br_initial = 400.0), "t_br_initial");
    assert_eq!(bad(|s| s.comfort_penalty = -1.0), "comfort_penalty");
    assert_eq!(bad(|s| s.mip_rel_gap = f64::INFINITY), "mip_rel_gap");
    assert_eq!(bad(|s| s.time_limit_s = 0.0), "time_limit_s");
}

#[test]
fn a_looser_gap_gives_nearly_the_same_profit() {
    let f = fixture();
    let mut settings = ScheduleSettings::for_capacity(0.25);
    settings.mip_rel_gap = 1e-2;
    settings.mip_abs_gap = 1.0;
    let loose = plan_with_model(&f.plant, &f.model, &f.day, &settings).unwrap();
    eprintln!(
        "gap 1e-2 / 1 CAD: {:.1} ms, objective {:.3}; gap {:e}: {:.1} ms, objective {:.3}",
        loose.stats.solve_ms,
        loose.stats.objective,
        f.case1.stats.mip_gap,
        f.case1.stats.solve_ms,
        f.case1.stats.objective
    );
    // Both objectives are within the looser gap of each other (the objective is negative:
    // profit less the fuel of the hours without sales).
    let tight = f.case1.stats.objective;
    assert!(loose.stats.objective <= tight + 1e-6);
    assert!(
        loose.stats.objective
            >= tight - 1.0 - 0.011 * tight.abs() - f.case1.stats.mip_gap * tight.abs() - 0.05
    );
}

/// The wholesale revenue of one more kWh of baseline in hour `h`, CAD/MWh:
/// p_se (1 + xi_da) + p_cm |xi_da| (eq. 5c with P_sl = (1 + xi_da) y_e^b).
fn revenue_per_mwh(day: &Scenario, xi: &[f64], h: usize) -> f64 {
    let t = h as f64 * 3600.0;
    day.prices.p_se(t) * (1.0 + xi[h]) + day.prices.p_cm(t) * xi[h].abs()
}

#[test]
fn the_merchant_day_sells_only_where_the_price_pays_the_fuel_and_the_contract_sells_always() {
    let f = fixture();
    let merchant = Scenario::named_or_load("hot-summer-day-merchant").unwrap();
    let m = &f.model;
    // Marginal fuel cost of electricity, CAD/MWh: p_f over the steepest slope of P_fc(G_ff)
    // (kW per kg/s), and over the microturbine's incremental gain.
    let per_mwh = |kw_per_kg_s: f64| f.day.prices.p_f * 3.6e6 / kw_per_kg_s;
    let lines = m.p_fc.lines();
    let fc_slope = lines.iter().map(|l| l.1).fold(0.0, f64::max);
    let fc_cost = per_mwh(fc_slope);
    let mt_cost = per_mwh(m.p_mt.coef[1]);
    eprintln!(
        "marginal fuel cost: SOFC {fc_cost:.1} CAD/MWh (cheapest segment), MT {mt_cost:.1} CAD/MWh"
    );
    // The SOFC's marginal cost at a fuel flow: the active segment of the concave map there (the
    // next segment up when the flow sits on a breakpoint), infinite at its largest flow.
    let g_max = plant_model::variables::INPUTS[0].max;
    let fc_marginal = |g: f64| {
        if g >= g_max - 1e-9 {
            return f64::INFINITY;
        }
        let probe = g + 1e-9 * g_max;
        let active = lines
            .iter()
            .min_by(|a, b| (a.0 + a.1 * probe).total_cmp(&(b.0 + b.1 * probe)))
            .unwrap();
        per_mwh(active.1)
    };
    for c in [0.25, 0.0] {
        let settings = ScheduleSettings::for_capacity(c);
        let spot = plan_with_model(&f.plant, m, &merchant, &settings).unwrap();
        let firm = plan_with_model(&f.plant, m, &f.day, &settings).unwrap();
        let xi = f.day.day_ahead.xi_hourly(c);
        let mut idle = 0;
        for h in 0..HOURS {
            let revenue = revenue_per_mwh(&f.day, &xi, h);
            eprintln!(
                "c {c:.2} h {h:2}: p_se {:5.1} xi {:+.3} revenue {revenue:5.1} CAD/MWh; \
                 merchant y_b {:6.2} kW, contract y_b {:6.2} kW z {:?}",
                f.day.prices.p_se(h as f64 * 3600.0),
                xi[h],
                spot.baseline_kw[h],
                firm.baseline_kw[h],
                firm.z[h]
            );
            if spot.baseline_kw[h] < 1e-6 {
                idle += 1;
                // Nothing is sold only where a kWh sold earns less than the next kWh costs:
                // the SOFC's at its planned fuel flow, or the microturbine's (within the
                // sampled maps' 1 CAD/MWh).
                let next = fc_marginal(spot.u[h][0]).min(mt_cost);
                assert!(
                    revenue < next + 1.0,
                    "hour {h}: {revenue} CAD/MWh against {next} CAD/MWh"
                );
            }
            assert!(firm.baseline_kw[h] >= 80.0 - 1e-6, "hour {h}");
        }
        eprintln!(
            "c {c:.2}: merchant plan sells nothing for {idle} h, profit {:.2} CAD; contract \
             profit {:.2} CAD",
            spot.profit_cad, firm.profit_cad
        );
        assert!(idle >= 12, "{idle}");
        // The floor costs money on this day: the contract plan earns less than the merchant's.
        assert!(firm.profit_cad < spot.profit_cad);
    }
}
