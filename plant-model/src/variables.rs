//! The variable table: the one source of names, units, descriptions and bounds.
//!
//! It generates the FMU's `modelDescription.xml` and gives the controller its indices. Names are
//! the paper's symbols (Table "Definition of state, input, disturbance, and output variables")
//! and their order is the paper's vector order (section 2.2).

use serde::Serialize;

/// Metadata of one model variable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VarSpec {
    /// The paper's symbol, ASCII (`I_f`, `G_H2`, `t_br`).
    pub name: &'static str,
    /// Unit as written in the FMU (`kW`, `degC`, `kg/s`, `1` for dimensionless).
    pub unit: &'static str,
    /// What the variable is.
    pub description: &'static str,
    /// Lower operating bound (for inputs: with the unit on, paper's z_r u_min), or -inf.
    pub min: f64,
    /// Upper operating bound, or +inf.
    pub max: f64,
    /// Typical magnitude for variables whose nominal value is zero (used to scale Jacobian
    /// columns and integrator tolerances, spec section 6.1); `None` means "use |nominal|".
    pub typical: Option<f64>,
    /// Lower end of the physical range: below it the value is no longer physics (a
    /// temperature below any climate, a negative load). The FMU declares it as `min`, refuses
    /// settings outside it and ends a step whose state leaves it with fmi2Discard; -inf for
    /// variables without one (the unit quantities).
    pub physical_min: f64,
    /// Upper end of the physical range, or +inf.
    pub physical_max: f64,
}

const INF: f64 = f64::INFINITY;

/// The temperatures of air, water and refrigerant the model represents, degC: wider than any
/// climate and any chilled- or cooling-water circuit; a state beyond them has left physics.
pub(crate) const T_MIN: f64 = -60.0;
/// See [`T_MIN`].
pub(crate) const T_MAX: f64 = 150.0;
/// Ambient temperature range, degC (the records of inhabited places are -68 and +57 degC).
const T_AMBIENT_MIN: f64 = -70.0;
/// See [`T_AMBIENT_MIN`].
const T_AMBIENT_MAX: f64 = 60.0;
/// Irradiance, W/m2: the solar constant is 1361 W/m2; cloud-edge enhancement briefly
/// reaches about 1.4 times clear-sky values at the ground.
const S_RA_MAX: f64 = 1500.0;
/// Microgrid electric load and other cooling load, kW: about thirty times the nominal values
/// (57.5 and 65 kW). A scenario's day-ahead values are bounded by these ranges over the
/// generator's deviation (`scenario::bounds`).
const LOAD_MAX: f64 = 2000.0;
/// Heat capacity of the cold storage's water at the default `M_st` = 18 000 kg, kJ/K: the
/// tanks' enthalpies (above 0 degC) are bounded by it times [`T_MIN`] and [`T_MAX`].
const TANK_KJ_PER_K: f64 = 18_000.0 * 4.18;

const fn v(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    min: f64,
    max: f64,
    typical: Option<f64>,
) -> VarSpec {
    VarSpec {
        name,
        unit,
        description,
        min,
        max,
        typical,
        physical_min: min,
        physical_max: max,
    }
}

impl VarSpec {
    /// A variable without bounds (the unit quantities of `model::QUANTITIES`).
    pub const fn unbounded(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        v(name, unit, description, -INF, INF, None)
    }

    /// The same variable with physical range `[min, max]`.
    pub const fn physical(self, min: f64, max: f64) -> Self {
        Self {
            physical_min: min,
            physical_max: max,
            ..self
        }
    }

    /// Whether `value` lies in the physical range, `slack` (>= 0) beyond either end allowed.
    pub fn physically_possible(&self, value: f64, slack: f64) -> bool {
        value >= self.physical_min - slack && value <= self.physical_max + slack
    }
}

/// The 23 states x1..x23.
pub const STATES: [VarSpec; crate::NX] = [
    v("I_f", "A", "Inside current in FC", -INF, INF, None).physical(0.0, 800.0),
    v(
        "G_H2",
        "mol/s",
        "Molar flow rate of hydrogen in FC",
        -INF,
        INF,
        None,
    )
    .physical(0.0, 1.0),
    v(
        "p_O2",
        "atm",
        "Partial pressure of oxygen in FC",
        -INF,
        INF,
        None,
    )
    .physical(0.0, 10.0),
    v(
        "p_H2O",
        "atm",
        "Partial pressure of vapor in FC",
        -INF,
        INF,
        None,
    )
    .physical(0.0, 10.0),
    v(
        "p_H2",
        "atm",
        "Partial pressure of hydrogen in FC",
        -INF,
        INF,
        None,
    )
    .physical(0.0, 10.0),
    v(
        "P_mtf",
        "kW",
        "Electrical power increment due to fuel flow rate change in MT",
        -INF,
        INF,
        Some(10.0),
    )
    .physical(-200.0, 200.0),
    v(
        "t_abf",
        "K",
        "Chilled water temperature increment due to MT exhaust variation in AB",
        -INF,
        INF,
        Some(1.0),
    )
    .physical(-50.0, 50.0),
    v(
        "t_abw",
        "K",
        "Chilled water temperature increment due to return flow rate change in AB",
        -INF,
        INF,
        Some(1.0),
    )
    .physical(-50.0, 50.0),
    v(
        "t_abt",
        "K",
        "Chilled water temperature increment due to return temperature change in AB",
        -INF,
        INF,
        Some(1.0),
    )
    .physical(-50.0, 50.0),
    v(
        "t_c",
        "degC",
        "Condensing temperature in EC",
        -INF,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v(
        "t_cs",
        "degC",
        "Condenser shell temperature in EC",
        -INF,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v(
        "t_cwm",
        "degC",
        "Mean temperature of cooling water in EC",
        -INF,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v(
        "t_e",
        "degC",
        "Evaporating temperature in EC",
        0.5,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v(
        "t_es",
        "degC",
        "Evaporator shell temperature in EC",
        -INF,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v(
        "t_ewm",
        "degC",
        "Mean temperature of chilled water in EC",
        -INF,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v(
        "v_cap",
        "V",
        "Capacitor voltage in BA (RC branch, per cell)",
        -INF,
        INF,
        Some(0.01),
    )
    .physical(-1.0, 1.0),
    v(
        "C_soc",
        "1",
        "Capacity state in BA (state of charge)",
        0.2,
        0.9,
        None,
    )
    .physical(0.0, 1.0),
    v(
        "I_ba",
        "A",
        "Through current in BA (positive when discharging)",
        -INF,
        INF,
        Some(50.0),
    )
    .physical(-2000.0, 2000.0),
    v(
        "C_sot",
        "1",
        "Capacity state in CS (fraction of water in the cold tank)",
        0.1,
        0.9,
        None,
    )
    .physical(0.0, 1.0),
    v(
        "C_stc",
        "kJ",
        "Heat capacity (enthalpy above 0 degC) of water in cold tank in CS",
        -INF,
        INF,
        None,
    )
    .physical(TANK_KJ_PER_K * T_MIN, TANK_KJ_PER_K * T_MAX),
    v(
        "C_sth",
        "kJ",
        "Heat capacity (enthalpy above 0 degC) of water in hot tank in CS",
        -INF,
        INF,
        None,
    )
    .physical(TANK_KJ_PER_K * T_MIN, TANK_KJ_PER_K * T_MAX),
    v(
        "t_re",
        "degC",
        "Return water temperature in fan coil unit",
        -INF,
        INF,
        None,
    )
    .physical(T_MIN, T_MAX),
    v("t_br", "degC", "Building temperature", 22.0, 26.0, None).physical(T_MIN, T_MAX),
];

/// The 7 continuous inputs u1..u7. Bounds are those with the unit switched on (spec section 1).
pub const INPUTS: [VarSpec; crate::NU] = [
    v(
        "G_ff",
        "kg/s",
        "Flow rate of feed natural gas in FC",
        0.75e-3,
        1.80e-3,
        None,
    )
    .physical(0.0, 1.80e-3),
    v(
        "G_fm",
        "kg/s",
        "Flow rate of feed natural gas in MT",
        2.857e-3,
        6.857e-3,
        None,
    )
    .physical(0.0, 6.857e-3),
    v(
        "G_ab",
        "kg/s",
        "Chilled water flow rate in AB",
        1.79,
        4.31,
        None,
    )
    .physical(0.0, 4.31),
    v(
        "N_ec",
        "rpm",
        "Compressor speed in EC",
        1450.0,
        3600.0,
        None,
    )
    .physical(0.0, 3600.0),
    v(
        "G_ec",
        "kg/s",
        "Chilled water flow rate in EC",
        1.20,
        2.87,
        None,
    )
    .physical(0.0, 2.87),
    v(
        "G_stu",
        "kg/s",
        "Absolute value of the water flow rate in CS",
        0.0,
        1.0,
        Some(1.0),
    )
    .physical(0.0, 1.0),
    v(
        "P_bar",
        "kW",
        "Reference signal of output power in BA (positive discharges)",
        -40.0,
        40.0,
        Some(40.0),
    )
    .physical(-40.0, 40.0),
];

/// The 4 integer inputs z1..z4.
pub const INTEGER_INPUTS: [VarSpec; crate::NZ] = [
    v("z_fc", "1", "FC switched on (1) or off (0)", 0.0, 1.0, None).physical(0.0, 1.0),
    v(
        "z_ma",
        "1",
        "MT and AB switched on (1) or off (0)",
        0.0,
        1.0,
        None,
    )
    .physical(0.0, 1.0),
    v("z_ec", "1", "EC switched on (1) or off (0)", 0.0, 1.0, None).physical(0.0, 1.0),
    v(
        "z_st",
        "1",
        "CS discharging (1) or charging (0)",
        0.0,
        1.0,
        None,
    )
    .physical(0.0, 1.0),
];

/// The 4 disturbances w1..w4.
pub const DISTURBANCES: [VarSpec; crate::NW] = [
    v("t_a", "degC", "Ambient temperature", -INF, INF, None).physical(T_AMBIENT_MIN, T_AMBIENT_MAX),
    v("S_ra", "W/m2", "Solar radiation", 0.0, INF, None).physical(0.0, S_RA_MAX),
    v("P_d", "kW", "Electric loads in microgrid", -INF, INF, None).physical(0.0, LOAD_MAX),
    v("Q_o", "kW", "Other cooling loads", -INF, INF, None).physical(0.0, LOAD_MAX),
];

/// The 2 controlled outputs y1, y2.
pub const OUTPUTS: [VarSpec; crate::NY] = [
    v(
        "P_sl",
        "kW",
        "Electricity delivered to the utility grid (paper eq. 14)",
        -INF,
        INF,
        None,
    )
    .physical(-(LOAD_MAX + 500.0), 500.0),
    v("t_br", "degC", "Building temperature", 22.0, 26.0, None).physical(T_MIN, T_MAX),
];

/// Indices of the states whose dynamics are pure integrators (energy and water stores).
pub const INTEGRATING_STATES: [usize; 4] = [16, 18, 19, 20];

/// Index of a state by its name.
pub fn state_index(name: &str) -> Option<usize> {
    STATES.iter().position(|s| s.name == name)
}

/// Index of a continuous input by its name.
pub fn input_index(name: &str) -> Option<usize> {
    INPUTS.iter().position(|s| s.name == name)
}

/// Index of a disturbance by its name.
pub fn disturbance_index(name: &str) -> Option<usize> {
    DISTURBANCES.iter().position(|s| s.name == name)
}
