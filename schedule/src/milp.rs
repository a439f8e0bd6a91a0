//! The day-ahead MILP, assembled on the sampled [`SteadyModel`] and solved with HiGHS.

use highs::{Col, HighsModelStatus, RowProblem, Sense};
use plant_model::index::x::{C_SOC, C_SOT, C_STC, C_STH, T_BR};
use plant_model::{Plant, NU, NZ};
use scenario::{Scenario, HOURS};

use super::steady::{input_bounds, quasi_steady, SteadyModel};
use crate::error::ScheduleError;
use crate::plan::{Schedule, SolveStats};
use crate::settings::ScheduleSettings;

/// Range of t_re (degC) for the exact linearization of z * t_re.
const T_RE_RANGE: [f64; 2] = [0.0, 40.0];
/// Hour, s.
const H: f64 = 3600.0;
/// Column scaling: the MILP's G_ff and G_fm columns are in g/s and its N_ec column in
/// 1000 r/min, so that all coefficients are of moderate size (HiGHS took about 10 s on the
/// unscaled problem). Physical value = column value * SCALE.
const SCALE: [f64; NU] = [1e-3, 1e-3, 1.0, 1e3, 1.0, 1.0, 1.0];

/// Columns of one hour.
struct HourCols {
    z_fc: Col,
    z_ma: Col,
    z_ec: Col,
    z_st: Col,
    z_pmp: Col,
    g_ff: Col,
    g_fm: Col,
    g_ab: Col,
    n_ec: Col,
    g_ec: Col,
    g_dis: Col,
    g_ch: Col,
    p_bar: Col,
    y_b: Col,
    p_fc: Col,
    p_mt: Col,
    p_cp: Col,
    p_pmp: Col,
    q_ab: Col,
    q_ec: Col,
    q_sl: Col,
    t_re: Col,
    w_ma: Col,
    w_ec: Col,
    slack: Col,
}

/// Plans the day on an already sampled model.
pub fn plan_with_model(
    plant: &Plant,
    m: &SteadyModel,
    scenario: &Scenario,
    settings: &ScheduleSettings,
) -> Result<Schedule, ScheduleError> {
    settings.validate()?;
    let c = settings.capacity;
    let (fc_concave, _) = m.p_fc.curvature();
    let (_, pmp_convex) = m.p_pmp.curvature();
    if !fc_concave {
        return Err(ScheduleError::Fit(
            "P_fc(G_ff) is not concave: the hypograph form does not hold",
        ));
    }
    if !pmp_convex {
        return Err(ScheduleError::Fit(
            "P_pmp(G_all) is not convex: the epigraph form does not hold",
        ));
    }
    let op = plant.nominal()?;
    let b = input_bounds();
    let xi = scenario.day_ahead.xi_hourly(c);
    let prices = &scenario.prices;
    let rule = &scenario.storage;
    // The scenario's contract commits a floor on the baseline in every hour.
    let min_baseline = settings
        .min_baseline_kw
        .max(scenario.contract.min_baseline_kw);
    let soc_b = [
        plant_model::variables::STATES[C_SOC].min,
        plant_model::variables::STATES[C_SOC].max,
    ];
    let sot_b = [
        plant_model::variables::STATES[C_SOT].min,
        plant_model::variables::STATES[C_SOT].max,
    ];
    // P_pv per hour: algebraic in w, from the plant.
    let mut p_pv = [0.0; HOURS];
    for (h, p) in p_pv.iter_mut().enumerate() {
        *p = plant
            .evaluate_checked(&op.x, &op.u, &op.z, &scenario.day_ahead.hour(h))?
            .q
            .p_pv;
    }
    let [a_br, b_ta, b_q] = m.building;
    let phi = (a_br * H).exp();
    let gamma = (phi - 1.0) / a_br;
    let g_all_max = b[2][1] + b[4][1] + b[5][1];
    let [t_lo, t_hi] = T_RE_RANGE;

    let mut pb = RowProblem::default();
    let inf = f64::INFINITY;
    let mut hours = Vec::with_capacity(HOURS);
    for (h, &xi_h) in xi.iter().enumerate() {
        let t = h as f64 * H;
        let revenue = (prices.p_se(t) * (1.0 + xi_h) + prices.p_cm(t) * xi_h.abs()) / 1000.0;
        let fuel = -prices.p_f * H;
        hours.push(HourCols {
            z_fc: pb.add_integer_column(0.0, 0..=1),
            z_ma: pb.add_integer_column(0.0, 0..=1),
            z_ec: pb.add_integer_column(0.0, 0..=1),
            // A tiny preference for "charging" when the storage is idle makes the plan unique.
            z_st: pb.add_integer_column(-1e-6, 0..=1),
            z_pmp: pb.add_integer_column(0.0, 0..=1),
            g_ff: pb.add_column(fuel * SCALE[0], 0.0..=b[0][1] / SCALE[0]),
            g_fm: pb.add_column(fuel * SCALE[1], 0.0..=b[1][1] / SCALE[1]),
            g_ab: pb.add_column(0.0, 0.0..=b[2][1]),
            n_ec: pb.add_column(0.0, 0.0..=b[3][1] / SCALE[3]),
            g_ec: pb.add_column(0.0, 0.0..=b[4][1]),
            g_dis: pb.add_column(0.0, 0.0..=b[5][1]),
            g_ch: pb.add_column(0.0, 0.0..=b[5][1]),
            p_bar: pb.add_column(0.0, b[6][0]..=b[6][1]),
            y_b: pb.add_column(revenue, min_baseline..=1000.0),
            p_fc: pb.add_column(0.0, 0.0..=m.p_fc_range[1]),
            p_mt: pb.add_column(0.0, 0.0..=m.p_mt_range[1]),
            p_cp: pb.add_column(0.0, -inf..inf),
            p_pmp: pb.add_column(0.0, 0.0..inf),
            q_ab: pb.add_column(0.0, -inf..inf),
            q_ec: pb.add_column(0.0, -inf..inf),
            q_sl: pb.add_column(0.0, -inf..inf),
            t_re: pb.add_column(0.0, t_lo..=t_hi),
            w_ma: pb.add_column(0.0, 0.0..=t_hi),
            w_ec: pb.add_column(0.0, 0.0..=t_hi),
            slack: pb.add_column(-settings.comfort_penalty, 0.0..inf),
        });
    }
    let soc: Vec<Col> = (0..=HOURS)
        .map(|k| {
            if k == 0 {
                pb.add_column(0.0, rule.c_soc_initial..=rule.c_soc_initial)
            } else {
                pb.add_column(0.0, soc_b[0]..=soc_b[1])
            }
        })
        .collect();
    let sot: Vec<Col> = (0..=HOURS)
        .map(|k| {
            if k == 0 {
                pb.add_column(0.0, rule.c_sot_initial..=rule.c_sot_initial)
            } else {
                pb.add_column(0.0, sot_b[0]..=sot_b[1])
            }
        })
        .collect();
    let t_br: Vec<Col> = (0..=HOURS)
        .map(|k| {
            if k == 0 {
                pb.add_column(0.0, settings.t_br_initial..=settings.t_br_initial)
            } else {
                pb.add_column(0.0, 0.0..=50.0)
            }
        })
        .collect();

    for (k, v) in hours.iter().enumerate() {
        let w = scenario.day_ahead.hour(k);
        // Input bounds z_r u_min <= u_r <= z_r u_max (paper eq. 11f).
        for (u, z, i) in [
            (v.g_ff, v.z_fc, 0),
            (v.g_fm, v.z_ma, 1),
            (v.g_ab, v.z_ma, 2),
            (v.n_ec, v.z_ec, 3),
            (v.g_ec, v.z_ec, 4),
        ] {
            let [lo, hi] = b[i];
            pb.add_row(0.0.., [(u, SCALE[i]), (z, -lo)]);
            pb.add_row(..=0.0, [(u, SCALE[i]), (z, -hi)]);
        }
        // Cold storage: discharge flow with z_st = 1, charge flow with z_st = 0, and charging
        // draws from the chillers' water (G_stu <= G_ab + G_ec).
        pb.add_row(..=0.0, [(v.g_dis, 1.0), (v.z_st, -b[5][1])]);
        pb.add_row(..=b[5][1], [(v.g_ch, 1.0), (v.z_st, b[5][1])]);
        pb.add_row(..=0.0, [(v.g_ch, 1.0), (v.g_ab, -1.0), (v.g_ec, -1.0)]);
        // P_fc: hypograph of the concave sampled map, zero when the FC is off.
        for (a0, a1) in m.p_fc.lines() {
            pb.add_row(
                ..=0.0,
                [(v.p_fc, 1.0), (v.z_fc, -a0), (v.g_ff, -a1 * SCALE[0])],
            );
        }
        pb.add_row(..=0.0, [(v.p_fc, 1.0), (v.z_fc, -m.p_fc_range[1])]);
        // P_mt: affine in G_fm when on.
        pb.add_row(
            0.0..=0.0,
            [
                (v.p_mt, 1.0),
                (v.z_ma, -m.p_mt.coef[0]),
                (v.g_fm, -m.p_mt.coef[1] * SCALE[1]),
            ],
        );
        // Pump: epigraph of the convex sampled map, running whenever water flows.
        let g_all = [(v.g_ab, 1.0), (v.g_ec, 1.0), (v.g_dis, 1.0), (v.g_ch, 1.0)];
        let mut row = g_all.to_vec();
        row.push((v.z_pmp, -g_all_max));
        pb.add_row(..=0.0, row);
        for (a0, a1) in m.p_pmp.lines() {
            let mut row: Vec<(Col, f64)> = g_all.iter().map(|&(c, _)| (c, -a1)).collect();
            row.push((v.p_pmp, 1.0));
            row.push((v.z_pmp, -a0));
            pb.add_row(0.0.., row);
        }
        // w = z t_re, exactly (McCormick with a binary factor).
        for (wc, z) in [(v.w_ma, v.z_ma), (v.w_ec, v.z_ec)] {
            pb.add_row(0.0.., [(wc, 1.0), (z, -t_lo)]);
            pb.add_row(..=0.0, [(wc, 1.0), (z, -t_hi)]);
            pb.add_row(-t_hi.., [(wc, 1.0), (v.t_re, -1.0), (z, -t_hi)]);
            pb.add_row(..=-t_lo, [(wc, 1.0), (v.t_re, -1.0), (z, -t_lo)]);
        }
        // Chillers (affine fits on quasi-steady samples).
        let q = &m.q_ab.coef;
        pb.add_row(
            0.0..=0.0,
            [
                (v.q_ab, 1.0),
                (v.z_ma, -q[0]),
                (v.g_fm, -q[1] * SCALE[1]),
                (v.g_ab, -q[2]),
                (v.w_ma, -q[3]),
            ],
        );
        let q = &m.q_ec.coef;
        pb.add_row(
            0.0..=0.0,
            [
                (v.q_ec, 1.0),
                (v.z_ec, -q[0]),
                (v.n_ec, -q[1] * SCALE[3]),
                (v.g_ec, -q[2]),
                (v.w_ec, -q[3]),
            ],
        );
        let q = &m.p_cp.coef;
        pb.add_row(
            0.0..=0.0,
            [
                (v.p_cp, 1.0),
                (v.z_ec, -q[0]),
                (v.n_ec, -q[1] * SCALE[3]),
                (v.g_ec, -q[2]),
                (v.w_ec, -q[3]),
            ],
        );
        // Q_sl = Q_ab + Q_ec + Q_st.
        pb.add_row(
            0.0..=0.0,
            [
                (v.q_sl, 1.0),
                (v.q_ab, -1.0),
                (v.q_ec, -1.0),
                (v.g_dis, -m.q_st_discharge),
                (v.g_ch, m.q_st_charge),
            ],
        );
        // Fan-coil return temperature at the hour's mean t_br.
        let r = &m.t_re.coef;
        pb.add_row(
            r[0]..=r[0],
            [
                (v.t_re, 1.0),
                (t_br[k], -0.5 * r[1]),
                (t_br[k + 1], -0.5 * r[1]),
                (v.q_sl, -r[2]),
            ],
        );
        // Building, exact zero-order-hold discretization of the plant's linearized eq. (8).
        let rhs = gamma * (b_ta * w[0] + b_q * w[3]);
        pb.add_row(
            rhs..=rhs,
            [(t_br[k + 1], 1.0), (t_br[k], -phi), (v.q_sl, gamma * b_q)],
        );
        // Comfort band at the hour's end (both adjacent hours' bands), softened by the slack.
        let band_a = scenario.comfort.band_of_hour(k);
        let band_b = scenario.comfort.band_of_hour((k + 1) % HOURS);
        let (lo, hi) = (band_a[0].max(band_b[0]), band_a[1].min(band_b[1]));
        pb.add_row(lo.., [(t_br[k + 1], 1.0), (v.slack, 1.0)]);
        pb.add_row(..=hi, [(t_br[k + 1], 1.0), (v.slack, -1.0)]);
        // Storage dynamics.
        let s = &m.soc_rate.coef;
        pb.add_row(
            H * s[0]..=H * s[0],
            [(soc[k + 1], 1.0), (soc[k], -1.0), (v.p_bar, -H * s[1])],
        );
        pb.add_row(
            0.0..=0.0,
            [
                (sot[k + 1], 1.0),
                (sot[k], -1.0),
                (v.g_dis, -H * m.sot_rate_discharge),
                (v.g_ch, -H * m.sot_rate_charge),
            ],
        );
        // Power balance, paper eq. (14): (1 + xi) y_b = P_pv + P_fc + P_mt + P_ba - P_cp - P_pmp - P_d.
        let rhs = p_pv[k] - w[2];
        pb.add_row(
            rhs..=rhs,
            [
                (v.y_b, 1.0 + xi[k]),
                (v.p_fc, -1.0),
                (v.p_mt, -1.0),
                (v.p_bar, -1.0),
                (v.p_cp, 1.0),
                (v.p_pmp, 1.0),
            ],
        );
        // Regulation headroom with the hour's units: up (c - xi) y_b, down (c + xi) y_b.
        let [fc_lo, fc_hi] = m.p_fc_range;
        let [mt_lo, mt_hi] = m.p_mt_range;
        pb.add_row(
            -b[6][1]..,
            [
                (v.z_fc, fc_hi),
                (v.p_fc, -1.0),
                (v.z_ma, mt_hi),
                (v.p_mt, -1.0),
                (v.p_bar, -1.0),
                (v.y_b, -(c - xi[k])),
            ],
        );
        pb.add_row(
            b[6][0]..,
            [
                (v.p_fc, 1.0),
                (v.z_fc, -fc_lo),
                (v.p_mt, 1.0),
                (v.z_ma, -mt_lo),
                (v.p_bar, 1.0),
                (v.y_b, -(c + xi[k])),
            ],
        );
    }
    // End-of-day rule.
    let [lo, hi] = rule.final_interval(rule.c_soc_initial);
    pb.add_row(lo..=hi, [(soc[HOURS], 1.0)]);
    let [lo, hi] = rule.final_interval(rule.c_sot_initial);
    pb.add_row(lo..=hi, [(sot[HOURS], 1.0)]);

    let columns = pb.num_cols();
    let rows = pb.num_rows();
    let mut model = pb.optimise(Sense::Maximise);
    model.make_quiet();
    model.set_option("mip_rel_gap", settings.mip_rel_gap);
    model.set_option("mip_abs_gap", settings.mip_abs_gap);
    model.set_option("time_limit", settings.time_limit_s);
    model.set_option("threads", 1);
    model.set_option("random_seed", 0);
    let t0 = std::time::Instant::now();
    let solved = model
        .try_solve()
        .map_err(|e| ScheduleError::Solver(format!("HiGHS failed: {e:?}")))?;
    let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    let status = solved.status();
    if status != HighsModelStatus::Optimal {
        return Err(ScheduleError::Solver(format!("status {status:?}")));
    }
    let sol = solved.get_solution();
    let x = sol.columns();
    let val = |c: Col| x[c.index()];
    let bin = |c: Col| i32::from(val(c) > 0.5);

    let mut plan = Schedule {
        capacity: c,
        baseline_kw: Vec::new(),
        z: Vec::new(),
        soc_ref: (1..=HOURS).map(|k| val(soc[k])).collect(),
        sot_ref: (1..=HOURS).map(|k| val(sot[k])).collect(),
        soc_initial: rule.c_soc_initial,
        sot_initial: rule.c_sot_initial,
        xi_day_ahead: xi.to_vec(),
        u: Vec::new(),
        t_br_plan: t_br.iter().map(|&c| val(c)).collect(),
        predicted_p_sl_kw: Vec::new(),
        steady_p_sl_kw: Vec::new(),
        headroom_up_kw: Vec::new(),
        headroom_down_kw: Vec::new(),
        profit_cad: 0.0,
        stats: SolveStats {
            sample_ms: 0.0,
            solve_ms,
            columns,
            binaries: 5 * HOURS,
            rows,
            status: format!("{status:?}"),
            mip_gap: solved.mip_gap(),
            objective: solved.objective_value(),
        },
    };
    for (k, v) in hours.iter().enumerate() {
        let g_dis = val(v.g_dis);
        let g_ch = val(v.g_ch);
        let z: [i32; NZ] = [bin(v.z_fc), bin(v.z_ma), bin(v.z_ec), bin(v.z_st)];
        // Exact zeros where a unit is off, and the inputs clipped into their boxes (the
        // solver's feasibility tolerance can leave 1e-9 outside).
        let on = |u: f64, z: i32, i: usize| {
            if z == 1 {
                u.clamp(b[i][0], b[i][1])
            } else {
                0.0
            }
        };
        let u: [f64; NU] = [
            on(val(v.g_ff) * SCALE[0], z[0], 0),
            on(val(v.g_fm) * SCALE[1], z[1], 1),
            on(val(v.g_ab), z[1], 2),
            on(val(v.n_ec) * SCALE[3], z[2], 3),
            on(val(v.g_ec), z[2], 4),
            (g_dis + g_ch).clamp(0.0, b[5][1]),
            val(v.p_bar).clamp(b[6][0], b[6][1]),
        ];
        let y_b = val(v.y_b);
        let t = k as f64 * H;
        let w = scenario.day_ahead.hour(k);
        let p_fc = val(v.p_fc);
        let p_mt = val(v.p_mt);
        let p_bar = val(v.p_bar);
        plan.headroom_up_kw.push(
            f64::from(z[0]) * m.p_fc_range[1] - p_fc + f64::from(z[1]) * m.p_mt_range[1] - p_mt
                + b[6][1]
                - p_bar,
        );
        plan.headroom_down_kw.push(
            p_fc - f64::from(z[0]) * m.p_fc_range[0] + p_mt - f64::from(z[1]) * m.p_mt_range[0]
                + p_bar
                - b[6][0],
        );
        plan.profit_cad += (prices.p_mg * w[2]
            + prices.p_se(t) * (1.0 + xi[k]) * y_b
            + prices.p_cm(t) * xi[k].abs() * y_b)
            / 1000.0
            - prices.p_f * H * (u[0] + u[1]);
        plan.predicted_p_sl_kw.push((1.0 + xi[k]) * y_b);
        plan.baseline_kw.push(y_b);
        plan.z.push(z);
        plan.u.push(u);
        // The plan's hour in the full nonlinear plant.
        let mut xs = op.x;
        xs[C_SOC] = if k == 0 {
            rule.c_soc_initial
        } else {
            plan.soc_ref[k - 1]
        };
        let sot_k = if k == 0 {
            rule.c_sot_initial
        } else {
            plan.sot_ref[k - 1]
        };
        xs[C_SOT] = sot_k;
        // Tank enthalpies at the nominal tank temperatures for this split of the water.
        xs[C_STC] = op.x[C_STC] * sot_k / op.x[C_SOT];
        xs[C_STH] = op.x[C_STH] * (1.0 - sot_k) / (1.0 - op.x[C_SOT]);
        xs[T_BR] = 0.5 * (plan.t_br_plan[k] + plan.t_br_plan[k + 1]);
        let s = quasi_steady(plant, xs, u, z, w)?;
        plan.steady_p_sl_kw.push(s.ev.y[0]);
    }
    Ok(plan)
}
