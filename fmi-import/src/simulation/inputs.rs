//! The input table of a run and its signals: Real continuous inputs interpolated linearly, the
//! others held (FMPy's `Input`), with the events that shorten a step.

use super::isclose;
use crate::error::{Error, Result};
use crate::instance::Instance;
use crate::model_description::{Causality, ModelDescription, VarType, Variability};

/// Input signals: a time column (s, non-decreasing) and named value columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InputTable {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Column names (variable names).
    pub names: Vec<String>,
    /// `columns[j][i]`: value of column j at `time[i]`.
    pub columns: Vec<Vec<f64>>,
}

impl InputTable {
    /// Builds a table, checking shapes and that time does not decrease.
    ///
    /// # Errors
    /// [`Error::InvalidValue`].
    pub fn new(time: Vec<f64>, names: Vec<String>, columns: Vec<Vec<f64>>) -> Result<Self> {
        if names.len() != columns.len() {
            return Err(Error::InvalidValue(format!(
                "{} input names but {} columns",
                names.len(),
                columns.len()
            )));
        }
        if let Some((name, col)) = names
            .iter()
            .zip(&columns)
            .find(|(_, c)| c.len() != time.len())
        {
            return Err(Error::InvalidValue(format!(
                "input column {name} has {} values for {} times",
                col.len(),
                time.len()
            )));
        }
        if time.is_empty() {
            return Err(Error::InvalidValue("the input table has no rows".into()));
        }
        if let Some(w) = time
            .windows(2)
            .find(|w| w[1].partial_cmp(&w[0]).is_none_or(|o| o.is_lt()))
        {
            return Err(Error::InvalidValue(format!(
                "input time must not decrease ({} then {})",
                w[0], w[1]
            )));
        }
        Ok(Self {
            time,
            names,
            columns,
        })
    }

    fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.columns[j].as_slice())
    }
}

/// First index `i` with `t[i] >= x` (NumPy `searchsorted(t, x, side='left')`).
fn searchsorted_left(t: &[f64], x: f64) -> usize {
    t.partition_point(|&v| v < x)
}

/// FMPy `Input.interpolate` for one column.
fn interpolate(time: f64, t: &[f64], y: &[f64], discrete: bool, after_event: bool) -> f64 {
    if t.len() < 2 {
        return y[0];
    }
    let mut i0 = searchsorted_left(t, time);
    if i0 == 0 {
        return y[0];
    }
    if i0 == t.len() {
        return y[t.len() - 1];
    }
    if discrete {
        let mut i = i0 - 1;
        if after_event {
            while i + 1 < t.len() && (t[i + 1] < time || isclose(time, t[i + 1])) {
                i += 1;
            }
        }
        return y[i];
    }
    if isclose(time, t[i0]) && i0 < t.len() - 1 && isclose(t[i0], t[i0 + 1]) {
        if after_event {
            while i0 < t.len() - 1 && isclose(t[i0], t[i0 + 1]) {
                i0 += 1;
            }
        }
        return y[i0];
    }
    let (a, b) = (i0 - 1, i0);
    let w0 = (t[b] - time) / (t[b] - t[a]);
    let w1 = 1.0 - w0;
    w0 * y[a] + w1 * y[b]
}

/// Refuses values of an Integer or Boolean column that are not whole numbers in `i32`.
fn whole_numbers(name: &str, ty: VarType, time: &[f64], values: &[f64]) -> Result<()> {
    let bad = values
        .iter()
        .position(|&v| !(v.fract() == 0.0 && v >= f64::from(i32::MIN) && v <= f64::from(i32::MAX)));
    match bad {
        None => Ok(()),
        Some(row) => Err(Error::FractionalInput {
            name: name.to_owned(),
            kind: ty.name(),
            row,
            time: time[row],
            value: values[row],
        }),
    }
}

/// Checks that `table` can drive `md`'s variables (whole numbers for Integer and Boolean
/// columns), as [`simulate`] does before it starts.
///
/// # Errors
/// [`Error::FractionalInput`], [`Error::InvalidValue`] for a String variable.
pub fn check_inputs(md: &ModelDescription, table: &InputTable) -> Result<()> {
    Inputs::new(md, Some(table)).map(drop)
}

struct InputSignal<'a> {
    vr: u32,
    ty: VarType,
    continuous: bool,
    values: &'a [f64],
}

/// The inputs of one run: which variables are driven by which column, and the event times.
pub(super) struct Inputs<'a> {
    t: &'a [f64],
    signals: Vec<InputSignal<'a>>,
    events: Vec<f64>,
}

impl<'a> Inputs<'a> {
    pub(super) fn new(md: &ModelDescription, table: Option<&'a InputTable>) -> Result<Self> {
        let Some(table) = table else {
            return Ok(Self {
                t: &[],
                signals: Vec::new(),
                events: vec![f64::INFINITY],
            });
        };
        let mut signals = Vec::new();
        for v in &md.variables {
            if v.causality != Causality::Input && v.variability != Variability::Tunable {
                continue;
            }
            let Some(values) = table.column(&v.name) else {
                if v.causality == Causality::Input {
                    log::warn!("missing input for variable \"{}\"", v.name);
                }
                continue;
            };
            let ty = v.var_type();
            if ty == VarType::String {
                return Err(Error::InvalidValue(format!(
                    "String variable \"{}\" cannot be driven by a numeric input column",
                    v.name
                )));
            }
            if matches!(ty, VarType::Integer | VarType::Boolean) {
                whole_numbers(&v.name, ty, &table.time, values)?;
            }
            let continuous = ty == VarType::Real
                && !matches!(v.variability, Variability::Discrete | Variability::Tunable);
            signals.push(InputSignal {
                vr: v.value_reference,
                ty,
                continuous,
                values,
            });
        }
        // Input.findEvents: repeated times, and changes of discrete or tunable inputs.
        let t = table.time.as_slice();
        let mut events = vec![f64::INFINITY];
        if t.len() >= 2 {
            events.extend(t.windows(2).filter(|w| w[1] - w[0] == 0.0).map(|w| w[0]));
            for v in &md.variables {
                if !matches!(v.variability, Variability::Discrete | Variability::Tunable) {
                    continue;
                }
                if let Some(y) = table.column(&v.name) {
                    events.extend(
                        y.windows(2)
                            .enumerate()
                            .filter(|(_, w)| w[1] != w[0])
                            .map(|(i, _)| t[i + 1]),
                    );
                }
            }
        }
        events.sort_by(f64::total_cmp);
        events.dedup();
        Ok(Self { t, signals, events })
    }

    /// `Input.nextEvent(time)`.
    pub(super) fn next_event(&self, time: f64) -> f64 {
        self.events
            .iter()
            .copied()
            .find(|&e| e > time && !isclose(e, time))
            .unwrap_or(f64::INFINITY)
    }

    /// `Input.apply(time, after_event)`: sets every driven variable.
    pub(super) fn apply(&self, inst: &mut Instance, time: f64, after_event: bool) -> Result<()> {
        for s in &self.signals {
            let v = interpolate(time, self.t, s.values, !s.continuous, after_event);
            match s.ty {
                VarType::Real => inst.set_real(&[s.vr], &[v])?,
                // Whole numbers (checked in `Inputs::new`): the cast is exact.
                VarType::Integer => inst.set_integer(&[s.vr], &[v as i32])?,
                VarType::Boolean => inst.set_boolean(&[s.vr], &[v as i32 != 0])?,
                VarType::String => {}
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_linear_step_and_events() {
        let t = [0.0, 1.0, 1.0, 2.0];
        let y = [0.0, 10.0, 20.0, 30.0];
        assert_eq!(interpolate(-1.0, &t, &y, false, true), 0.0);
        assert_eq!(interpolate(0.5, &t, &y, false, true), 5.0);
        assert_eq!(interpolate(1.0, &t, &y, false, true), 20.0);
        assert_eq!(interpolate(1.0, &t, &y, false, false), 10.0);
        assert_eq!(interpolate(1.5, &t, &y, false, true), 25.0);
        assert_eq!(interpolate(3.0, &t, &y, false, true), 30.0);
        assert_eq!(interpolate(0.5, &t, &y, true, true), 0.0);
        assert_eq!(interpolate(1.0, &t, &y, true, true), 20.0);
        assert_eq!(interpolate(1.0, &t, &y, true, false), 0.0);
        assert_eq!(interpolate(1.9, &t, &y, true, true), 20.0);
        assert_eq!(interpolate(7.0, &[0.0], &[4.0], false, true), 4.0);
    }
}
