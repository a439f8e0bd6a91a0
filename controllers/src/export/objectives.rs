//! The stage costs of the controllers' objectives as data: the fast agents' (eq. 12), the
//! supervisory upper layer's (eq. 5) and the slow EMPC's (eq. 10).

use plant_model::NU;

use crate::dempc::slow::{SlowObjective, P_EXTRA_SLOW};
use crate::prediction::{PowerObjective, POWER_DATA, P_W};
use crate::supervisory::upper::{UpperObjective, UPPER_DATA};

use super::cost::{DescribeObjective, Linear, Signal, Square, StageCost};

impl DescribeObjective for PowerObjective {
    /// Eq. (12): the squared tracking error and fine on `P_sl`, the references, the profit.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let e = self.model.extra(p);
        let (p_target, p_se, p_mg, p_pn, p_f, c_cm) = (e[0], e[1], e[2], e[3], e[4], e[5]);
        let (states, inputs) = (self.model.states(), self.model.inputs());
        let mut squares = vec![Square::new(
            Signal::output(0),
            (self.alpha_1 + self.alpha_2 * p_pn / 1000.0).max(0.0),
            p_target,
        )];
        for (i, &s) in states.iter().enumerate() {
            squares.push(Square::new(
                Signal::state(s),
                self.r_x[i],
                e[POWER_DATA + i],
            ));
        }
        for (i, &s) in inputs.iter().enumerate() {
            squares.push(Square::new(
                Signal::input(s),
                self.r_u[i],
                e[POWER_DATA + states.len() + i],
            ));
        }
        let (linear, constant) = profit(self.alpha_2, p_se, p_mg, p_f, c_cm, p[P_W + 2]);
        StageCost {
            squares,
            linear,
            constant,
        }
    }
}

/// The profit term of eqs. (5c), (10c), (12b) without its penalty square:
/// `-alpha ((p_se P_sl + p_mg P_d) / 1000 + c_cm - 3600 p_f (G_ff + G_fm))`, CAD/h, as linear
/// terms and a constant (`p_d` = `P_d`, kW, the stage's third disturbance).
fn profit(alpha: f64, p_se: f64, p_mg: f64, p_f: f64, c_cm: f64, p_d: f64) -> (Vec<Linear>, f64) {
    let fuel = alpha * p_f * 3600.0;
    (
        vec![
            Linear {
                signal: Signal::output(0),
                coef: -alpha * p_se / 1000.0,
            },
            Linear {
                signal: Signal::input(0),
                coef: fuel,
            },
            Linear {
                signal: Signal::input(1),
                coef: fuel,
            },
        ],
        -alpha * (p_mg * p_d / 1000.0 + c_cm),
    )
}

/// Name of the building set-point decision `y_sp,t` (degC) in an instance.
pub const Y_SP_NAME: &str = "y_sp";

/// `weight (t_br - y_sp,t)^2` (eqs. 5b, 10b), `t_br` the plant state of index `t_br`.
fn comfort(t_br: usize, weight: f64) -> Square {
    Square {
        signal: Signal::state(t_br),
        weight,
        target: 0.0,
        minus: Some(Signal::aux(0, Y_SP_NAME)),
    }
}

impl DescribeObjective for UpperObjective {
    /// Eqs. (5a) to (5c), (10d) and the pull toward the day-ahead inputs (see
    /// [`crate::supervisory::upper`]).
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        use plant_model::index::x::{C_SOC, C_SOT};
        let w = &self.weights;
        let e = self.model.extra(p);
        let mut squares = vec![
            Square::new(
                Signal::output(0),
                (w.alpha_1 + w.alpha_3 * e[3] / 1000.0).max(0.0),
                e[0],
            ),
            comfort(plant_model::index::x::T_BR, w.alpha_2),
            Square::new(Signal::state(C_SOC), w.w_soc, e[6]),
            Square::new(Signal::state(C_SOT), w.w_sot, e[7]),
        ];
        for i in 0..NU {
            squares.push(Square::new(Signal::input(i), w.r_u[i], e[UPPER_DATA + i]));
        }
        let (linear, constant) = profit(w.alpha_3, e[1], e[2], e[4], e[5], p[P_W + 2]);
        StageCost {
            squares,
            linear,
            constant,
        }
    }

    /// The storage references (eq. 10d) on `x_N`.
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        use plant_model::index::x::{C_SOC, C_SOT};
        let e = self.model.extra(p);
        StageCost {
            squares: vec![
                Square::new(Signal::state(C_SOC), self.weights.w_soc, e[6]),
                Square::new(Signal::state(C_SOT), self.weights.w_sot, e[7]),
            ],
            ..StageCost::default()
        }
    }
}

impl SlowObjective {
    /// The storage references (eq. 10d) as squares of plant states.
    fn storage_squares(&self, e: &[f64]) -> [Square; 2] {
        let slow = self.model.slow();
        std::array::from_fn(|j| {
            Square::new(
                Signal::state(slow[self.storage_index[j]]),
                self.r_storage[j],
                e[6 + j],
            )
        })
    }
}

impl DescribeObjective for SlowObjective {
    /// Eqs. (10a) to (10d) and the regularization toward the day-ahead inputs.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let e = &p[P_EXTRA_SLOW..];
        let mut squares = vec![
            Square::new(
                Signal::output(0),
                (self.alpha_1 + self.alpha_3 * e[3] / 1000.0).max(0.0),
                e[0],
            ),
            comfort(self.model.slow()[self.t_br_index], self.alpha_2),
        ];
        squares.extend(self.storage_squares(e));
        for i in 0..NU {
            squares.push(Square::new(Signal::input(i), self.r_u[i], e[8 + i]));
        }
        let (linear, constant) = profit(self.alpha_3, e[1], e[2], e[4], e[5], p[P_W + 2]);
        StageCost {
            squares,
            linear,
            constant,
        }
    }

    /// The storage references (eq. 10d) on `x_N`.
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        StageCost {
            squares: self.storage_squares(&p[P_EXTRA_SLOW..]).into(),
            ..StageCost::default()
        }
    }
}
