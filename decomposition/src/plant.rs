//! The plant's graph: exact AD Jacobians at the nominal point (plant-model.md section 6.1),
//! column scales from the variable table, and the time constants of section 5.

use plant_model::analysis::{diagonal_time_constants, eigen_time_constants};
use plant_model::variables::{DISTURBANCES, INPUTS, OUTPUTS, STATES};
use plant_model::{OperatingPoint, Plant, NU};
use serde::{Deserialize, Serialize};

use super::graph::{graph_from_jacobians, Graph, JacobianBlocks, SparsityRule, VariableNames};
use super::DecompositionError;

/// Which time constant feeds the vertical split (plant-model.md section 5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeConstantMethod {
    /// `-1/J_ii` (definition (a), the one that reproduces the paper's Table 2).
    #[default]
    Diagonal,
    /// `-1/Re λ` of the mode with the largest participation (definition (b)).
    Eigen,
}

/// The plant's system at an operating point, ready for [`super::decompose`].
#[derive(Clone, Debug)]
pub struct PlantSystem {
    /// The operating point.
    pub op: OperatingPoint,
    /// Its Jacobian blocks.
    pub jacobians: JacobianBlocks,
    /// `A_e`.
    pub graph: Graph,
    /// Diagonal time constants, s.
    pub tau_diagonal: Vec<Option<f64>>,
    /// Eigen time constants, s.
    pub tau_eigen: Vec<Option<f64>>,
}

impl PlantSystem {
    /// The time constants of the chosen method.
    pub fn tau(&self, method: TimeConstantMethod) -> &[Option<f64>] {
        match method {
            TimeConstantMethod::Diagonal => &self.tau_diagonal,
            TimeConstantMethod::Eigen => &self.tau_eigen,
        }
    }
}

/// The plant's variable names in the paper's order.
pub fn plant_variable_names() -> VariableNames {
    let names = |specs: &[plant_model::VarSpec]| specs.iter().map(|s| s.name.to_string()).collect();
    VariableNames {
        states: names(&STATES),
        inputs: names(&INPUTS),
        disturbances: names(&DISTURBANCES),
        outputs: names(&OUTPUTS),
    }
}

/// Builds the plant's graph at `op` (the nominal point when `None`).
pub fn plant_system(
    plant: &Plant,
    op: Option<OperatingPoint>,
) -> Result<PlantSystem, DecompositionError> {
    let op = match op {
        Some(op) => op,
        None => plant
            .nominal()
            .map_err(|e| DecompositionError::Plant(e.to_string()))?,
    };
    let j = plant.jacobians(&op);
    let jacobians = JacobianBlocks {
        a: j.a,
        b: j.b,
        c: j.c,
        d: j.d,
    };
    let rule = SparsityRule::new(plant.typical_magnitudes(&op));
    let graph = graph_from_jacobians(&plant_variable_names(), NU, &jacobians, &rule)?;
    let tau_diagonal = diagonal_time_constants(&jacobians.a);
    let tau_eigen = eigen_time_constants(&jacobians.a);
    Ok(PlantSystem {
        op,
        jacobians,
        graph,
        tau_diagonal,
        tau_eigen,
    })
}
