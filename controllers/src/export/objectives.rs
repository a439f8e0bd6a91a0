//! The stage costs of the controllers' objectives as data: the fast agents' (eq. 12), the
//! supervisory upper layer's (eq. 5) and the slow EMPC's (eq. 10).

use plant_model::index::u::{G_FF, G_FM};
use plant_model::index::x::{C_SOC, C_SOT, T_BR};
use plant_model::index::y::P_SL;
use plant_model::NU;

use crate::dempc::slow::{SlowObjective, P_EXTRA_SLOW};
use crate::prediction::{EconomicData, HeldPlant, PowerObjective, PowerStage};
use crate::supervisory::upper::UpperObjective;

use super::cost::{DescribeObjective, Linear, Signal, Square, StageCost};

impl DescribeObjective for PowerObjective {
    /// Eq. (12): the squared tracking error and fine on `P_sl`, the references, the profit.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let d = self.data(p);
        let (states, inputs) = (self.model.states(), self.model.inputs());
        let mut squares = vec![power_square(self.alpha_1, self.alpha_2, &d.stage)];
        for (i, &s) in states.iter().enumerate() {
            squares.push(Square::new(Signal::state(s), self.r_x[i], d.x_ref[i]));
        }
        for (i, &s) in inputs.iter().enumerate() {
            squares.push(Square::new(Signal::input(s), self.r_u[i], d.u_ref[i]));
        }
        let (linear, constant) = profit(self.alpha_2, &d.stage, HeldPlant::of(p).p_d());
        StageCost {
            squares,
            linear,
            constant,
        }
    }
}

/// The power tracking with its fine, `(alpha_1 + alpha_fine p_pn / 1000) (P_sl - P_target)^2`
/// (eqs. 5a and 5c's penalty, 10a and 10c's, 12a and 12b's).
fn power_square(alpha_1: f64, alpha_fine: f64, s: &PowerStage) -> Square {
    Square::new(
        Signal::output(P_SL),
        (alpha_1 + alpha_fine * s.p_pn / 1000.0).max(0.0),
        s.p_target,
    )
}

/// The profit term of eqs. (5c), (10c), (12b) without its penalty square:
/// `-alpha ((p_se P_sl + p_mg P_d) / 1000 + c_cm - 3600 p_f (G_ff + G_fm))`, CAD/h, as linear
/// terms and a constant (`p_d` = `P_d`, kW, the stage's demand).
fn profit(alpha: f64, s: &PowerStage, p_d: f64) -> (Vec<Linear>, f64) {
    let fuel = alpha * s.p_f * 3600.0;
    (
        vec![
            Linear {
                signal: Signal::output(P_SL),
                coef: -alpha * s.p_se / 1000.0,
            },
            Linear {
                signal: Signal::input(G_FF),
                coef: fuel,
            },
            Linear {
                signal: Signal::input(G_FM),
                coef: fuel,
            },
        ],
        -alpha * (s.p_mg * p_d / 1000.0 + s.c_cm),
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
        let w = &self.weights;
        let d = EconomicData::unpack(self.model.extra(p));
        let mut squares = vec![
            power_square(w.alpha_1, w.alpha_3, &d.stage),
            comfort(T_BR, w.alpha_2),
            Square::new(Signal::state(C_SOC), w.w_soc, d.soc_ref),
            Square::new(Signal::state(C_SOT), w.w_sot, d.sot_ref),
        ];
        for i in 0..NU {
            squares.push(Square::new(Signal::input(i), w.r_u[i], d.u_day[i]));
        }
        let (linear, constant) = profit(w.alpha_3, &d.stage, HeldPlant::of(p).p_d());
        StageCost {
            squares,
            linear,
            constant,
        }
    }

    /// The storage references (eq. 10d) on `x_N`.
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        let d = EconomicData::unpack(self.model.extra(p));
        StageCost {
            squares: vec![
                Square::new(Signal::state(C_SOC), self.weights.w_soc, d.soc_ref),
                Square::new(Signal::state(C_SOT), self.weights.w_sot, d.sot_ref),
            ],
            ..StageCost::default()
        }
    }
}

impl SlowObjective {
    /// The objective data of the stage parameters `p`.
    fn economic_data(p: &[f64]) -> EconomicData {
        EconomicData::unpack(&p[P_EXTRA_SLOW..])
    }

    /// The storage references (eq. 10d) as squares of plant states.
    fn storage_squares(&self, d: &EconomicData) -> [Square; 2] {
        let slow = self.model.slow();
        let refs = d.storage_refs();
        std::array::from_fn(|j| {
            Square::new(
                Signal::state(slow[self.storage_index[j]]),
                self.r_storage[j],
                refs[j],
            )
        })
    }
}

impl DescribeObjective for SlowObjective {
    /// Eqs. (10a) to (10d) and the regularization toward the day-ahead inputs.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let d = Self::economic_data(p);
        let mut squares = vec![
            power_square(self.alpha_1, self.alpha_3, &d.stage),
            comfort(self.model.slow()[self.t_br_index], self.alpha_2),
        ];
        squares.extend(self.storage_squares(&d));
        for i in 0..NU {
            squares.push(Square::new(Signal::input(i), self.r_u[i], d.u_day[i]));
        }
        let (linear, constant) = profit(self.alpha_3, &d.stage, HeldPlant::of(p).p_d());
        StageCost {
            squares,
            linear,
            constant,
        }
    }

    /// The storage references (eq. 10d) on `x_N`.
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        StageCost {
            squares: self.storage_squares(&Self::economic_data(p)).into(),
            ..StageCost::default()
        }
    }
}
