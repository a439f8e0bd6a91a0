//! A complete Co-Simulation run, with the semantics of FMPy's `simulate_fmu` for FMI 2.0 CS
//! (fmpy 0.3.32, `fmpy/simulation.py`: `simulate_fmu`, `simulateCS`, `Input`, `Recorder`), so
//! that `ies simulate` and `fmpy simulate` give the same table for the same arguments:
//!
//! - start/stop time from the arguments, else `DefaultExperiment`, else 0 and start + 1;
//! - output interval (= communication step) from the argument, else `DefaultExperiment
//!   stepSize` doubled until at most 1000 steps, else FMPy's `auto_interval`;
//! - communication points `t0 + (n+1)·h`, shortened to the next input event (a repeated time
//!   in the input table, or a change of a discrete/tunable input) if the FMU can handle variable
//!   steps, and to the stop time;
//! - start values set in Instantiated mode when FMPy's `settable_in_instantiated` holds, the
//!   others in Initialization mode when `settable_in_initialization_mode` holds;
//! - inputs: Real continuous variables interpolated linearly, the others (and discrete or
//!   tunable Reals) held at the last sample (step); before the first and after the last sample
//!   the end values are held;
//! - recorded: time, then the Real, Integer and Boolean outputs (in that order), after
//!   initialisation and after every step.
//!
//! Deliberate differences: unknown start-value names and values that cannot be set are
//! errors (FMPy ignores them unless validating); a step that returns fmi2Discard without the FMU
//! asking to terminate is an error (FMPy retries the same step forever).

use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::instance::Instance;
use crate::model_description::{
    Causality, Initial, ModelDescription, ScalarVariable, Value, VarType, Variability,
};

/// `math.isclose(a, b)` with Python's defaults (relative tolerance 1e-9, no absolute one).
pub fn isclose(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// FMPy's `auto_interval(t)`: a round interval giving 500 to 1000 steps over `t` seconds.
pub fn auto_interval(t: f64) -> f64 {
    let mut h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n_samples = t / h;
    if n_samples >= 2500.0 {
        h *= 5.0;
    } else if n_samples >= 2000.0 {
        h *= 4.0;
    } else if n_samples >= 1000.0 {
        h *= 2.0;
    } else if n_samples <= 200.0 {
        h /= 5.0;
    } else if n_samples <= 250.0 {
        h /= 4.0;
    } else if n_samples <= 500.0 {
        h /= 2.0;
    }
    h
}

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
struct Inputs<'a> {
    t: &'a [f64],
    signals: Vec<InputSignal<'a>>,
    events: Vec<f64>,
}

impl<'a> Inputs<'a> {
    fn new(md: &ModelDescription, table: Option<&'a InputTable>) -> Result<Self> {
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
    fn next_event(&self, time: f64) -> f64 {
        self.events
            .iter()
            .copied()
            .find(|&e| e > time && !isclose(e, time))
            .unwrap_or(f64::INFINITY)
    }

    /// `Input.apply(time, after_event)`: sets every driven variable.
    fn apply(&self, inst: &mut Instance, time: f64, after_event: bool) -> Result<()> {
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

/// Options of [`simulate`], as `fmpy simulate` takes them.
#[derive(Debug, Clone, Default)]
pub struct SimulationOptions {
    /// `--start-time` (s).
    pub start_time: Option<f64>,
    /// `--stop-time` (s).
    pub stop_time: Option<f64>,
    /// `--output-interval` (s): the communication step size.
    pub output_interval: Option<f64>,
    /// `--start-values`: name and value text, converted by the variable's type.
    pub start_values: Vec<(String, String)>,
    /// `--input-file`, already read.
    pub input: Option<InputTable>,
    /// Enable the FMU's debug logging (`loggingOn`).
    pub debug_logging: bool,
}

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

/// Converts a start value given as text, by the variable's type (as FMPy does: `float`, `int`,
/// `true`/`false` in any case, or the text itself).
///
/// # Errors
/// [`Error::InvalidValue`].
pub fn parse_value(variable: &ScalarVariable, text: &str) -> Result<Value> {
    let bad = || {
        Error::InvalidValue(format!(
            "\"{text}\" is not a valid {} value for \"{}\"",
            variable.var_type().name(),
            variable.name
        ))
    };
    Ok(match variable.var_type() {
        VarType::Real => Value::Real(text.trim().parse().map_err(|_| bad())?),
        VarType::Integer => Value::Integer(text.trim().parse().map_err(|_| bad())?),
        VarType::Boolean => match text.trim().to_ascii_lowercase().as_str() {
            "true" => Value::Boolean(true),
            "false" => Value::Boolean(false),
            _ => return Err(bad()),
        },
        VarType::String => Value::String(text.to_owned()),
    })
}

fn settable_in_instantiated(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input
        || (v.variability != Variability::Constant
            && matches!(v.initial(), Some(Initial::Approx | Initial::Exact)))
}

fn settable_in_initialization_mode(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input
        || (v.causality != Causality::Parameter && v.variability == Variability::Tunable)
        || (v.variability != Variability::Constant && v.initial() == Some(Initial::Exact))
}

/// FMPy's default recorded variables: the outputs; without outputs the first five continuous
/// states; else the first five variables. Strings are never recorded.
fn recorded_variables(md: &ModelDescription) -> Vec<&ScalarVariable> {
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

struct Recorder {
    real: (Vec<u32>, Vec<f64>),
    integer: (Vec<u32>, Vec<i32>),
    boolean: (Vec<u32>, Vec<bool>),
    result: SimulationResult,
}

impl Recorder {
    fn new(variables: &[&ScalarVariable]) -> Self {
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

    fn sample(&mut self, inst: &mut Instance, time: f64) -> Result<()> {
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

/// The resolved time settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Communication step / output interval (s).
    pub output_interval: f64,
}

impl TimeGrid {
    /// Resolves start, stop and interval as `simulate_fmu` does.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] for a non-finite time, stop before start or interval ≤ 0.
    pub fn resolve(md: &ModelDescription, options: &SimulationOptions) -> Result<Self> {
        let de = &md.default_experiment;
        let start_time = options.start_time.or(de.start_time).unwrap_or(0.0);
        let stop_time = options
            .stop_time
            .or(de.stop_time)
            .unwrap_or(start_time + 1.0);
        if !(start_time.is_finite() && stop_time.is_finite() && stop_time >= start_time) {
            return Err(Error::InvalidValue(format!(
                "need finite start <= stop (start {start_time}, stop {stop_time})"
            )));
        }
        let output_interval = match (options.output_interval, de.step_size) {
            (Some(h), _) => h,
            (None, Some(mut h)) => {
                while h > 0.0 && (stop_time - start_time) / h > 1000.0 {
                    h *= 2.0;
                }
                h
            }
            (None, None) => auto_interval(stop_time - start_time),
        };
        if !(output_interval.is_finite() && output_interval > 0.0) {
            return Err(Error::InvalidValue(format!(
                "the output interval must be positive (got {output_interval})"
            )));
        }
        Ok(Self {
            start_time,
            stop_time,
            output_interval,
        })
    }

    /// Number of regular communication points after the start.
    pub fn regular_steps(&self) -> u64 {
        ((self.stop_time - self.start_time) / self.output_interval).ceil() as u64
    }
}

/// Simulates an FMU as `fmpy simulate` does. `progress(t)` is called after every step.
///
/// # Errors
/// Any [`Error`] of the FMU calls; [`Error::UnknownVariable`] or [`Error::InvalidValue`] for
/// start values that do not exist or cannot be set.
pub fn simulate(
    fmu: &Fmu,
    options: &SimulationOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationResult> {
    let md = fmu.model_description();
    let grid = TimeGrid::resolve(md, options)?;
    let (start_time, stop_time, h) = (grid.start_time, grid.stop_time, grid.output_interval);
    let mut start_values = options
        .start_values
        .iter()
        .map(|(name, text)| {
            let v = md.variable(name)?;
            Ok((v, parse_value(v, text)?))
        })
        .collect::<Result<Vec<_>>>()?;
    // Refused before anything is instantiated, so that no clean-up call can fail first.
    if let Some((v, _)) = start_values
        .iter()
        .find(|(v, _)| !settable_in_instantiated(v) && !settable_in_initialization_mode(v))
    {
        return Err(Error::InvalidValue(format!(
            "the start value of \"{}\" cannot be set (causality {:?}, variability {:?})",
            v.name, v.causality, v.variability
        )));
    }
    let inputs = Inputs::new(md, options.input.as_ref())?;
    let can_vary = md.co_simulation.can_handle_variable_communication_step_size;

    let mut inst = fmu.instantiate(&md.model_name, options.debug_logging)?;
    inst.setup_experiment(md.default_experiment.tolerance, start_time, Some(stop_time))?;
    let mut apply = |inst: &mut Instance, settable: fn(&ScalarVariable) -> bool| -> Result<()> {
        let mut rest = Vec::new();
        for (v, value) in start_values.drain(..) {
            if settable(v) {
                inst.set(&v.name, &value)?;
            } else {
                rest.push((v, value));
            }
        }
        start_values = rest;
        Ok(())
    };
    apply(&mut inst, settable_in_instantiated)?;
    inst.enter_initialization_mode()?;
    apply(&mut inst, settable_in_initialization_mode)?;
    let mut time = start_time;
    inputs.apply(&mut inst, time, false)?;
    inst.exit_initialization_mode()?;

    let mut recorder = Recorder::new(&recorded_variables(md));
    recorder.sample(&mut inst, time)?;
    let mut n_steps: u64 = 0;
    loop {
        if time > stop_time || isclose(time, stop_time) {
            break;
        }
        // t0 + (n+1)·h, never accumulated.
        let next_regular_point = start_time + (n_steps + 1) as f64 * h;
        let mut next_point = next_regular_point;
        let next_input_event = inputs.next_event(time);
        if can_vary && next_point > next_input_event && !isclose(next_point, next_input_event) {
            next_point = next_input_event;
        }
        if next_point > stop_time && !isclose(next_point, stop_time) {
            if can_vary {
                next_point = stop_time;
            } else {
                break;
            }
        }
        inputs.apply(&mut inst, time, true)?;
        match inst.do_step(time, next_point - time) {
            Ok(_) => time = next_point,
            Err(Error::Call {
                status: crate::Status::Discard,
                last_successful_time,
                last_message,
                function,
            }) => {
                if inst.boolean_status_terminated() == Some(true) {
                    time = last_successful_time.unwrap_or(time);
                    recorder.sample(&mut inst, time)?;
                    break;
                }
                return Err(Error::Call {
                    function,
                    status: crate::Status::Discard,
                    last_successful_time,
                    last_message,
                });
            }
            Err(e) => return Err(e),
        }
        recorder.sample(&mut inst, time)?;
        if isclose(time, next_regular_point) {
            n_steps += 1;
        }
        progress(time);
    }
    inst.terminate()?;
    Ok(recorder.result)
}

/// Formats a float as Python's `repr` does (what FMPy's `write_csv` prints): shortest
/// round-trip digits, positional notation for decimal exponents -4..16, else `1e-05` style.
pub fn python_float_repr(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    if x == 0.0 {
        return if x.is_sign_negative() { "-0.0" } else { "0.0" }.into();
    }
    // Rust's `{:e}` gives the shortest round-trip digits, e.g. "-1.2345e-7".
    let sci = format!("{x:e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    let decpt = exp + 1; // value = 0.digits × 10^decpt
    if (-4 < decpt) && (decpt <= 16) {
        let n = digits.len() as i32;
        if decpt <= 0 {
            format!("{sign}0.{}{digits}", "0".repeat((-decpt) as usize))
        } else if decpt >= n {
            format!("{sign}{digits}{}.0", "0".repeat((decpt - n) as usize))
        } else {
            let (a, b) = digits.split_at(decpt as usize);
            format!("{sign}{a}.{b}")
        }
    } else {
        let (first, rest) = digits.split_at(1);
        let frac = if rest.is_empty() {
            String::new()
        } else {
            format!(".{rest}")
        };
        let esign = if exp < 0 { '-' } else { '+' };
        format!("{sign}{first}{frac}e{esign}{:02}", exp.abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_interval_matches_fmpy() {
        // Values printed by fmpy.util.auto_interval (fmpy 0.3.32).
        for (t, h) in [
            (1.0, 0.002),
            (2.0, 0.004),
            (3.0, 0.005),
            (5.0, 0.005),
            (10.0, 0.02),
            (0.5, 0.0005),
            (7200.0, 10.0),
            (86400.0, 100.0),
        ] {
            assert!(
                (auto_interval(t) - h).abs() < 1e-15 * h.max(1.0),
                "{t}: {}",
                auto_interval(t)
            );
        }
    }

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

    #[test]
    fn python_repr_formats() {
        for (x, s) in [
            (1.0, "1.0"),
            (0.1, "0.1"),
            (0.30000000000000004, "0.30000000000000004"),
            (-2.5, "-2.5"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (1.5e16, "1.5e+16"),
            (1e15, "1000000000000000.0"),
            (123456.789, "123456.789"),
            (-1.25e-7, "-1.25e-07"),
            (1e100, "1e+100"),
            (0.0, "0.0"),
        ] {
            assert_eq!(python_float_repr(x), s, "{x}");
        }
    }

    #[test]
    fn isclose_is_relative() {
        assert!(isclose(0.30000000000000004, 0.3));
        assert!(!isclose(1e-12, 0.0));
        assert!(isclose(0.0, 0.0));
    }
}
