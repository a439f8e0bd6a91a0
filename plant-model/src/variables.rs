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

// Physical ranges of the calculated unit quantities (`model::QUANTITIES`), at the default
// parameters (`shared/design/plant-model.md`): what each unit can give with its inputs and
// disturbances in their physical ranges, not what a run is expected to see. The temperatures
// of water take [`T_MIN`], [`T_MAX`] as the states do; the flows and the heat flows follow from
// the inputs' largest flows.

/// PV array power, kW: 272 modules of 200 Wp (54.4 kWp at 1000 W/m2 and 25 degC) at
/// [`S_RA_MAX`], times 1.5 for the coldest cells (about -0.5 %/K below 25 degC, cells 95 K
/// colder at [`T_AMBIENT_MIN`]): 54.4 x 1.5 x 1.5.
pub(crate) const P_PV_MAX: f64 = 122.4;
/// SOFC stack voltage, V: 154 cells at 1.6 V each at most (the open-circuit voltage of a cell
/// is about 1.2 V at 1 atm; the Nernst term adds less than 0.4 V up to 10 atm).
pub(crate) const V_FC_MAX: f64 = 154.0 * 1.6;
/// SOFC stack power, kW: [`V_FC_MAX`] at the limiting current I_L = 800 A.
pub(crate) const P_FC_MAX: f64 = V_FC_MAX * 800.0 / 1000.0;
/// MT electrical power, kW: P_mt0 + K_mt (G_fm - G_fm0) (K_mt = 17 500 kJ/kg, G_fm0 =
/// 5.714e-3 kg/s: 80 kW at 28 % of 50 000 kJ/kg) at the physical
/// ends of G_fm, 0 and 6.857e-3 kg/s (-20 and 99.9975 kW): the model's turbine absorbs 20 kW
/// without fuel.
pub(crate) const P_MT_RANGE: [f64; 2] = [-20.0, 100.0];
/// Battery power reference and its effective value, kW (P_bar's physical range).
pub(crate) const P_BAR_MAX: f64 = 40.0;
/// Battery power, kW: the bank's current follows the reference (at most [`P_BAR_MAX`])
/// through a 0.8 s lag while its voltage moves; twice the rating bounds the lag's transients.
pub(crate) const P_BA_MAX: f64 = 2.0 * P_BAR_MAX;
/// Battery bank voltage, V: 100 cells in series, each between its open-circuit voltage when
/// empty (2.65 V) less 1 V of polarization and when full (4.10 V) plus 1 V (|v_cap| <= 1 V,
/// `v_cap`'s physical range, and the series drop at the current's physical range).
pub(crate) const V_BA_RANGE: [f64; 2] = [100.0, 600.0];
/// EC compressor power, kW: eight times the rated 12.6 kW (50 kW of cooling at COP 3.97),
/// for 3600 rpm at the least efficient pressure ratio the model knows (efficiency 0.05, its
/// floor, against 0.57 at the design point).
pub(crate) const P_CP_MAX: f64 = 8.0 * 12.6;
/// Largest water flows, kg/s: G_ab, G_ec and G_stu at their physical maxima.
const G_AB_MAX: f64 = 4.31;
/// See [`G_AB_MAX`].
const G_EC_MAX: f64 = 2.87;
/// See [`G_AB_MAX`].
pub(crate) const G_STU_MAX: f64 = 1.0;
/// Circulated water flow, kg/s: every chiller and the storage at its largest flow.
pub(crate) const G_ALL_MAX: f64 = G_AB_MAX + G_EC_MAX + G_STU_MAX;
/// Pump power, kW: 16.9 kW at [`G_ALL_MAX`] (head 147 m, efficiency 0.70), the most on the
/// pump's curve (at small flows the efficiency floor 0.05 with the 210 m shut-off head gives
/// less than 10 kW); rounded up to 20 kW.
pub(crate) const P_PMP_MAX: f64 = 20.0;
/// AB cooling power, kW: [`G_AB_MAX`] of water (4.18 kJ/(kg K)) across the whole temperature
/// range [`T_MIN`]..[`T_MAX`] (3783 kW), rounded up; the heat flows below alike.
pub(crate) const Q_AB_MAX: f64 = 3800.0;
/// EC cooling power, kW: [`G_EC_MAX`] across twice the temperature range (t_ec = 2 t_ewm -
/// t_rec; 5039 kW).
pub(crate) const Q_EC_MAX: f64 = 5100.0;
/// CS cooling power, kW: [`G_STU_MAX`] across the temperature range (878 kW).
pub(crate) const Q_ST_MAX: f64 = 900.0;
/// Cooling power supplied to the building, kW: [`G_ALL_MAX`] across the temperature range
/// (7180 kW).
pub(crate) const Q_SL_MAX: f64 = 7200.0;
/// EC refrigerant flow, kg/s: the compressor's displacement (4.651e-4 m3/rev at 3600 rpm)
/// filled with R134a vapour at its saturation density at 40 degC (about 50 kg/m3), above any
/// evaporating temperature of a chiller (1.395 kg/s).
pub(crate) const G_R_MAX: f64 = 1.4;
/// FC fuel utilization, 1: above 1 the current draws more hydrogen than is supplied, which
/// this model allows while the current lags a falling fuel flow (at most
/// U_opt T_f / (T_f - T_e) = 1.01 after a step to no fuel from a steady state); twice the
/// supply is no longer a lag.
pub(crate) const U_FC_MAX: f64 = 2.0;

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
    /// A calculated unit quantity (`model::QUANTITIES`): no operating bounds, the physical
    /// range `range`.
    pub const fn quantity(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        range: [f64; 2],
    ) -> Self {
        v(name, unit, description, -INF, INF, None).physical(range[0], range[1])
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::QUANTITIES;
    use crate::units::{chiller, pump, pv, sofc};
    use crate::Plant;

    #[test]
    fn every_quantity_has_a_finite_physical_range_holding_its_nominal_value() {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let q = plant.evaluate(&op.x, &op.u, &op.z, &op.w).q.values();
        for (spec, value) in QUANTITIES.iter().zip(q) {
            assert!(
                spec.physical_min.is_finite() && spec.physical_max.is_finite(),
                "{}",
                spec.name
            );
            assert!(spec.physical_min < spec.physical_max, "{}", spec.name);
            assert!(
                spec.physically_possible(value, 0.0),
                "{} = {value}",
                spec.name
            );
        }
    }

    #[test]
    fn the_quantity_ranges_are_the_units_own_limits_at_the_default_parameters() {
        let p = Plant::default().params;
        // The derivations use the default parameters: a changed default must change them.
        assert_eq!(p.pv.n_sp * p.pv.n_pp, 272.0);
        assert_eq!(p.mt.g_fm0, 80.0 / (0.28 * 50_000.0));
        assert_eq!((p.mt.p_mt0, p.mt.k_mt), (80.0, 17_500.0));
        assert_eq!((p.fc.n0, p.fc.i_lim), (154.0, 800.0));
        assert!((p.ec.v_d - 4.651e-4).abs() < 1e-7);
        assert_eq!(p.st.g_stu_max, G_STU_MAX);
        assert_eq!(
            INPUTS[2].physical_max + INPUTS[4].physical_max,
            G_AB_MAX + G_EC_MAX
        );
        assert_eq!(INPUTS[6].physical_max, P_BAR_MAX);

        // The rounded figures are the derivations', rounded up.
        let heat = |flow: f64| flow * crate::params::C_W * (T_MAX - T_MIN);
        for (derived, declared) in [
            (54.4 * (S_RA_MAX / 1000.0) * 1.5, P_PV_MAX),
            (heat(G_AB_MAX), Q_AB_MAX),
            (2.0 * heat(G_EC_MAX), Q_EC_MAX),
            (heat(G_STU_MAX), Q_ST_MAX),
            (heat(G_ALL_MAX), Q_SL_MAX),
            (p.ec.v_d * INPUTS[3].physical_max / 60.0 * 50.0, G_R_MAX),
        ] {
            assert!(
                derived <= declared && declared < 1.03 * derived,
                "{derived} {declared}"
            );
        }
        // PV: the most the array gives, at the strongest irradiance on the coldest day.
        let corner = pv::array_power(&p.pv, T_AMBIENT_MIN, S_RA_MAX);
        assert!(corner > 54.4 && corner <= P_PV_MAX, "{corner}");
        assert_eq!(pv::array_power(&p.pv, T_AMBIENT_MAX, 0.0), 0.0);
        // MT: the power at the ends of G_fm in steady state (P_mtf = K_mt (G_fm - G_fm0)).
        let p_mt = |g_fm: f64| p.mt.p_mt0 + p.mt.k_mt * (g_fm - p.mt.g_fm0);
        assert!((p_mt(0.0) - P_MT_RANGE[0]).abs() < 1e-9);
        let full = p_mt(INPUTS[1].physical_max);
        assert!(
            full <= P_MT_RANGE[1] && full > P_MT_RANGE[1] - 0.01,
            "{full}"
        );
        // Pump: its largest power over the whole flow range.
        let most = (0..=1000)
            .map(|i| pump::power(&p.pump, G_ALL_MAX * f64::from(i) / 1000.0))
            .fold(0.0, f64::max);
        assert!(most > 16.0 && most <= P_PMP_MAX, "{most}");
        // SOFC: the nominal stack (40 kW) is well within, at most 1.6 V a cell.
        let op = Plant::default().nominal().unwrap();
        let x_fc: [f64; 5] = std::array::from_fn(|i| op.x[i]);
        let (v, pw) = sofc::power(&p.fc, &x_fc, 1);
        assert!(
            v / p.fc.n0 < 1.6 && v < V_FC_MAX && pw < P_FC_MAX,
            "{v} {pw}"
        );
        // EC: the refrigerant flow at 3600 rpm with an evaporating temperature of 40 degC.
        let c = chiller::compressor(&p.ec, 40.0, 45.0, INPUTS[3].physical_max, 1);
        assert!(c.g_r > 0.0 && c.g_r <= G_R_MAX, "{}", c.g_r);
        assert!(c.eta_cp >= 0.05 && c.eta_cp <= 1.0);
    }
}
