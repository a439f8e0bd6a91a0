//! The iterative fast EMPCs of eqs. (12) and (13).
//!
//! Each agent's problem is the power agent of [`crate::prediction`] (prediction model of its
//! fast subsystem, eq. 13b, with the other agents' latest trajectories and the held slow
//! variables in the stage parameters; objective terms J_1 to J_3 of eq. 12) plus the slack term
//! J_4 of (12d) with the neighbourhood constraint (13g) on the slow EMPC's input reference.
//! The iteration constraint (13h) and the prediction constraint (13i) are per-stage input
//! bounds that the coordinator sets at every solve ([`stage_bounds`]).

use decomposition::{Decomposition, NodeKind};
use mpc::problem::{Objective, Ocp, ProblemError};
use mpc::Rk4;
use mpc::{Scalar, SqpSettings};
use plant_model::{OperatingPoint, Plant};

use super::settings::DempcSettings;
use crate::prediction::{power_agent, PlantSubsystem, PowerAgentSpec, PowerObjective};
use crate::shared::{agent_sqp_settings, input_range, own_state_bounds, plant_indices};

/// A fast subsystem of the decomposition as a DEMPC agent sees it: its name, its plant states
/// and inputs (0-based plant indices, Table 3) and its horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct FastSubsystem {
    /// The subsystem's name in the decomposition.
    pub name: String,
    /// Plant indices of its states.
    pub states: Vec<usize>,
    /// Plant indices of its inputs.
    pub inputs: Vec<usize>,
    /// Its horizon `N` (Table 4).
    pub horizon: usize,
}

/// The DEMPC's fast agents: the decomposition's fast subsystems in order, each with its horizon
/// from `settings.fast_horizons` (one per subsystem).
pub fn fast_subsystems(
    d: &Decomposition,
    settings: &DempcSettings,
) -> Result<Vec<FastSubsystem>, ProblemError> {
    let subs = d.fast_subsystems();
    if subs.len() != settings.fast_horizons.len() {
        return Err(ProblemError::Invalid {
            what: "fast horizons",
            why: format!(
                "{} fast subsystems but {} fast horizons",
                subs.len(),
                settings.fast_horizons.len()
            ),
        });
    }
    Ok(subs
        .iter()
        .zip(&settings.fast_horizons)
        .map(|(sub, &horizon)| FastSubsystem {
            name: sub.name.clone(),
            states: plant_indices(d, &sub.states, NodeKind::State),
            inputs: plant_indices(d, &sub.inputs, NodeKind::Input),
            horizon,
        })
        .collect())
}

/// A fast agent's power problem under the DEMPC's `settings`: the power agent of
/// [`power_agent`] (prediction model 13b, objective 12a to 12c, input bounds 13d, rate limits
/// 13e), without the (13g) slack and the coordination bounds 13h, 13i.
pub fn agent_problem(
    plant: &Plant,
    op: &OperatingPoint,
    settings: &DempcSettings,
    sub: &FastSubsystem,
) -> Result<Ocp<Rk4<PlantSubsystem>, PowerObjective>, ProblemError> {
    let spec = PowerAgentSpec {
        states: sub.states.clone(),
        inputs: sub.inputs.clone(),
        dt: settings.fast_dt,
        horizon: sub.horizon,
        alpha_1: settings.fast_alpha_1,
        alpha_2: settings.fast_alpha_2,
        r_x: settings.fast_r_1.0,
        r_u: settings.fast_r_1.1,
        rate_fraction: settings.fast_rate_fraction,
        substep_factor: 1,
    };
    power_agent(plant, op, &spec)
}

/// The problem a fast agent solves (eqs. 12 and 13b to 13g, with the soft state bounds 13f): [`agent_problem`] with the (13g)
/// slack term of [`FastObjective`].
pub fn fast_ocp(
    plant: &Plant,
    op: &OperatingPoint,
    settings: &DempcSettings,
    sub: &FastSubsystem,
) -> Result<Ocp<Rk4<PlantSubsystem>, FastObjective>, ProblemError> {
    let Ocp {
        dynamics,
        objective,
        horizon,
        mut constraints,
        x_scale,
        u_scale,
    } = agent_problem(plant, op, settings, sub)?;
    // (13f): the agent's own states carry the baselines' soft bounds and penalty.
    constraints.state_bounds = own_state_bounds(&sub.states, &[]);
    let objective = FastObjective {
        power: objective,
        r_2: sub
            .inputs
            .iter()
            .map(|&i| settings.fast_r_2 / (input_range(i) * input_range(i)))
            .collect(),
        du_s: sub
            .inputs
            .iter()
            .map(|&i| {
                let w = settings.du_s_fraction * input_range(i);
                (-w, w)
            })
            .collect(),
    };
    Ocp::new(dynamics, objective, horizon, constraints)?.with_scaling(x_scale, u_scale)
}

/// The SQP settings of the fast agents' solves.
pub fn fast_sqp_settings(settings: &DempcSettings) -> SqpSettings {
    agent_sqp_settings(settings.fast_sqp_iterations, settings.qp_path)
}

/// A fast agent's objective: eq. (12a) to (12c) from [`PowerObjective`], and (12d) with (13g).
///
/// The slack `eps` of (13g), `du_min <= u - u^s + eps <= du_max`, enters the cost as
/// `||eps||^2_{R_2}`. Minimizing over `eps` in closed form leaves
/// `R_2 dist(u - u^s, [du_min, du_max])^2`, a least-squares residual that is zero inside the
/// neighbourhood and grows linearly outside it; that is how it is written here (the same
/// optimum as carrying `eps` as a decision, with fewer variables).
#[derive(Debug, Clone)]
pub struct FastObjective {
    /// J_1 to J_3.
    pub power: PowerObjective,
    /// Diagonal of `R_2`, one per own input (scaled by the input's range).
    pub r_2: Vec<f64>,
    /// `(du_min, du_max)` of (13g) per own input.
    pub du_s: Vec<(f64, f64)>,
}

impl FastObjective {
    fn base(&self) -> usize {
        self.power.n_residuals()
    }

    /// The (13g) residuals `sqrt(R_2) dist(u - u^s, [du_min, du_max])` into `r`.
    fn neighbourhood_residuals<T: Scalar>(&self, u: &[T], p: &[f64], r: &mut [T]) {
        let u_ref = self.power.data(p).u_ref;
        for (i, ui) in u.iter().enumerate() {
            let d = *ui - u_ref[i];
            let (lo, hi) = self.du_s[i];
            let excess = if d.re() > hi {
                d - hi
            } else if d.re() < lo {
                d - lo
            } else {
                T::zero()
            };
            r[i] = excess * self.r_2[i].sqrt();
        }
    }
}

impl Objective for FastObjective {
    fn n_residuals(&self) -> usize {
        self.base() + self.r_2.len()
    }
    fn residuals<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let n0 = self.base();
        self.power.residuals(k, x, u, p, &mut r[..n0]);
        self.neighbourhood_residuals(u, p, &mut r[n0..]);
    }
    fn stage_terms<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) -> T {
        let n0 = self.base();
        let e = self.power.stage_terms(k, x, u, p, &mut r[..n0]);
        self.neighbourhood_residuals(u, p, &mut r[n0..]);
        e
    }
    fn has_economic(&self) -> bool {
        self.power.has_economic()
    }
    fn economic<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
        self.power.economic(k, x, u, p)
    }
}

/// Per-stage input bounds of a fast agent: the physical bounds of the stage (eq. 13d, already
/// gated by `z`), narrowed by the iteration bound (13h) around the previous iteration's input
/// and by the prediction bound (13i) around the previous sample's prediction. A narrowing that
/// would leave no feasible input (a unit switching, the paper's `V_{f_j}` and `V_{f_j,p}`) is
/// dropped for that input and stage.
pub fn stage_bounds(
    physical: (&[f64], &[f64]),
    previous_iteration: Option<&[f64]>,
    previous_sample: Option<&[f64]>,
    du_c: &[f64],
    du_p: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (physical.0.to_vec(), physical.1.to_vec());
    let mut narrow = |centre: &[f64], width: &[f64]| {
        for i in 0..lo.len() {
            let (l, h) = (
                lo[i].max(centre[i] - width[i]),
                hi[i].min(centre[i] + width[i]),
            );
            if l <= h {
                lo[i] = l;
                hi[i] = h;
            }
        }
    };
    if let Some(u) = previous_sample {
        narrow(u, du_p);
    }
    if let Some(u) = previous_iteration {
        narrow(u, du_c);
    }
    (lo, hi)
}
