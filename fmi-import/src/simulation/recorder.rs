//! What a run records (FMPy's default variables), the recorder itself and its result.

use crate::error::Result;
use crate::instance::Instance;
use crate::model_description::{ModelDescription, ScalarVariable, Value, VarType};

/// The recorded trajectories: one row per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// Names of the recorded variables (after `time`).
    pub names: Vec<String>,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// `rows[i][j]`: variable j at `time[i]`.
    pub rows: Vec<Vec<Value>>,
}

/// FMPy's default recorded variables: the outputs; without outputs the first five continuous
/// states; else the first five variables. Strings are never recorded.
pub(super) fn recorded_variables(md: &ModelDescription) -> Vec<&ScalarVariable> {
    let mut chosen: Vec<&ScalarVariable> = md.outputs().collect();
    if chosen.is_empty() {
        chosen = md
            .model_structure
            .derivatives
            .unknowns
            .iter()
            .filter_map(|u| md.variables.get((u.index as usize).checked_sub(1)?))
            .filter_map(|der| match &der.ty {
                crate::model_description::TypeAttributes::Real(a) => {
                    md.variables.get((a.derivative? as usize).checked_sub(1)?)
                }
                _ => None,
            })
            .take(5)
            .collect();
    }
    if chosen.is_empty() {
        chosen = md.variables.iter().take(5).collect();
    }
    // Recorder column order: Real, Integer, Boolean; model order within a type.
    let mut ordered = Vec::with_capacity(chosen.len());
    for ty in [VarType::Real, VarType::Integer, VarType::Boolean] {
        ordered.extend(
            md.variables
                .iter()
                .filter(|v| v.var_type() == ty && chosen.iter().any(|c| std::ptr::eq(*c, *v))),
        );
    }
    ordered
}

pub(super) struct Recorder {
    real: (Vec<u32>, Vec<f64>),
    integer: (Vec<u32>, Vec<i32>),
    boolean: (Vec<u32>, Vec<bool>),
    pub(super) result: SimulationResult,
}

impl Recorder {
    pub(super) fn new(variables: &[&ScalarVariable]) -> Self {
        let vrs = |ty| -> Vec<u32> {
            variables
                .iter()
                .filter(|v| v.var_type() == ty)
                .map(|v| v.value_reference)
                .collect()
        };
        let (r, i, b) = (
            vrs(VarType::Real),
            vrs(VarType::Integer),
            vrs(VarType::Boolean),
        );
        Self {
            real: (r.clone(), vec![0.0; r.len()]),
            integer: (i.clone(), vec![0; i.len()]),
            boolean: (b.clone(), vec![false; b.len()]),
            result: SimulationResult {
                names: variables.iter().map(|v| v.name.clone()).collect(),
                time: Vec::new(),
                rows: Vec::new(),
            },
        }
    }

    pub(super) fn sample(&mut self, inst: &mut Instance, time: f64) -> Result<()> {
        inst.get_real(&self.real.0, &mut self.real.1)?;
        inst.get_integer(&self.integer.0, &mut self.integer.1)?;
        inst.get_boolean(&self.boolean.0, &mut self.boolean.1)?;
        let mut row = Vec::with_capacity(self.result.names.len());
        row.extend(self.real.1.iter().map(|&v| Value::Real(v)));
        row.extend(self.integer.1.iter().map(|&v| Value::Integer(v)));
        row.extend(self.boolean.1.iter().map(|&v| Value::Boolean(v)));
        self.result.time.push(time);
        self.result.rows.push(row);
        Ok(())
    }
}
