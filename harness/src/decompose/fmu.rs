//! The graph `A_e` of any FMI 2.0 FMU, for `ies decompose --fmu`.
//!
//! Nodes from the variables' causality (FMI 2.0.5 section 2.2.7): the states are the variables
//! the `<Derivatives>` point to (their `derivative` attribute), in that order; the inputs are
//! the Real `causality="input"` variables, split into manipulated inputs `u` and disturbances
//! `w` (an FMU does not say which is which: named with `--disturbances`, by default the inputs
//! whose description mentions "disturbance"); the outputs `y` are the Real
//! `causality="output"` variables that are not states, or those named with `--outputs` (a
//! state named there becomes an output node fed by that state). Discrete (Integer, Boolean)
//! inputs are not nodes.
//!
//! Edges either from the `<ModelStructure>`: `dependencies` of each derivative and output (an
//! absent list means "all knowns"), a structural pattern; or, with `--jacobian`, from
//! `fmi2GetDirectionalDerivative` at the start point (after initialization), one column per
//! state and input, through the same sparsity rule as the plant's AD Jacobians (columns scaled
//! by `|value|` at the start point, or by the `nominal` where the value is negligible). The
//! diagonal time constants `-1/J_ii` come from the same derivatives whenever the FMU provides
//! them; without them every state counts as fast. `<InitialUnknowns>` describe the initialization
//! (dependencies on parameters and start values), not the dynamics, and give no edges.

use std::collections::HashMap;
use std::path::Path;

use decomposition::{
    graph_from_jacobians, DecompositionError, Edge, Graph, JacobianBlocks, SparsityRule,
    VariableNames,
};
use fmi_import::model_description::{TypeAttributes, Unknown};
use fmi_import::{Causality, Fmu, ModelDescription, VarType};
use nalgebra::DMatrix;

/// Errors of building the graph of an FMU.
#[derive(Debug, thiserror::Error)]
pub enum FmuGraphError {
    /// Reading or loading the FMU failed.
    #[error("{step}")]
    Fmi {
        /// What was being done.
        step: &'static str,
        /// The cause.
        #[source]
        source: fmi_import::Error,
    },
    /// A name given on the command line is not a variable of the right kind.
    #[error("{0}")]
    Name(String),
    /// The model structure is inconsistent.
    #[error("model structure: {0}")]
    Structure(String),
    /// The graph could not be built.
    #[error("building the graph")]
    Graph(#[source] DecompositionError),
}

fn fmi(step: &'static str) -> impl FnOnce(fmi_import::Error) -> FmuGraphError {
    move |source| FmuGraphError::Fmi { step, source }
}

/// Which FMU variables play which role in the graph.
#[derive(Clone, Debug, Default)]
pub struct Roles {
    /// Inputs that are disturbances (`None`: those whose description mentions "disturbance").
    pub disturbances: Option<Vec<String>>,
    /// The controlled outputs (`None`: every Real output that is not a state).
    pub outputs: Option<Vec<String>>,
}

/// An FMU's graph with its time constants.
#[derive(Clone, Debug)]
pub struct FmuGraph {
    /// `A_e`.
    pub graph: Graph,
    /// Diagonal time constants of the states, s (`None` = not decaying); all `Some(1.0)`
    /// (every state fast) when the FMU gives no derivatives.
    pub tau: Vec<Option<f64>>,
    /// Whether `tau` came from directional derivatives.
    pub tau_from_derivatives: bool,
    /// The model's name.
    pub model_name: String,
}

/// The nodes: indices into `md.variables` per kind, in the paper's order.
struct Layout {
    states: Vec<usize>,
    /// `derivative_of[k]`: the variable index of the derivative of state k.
    derivatives: Vec<usize>,
    inputs: Vec<usize>,
    disturbances: Vec<usize>,
    outputs: Vec<usize>,
}

impl Layout {
    fn new(md: &ModelDescription, roles: &Roles) -> Result<Self, FmuGraphError> {
        let vars = &md.variables;
        let mut states = Vec::new();
        let mut derivatives = Vec::new();
        for u in &md.model_structure.derivatives.unknowns {
            let d = u.index as usize - 1;
            let TypeAttributes::Real(a) = &vars[d].ty else {
                return Err(FmuGraphError::Structure(format!(
                    "derivative {} is not Real",
                    vars[d].name
                )));
            };
            let Some(s) = a.derivative.filter(|&s| s >= 1 && s as usize <= vars.len()) else {
                return Err(FmuGraphError::Structure(format!(
                    "{} is listed as a derivative but has no valid derivative attribute",
                    vars[d].name
                )));
            };
            states.push(s as usize - 1);
            derivatives.push(d);
        }
        let by_name: HashMap<&str, usize> = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.as_str(), i))
            .collect();
        let lookup = |name: &str, what: &str| {
            by_name
                .get(name)
                .copied()
                .ok_or_else(|| FmuGraphError::Name(format!("{what} {name:?} is not a variable")))
        };
        let real_inputs: Vec<usize> = (0..vars.len())
            .filter(|&i| {
                vars[i].causality == Causality::Input && vars[i].var_type() == VarType::Real
            })
            .collect();
        let is_disturbance: Vec<bool> = match &roles.disturbances {
            Some(names) => {
                let mut flags = vec![false; vars.len()];
                for name in names {
                    let i = lookup(name, "disturbance")?;
                    if !real_inputs.contains(&i) {
                        return Err(FmuGraphError::Name(format!(
                            "disturbance {name:?} is not a Real input"
                        )));
                    }
                    flags[i] = true;
                }
                flags
            }
            None => vars
                .iter()
                .map(|v| {
                    v.description
                        .as_deref()
                        .is_some_and(|d| d.to_lowercase().contains("disturbance"))
                })
                .collect(),
        };
        let (disturbances, inputs): (Vec<usize>, Vec<usize>) =
            real_inputs.iter().partition(|&&i| is_disturbance[i]);
        let outputs = match &roles.outputs {
            Some(names) => names
                .iter()
                .map(|name| {
                    let i = lookup(name, "output")?;
                    if vars[i].var_type() != VarType::Real {
                        return Err(FmuGraphError::Name(format!("output {name:?} is not Real")));
                    }
                    Ok(i)
                })
                .collect::<Result<Vec<_>, _>>()?,
            None => (0..vars.len())
                .filter(|&i| {
                    vars[i].causality == Causality::Output
                        && vars[i].var_type() == VarType::Real
                        && !states.contains(&i)
                })
                .collect(),
        };
        Ok(Self {
            states,
            derivatives,
            inputs,
            disturbances,
            outputs,
        })
    }

    fn names(&self, md: &ModelDescription) -> VariableNames {
        let names = |idx: &[usize]| idx.iter().map(|&i| md.variables[i].name.clone()).collect();
        VariableNames {
            states: names(&self.states),
            inputs: names(&self.inputs),
            disturbances: names(&self.disturbances),
            outputs: names(&self.outputs),
        }
    }

    /// The knowns `[x; u; w]` (variable indices), i.e. the columns of `[A B]`.
    fn knowns(&self) -> Vec<usize> {
        let mut k = self.states.clone();
        k.extend(&self.inputs);
        k.extend(&self.disturbances);
        k
    }
}

/// The `<Unknown>` of `list` for variable `index` (0-based).
fn unknown_of(list: &[Unknown], index: usize) -> Option<&Unknown> {
    list.iter().find(|u| u.index as usize == index + 1)
}

/// Edges from the model structure's dependencies.
fn structure_edges(md: &ModelDescription, layout: &Layout) -> Result<Vec<Edge>, FmuGraphError> {
    let knowns = layout.knowns();
    let column: HashMap<usize, usize> = knowns.iter().enumerate().map(|(c, &v)| (v, c)).collect();
    let ms = &md.model_structure;
    // The known columns an unknown depends on; no list (or no entry) means all knowns.
    let row_columns = |unknown: Option<&Unknown>| -> Result<Vec<usize>, FmuGraphError> {
        let deps: Vec<usize> = match unknown.and_then(Unknown::dependency_indices) {
            Some(deps) => deps
                .map_err(|e| FmuGraphError::Structure(e.to_string()))?
                .into_iter()
                .map(|d| d as usize - 1)
                .collect(),
            None => knowns.clone(),
        };
        Ok(deps.iter().filter_map(|d| column.get(d).copied()).collect())
    };
    let mut edges = Vec::new();
    for (k, &d) in layout.derivatives.iter().enumerate() {
        for from in row_columns(unknown_of(&ms.derivatives.unknowns, d))? {
            edges.push(Edge { from, to: k });
        }
    }
    let first_output = knowns.len();
    for (k, &o) in layout.outputs.iter().enumerate() {
        let to = first_output + k;
        match layout.states.iter().position(|&s| s == o) {
            // An output that is a state is fed by that state alone.
            Some(from) => edges.push(Edge { from, to }),
            None => {
                for from in row_columns(unknown_of(&ms.outputs.unknowns, o))? {
                    edges.push(Edge { from, to });
                }
            }
        }
    }
    Ok(edges)
}

/// `∂[dx/dt; y]/∂[x; u; w]` at the start point by directional derivatives, with the values of
/// the knowns there.
fn start_point_jacobian(
    fmu: &Fmu,
    layout: &Layout,
) -> Result<(DMatrix<f64>, Vec<f64>), FmuGraphError> {
    let md = fmu.model_description();
    let vr = |i: usize| md.variables[i].value_reference;
    let mut inst = fmu
        .instantiate("decompose", false)
        .map_err(fmi("instantiating the FMU"))?;
    let start = md.default_experiment.start_time.unwrap_or(0.0);
    inst.setup_experiment(None, start, None)
        .map_err(fmi("setting up the experiment"))?;
    inst.enter_initialization_mode()
        .map_err(fmi("entering initialization mode"))?;
    inst.exit_initialization_mode()
        .map_err(fmi("exiting initialization mode"))?;
    let knowns: Vec<u32> = layout.knowns().into_iter().map(vr).collect();
    let unknowns: Vec<u32> = layout
        .derivatives
        .iter()
        .chain(&layout.outputs)
        .map(|&i| vr(i))
        .collect();
    let mut values = vec![0.0; knowns.len()];
    inst.get_real(&knowns, &mut values)
        .map_err(fmi("reading the start point"))?;
    let mut jac = DMatrix::zeros(unknowns.len(), knowns.len());
    let mut seed = vec![0.0; knowns.len()];
    let mut column = vec![0.0; unknowns.len()];
    for j in 0..knowns.len() {
        seed.fill(0.0);
        seed[j] = 1.0;
        inst.get_directional_derivative(&unknowns, &knowns, &seed, &mut column)
            .map_err(fmi("computing directional derivatives"))?;
        jac.set_column(j, &nalgebra::DVector::from_column_slice(&column));
    }
    inst.terminate().map_err(fmi("terminating the FMU"))?;
    Ok((jac, values))
}

/// Column scales of the sparsity rule: the variable's `|value|` at the start point, unless it
/// is negligible against its nominal (the `nominal` attribute, by FMI's default 1), which is
/// then used: a zero equilibrium solved to 1e-31 is a zero, not a scale.
fn column_scales(md: &ModelDescription, layout: &Layout, values: &[f64]) -> Vec<f64> {
    /// A value below this fraction of the nominal counts as zero.
    const NEGLIGIBLE: f64 = 1e-6;
    layout
        .knowns()
        .iter()
        .zip(values)
        .map(|(&i, &v)| {
            let nominal = match &md.variables[i].ty {
                TypeAttributes::Real(a) => a.nominal,
                _ => None,
            }
            .filter(|n| n.is_finite() && *n != 0.0)
            .map_or(1.0, f64::abs);
            if v.is_finite() && v.abs() >= NEGLIGIBLE * nominal {
                v.abs()
            } else {
                nominal
            }
        })
        .collect()
}

/// Builds the graph of the FMU at `path`: from the model structure, or (`jacobian`) from
/// directional derivatives at the start point.
pub fn fmu_graph(path: &Path, roles: &Roles, jacobian: bool) -> Result<FmuGraph, FmuGraphError> {
    let md = Fmu::read_model_description(path).map_err(fmi("reading the model description"))?;
    let layout = Layout::new(&md, roles)?;
    let names = layout.names(&md);
    let nx = layout.states.len();
    let derivatives = md.co_simulation.provides_directional_derivative;
    if jacobian && !derivatives {
        return Err(FmuGraphError::Fmi {
            step: "computing directional derivatives",
            source: fmi_import::Error::NotSupported {
                capability: "providesDirectionalDerivative",
            },
        });
    }
    let numeric = if derivatives && (jacobian || nx > 0) {
        let fmu = Fmu::open(path).map_err(fmi("loading the FMU"))?;
        Some(start_point_jacobian(&fmu, &layout)?)
    } else {
        None
    };
    let tau = match &numeric {
        Some((j, _)) => {
            plant_model::analysis::diagonal_time_constants(&j.view((0, 0), (nx, nx)).into_owned())
        }
        None => vec![Some(1.0); nx],
    };
    let graph = match (&numeric, jacobian) {
        (Some((j, values)), true) => {
            let ng = layout.inputs.len() + layout.disturbances.len();
            let ny = layout.outputs.len();
            let blocks = JacobianBlocks {
                a: j.view((0, 0), (nx, nx)).into_owned(),
                b: j.view((0, nx), (nx, ng)).into_owned(),
                c: j.view((nx, 0), (ny, nx)).into_owned(),
                d: j.view((nx, nx), (ny, ng)).into_owned(),
            };
            let rule = SparsityRule::new(column_scales(&md, &layout, values));
            graph_from_jacobians(&names, layout.inputs.len(), &blocks, &rule)
        }
        _ => Graph::new(names.nodes(), structure_edges(&md, &layout)?),
    }
    .map_err(FmuGraphError::Graph)?;
    Ok(FmuGraph {
        graph,
        tau_from_derivatives: numeric.is_some(),
        tau,
        model_name: md.model_name,
    })
}
