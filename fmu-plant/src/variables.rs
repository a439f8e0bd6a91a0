//! The FMU's variable table: every FMI variable with its value reference, causality,
//! variability, unit, bounds and start value, built from plant-model's table
//! (`plant_model::variables`, `plant_model::model::QUANTITIES`) and the nominal equilibrium.
//!
//! This one table drives `modelDescription.xml`, the `fmi2Get/Set*` dispatch, the GUID and the
//! documentation, so value references cannot drift between them.
//!
//! Value references (unique across types, grouped by role):
//!
//! | vr | variables | FMI causality |
//! | --- | --- | --- |
//! | 0..7 | u = G_ff .. P_bar | input (Real) |
//! | 7..11 | w = t_a .. Q_o | input (Real) |
//! | 11..15 | z = z_fc .. z_st | input (Integer) |
//! | 100..123 | x = I_f .. t_br (x23 = t_br is also the output y2) | output, initial exact |
//! | 200 | y1 = P_sl | output, calculated |
//! | 300.. | unit quantities P_pv, P_fc, ... (plant-model's `QUANTITIES`) | output, calculated |
//! | 400..423 | der(I_f) .. der(t_br) | local, calculated |
//! | 500.. | main physical parameters | parameter, fixed |

use plant_model::model::QUANTITIES;
use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, OUTPUTS, STATES};
use plant_model::{OperatingPoint, Params, VarSpec, NU, NW, NX, NZ};

/// First value reference of each group.
pub mod vr {
    /// u1..u7.
    pub const INPUT: u32 = 0;
    /// w1..w4.
    pub const DISTURBANCE: u32 = 7;
    /// z1..z4.
    pub const INTEGER_INPUT: u32 = 11;
    /// x1..x23.
    pub const STATE: u32 = 100;
    /// y1 = P_sl.
    pub const P_SL: u32 = 200;
    /// Unit quantities.
    pub const QUANTITY: u32 = 300;
    /// der(x1)..der(x23).
    pub const DERIVATIVE: u32 = 400;
    /// Parameters.
    pub const PARAMETER: u32 = 500;
}

/// What a variable is inside the instance (index into the model's vectors).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// u\[i\].
    Input(usize),
    /// w\[i\].
    Disturbance(usize),
    /// z\[i\].
    IntegerInput(usize),
    /// x\[i\].
    State(usize),
    /// y\[i\] (only y1 = P_sl; y2 = t_br is the state x23).
    Output(usize),
    /// Quantity i of `QUANTITIES`.
    Quantity(usize),
    /// dx\[i\].
    Derivative(usize),
    /// Parameter i of [`PARAMETERS`].
    Parameter(usize),
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local`.
    Local,
    /// `parameter`.
    Parameter,
}

impl Causality {
    /// XML spelling.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Parameter => "parameter",
        }
    }
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `continuous`.
    Continuous,
    /// `discrete`.
    Discrete,
    /// `fixed`.
    Fixed,
}

impl Variability {
    /// XML spelling.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Continuous => "continuous",
            Self::Discrete => "discrete",
            Self::Fixed => "fixed",
        }
    }
}

/// FMI `initial` attribute (absent for inputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// `exact`.
    Exact,
    /// `calculated`.
    Calculated,
}

impl Initial {
    /// XML spelling.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Calculated => "calculated",
        }
    }
}

/// What the FMU does with a value outside `[min, max]` (documented per variable).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangePolicy {
    /// Store the nearest bound and return `fmi2Warning`.
    Clamp,
    /// Keep the old value and return `fmi2Error`.
    Reject,
}

/// Start value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// Real start.
    Real(f64),
    /// Integer start.
    Integer(i32),
}

/// One FMI variable.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuVariable {
    /// Unique name (`G_ff`, `der(I_f)`).
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Where its value lives.
    pub role: Role,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, if written.
    pub initial: Option<Initial>,
    /// Unit symbol (`None` for dimensionless).
    pub unit: Option<&'static str>,
    /// Description.
    pub description: String,
    /// Declared minimum (finite values only are written).
    pub min: f64,
    /// Declared maximum.
    pub max: f64,
    /// Policy for values outside `[min, max]` (settable variables only).
    pub range_policy: RangePolicy,
    /// Start value.
    pub start: Option<Start>,
}

impl FmuVariable {
    /// Whether this is an FMI Integer (the z); otherwise Real.
    #[must_use]
    pub const fn is_integer(&self) -> bool {
        matches!(self.role, Role::IntegerInput(_))
    }
}

/// The values a parameter can physically take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamDomain {
    /// Lower bound (declared as the modelDescription's `min`).
    pub min: f64,
    /// Whether `min` itself is excluded (a positive quantity: `min` 0, open).
    pub min_open: bool,
    /// Upper bound (`max`; infinite where physics sets none).
    pub max: f64,
    /// Whether only whole numbers are allowed (counts of cells, modules, strings).
    pub whole: bool,
}

impl ParamDomain {
    /// A positive quantity with no physical upper bound (capacities, conductances, time
    /// constants, masses, flows).
    pub const POSITIVE: Self = Self {
        min: 0.0,
        min_open: true,
        max: f64::INFINITY,
        whole: false,
    };
    /// A count of identical elements: a whole number, at least 1.
    pub const COUNT: Self = Self {
        min: 1.0,
        min_open: false,
        max: f64::INFINITY,
        whole: true,
    };
    /// A fraction of a whole (an efficiency, a utilization): in (0, 1].
    pub const FRACTION: Self = Self {
        min: 0.0,
        min_open: true,
        max: 1.0,
        whole: false,
    };

    /// A positive quantity of at most `max`.
    #[must_use]
    pub const fn positive_up_to(max: f64) -> Self {
        Self {
            max,
            ..Self::POSITIVE
        }
    }

    /// The closed range `[min, max]`.
    #[must_use]
    pub const fn between(min: f64, max: f64) -> Self {
        Self {
            min,
            min_open: false,
            max,
            whole: false,
        }
    }

    /// Whether `value` is in the domain (NaN never is).
    #[must_use]
    pub fn contains(&self, value: f64) -> bool {
        let above = if self.min_open {
            value > self.min
        } else {
            value >= self.min
        };
        above && value <= self.max && value.is_finite() && (!self.whole || value.fract() == 0.0)
    }

    /// The domain in words, for messages: `a whole number >= 1`, `in (0, 1]`.
    #[must_use]
    pub fn describe(&self) -> String {
        if self.whole {
            return format!("a whole number >= {}", self.min);
        }
        let open = if self.min_open { '(' } else { '[' };
        if self.max.is_finite() {
            format!("in {open}{}, {}]", self.min, self.max)
        } else if self.min_open && self.min == 0.0 {
            "finite and positive".to_owned()
        } else {
            format!("finite and >= {}", self.min)
        }
    }
}

/// One FMU parameter: a field of [`Params`].
pub struct ParameterSpec {
    /// Name.
    pub name: &'static str,
    /// Unit.
    pub unit: Option<&'static str>,
    /// Description.
    pub description: &'static str,
    /// The values it can physically take: declared in the modelDescription and enforced by
    /// `fmi2SetReal` and on every restored FMU state.
    pub domain: ParamDomain,
    /// Reads the field.
    pub get: fn(&Params) -> f64,
    /// Writes the field.
    pub set: fn(&mut Params, f64),
}

impl ParameterSpec {
    /// `value` checked against the domain; the message names the parameter and the domain.
    ///
    /// # Errors
    /// The message, for a value outside the domain.
    pub fn check(&self, value: f64) -> Result<(), String> {
        if self.domain.contains(value) {
            Ok(())
        } else {
            Err(format!(
                "parameter {} = {value} must be {}",
                self.name,
                self.domain.describe()
            ))
        }
    }
}

macro_rules! parameters {
    ($( $name:literal, $unit:expr, $domain:expr, $desc:literal, $($field:ident).+ ; )*) => {
        /// The main physical parameters exposed as FMI parameters (`fixed`: settable only
        /// before `fmi2ExitInitializationMode`), each with its physical domain.
        pub const PARAMETERS: &[ParameterSpec] = &[
            $( ParameterSpec {
                name: $name,
                unit: $unit,
                description: $desc,
                domain: $domain,
                get: |p: &Params| p.$($field).+,
                set: |p: &mut Params, v: f64| p.$($field).+ = v,
            }, )*
        ];
    };
}

/// Temperatures solid-oxide cells are operated at, K: 500 to 1100 degC (below about 500 degC
/// the oxide electrolyte hardly conducts).
const SOFC_TEMPERATURES: ParamDomain = ParamDomain::between(773.15, 1373.15);

/// The ideal standard potential of hydrogen oxidation at 25 degC, V (Delta G0 / 2F): the
/// largest a cell's ideal potential can be; it falls with temperature.
const E0_MAX: f64 = 1.229;

use ParamDomain as D;

parameters! {
    "N0", None, D::COUNT, "Number of SOFC cells in the stack", fc.n0;
    "T_fc", Some("K"), SOFC_TEMPERATURES, "SOFC stack temperature", fc.t_stack;
    "E0", Some("V"), D::positive_up_to(E0_MAX), "SOFC ideal standard potential per cell", fc.e0;
    "U_opt", None, D::FRACTION, "SOFC optimal fuel utilization", fc.u_opt;
    "P_mt0", Some("kW"), D::POSITIVE, "MT design electrical power", mt.p_mt0;
    "K_mt", Some("kJ/kg"), D::POSITIVE, "MT incremental power gain per fuel flow", mt.k_mt;
    "T_mt", Some("s"), D::POSITIVE, "MT power time constant", mt.t_mt;
    "V_d", Some("m3"), D::POSITIVE, "EC compressor displacement per revolution", ec.v_d;
    "eta_cp0", None, D::FRACTION, "EC design compressor efficiency", ec.eta_cp0;
    "UA_ew", Some("kW/K"), D::POSITIVE, "EC evaporator water-to-shell conductance", ec.ua_ew;
    "UA_cw", Some("kW/K"), D::POSITIVE, "EC condenser shell-to-water conductance", ec.ua_cw;
    "n_sb", None, D::COUNT, "Battery cells in series", ba.n_sb;
    "n_pb", None, D::COUNT, "Battery strings in parallel", ba.n_pb;
    "Q_cell", Some("A.h"), D::POSITIVE, "Battery cell capacity", ba.q_cell;
    "R_0b", Some("Ohm"), D::POSITIVE, "Battery cell series resistance", ba.r_0b;
    "M_st", Some("kg"), D::POSITIVE, "Total water in the cold storage", st.m_st;
    "G_stu_max", Some("kg/s"), D::POSITIVE, "Maximum cold-storage flow", st.g_stu_max;
    "UA_fc", Some("kW/K"), D::POSITIVE, "Fan-coil conductance", bld.ua_fc;
    "C_fc", Some("kJ/K"), D::POSITIVE, "Fan-coil heat capacity", bld.c_fc;
    "U_br", Some("kW/K"), D::POSITIVE, "Building envelope conductance", bld.u_br;
    "C_br", Some("kJ/K"), D::POSITIVE, "Building heat capacity", bld.c_br;
    "n_sp", None, D::COUNT, "PV modules in series per string", pv.n_sp;
    "n_pp", None, D::COUNT, "PV strings in parallel", pv.n_pp;
    "H_0", Some("m"), D::POSITIVE, "Pump shut-off head", pump.h_0;
}

fn unit_of(spec: &VarSpec) -> Option<&'static str> {
    match spec.unit {
        "1" | "-" | "" => None,
        u => Some(u),
    }
}

fn operating_range(spec: &VarSpec) -> String {
    if spec.min.is_finite() || spec.max.is_finite() {
        format!(" (operating range [{}, {}])", spec.min, spec.max)
    } else {
        String::new()
    }
}

/// A calculated continuous output-like variable; the other kinds override fields of it.
fn calculated(
    name: String,
    vr: u32,
    role: Role,
    unit: Option<&'static str>,
    description: String,
) -> FmuVariable {
    FmuVariable {
        name,
        vr,
        role,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        unit,
        description,
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        range_policy: RangePolicy::Reject,
        start: None,
    }
}

/// Builds the table at the nominal operating point `op` with parameters `params`.
#[must_use]
pub fn table(op: &OperatingPoint, params: &Params) -> Vec<FmuVariable> {
    let mut v = Vec::with_capacity(NU + NW + NZ + 2 * NX + 1 + QUANTITIES.len() + PARAMETERS.len());
    let offset = |start: u32, i: usize| start + i as u32;
    for (i, spec) in INPUTS.iter().enumerate() {
        // The unit may be switched off (z = 0 with u = 0), so the accepted (physical) range is
        // the hull of 0 and the operating range z_r [u_min, u_max] (spec section 1).
        let description = format!("{}{}", spec.description, operating_range(spec));
        v.push(FmuVariable {
            causality: Causality::Input,
            initial: None,
            min: spec.physical_min,
            max: spec.physical_max,
            range_policy: RangePolicy::Clamp,
            start: Some(Start::Real(op.u[i])),
            ..calculated(
                spec.name.to_owned(),
                offset(vr::INPUT, i),
                Role::Input(i),
                unit_of(spec),
                description,
            )
        });
    }
    for (i, spec) in DISTURBANCES.iter().enumerate() {
        // A disturbance outside its physical range is bad data, not a control action near a
        // bound: it is refused (fmi2Error), never clamped.
        let description = format!(
            "{} (disturbance; outside the physical range: fmi2Error)",
            spec.description
        );
        v.push(FmuVariable {
            causality: Causality::Input,
            initial: None,
            min: spec.physical_min,
            max: spec.physical_max,
            range_policy: RangePolicy::Reject,
            start: Some(Start::Real(op.w[i])),
            ..calculated(
                spec.name.to_owned(),
                offset(vr::DISTURBANCE, i),
                Role::Disturbance(i),
                unit_of(spec),
                description,
            )
        });
    }
    for (i, spec) in INTEGER_INPUTS.iter().enumerate() {
        let role = Role::IntegerInput(i);
        v.push(FmuVariable {
            causality: Causality::Input,
            variability: Variability::Discrete,
            initial: None,
            min: 0.0,
            max: 1.0,
            start: Some(Start::Integer(op.z[i])),
            ..calculated(
                spec.name.to_owned(),
                offset(vr::INTEGER_INPUT, i),
                role,
                None,
                spec.description.to_owned(),
            )
        });
    }
    for (i, spec) in STATES.iter().enumerate() {
        let also = if spec.name == OUTPUTS[1].name {
            " (also the controlled output y2)"
        } else {
            ""
        };
        let description = format!(
            "State x{}: {}{}{}",
            i + 1,
            spec.description,
            operating_range(spec),
            also
        );
        v.push(FmuVariable {
            initial: Some(Initial::Exact),
            min: spec.physical_min,
            max: spec.physical_max,
            start: Some(Start::Real(op.x[i])),
            ..calculated(
                spec.name.to_owned(),
                offset(vr::STATE, i),
                Role::State(i),
                unit_of(spec),
                description,
            )
        });
    }
    let p_sl = &OUTPUTS[0];
    let description = format!("Output y1: {}", p_sl.description);
    v.push(FmuVariable {
        min: p_sl.physical_min,
        max: p_sl.physical_max,
        ..calculated(
            p_sl.name.to_owned(),
            vr::P_SL,
            Role::Output(0),
            unit_of(p_sl),
            description,
        )
    });
    for (i, spec) in QUANTITIES.iter().enumerate() {
        // The unit's physical range at the default parameters (plant-model's table), as the
        // states': an output outside it is no longer physics.
        v.push(FmuVariable {
            min: spec.physical_min,
            max: spec.physical_max,
            ..calculated(
                spec.name.to_owned(),
                offset(vr::QUANTITY, i),
                Role::Quantity(i),
                unit_of(spec),
                spec.description.to_owned(),
            )
        });
    }
    for (i, spec) in STATES.iter().enumerate() {
        let description = format!("Time derivative of {} (paper eq. 1a)", spec.name);
        let name = format!("der({})", spec.name);
        let role = Role::Derivative(i);
        v.push(FmuVariable {
            causality: Causality::Local,
            ..calculated(
                name,
                offset(vr::DERIVATIVE, i),
                role,
                derivative_unit(spec.unit),
                description,
            )
        });
    }
    for (i, spec) in PARAMETERS.iter().enumerate() {
        let role = Role::Parameter(i);
        v.push(FmuVariable {
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            min: spec.domain.min,
            max: spec.domain.max,
            start: Some(Start::Real((spec.get)(params))),
            ..calculated(
                spec.name.to_owned(),
                offset(vr::PARAMETER, i),
                role,
                spec.unit,
                format!("{} ({})", spec.description, spec.domain.describe()),
            )
        });
    }
    v
}

/// The unit of the time derivative of a quantity in `unit` (per second).
#[must_use]
pub fn derivative_unit(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "A" => "A/s",
        "mol/s" => "mol/s2",
        "atm" => "atm/s",
        "kW" => "kW/s",
        "K" | "degC" => "K/s",
        "V" => "V/s",
        "kJ" => "kW",
        _ => "1/s",
    })
}

/// Index of a state variable in the table (position in `ModelVariables`, 0-based).
#[must_use]
pub fn state_position(table: &[FmuVariable], i: usize) -> Option<usize> {
    table.iter().position(|v| v.role == Role::State(i))
}

/// The role of a value reference, by arithmetic on the layout above (no table search).
#[must_use]
pub fn role_of(vr: u32) -> Option<Role> {
    let in_group = |start: u32, n: usize| -> Option<usize> {
        vr.checked_sub(start).map(|d| d as usize).filter(|&d| d < n)
    };
    if let Some(i) = in_group(vr::INPUT, NU) {
        Some(Role::Input(i))
    } else if let Some(i) = in_group(vr::DISTURBANCE, NW) {
        Some(Role::Disturbance(i))
    } else if let Some(i) = in_group(vr::INTEGER_INPUT, NZ) {
        Some(Role::IntegerInput(i))
    } else if let Some(i) = in_group(vr::STATE, NX) {
        Some(Role::State(i))
    } else if vr == vr::P_SL {
        Some(Role::Output(0))
    } else if let Some(i) = in_group(vr::QUANTITY, QUANTITIES.len()) {
        Some(Role::Quantity(i))
    } else if let Some(i) = in_group(vr::DERIVATIVE, NX) {
        Some(Role::Derivative(i))
    } else {
        in_group(vr::PARAMETER, PARAMETERS.len()).map(Role::Parameter)
    }
}

/// Name of the variable with this role (for log messages).
#[must_use]
pub fn name_of(role: Role) -> String {
    match role {
        Role::Input(i) => INPUTS[i].name.to_owned(),
        Role::Disturbance(i) => DISTURBANCES[i].name.to_owned(),
        Role::IntegerInput(i) => INTEGER_INPUTS[i].name.to_owned(),
        Role::State(i) => STATES[i].name.to_owned(),
        Role::Output(i) => OUTPUTS[i].name.to_owned(),
        Role::Quantity(i) => QUANTITIES[i].name.to_owned(),
        Role::Derivative(i) => format!("der({})", STATES[i].name),
        Role::Parameter(i) => PARAMETERS[i].name.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_domains_hold_the_defaults_and_are_declared() {
        let params = Params::default();
        for spec in PARAMETERS {
            let value = (spec.get)(&params);
            assert!(spec.check(value).is_ok(), "{}", spec.name);
        }
        let op = plant_model::Plant::default().nominal().unwrap();
        let t = table(&op, &params);
        for (i, spec) in PARAMETERS.iter().enumerate() {
            let v = t.iter().find(|v| v.role == Role::Parameter(i)).unwrap();
            assert_eq!(
                (v.min, v.max),
                (spec.domain.min, spec.domain.max),
                "{}",
                spec.name
            );
            assert!(v
                .description
                .ends_with(&format!("({})", spec.domain.describe())));
        }
        let count = ParamDomain::COUNT;
        assert!(count.contains(3.0) && !count.contains(2.5) && !count.contains(0.0));
        let fraction = ParamDomain::FRACTION;
        assert!(fraction.contains(1.0) && !fraction.contains(0.0) && !fraction.contains(f64::NAN));
        assert!(!ParamDomain::POSITIVE.contains(f64::INFINITY));
        assert_eq!(fraction.describe(), "in (0, 1]");
        assert_eq!(ParamDomain::between(1.0, 2.0).describe(), "in [1, 2]");
    }

    #[test]
    fn roles_match_the_table_and_names_are_unique() {
        let plant = plant_model::Plant::default();
        let op = plant.nominal().expect("nominal point");
        let t = table(&op, &plant.params);
        let mut names: Vec<&str> = t.iter().map(|v| v.name.as_str()).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "duplicate variable names");
        for v in &t {
            assert_eq!(role_of(v.vr), Some(v.role), "{}", v.name);
            assert_eq!(name_of(v.role), v.name);
        }
        assert_eq!(role_of(15), None);
        assert_eq!(role_of(123), None);
        assert_eq!(role_of(u32::MAX), None);
    }
}
