//! The exchange step of the coordination rounds (section 4.2): how the agents' new solutions of
//! a round become the trajectories that the next round starts from.
//!
//! Every agent's round hands over its new solution as it is ([`super::AgentRound`]); the
//! exchange step is taken when the round is recorded, with the weights of every agent's
//! solution known ([`super::Dempc::record_round`]), in the one process or in each federate
//! alike.

use mpc::Plan;

use super::settings::Exchange;

/// The largest change of an input from `prev` to `new` over the stages, in units of `scale`
/// (the 13h half-widths of each input).
pub(super) fn input_move(prev: &Plan, new: &Plan, scale: &[f64]) -> f64 {
    prev.u
        .iter()
        .zip(&new.u)
        .flat_map(|(a, b)| a.iter().zip(b).zip(scale))
        .map(|((a, b), h)| (b - a).abs() / h)
        .fold(0.0, f64::max)
}

/// Every agent's weight of its new solution in round `c`, from its move this round (`None`: its
/// solution did not arrive, it keeps its trajectory). The first round adopts every solution
/// (the rounds start from the previous sample's plans, not from a joint iterate).
pub(super) fn weights(exchange: Exchange, c: usize, moves: &[Option<f64>]) -> Vec<f64> {
    let equal = 1.0 / moves.len() as f64;
    match exchange {
        _ if c == 0 => vec![1.0; moves.len()],
        Exchange::Jacobi => vec![1.0; moves.len()],
        Exchange::ConvexCombination => vec![equal; moves.len()],
        Exchange::WeightedByMove => {
            let total: f64 = moves.iter().flatten().sum();
            moves
                .iter()
                .map(|m| match m {
                    Some(m) if total > 0.0 => m / total,
                    _ => equal,
                })
                .collect()
        }
    }
}

/// `w new + (1 - w) prev`, inputs and states (`new` itself when `w` is one).
pub(super) fn combined(prev: &Plan, mut new: Plan, w: f64) -> Plan {
    if w == 1.0 {
        return new;
    }
    for (u, p) in new.u.iter_mut().zip(&prev.u) {
        for (v, p) in u.iter_mut().zip(p) {
            *v = w * *v + (1.0 - w) * p;
        }
    }
    for (x, p) in new.x.iter_mut().zip(&prev.x) {
        for (v, p) in x.iter_mut().zip(p) {
            *v = w * *v + (1.0 - w) * p;
        }
    }
    new
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(u: &[[f64; 2]]) -> Plan {
        Plan {
            x: vec![vec![0.0]; u.len() + 1],
            u: u.iter().map(|v| v.to_vec()).collect(),
            slack: Vec::new(),
            cost: 0.0,
            defect: 0.0,
        }
    }

    #[test]
    fn moves_are_measured_in_half_widths_and_weights_sum_to_one() {
        let prev = plan(&[[0.0, 1.0], [0.5, 1.0]]);
        let new = plan(&[[0.1, 1.0], [0.5, 0.6]]);
        // 0.1 / 0.2 on the first input, 0.4 / 0.1 on the second.
        assert!((input_move(&prev, &new, &[0.2, 0.1]) - 4.0).abs() < 1e-12);
        let moves = [Some(3.0), Some(1.0), Some(0.0)];
        assert_eq!(
            weights(Exchange::WeightedByMove, 1, &moves),
            [0.75, 0.25, 0.0]
        );
        assert_eq!(weights(Exchange::WeightedByMove, 0, &moves), [1.0; 3]);
        assert_eq!(
            weights(Exchange::ConvexCombination, 2, &moves),
            [1.0 / 3.0; 3]
        );
        assert_eq!(weights(Exchange::Jacobi, 2, &moves), [1.0; 3]);
        // Nobody moved: equal weights (the trajectories stay either way).
        let still = [Some(0.0), None, Some(0.0)];
        assert_eq!(weights(Exchange::WeightedByMove, 1, &still), [1.0 / 3.0; 3]);
        // The one agent that moved takes the whole step.
        let one = weights(Exchange::WeightedByMove, 1, &[Some(0.0), Some(2.0), None]);
        assert_eq!(&one[..2], [0.0, 1.0]);
        let c = combined(&prev, new.clone(), 0.25);
        assert!((c.u[1][1] - (0.25 * 0.6 + 0.75 * 1.0)).abs() < 1e-15);
        assert_eq!(combined(&prev, new.clone(), 1.0), new);
    }
}
