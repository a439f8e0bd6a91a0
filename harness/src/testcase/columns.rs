//! The recorded results of a test: one column per measurement and input (BOPTEST's point
//! names), one row per base sample, and the values of the last row.

use std::collections::BTreeMap;

use controllers::closed_loop::Action;
use fmi_import::{Instance, ModelDescription, VarType};
use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, STATES};
use plant_model::{NW, NX};
use serve::inputs::{ACTIVATE_SUFFIX, VALUE_SUFFIX};
use serve::testcase::{CaseError, Overwrites, Signals, TimeSeries, Values};

use super::signals::{INSTRUCTION, XI};

/// Where a column's values come from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// The FMU output read at this position of the read list.
    Fmu(usize),
    /// A disturbance of the realization.
    W(usize),
    /// The regulation factor.
    Xi,
    /// The instruction.
    Instruction,
    /// A continuous input's applied value.
    U(usize),
    /// An integer input's applied value.
    Z(usize),
    /// Whether the client overwrote input `name` at this row.
    Active(&'static str),
}

/// What one row gives the loop's indices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// P_sl, kW.
    pub p_sl: f64,
    /// t_br, degC.
    pub t_br: f64,
    /// xi.
    pub xi: f64,
    /// Disturbances.
    pub w: [f64; NW],
}

/// The columns.
#[derive(Debug, Clone)]
pub struct Columns {
    names: Vec<String>,
    sources: Vec<Source>,
    vrs: Vec<u32>,
    states: [usize; NX],
    p_sl: usize,
    t_br: usize,
    time: Vec<f64>,
    data: Vec<Vec<f64>>,
    read: Vec<f64>,
}

fn err(m: String) -> CaseError {
    CaseError::Failed(m)
}

impl Columns {
    /// Columns for `measurements` and `inputs`, the FMU outputs resolved in `md`.
    pub fn new(
        md: &ModelDescription,
        measurements: &Signals,
        inputs: &Signals,
    ) -> Result<Self, CaseError> {
        let mut names = Vec::new();
        let mut sources = Vec::new();
        let mut vrs = Vec::new();
        for name in measurements.keys() {
            let source = if let Some(i) = DISTURBANCES.iter().position(|d| d.name == name) {
                Source::W(i)
            } else if name == XI {
                Source::Xi
            } else if name == INSTRUCTION {
                Source::Instruction
            } else {
                vrs.push(
                    md.value_reference(name, VarType::Real)
                        .map_err(|e| err(format!("measurement {name}: {e}")))?,
                );
                Source::Fmu(vrs.len() - 1)
            };
            names.push(name.clone());
            sources.push(source);
        }
        for name in inputs.keys() {
            let source = if let Some(base) = name.strip_suffix(ACTIVATE_SUFFIX) {
                let spec = INPUTS
                    .iter()
                    .chain(INTEGER_INPUTS.iter())
                    .find(|s| s.name == base)
                    .ok_or_else(|| err(format!("input {name}: not a plant input")))?;
                Source::Active(spec.name)
            } else {
                let base = name.strip_suffix(VALUE_SUFFIX).unwrap_or(name);
                if let Some(i) = INPUTS.iter().position(|s| s.name == base) {
                    Source::U(i)
                } else if let Some(i) = INTEGER_INPUTS.iter().position(|s| s.name == base) {
                    Source::Z(i)
                } else {
                    return Err(err(format!("input {name}: not a plant input")));
                }
            };
            names.push(name.clone());
            sources.push(source);
        }
        let fmu_column = |name: &str| {
            names
                .iter()
                .position(|n| n == name)
                .and_then(|i| match sources[i] {
                    Source::Fmu(j) => Some(j),
                    _ => None,
                })
                .ok_or_else(|| err(format!("the FMU has no output {name}")))
        };
        let mut states = [0; NX];
        for (s, spec) in states.iter_mut().zip(&STATES) {
            *s = fmu_column(spec.name)?;
        }
        let p_sl = fmu_column("P_sl")?;
        let t_br = fmu_column("t_br")?;
        let n = names.len();
        let read = vec![0.0; vrs.len()];
        Ok(Self {
            names,
            sources,
            vrs,
            states,
            p_sl,
            t_br,
            time: Vec::new(),
            data: vec![Vec::new(); n],
            read,
        })
    }

    /// Reads the FMU and appends the row at `t`.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        inst: &mut Instance,
        t: f64,
        w: [f64; NW],
        xi: f64,
        instruction: f64,
        applied: &Action,
        overwrites: &Overwrites,
    ) -> Result<Row, fmi_import::Error> {
        inst.get_real(&self.vrs, &mut self.read)?;
        self.time.push(t);
        for (col, source) in self.data.iter_mut().zip(&self.sources) {
            col.push(match *source {
                Source::Fmu(j) => self.read[j],
                Source::W(i) => w[i],
                Source::Xi => xi,
                Source::Instruction => instruction,
                Source::U(i) => applied.u[i],
                Source::Z(i) => f64::from(applied.z[i]),
                Source::Active(name) => f64::from(u8::from(overwrites.contains_key(name))),
            });
        }
        Ok(Row {
            p_sl: self.read[self.p_sl],
            t_br: self.read[self.t_br],
            xi,
            w,
        })
    }

    /// The states of the last row.
    pub fn last_states(&self) -> [f64; NX] {
        let mut x = [0.0; NX];
        for (v, &j) in x.iter_mut().zip(&self.states) {
            *v = self.read[j];
        }
        x
    }

    /// The last row by name, with `time`.
    pub fn last(&self) -> Values {
        let mut v: Values = self
            .names
            .iter()
            .zip(&self.data)
            .filter_map(|(n, c)| c.last().map(|x| (n.clone(), *x)))
            .collect();
        if let Some(t) = self.time.last() {
            v.insert("time".into(), *t);
        }
        v
    }

    /// Rows recorded.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// No row recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The times of the rows, s.
    pub fn times(&self) -> &[f64] {
        &self.time
    }

    /// The column `name`, if recorded.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.data[i].as_slice())
    }

    /// `points` between `start` and `end` (inclusive), with `time`.
    pub fn series(&self, points: &[String], start: f64, end: f64) -> Result<TimeSeries, CaseError> {
        let rows: Vec<usize> = (0..self.time.len())
            .filter(|&i| (start..=end).contains(&self.time[i]))
            .collect();
        let mut out = BTreeMap::new();
        out.insert(
            "time".to_string(),
            rows.iter().map(|&i| self.time[i]).collect(),
        );
        for p in points.iter().filter(|p| *p != "time") {
            let col = self.column(p).ok_or_else(|| {
                CaseError::BadRequest(format!(
                    "unknown point {p:?}: results are kept for the measurements and inputs \
                     (GET /measurements, GET /inputs)"
                ))
            })?;
            out.insert(p.clone(), rows.iter().map(|&i| col[i]).collect());
        }
        Ok(out)
    }
}
