//! The sequential slow EMPC of eqs. (10) and (11).
//!
//! The prediction model has the slow states `x_s` (Table 3: C_soc, C_sot, C_stc, C_sth, t_br)
//! as its dynamic states. The fast states enter through the algebraic steady-state
//! constraint (11c), `0 = f_f(x_s, x_f, u_s, u_f, z, w)`: at every stage the model solves it for
//! `x_f` by Newton's method on the plant's own right-hand side, then integrates `f_s` over the
//! 60-s sample with `x_f` held (eq. 11b, one classical RK4 step). The sensitivities of the
//! quasi-steady `x_f` to `x_s` and `u` are exact: after the real Newton iteration has
//! converged, one more Newton step taken in the dual numbers of the caller gives
//! `dx_f = -J_ff^{-1} (J_fs dx_s + B_f du)` (the implicit function theorem), with `J_ff` the
//! exact Jacobian at the solution.
//!
//! Timing of (11c): the paper solves `x_f(k+i+1)` from `x_s(k+i+1)` and the inputs of step
//! `k + i`; this model solves the fast states of stage `k + i` from `x_s(k+i)` and the inputs of
//! the same stage, i.e. the fast units settle within the sample whose inputs drive them. The two
//! differ only by when within the minute the fast units reach their new steady state.
//!
//! The decision vector of a stage is every continuous input of the plant (u_s and u_f: the
//! slow EMPC decides the fast inputs' references too) followed by the temperature setpoint
//! `y_sp,t`, bounded by the comfort band (eq. 11i).

use nalgebra::{DMatrix, SVector};
use num_dual::{jacobian, DualVec};
use plant_model::{Plant, Units, NU, NW, NX, NZ};

use plant_model::index::x;
use plant_model::variables::INPUTS;

use super::settings::DempcSettings;
use super::steady_cache::{Key, SteadyCache};
use crate::prediction::{rate_limits, EconomicData, HeldPlant, HELD_LEN};
use crate::shared::{input_range, own_state_bounds, whole_plant_sqp_settings, SLACK_WEIGHT};
use mpc::problem::{Constraints, DiscreteDynamics, Objective, Ocp, ProblemError};
use mpc::{Scalar, SqpSettings};

/// Index of `y_sp,t` in the slow EMPC's decision vector.
pub const Y_SP: usize = NU;
/// Number of decisions per stage: the seven continuous inputs and `y_sp,t`.
pub const N_DECISIONS: usize = NU + 1;

/// Objective data per stage (an [`EconomicData`]), after the plant vectors (offset
/// [`P_EXTRA_SLOW`]).
pub const SLOW_DATA: usize = EconomicData::LEN;
/// Offset of the objective data in a stage's parameters: right after the plant vectors (the
/// slow model evaluates the PV power itself).
pub const P_EXTRA_SLOW: usize = HELD_LEN;

/// Residual of (11c) taken as zero, per second and per typical magnitude of the state (the
/// converged residuals of the default day are below 1e-15 in absolute terms).
const RESIDUAL_TOL: f64 = 1e-13;

/// The slow subsystem with its fast states at steady state (eqs. 11b to 11e).
#[derive(Debug, Clone)]
pub struct SlowModel {
    plant: Plant,
    slow: Vec<usize>,
    fast: Vec<usize>,
    /// Newton convergence scale per state (typical magnitudes at the nominal point).
    scale: [f64; NX],
    pub(crate) dt: f64,
    /// The last steady states found (the same point's dynamics and objective need it twice).
    steady: SteadyCache,
}

impl SlowModel {
    /// The model over `slow` states (plant indices) with all other states fast, sampled at
    /// `dt` seconds.
    pub fn new(plant: Plant, slow: Vec<usize>, scale: [f64; NX], dt: f64) -> Self {
        let fast = (0..NX).filter(|i| !slow.contains(i)).collect();
        Self {
            plant,
            slow,
            fast,
            scale,
            dt,
            steady: SteadyCache::default(),
        }
    }

    /// Plant indices of the slow states.
    pub fn slow(&self) -> &[usize] {
        &self.slow
    }
    /// Plant indices of the fast states.
    pub fn fast(&self) -> &[usize] {
        &self.fast
    }
    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The integer inputs and disturbances of a stage.
    pub(crate) fn modes(p: &[f64]) -> ([i32; NZ], [f64; NW]) {
        let held = HeldPlant::of(p);
        (held.z(), held.w())
    }

    /// `d f / d x` at a point, by forward-mode AD over the states only.
    fn state_jacobian(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
    ) -> DMatrix<f64> {
        let x0 = SVector::<f64, NX>::from_column_slice(x);
        let (_, j) = jacobian(
            |v: SVector<DualVec<f64, nalgebra::Const<NX>>, NX>| {
                let xs: [_; NX] = std::array::from_fn(|i| v[i]);
                let us = u.map(DualVec::from);
                let dx = self.plant.derivatives_of(&xs, &us, z, w, Units::ALL);
                SVector::<_, NX>::from_fn(|i, _| dx[i])
            },
            &x0,
        );
        DMatrix::from_fn(self.fast.len(), self.fast.len(), |r, c| {
            j[(self.fast[r], self.fast[c])]
        })
    }

    /// Solves (11c) for the fast states: the full state with the slow entries `xs` and the
    /// fast entries at `f_f = 0` under inputs `u`, starting from the fast entries of `guess`.
    /// Returns the state and the LU factors of `J_ff` at the solution.
    pub fn steady_state(
        &self,
        xs: &[f64],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        guess: &[f64; NX],
    ) -> Option<([f64; NX], nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>)> {
        let mut x = *guess;
        for (&i, &v) in self.slow.iter().zip(xs) {
            x[i] = v;
        }
        let residual = |x: &[f64; NX]| -> Option<nalgebra::DVector<f64>> {
            let dx = self.plant.derivatives_of(x, u, z, w, Units::ALL);
            let r =
                nalgebra::DVector::from_iterator(self.fast.len(), self.fast.iter().map(|&i| dx[i]));
            r.iter().all(|v| v.is_finite()).then_some(r)
        };
        let mut r = residual(&x)?;
        // Converged on the residual too: with units off, J_ff can be close to singular (a
        // loop of heat exchange without a sink has a neutral mode), and then Newton steps of
        // a residual at rounding level are rounding noise amplified by J_ff^-1, never small.
        let at_rounding = |r: &nalgebra::DVector<f64>| {
            (self.fast.iter().enumerate()).all(|(k, &i)| r[k].abs() <= RESIDUAL_TOL * self.scale[i])
        };
        for _ in 0..40 {
            if at_rounding(&r) {
                let lu = self.state_jacobian(&x, u, z, w).lu();
                return Some((x, lu));
            }
            let lu = self.state_jacobian(&x, u, z, w).lu();
            let step = lu.solve(&(-&r))?;
            let size = self
                .fast
                .iter()
                .enumerate()
                .map(|(k, &i)| step[k].abs() / self.scale[i])
                .fold(0.0, f64::max);
            // Damped step: halve until the residual decreases (or accept a tiny step).
            let mut alpha = 1.0;
            loop {
                let mut trial = x;
                for (k, &i) in self.fast.iter().enumerate() {
                    trial[i] += alpha * step[k];
                }
                match residual(&trial) {
                    Some(rt) if rt.norm() <= r.norm() || alpha < 1e-3 => {
                        x = trial;
                        r = rt;
                        break;
                    }
                    _ if alpha < 1e-3 => return None,
                    _ => alpha *= 0.5,
                }
            }
            if size * alpha < 1e-11 {
                let lu = self.state_jacobian(&x, u, z, w).lu();
                return Some((x, lu));
            }
        }
        None
    }

    /// The full state of a stage for decisions `(xs, v)` in any scalar type: slow entries from
    /// `xs`, fast entries from (11c) with their exact sensitivities. `None` when the steady
    /// state cannot be found.
    pub fn full_state<T: Scalar>(&self, xs: &[T], v: &[T], p: &[f64]) -> Option<[T; NX]> {
        let (z, w) = Self::modes(p);
        let guess = HeldPlant::of(p).x_array();
        let xs_re: Vec<f64> = xs.iter().map(|a| a.re()).collect();
        let u_re: [f64; NU] = std::array::from_fn(|i| v[i].re());
        let key = Key::new(&xs_re, &u_re, &z, &w, &guess);
        let (x_re, lu) = match self.steady.get(&key) {
            Some(kept) => kept,
            None => {
                let solved = self.steady_state(&xs_re, &u_re, &z, &w, &guess);
                self.steady.put(key, solved.clone());
                solved
            }
        }?;
        let mut x: [T; NX] = x_re.map(T::from);
        for (&i, &val) in self.slow.iter().zip(xs) {
            x[i] = val;
        }
        let u: [T; NU] = std::array::from_fn(|i| v[i]);
        let dx = self.plant.derivatives_of(&x, &u, &z, &w, Units::ALL);
        // One Newton step in T: the real part stays (the residual is zero to rounding), the
        // derivative parts become -J_ff^{-1} (d f_f / d (x_s, u)).
        let nf = self.fast.len();
        let identity = DMatrix::<f64>::identity(nf, nf);
        let inv = lu.solve(&identity)?;
        let r: Vec<T> = self.fast.iter().map(|&i| dx[i]).collect();
        let mut out = x;
        for (a, &i) in self.fast.iter().enumerate() {
            let mut corr = T::zero();
            for (b, rb) in r.iter().enumerate() {
                corr += *rb * inv[(a, b)];
            }
            out[i] = x[i] - corr;
        }
        Some(out)
    }

    /// The continuous inputs of a decision vector.
    pub fn inputs<T: Scalar>(v: &[T]) -> [T; NU] {
        std::array::from_fn(|i| v[i])
    }

    /// The plant's outputs `y = [P_sl, t_br]` at a stage (eqs. 11d and 11e).
    pub fn outputs<T: Scalar>(&self, xs: &[T], v: &[T], p: &[f64]) -> Option<[T; 2]> {
        let x = self.full_state(xs, v, p)?;
        let (z, w) = Self::modes(p);
        let p_sl = (self.plant).grid_power(&x, &Self::inputs(v), &z, &w, self.plant.pv_power(&w));
        Some([p_sl, x[x::T_BR]])
    }
}

impl DiscreteDynamics for SlowModel {
    fn nx(&self) -> usize {
        self.slow.len()
    }
    fn nu(&self) -> usize {
        N_DECISIONS
    }
    fn np(&self) -> usize {
        P_EXTRA_SLOW + SLOW_DATA
    }

    fn step<T: Scalar>(&self, xs: &[T], v: &[T], p: &[f64], x_next: &mut [T]) {
        let Some(mut x) = self.full_state(xs, v, p) else {
            x_next.iter_mut().for_each(|e| *e = T::from(f64::NAN));
            return;
        };
        let (z, w) = Self::modes(p);
        let u = Self::inputs(v);
        let h = self.dt;
        let f_s = |x: &[T; NX]| -> Vec<T> {
            let dx = self.plant.derivatives_of(x, &u, &z, &w, Units::ALL);
            self.slow.iter().map(|&i| dx[i]).collect()
        };
        // Classical RK4 on the slow states with the fast states held (eq. 11b).
        let base: Vec<T> = xs.to_vec();
        let set = |x: &mut [T; NX], s: &[T], k: &[T], c: f64| {
            for (j, &i) in self.slow.iter().enumerate() {
                x[i] = s[j] + k[j] * c;
            }
        };
        let k1 = f_s(&x);
        set(&mut x, &base, &k1, 0.5 * h);
        let k2 = f_s(&x);
        set(&mut x, &base, &k2, 0.5 * h);
        let k3 = f_s(&x);
        set(&mut x, &base, &k3, h);
        let k4 = f_s(&x);
        for j in 0..self.slow.len() {
            x_next[j] = base[j] + (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * (h / 6.0);
        }
    }
}

/// The slow EMPC's objective, eqs. (10a) to (10d), per stage (money in CAD/h):
///
/// ```text
/// J_1^s = alpha_1 (P_sl - P_target)^2
/// J_2^s = alpha_2 (t_br - y_sp,t)^2
/// J_3^s = -alpha_3 (p_mg w_3 + p_se P_sl + c_cm - p_f (G_ff + G_fm) - p_pn (P_sl - P_target)^2)
/// J_4^s = r_soc (C_soc - C_soc^d)^2 + r_sot (C_sot - C_sot^d)^2      (also on x_N)
/// ```
///
/// plus a small regularization `r_u ||u - u_plan||^2` towards the day-ahead plan's inputs (scaled
/// by each input's range) that keeps the inputs without a price of their own determined.
#[derive(Debug, Clone)]
pub struct SlowObjective {
    /// The prediction model (for the outputs).
    pub model: SlowModel,
    /// Power tracking weight, 1/kW^2.
    pub alpha_1: f64,
    /// Comfort weight, 1/K^2.
    pub alpha_2: f64,
    /// Profit weight, h/CAD.
    pub alpha_3: f64,
    /// Storage reference weights `R^s` for C_soc and C_sot.
    pub r_storage: [f64; 2],
    /// Input regularization per input (already divided by the squared range).
    pub r_u: [f64; NU],
    /// Positions of C_soc and C_sot among the slow states.
    pub storage_index: [usize; 2],
    /// Position of t_br among the slow states.
    pub t_br_index: usize,
}

impl SlowObjective {
    fn data(&self, p: &[f64]) -> EconomicData {
        EconomicData::unpack(&p[P_EXTRA_SLOW..])
    }
}

impl SlowObjective {
    /// The stage's grid power from the model's outputs (`None` without a steady state).
    fn p_sl<T: Scalar>(&self, x: &[T], v: &[T], p: &[f64]) -> Option<T> {
        self.model.outputs(x, v, p).map(|y| y[0])
    }

    /// The residuals at the stage's grid power `p_sl` (kW).
    fn residuals_at<T: Scalar>(&self, p_sl: T, x: &[T], v: &[T], p: &[f64], r: &mut [T]) {
        let e = self.data(p);
        let w1 = self.alpha_1 + self.alpha_3 * e.stage.p_pn / 1000.0;
        r[0] = (p_sl - e.stage.p_target) * w1.max(0.0).sqrt();
        r[1] = (x[self.t_br_index] - v[Y_SP]) * self.alpha_2.sqrt();
        r[2] = (x[self.storage_index[0]] - e.soc_ref) * self.r_storage[0].sqrt();
        r[3] = (x[self.storage_index[1]] - e.sot_ref) * self.r_storage[1].sqrt();
        for i in 0..NU {
            r[4 + i] = (v[i] - e.u_day[i]) * self.r_u[i].sqrt();
        }
    }

    /// The economic term at the stage's grid power `p_sl` (kW).
    fn economic_at<T: Scalar>(&self, p_sl: T, v: &[T], p: &[f64]) -> T {
        let e = self.data(p);
        let (p_se, p_mg, p_f, c_cm) = (e.stage.p_se, e.stage.p_mg, e.stage.p_f, e.stage.c_cm);
        let revenue = (p_sl * p_se + p_mg * HeldPlant::of(p).p_d()) / 1000.0 + c_cm;
        let fuel = (v[0] + v[1]) * (p_f * 3600.0);
        -(revenue - fuel) * self.alpha_3
    }
}

impl Objective for SlowObjective {
    fn n_residuals(&self) -> usize {
        4 + NU
    }
    fn residuals<T: Scalar>(&self, _k: usize, x: &[T], v: &[T], p: &[f64], r: &mut [T]) {
        let p_sl = self.p_sl(x, v, p).unwrap_or(T::from(f64::NAN));
        self.residuals_at(p_sl, x, v, p, r);
    }
    fn economic<T: Scalar>(&self, _k: usize, x: &[T], v: &[T], p: &[f64]) -> T {
        self.p_sl(x, v, p)
            .map_or(T::from(f64::NAN), |p_sl| self.economic_at(p_sl, v, p))
    }
    fn stage_terms<T: Scalar>(&self, _k: usize, x: &[T], v: &[T], p: &[f64], r: &mut [T]) -> T {
        // Both terms read P_sl: one steady state of the fast states (11c) instead of two.
        let p_sl = self.p_sl(x, v, p);
        self.residuals_at(p_sl.unwrap_or(T::from(f64::NAN)), x, v, p, r);
        p_sl.map_or(T::from(f64::NAN), |p_sl| self.economic_at(p_sl, v, p))
    }
    fn n_terminal_residuals(&self) -> usize {
        2
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], p: &[f64], r: &mut [T]) {
        let e = self.data(p);
        r[0] = (x[self.storage_index[0]] - e.soc_ref) * self.r_storage[0].sqrt();
        r[1] = (x[self.storage_index[1]] - e.sot_ref) * self.r_storage[1].sqrt();
    }
}

/// Builds one stage's parameters of the slow EMPC.
pub fn slow_stage_params(
    guess: &[f64; NX],
    z: &[i32; NZ],
    w: &[f64; NW],
    data: &[f64; SLOW_DATA],
) -> Vec<f64> {
    let mut p = Vec::with_capacity(P_EXTRA_SLOW + SLOW_DATA);
    // The held inputs are unused: every input is a decision.
    HeldPlant::pack(guess, &[0.0; NU], z, w, &mut p);
    p.extend_from_slice(data);
    p
}

/// The slow EMPC's problem (eqs. 10 and 11) over the plant's `slow_states`: the model with the
/// other states at steady state (11c), the objective J1 to J4, all seven inputs and `y_sp,t` as
/// decisions (nominal bounds; the per-stage z gating and comfort band are set per solve), rate
/// limits (11g), and typical magnitudes at `op` (1 K for `y_sp,t`).
pub fn slow_ocp(
    plant: &Plant,
    op: &plant_model::OperatingPoint,
    slow_states: &[usize],
    settings: &DempcSettings,
) -> Result<Ocp<SlowModel, SlowObjective>, ProblemError> {
    let mag = plant.typical_magnitudes(op);
    let scale: [f64; NX] = std::array::from_fn(|i| mag[i]);
    let model = SlowModel::new(plant.clone(), slow_states.to_vec(), scale, settings.slow_dt);
    let pos = |i: usize| {
        slow_states
            .iter()
            .position(|&s| s == i)
            .ok_or_else(|| ProblemError::Invalid {
                what: "slow states",
                why: format!("state x{} is not slow", i + 1),
            })
    };
    let objective = SlowObjective {
        model: model.clone(),
        alpha_1: settings.slow_alpha[0],
        alpha_2: settings.slow_alpha[1],
        alpha_3: settings.slow_alpha[2],
        r_storage: settings.slow_r_storage,
        r_u: std::array::from_fn(|i| settings.slow_r_u / (input_range(i) * input_range(i))),
        storage_index: [pos(x::C_SOC)?, pos(x::C_SOT)?],
        t_br_index: pos(x::T_BR)?,
    };
    let (band_lo, band_hi) = (10.0, 35.0);
    let mut u_min: Vec<f64> = INPUTS.iter().map(|v| v.min.min(0.0)).collect();
    let mut u_max: Vec<f64> = INPUTS.iter().map(|v| v.max).collect();
    u_min.push(band_lo);
    u_max.push(band_hi);
    let all: Vec<usize> = (0..NU).collect();
    let rate_limits = rate_limits(&all, settings.slow_rate_fraction);
    let constraints = Constraints {
        u_min,
        u_max,
        rate_limits,
        // (11h): the slow states carry the baselines' soft bounds (t_br has the comfort band
        // through y_sp,t, as in the upper layer).
        state_bounds: own_state_bounds(slow_states, &[x::T_BR]),
        slack_weight: SLACK_WEIGHT,
    };
    let mut u_scale: Vec<f64> = (0..NU).map(|i| mag[NX + i]).collect();
    u_scale.push(1.0);
    let x_scale = slow_states.iter().map(|&i| mag[i]).collect();
    Ocp::new(model, objective, settings.slow_horizon, constraints)?.with_scaling(x_scale, u_scale)
}

/// The SQP settings of the slow EMPC's solves (a whole-plant problem, stages in parallel).
pub fn slow_sqp_settings(settings: &DempcSettings) -> SqpSettings {
    whole_plant_sqp_settings(settings.slow_sqp_iterations, settings.qp_path)
}
