//! Quasi-steady states of the plant and the maps the day-ahead MILP is built from.
//!
//! Everything here is sampled from `plant_model` (values of f, h and their Jacobians); no model
//! equation is written again. At hourly resolution the fast states settle within seconds to
//! minutes (Table 2), while the storage states (x17, x19, x20, x21) and the building temperature
//! x23 move over hours: a *quasi-steady* state solves f_i = 0 for the fast states i with those
//! five slow states held.

use nalgebra::{DMatrix, DVector};
use plant_model::index::{u, w, x};
use plant_model::variables::INTEGRATING_STATES;
use plant_model::{Evaluation, OperatingPoint, Plant, NU, NW, NX, NZ};
use serde::Serialize;

use crate::error::ScheduleError;

pub use plant_model::index::x::{C_SOC, C_SOT, T_BR};

/// Indices of the evaporator states t_e, t_es, t_ewm (x13 to x15), which have no unique
/// steady state when the EC is off and no water flows through it.
const EVAPORATOR: [usize; 3] = [x::T_E, x::T_ES, x::T_EWM];

/// A quasi-steady state: the fast states settled for given slow states, inputs and disturbances.
#[derive(Debug, Clone)]
pub struct QuasiSteady {
    /// The full state.
    pub x: [f64; NX],
    /// The plant's evaluation there (derivatives of the slow states, outputs, quantities).
    pub ev: Evaluation<f64>,
}

/// Solves f_i(x, u, z, w) = 0 for the fast states i by damped Newton with the plant's exact
/// Jacobian; the slow states of `x` (storage states and t_br) are held.
pub fn quasi_steady(
    plant: &Plant,
    mut x: [f64; NX],
    u: [f64; NU],
    z: [i32; NZ],
    w: [f64; NW],
) -> Result<QuasiSteady, ScheduleError> {
    let evaporator_idle = z[2] == 0 && u[4] <= 0.0;
    let free: Vec<usize> = (0..NX)
        .filter(|i| !INTEGRATING_STATES.contains(i) && *i != T_BR)
        .filter(|i| !(evaporator_idle && EVAPORATOR.contains(i)))
        .collect();
    let residual = |x: &[f64; NX]| -> Result<DVector<f64>, ScheduleError> {
        let dx = plant.derivatives(x, &u, &z, &w)?;
        Ok(DVector::from_iterator(
            free.len(),
            free.iter().map(|&i| dx[i]),
        ))
    };
    let scaled = |r: &DVector<f64>, x: &[f64; NX]| {
        free.iter()
            .enumerate()
            .map(|(k, &i)| r[k].abs() / x[i].abs().max(1.0))
            .fold(0.0, f64::max)
    };
    let mut r = residual(&x)?;
    const MAX_ITER: usize = 60;
    for _ in 0..MAX_ITER {
        if scaled(&r, &x) < 1e-11 {
            let ev = plant.evaluate_checked(&x, &u, &z, &w)?;
            return Ok(QuasiSteady { x, ev });
        }
        let a = plant.jacobians(&OperatingPoint { x, u, z, w }).a;
        let j = DMatrix::from_fn(free.len(), free.len(), |p, q| a[(free[p], free[q])]);
        let step = j
            .lu()
            .solve(&(-&r))
            .ok_or(ScheduleError::SteadyState("singular fast-state Jacobian"))?;
        let mut alpha = 1.0;
        loop {
            let mut trial = x;
            for (k, &i) in free.iter().enumerate() {
                trial[i] += alpha * step[k];
            }
            if let Ok(r_t) = residual(&trial) {
                if r_t.norm() < r.norm() || alpha < 1e-3 {
                    x = trial;
                    r = r_t;
                    break;
                }
            }
            alpha *= 0.5;
            if alpha < 1e-6 {
                return Err(ScheduleError::SteadyState("line search failed"));
            }
        }
    }
    Err(ScheduleError::SteadyState(
        "no convergence in 60 Newton steps",
    ))
}

/// A piecewise-linear map y(g) through sampled breakpoints.
#[derive(Debug, Clone, Serialize)]
pub struct Pwl {
    /// Breakpoints of the argument.
    pub g: Vec<f64>,
    /// Values at the breakpoints.
    pub y: Vec<f64>,
}

impl Pwl {
    /// Linear interpolation (held constant outside the breakpoints).
    pub fn at(&self, g: f64) -> f64 {
        let n = self.g.len();
        if g <= self.g[0] {
            return self.y[0];
        }
        for i in 1..n {
            if g <= self.g[i] {
                let s = (g - self.g[i - 1]) / (self.g[i] - self.g[i - 1]);
                return self.y[i - 1] + s * (self.y[i] - self.y[i - 1]);
            }
        }
        self.y[n - 1]
    }

    /// The segments' lines (intercept, slope).
    pub fn lines(&self) -> Vec<(f64, f64)> {
        self.g
            .windows(2)
            .zip(self.y.windows(2))
            .map(|(g, y)| {
                let b = (y[1] - y[0]) / (g[1] - g[0]);
                (y[0] - b * g[0], b)
            })
            .collect()
    }

    /// Whether the slopes never increase (concave) or never decrease (convex).
    pub fn curvature(&self) -> (bool, bool) {
        let s: Vec<f64> = self.lines().iter().map(|l| l.1).collect();
        let tol = 1e-9 * s.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let concave = s.windows(2).all(|w| w[1] <= w[0] + tol);
        let convex = s.windows(2).all(|w| w[1] >= w[0] - tol);
        (concave, convex)
    }
}

/// An affine map y = c0 + sum c_i v_i fitted by least squares to plant samples.
#[derive(Debug, Clone, Serialize)]
pub struct Affine {
    /// Names of the regressors v_i.
    pub regressors: Vec<&'static str>,
    /// [c0, c_1, ...].
    pub coef: Vec<f64>,
    /// Largest absolute error on the samples.
    pub max_error: f64,
    /// Root-mean-square error on the samples.
    pub rms_error: f64,
    /// Number of samples.
    pub samples: usize,
}

impl Affine {
    /// Fits `y ~ c0 + c . v` to rows `(v, y)`.
    pub fn fit(
        regressors: Vec<&'static str>,
        rows: &[(Vec<f64>, f64)],
    ) -> Result<Self, ScheduleError> {
        let p = regressors.len() + 1;
        if rows.len() < p {
            return Err(ScheduleError::Fit("fewer samples than coefficients"));
        }
        let a = DMatrix::from_fn(
            rows.len(),
            p,
            |i, j| if j == 0 { 1.0 } else { rows[i].0[j - 1] },
        );
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        let coef = a
            .clone()
            .svd(true, true)
            .solve(&b, 1e-12)
            .map_err(|_| ScheduleError::Fit("least squares failed"))?;
        let resid = &a * &coef - &b;
        let max_error = resid.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let rms_error = (resid.norm_squared() / rows.len() as f64).sqrt();
        Ok(Self {
            regressors,
            coef: coef.iter().copied().collect(),
            max_error,
            rms_error,
            samples: rows.len(),
        })
    }

    /// The map at `v`.
    pub fn at(&self, v: &[f64]) -> f64 {
        self.coef[0]
            + self.coef[1..]
                .iter()
                .zip(v)
                .map(|(c, x)| c * x)
                .sum::<f64>()
    }
}

/// Input bounds with the unit on (`plant_model::variables::INPUTS`).
pub fn input_bounds() -> [[f64; 2]; NU] {
    std::array::from_fn(|i| {
        [
            plant_model::variables::INPUTS[i].min,
            plant_model::variables::INPUTS[i].max,
        ]
    })
}

/// The steady-state model of the plant at hourly resolution, sampled from `plant_model`.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyModel {
    /// P_fc (kW) against G_ff (kg/s), FC on.
    pub p_fc: Pwl,
    /// P_mt (kW) = c0 + c1 G_fm, MT on.
    pub p_mt: Affine,
    /// P_pmp (kW) against G_all = G_ab + G_ec + G_stu (kg/s), pump running.
    pub p_pmp: Pwl,
    /// Q_ab (kW) ~ [G_fm, G_ab, t_re], MT+AB on.
    pub q_ab: Affine,
    /// Q_ec (kW) ~ [N_ec, G_ec, t_re], EC on.
    pub q_ec: Affine,
    /// P_cp (kW) ~ [N_ec, G_ec, t_re], EC on.
    pub p_cp: Affine,
    /// t_re (degC) ~ [t_br, Q_sl].
    pub t_re: Affine,
    /// Q_st per unit G_stu when discharging (kW per kg/s), at the nominal tank temperatures.
    pub q_st_discharge: f64,
    /// -Q_st per unit G_stu when charging (kW per kg/s).
    pub q_st_charge: f64,
    /// dC_soc/dtau (1/s) ~ [P_bar].
    pub soc_rate: Affine,
    /// dC_sot/dtau per unit G_stu when discharging (1/s per kg/s; negative).
    pub sot_rate_discharge: f64,
    /// dC_sot/dtau per unit G_stu when charging (1/s per kg/s; positive).
    pub sot_rate_charge: f64,
    /// Building: dt_br/dtau = a t_br + b_ta t_a + b_q (Q_o - Q_sl) (1/s, 1/s, K/(kJ)); from the
    /// plant's Jacobian at the nominal point.
    pub building: [f64; 3],
    /// P_fc at the G_ff bounds (kW).
    pub p_fc_range: [f64; 2],
    /// P_mt at the G_fm bounds (kW).
    pub p_mt_range: [f64; 2],
    /// Number of quasi-steady solves used to sample the model.
    pub solves: usize,
}

/// Evenly spaced points from `lo` to `hi`.
fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

impl SteadyModel {
    /// Samples the maps from `plant` around its nominal point.
    pub fn sample(plant: &Plant) -> Result<Self, ScheduleError> {
        let op = plant.nominal()?;
        let b = input_bounds();
        let mut solves = 0usize;
        let mut qs = |x: [f64; NX], u: [f64; NU], z: [i32; NZ]| {
            solves += 1;
            quasi_steady(plant, x, u, z, op.w)
        };

        // P_fc(G_ff): the FC is decoupled from the rest of the plant.
        let g = linspace(b[0][0], b[0][1], 8);
        let mut y = Vec::new();
        for &gff in &g {
            let mut u = op.u;
            u[0] = gff;
            y.push(qs(op.x, u, op.z)?.ev.q.p_fc);
        }
        let p_fc = Pwl { g, y };

        // P_mt(G_fm).
        let mut rows = Vec::new();
        for gfm in linspace(b[1][0], b[1][1], 5) {
            let mut u = op.u;
            u[1] = gfm;
            rows.push((vec![gfm], qs(op.x, u, op.z)?.ev.q.p_mt));
        }
        let p_mt = Affine::fit(vec!["G_fm"], &rows)?;

        // P_pmp(G_all) is algebraic: sampled from one evaluation per flow.
        let g_max = b[2][1] + b[4][1] + b[5][1];
        let g = linspace(b[4][0], g_max, 8);
        let mut y = Vec::new();
        for &ga in &g {
            let mut u = op.u;
            let share = op.u[u::G_AB] / (op.u[u::G_AB] + op.u[u::G_EC]);
            u[2] = ga * share;
            u[4] = ga * (1.0 - share);
            y.push(plant.evaluate_checked(&op.x, &u, &op.z, &op.w)?.q.p_pmp);
        }
        let p_pmp = Pwl { g, y };

        // Chillers: grids over their inputs and t_br, the other chiller on (nominal) or off.
        let t_brs = [21.0, 24.0, 27.0];
        let mut ab_rows = Vec::new();
        let mut ec_rows = Vec::new();
        let mut cp_rows = Vec::new();
        let mut re_rows = Vec::new();
        for other_on in [true, false] {
            for &t_br in &t_brs {
                let mut x = op.x;
                x[T_BR] = t_br;
                for gfm in linspace(b[1][0], b[1][1], 3) {
                    for gab in linspace(b[2][0], b[2][1], 3) {
                        let mut u = op.u;
                        let mut z = op.z;
                        u[1] = gfm;
                        u[2] = gab;
                        if !other_on {
                            z[2] = 0;
                            u[3] = 0.0;
                            u[4] = 0.0;
                        }
                        let s = qs(x, u, z)?;
                        ab_rows.push((vec![gfm, gab, s.x[21]], s.ev.q.q_ab));
                        re_rows.push((vec![t_br, s.ev.q.q_sl], s.x[21]));
                    }
                }
                for nec in linspace(b[3][0], b[3][1], 3) {
                    for gec in linspace(b[4][0], b[4][1], 3) {
                        let mut u = op.u;
                        let mut z = op.z;
                        u[3] = nec;
                        u[4] = gec;
                        if !other_on {
                            z[1] = 0;
                            u[1] = 0.0;
                            u[2] = 0.0;
                        }
                        let s = qs(x, u, z)?;
                        ec_rows.push((vec![nec, gec, s.x[21]], s.ev.q.q_ec));
                        cp_rows.push((vec![nec, gec, s.x[21]], s.ev.q.p_cp));
                        re_rows.push((vec![t_br, s.ev.q.q_sl], s.x[21]));
                    }
                }
            }
        }
        let q_ab = Affine::fit(vec!["G_fm", "G_ab", "t_re"], &ab_rows)?;
        let q_ec = Affine::fit(vec!["N_ec", "G_ec", "t_re"], &ec_rows)?;
        let p_cp = Affine::fit(vec!["N_ec", "G_ec", "t_re"], &cp_rows)?;
        let t_re = Affine::fit(vec!["t_br", "Q_sl"], &re_rows)?;

        // Cold storage at half flow, both modes, nominal tanks: Q_st and dC_sot/dtau per kg/s.
        let mut per_flow = [(0.0, 0.0); 2];
        for (slot, z_st) in per_flow.iter_mut().zip([1, 0]) {
            let mut u = op.u;
            let mut z = op.z;
            u[5] = 0.5;
            z[3] = z_st;
            let s = qs(op.x, u, z)?;
            *slot = (s.ev.q.q_st / 0.5, s.ev.dx[C_SOT] / 0.5);
        }
        let [(q_dis, sot_dis), (q_ch, sot_ch)] = per_flow;

        // Battery: dC_soc/dtau against P_bar.
        let mut rows = Vec::new();
        for p_bar in linspace(b[6][0], b[6][1], 5) {
            let mut u = op.u;
            u[6] = p_bar;
            let s = qs(op.x, u, op.z)?;
            rows.push((vec![p_bar], s.ev.dx[C_SOC]));
        }
        let soc_rate = Affine::fit(vec!["P_bar"], &rows)?;

        // Building: the plant's linear sensitivities of dt_br/dtau at the nominal point.
        let j = plant.jacobians(&op);
        let a = j.a[(T_BR, T_BR)];
        let b_ta = j.b[(T_BR, NU + w::T_A)];
        let b_q = j.b[(T_BR, NU + w::Q_O)];

        Ok(Self {
            p_fc_range: [p_fc.y[0], p_fc.y[p_fc.y.len() - 1]],
            p_mt_range: [p_mt.at(&[b[1][0]]), p_mt.at(&[b[1][1]])],
            p_fc,
            p_mt,
            p_pmp,
            q_ab,
            q_ec,
            p_cp,
            t_re,
            q_st_discharge: q_dis,
            q_st_charge: -q_ch,
            soc_rate,
            sot_rate_discharge: sot_dis,
            sot_rate_charge: sot_ch,
            building: [a, b_ta, b_q],
            solves,
        })
    }
}
