//! The paper's three closed-loop cases (section 5).

use serde::{Deserialize, Serialize};

use crate::error::{Result, ScenarioError};
use crate::generator::{realize, Realization};
use crate::spec::Scenario;

/// A closed-loop case of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Case {
    /// Case 1: offering 25 % available regulation capacity.
    One,
    /// Case 2: not participating in grid response (xi = 0, deliver the baseline).
    Two,
    /// Case 3: varying available regulation capacity, 0 to 30 % in steps of 5 %.
    Three,
}

impl Case {
    /// The case numbered `n` (1, 2 or 3).
    pub fn from_number(n: u32) -> Result<Self> {
        match n {
            1 => Ok(Self::One),
            2 => Ok(Self::Two),
            3 => Ok(Self::Three),
            _ => Err(ScenarioError::Request(format!(
                "the paper has cases 1, 2 and 3, not {n}"
            ))),
        }
    }

    /// The case's number.
    pub fn number(self) -> u32 {
        match self {
            Self::One => 1,
            Self::Two => 2,
            Self::Three => 3,
        }
    }

    /// The available regulation capacities c (fractions) the case runs.
    pub fn capacities(self) -> Vec<f64> {
        match self {
            Self::One => vec![0.25],
            Self::Two => vec![0.0],
            // Integer steps, so that 0.15 and 0.30 are the decimal values the paper names.
            Self::Three => (0..=6).map(|i| f64::from(i) * 5.0 / 100.0).collect(),
        }
    }

    /// The case's realizations of `scenario` with the scenario's own seed, one per capacity.
    pub fn realize(self, scenario: &Scenario) -> Result<Vec<Realization>> {
        self.realize_with_seed(scenario, scenario.generator.seed)
    }

    /// The case's realizations with an explicit seed.
    pub fn realize_with_seed(self, scenario: &Scenario, seed: u64) -> Result<Vec<Realization>> {
        self.capacities()
            .into_iter()
            .map(|c| realize(scenario, c, seed))
            .collect()
    }
}
