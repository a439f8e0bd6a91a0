//! The paper's four control problems (section 5.1) and what every controller is built from.
//!
//! | problem | controller |
//! |---|---|
//! | P1 | the cooperative distributed economic MPC of section 4 ([`crate::dempc`]), the project's variant |
//! | P1-paper | the same DEMPC with the paper's exchange, converged agents and termination rule |
//! | P2 | supervisory MPC on the subsystems of our decomposition |
//! | P3 | supervisory MPC with one subsystem per operating unit |
//! | P4 | supervisory MPC with an electricity and a cooling subsystem |
//!
//! Every controller is built from the same [`Setup`]: the plant model its prediction models
//! are made of, the scenario (prices, comfort band), what they predict w and xi from (the
//! day-ahead forecast corrected by the measurement, or the realized curves), the day-ahead plan
//! and the plant's decomposition.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use plant_model::Plant;
use scenario::{Predictor, Preview, Realization, Scenario};
use serde::Serialize;

use decomposition::{
    decompose, plant_system, Algorithm1Params, Decomposition, DecompositionParams, NodeKind,
    TimeConstantMethod,
};
use schedule::Schedule;

use crate::closed_loop::ControlError;

/// One of the paper's control problems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Problem {
    /// The proposed DEMPC (the project's variant: convex-combination exchange weighted by the
    /// agents' moves, one QP per agent and iteration).
    P1,
    /// The proposed DEMPC as section 4.2 writes it (`DempcSettings::paper`).
    P1Paper,
    /// Supervisory MPC, configuration (a): our decomposition.
    P2,
    /// Supervisory MPC, configuration (b): one subsystem per unit.
    P3,
    /// Supervisory MPC, configuration (c): electricity and cooling.
    P4,
}

impl Problem {
    /// The paper's four, in the paper's order.
    pub const ALL: [Problem; 4] = [Problem::P1, Problem::P2, Problem::P3, Problem::P4];

    /// `"P1"`, `"P1-paper"`, `"P2"` ... `"P4"`.
    pub fn name(self) -> &'static str {
        match self {
            Problem::P1 => "P1",
            Problem::P1Paper => "P1-paper",
            Problem::P2 => "P2",
            Problem::P3 => "P3",
            Problem::P4 => "P4",
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A problem name that is not one of `P1`, `P1-paper`, `P2` to `P4`.
#[derive(Debug, thiserror::Error)]
#[error("unknown problem {0:?} (expected P1, P1-paper, P2, P3 or P4)")]
pub struct UnknownProblem(pub String);

impl FromStr for Problem {
    type Err = UnknownProblem;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_uppercase().as_str() {
            "P1" => Ok(Problem::P1),
            "P1-PAPER" => Ok(Problem::P1Paper),
            "P2" => Ok(Problem::P2),
            "P3" => Ok(Problem::P3),
            "P4" => Ok(Problem::P4),
            _ => Err(UnknownProblem(s.to_string())),
        }
    }
}

/// What every controller is built from. Cheap to clone (shared, immutable parts).
#[derive(Debug, Clone)]
pub struct Setup {
    /// The plant model the prediction models are made of.
    pub plant: Plant,
    /// Prices, comfort band, storage rule.
    pub scenario: Arc<Scenario>,
    /// The real-time curves of w and xi, for the master that closes the loop. Controllers never
    /// read it: they predict w and xi over their horizons with `predictor`.
    pub realization: Arc<Realization>,
    /// What the controllers predict w and xi from: the day-ahead forecast corrected by the
    /// current measurement ([`Preview::Forecast`], the default) or the realized curves
    /// ([`Preview::Perfect`]).
    pub predictor: Arc<Predictor>,
    /// The day-ahead plan: y_e^b, z, storage references.
    pub schedule: Arc<Schedule>,
    /// The vertical-horizontal decomposition of the plant (Table 3).
    pub decomposition: Arc<Decomposition>,
}

impl Setup {
    /// A setup with the plant's own decomposition at its nominal point ([`paper_decomposition`])
    /// and the controllers predicting from the forecast ([`Preview::Forecast`]).
    pub fn new(
        plant: Plant,
        scenario: Scenario,
        realization: Realization,
        schedule: Schedule,
    ) -> Result<Self, ControlError> {
        let decomposition = paper_decomposition(&plant)?;
        let realization = Arc::new(realization);
        let predictor = Arc::new(Predictor::new(
            Preview::Forecast,
            &scenario,
            realization.clone(),
        ));
        Ok(Self {
            plant,
            scenario: Arc::new(scenario),
            realization,
            predictor,
            schedule: Arc::new(schedule),
            decomposition: Arc::new(decomposition),
        })
    }

    /// This setup with the controllers' predictions from `preview`.
    pub fn with_preview(mut self, preview: Preview) -> Self {
        self.predictor = Arc::new(Predictor::new(
            preview,
            &self.scenario,
            self.realization.clone(),
        ));
        self
    }
}

/// The decomposition of section 3 on the plant's nominal graph as the paper runs it: diagonal
/// time constants, Algorithm 1 with the upper limit of three communities (`N_c^u = 3`,
/// section 3.3.2) and its default seed, which gives the partition of Table 3.
pub fn paper_decomposition(plant: &Plant) -> Result<Decomposition, ControlError> {
    let sys = plant_system(plant, None)
        .map_err(|e| ControlError::step("decomposition", "the plant's graph", e))?;
    let tau = sys.tau(TimeConstantMethod::Diagonal).to_vec();
    let params = DecompositionParams {
        community: Algorithm1Params {
            max_communities: Some(3),
            ..Algorithm1Params::default()
        },
        ..DecompositionParams::default()
    };
    decompose(sys.graph, &tau, &params)
        .map_err(|e| ControlError::step("decomposition", "Algorithm 1", e))
}

/// Plant indices (0-based) of a subsystem's nodes of one kind (states, inputs, disturbances or
/// outputs): a node's position among the graph's nodes of its kind, the order in which
/// `decomposition::plant_system` lays out the plant's variable table.
pub fn plant_indices(d: &Decomposition, nodes: &[usize], kind: NodeKind) -> Vec<usize> {
    let of_kind = d.graph.nodes_of(kind);
    nodes
        .iter()
        .filter_map(|n| of_kind.iter().position(|m| m == n))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn problem_names_round_trip() {
        for p in Problem::ALL.into_iter().chain([Problem::P1Paper]) {
            assert_eq!(p.name().parse::<Problem>().unwrap(), p);
        }
        assert_eq!("p1-paper".parse::<Problem>().unwrap(), Problem::P1Paper);
        assert_eq!(" p3 ".parse::<Problem>().unwrap(), Problem::P3);
        assert!("P5".parse::<Problem>().is_err());
    }

    #[test]
    fn the_paper_decomposition_is_table_3() {
        let d = paper_decomposition(&Plant::default()).unwrap();
        let slow = d.slow_subsystem();
        assert_eq!(
            plant_indices(&d, &slow.states, NodeKind::State),
            vec![16, 18, 19, 20, 22]
        );
        assert_eq!(
            plant_indices(&d, &slow.inputs, NodeKind::Input),
            vec![2, 4, 5]
        );
        let fast: Vec<(Vec<usize>, Vec<usize>)> = d
            .fast_subsystems()
            .iter()
            .map(|s| {
                (
                    plant_indices(&d, &s.states, NodeKind::State),
                    plant_indices(&d, &s.inputs, NodeKind::Input),
                )
            })
            .collect();
        assert_eq!(
            fast,
            vec![
                (vec![0, 1, 2, 3, 4, 15, 17], vec![0, 6]),
                (vec![5, 6, 7, 8, 14, 21], vec![1]),
                (vec![9, 10, 11, 12, 13], vec![3]),
            ]
        );
    }
}
