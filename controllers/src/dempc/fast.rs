//! The iterative fast EMPCs of eqs. (12) and (13).
//!
//! Each agent's problem is the power agent of [`crate::prediction`] (prediction model of its
//! fast subsystem, eq. 13b, with the other agents' latest trajectories and the held slow
//! variables in the stage parameters; objective terms J_1 to J_3 of eq. 12) plus the slack term
//! J_4 of (12d) with the neighbourhood constraint (13g) on the slow EMPC's input reference.
//! The iteration constraint (13h) and the prediction constraint (13i) are per-stage input
//! bounds that the coordinator sets at every solve ([`stage_bounds`]).

use crate::prediction::{PowerObjective, POWER_DATA};
use mpc::problem::Objective;
use mpc::Scalar;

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
}

impl Objective for FastObjective {
    fn n_residuals(&self) -> usize {
        self.base() + self.r_2.len()
    }
    fn residuals<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let n0 = self.base();
        self.power.residuals(k, x, u, p, &mut r[..n0]);
        let e = self.power.model.extra(p);
        let nx = x.len();
        for (i, ui) in u.iter().enumerate() {
            let d = *ui - e[POWER_DATA + nx + i];
            let (lo, hi) = self.du_s[i];
            let excess = if d.re() > hi {
                d - hi
            } else if d.re() < lo {
                d - lo
            } else {
                T::zero()
            };
            r[n0 + i] = excess * self.r_2[i].sqrt();
        }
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
