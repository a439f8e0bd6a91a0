//! The plant's variables by name: 0-based indices into the state, input, integer-input,
//! disturbance and output vectors, in the order of the variable table
//! ([`crate::variables`], the paper's vector order of section 2.2). Code that needs a
//! particular variable names it here instead of writing its position; the paper's 1-based
//! symbol of `x::C_SOC` is x17.

/// States `x` (paper's x1..x23).
pub mod x {
    /// `I_f`, inside current in the fuel cell (x1).
    pub const I_F: usize = 0;
    /// `G_H2`, molar flow of hydrogen in the fuel cell (x2).
    pub const G_H2: usize = 1;
    /// `p_O2` (x3).
    pub const P_O2: usize = 2;
    /// `p_H2O` (x4).
    pub const P_H2O: usize = 3;
    /// `p_H2` (x5).
    pub const P_H2: usize = 4;
    /// `P_mtf`, the microturbine's power increment from its fuel flow (x6).
    pub const P_MTF: usize = 5;
    /// `t_abf` (x7).
    pub const T_ABF: usize = 6;
    /// `t_abw` (x8).
    pub const T_ABW: usize = 7;
    /// `t_abt` (x9).
    pub const T_ABT: usize = 8;
    /// `t_c` (x10).
    pub const T_C: usize = 9;
    /// `t_cs` (x11).
    pub const T_CS: usize = 10;
    /// `t_cwm` (x12).
    pub const T_CWM: usize = 11;
    /// `t_e` (x13).
    pub const T_E: usize = 12;
    /// `t_es` (x14).
    pub const T_ES: usize = 13;
    /// `t_ewm` (x15).
    pub const T_EWM: usize = 14;
    /// `v_cap`, the battery's RC capacitor voltage (x16).
    pub const V_CAP: usize = 15;
    /// `C_soc`, the battery's state of charge (x17).
    pub const C_SOC: usize = 16;
    /// `I_ba`, the battery's through current (x18, positive discharging).
    pub const I_BA: usize = 17;
    /// `C_sot`, the cold storage's capacity state: the fraction of water in the cold tank (x19).
    pub const C_SOT: usize = 18;
    /// `C_stc`, the heat content of the cold tank's water (x20).
    pub const C_STC: usize = 19;
    /// `C_sth`, the heat content of the hot tank's water (x21).
    pub const C_STH: usize = 20;
    /// `t_re`, the fan coil unit's return water temperature (x22).
    pub const T_RE: usize = 21;
    /// `t_br`, the building temperature (x23).
    pub const T_BR: usize = 22;
}

/// Continuous inputs `u` (paper's u1..u7).
pub mod u {
    /// `G_ff`, natural gas fed to the fuel cell (u1).
    pub const G_FF: usize = 0;
    /// `G_fm`, natural gas fed to the microturbine (u2).
    pub const G_FM: usize = 1;
    /// `G_ab`, chilled water flow of the absorption chiller (u3).
    pub const G_AB: usize = 2;
    /// `N_ec`, compressor speed of the electric chiller (u4).
    pub const N_EC: usize = 3;
    /// `G_ec`, chilled water flow of the electric chiller (u5).
    pub const G_EC: usize = 4;
    /// `G_stu`, water flow of the cold storage (u6, absolute value).
    pub const G_STU: usize = 5;
    /// `P_bar`, the battery's power reference (u7, positive discharges).
    pub const P_BAR: usize = 6;
}

/// Integer inputs (modes) `z`.
pub mod z {
    /// `z_fc`: fuel cell on.
    pub const Z_FC: usize = 0;
    /// `z_ma`: microturbine and absorption chiller on.
    pub const Z_MA: usize = 1;
    /// `z_ec`: electric chiller on.
    pub const Z_EC: usize = 2;
    /// `z_st`: cold storage discharging (1) or charging (0).
    pub const Z_ST: usize = 3;
}

/// Disturbances `w`.
pub mod w {
    /// `t_a`, the ambient temperature.
    pub const T_A: usize = 0;
    /// `S_ra`, the solar radiation.
    pub const S_RA: usize = 1;
    /// `P_d`, the electric loads of the microgrid.
    pub const P_D: usize = 2;
    /// `Q_o`, the other cooling loads.
    pub const Q_O: usize = 3;
}

/// Outputs `y`.
pub mod y {
    /// `P_sl`, the electricity delivered to the utility grid.
    pub const P_SL: usize = 0;
    /// `t_br`, the building temperature.
    pub const T_BR: usize = 1;
}

#[cfg(test)]
mod tests {
    use crate::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, OUTPUTS, STATES};

    #[test]
    fn names_match_the_variable_table() {
        let states = [
            (super::x::I_F, "I_f"),
            (super::x::G_H2, "G_H2"),
            (super::x::P_O2, "p_O2"),
            (super::x::P_H2O, "p_H2O"),
            (super::x::P_H2, "p_H2"),
            (super::x::P_MTF, "P_mtf"),
            (super::x::T_ABF, "t_abf"),
            (super::x::T_ABW, "t_abw"),
            (super::x::T_ABT, "t_abt"),
            (super::x::T_C, "t_c"),
            (super::x::T_CS, "t_cs"),
            (super::x::T_CWM, "t_cwm"),
            (super::x::T_E, "t_e"),
            (super::x::T_ES, "t_es"),
            (super::x::T_EWM, "t_ewm"),
            (super::x::V_CAP, "v_cap"),
            (super::x::C_SOC, "C_soc"),
            (super::x::I_BA, "I_ba"),
            (super::x::C_SOT, "C_sot"),
            (super::x::C_STC, "C_stc"),
            (super::x::C_STH, "C_sth"),
            (super::x::T_RE, "t_re"),
            (super::x::T_BR, "t_br"),
        ];
        assert_eq!(states.len(), STATES.len());
        for (i, name) in states {
            assert_eq!(STATES[i].name, name);
        }
        let inputs = [
            (super::u::G_FF, "G_ff"),
            (super::u::G_FM, "G_fm"),
            (super::u::G_AB, "G_ab"),
            (super::u::N_EC, "N_ec"),
            (super::u::G_EC, "G_ec"),
            (super::u::G_STU, "G_stu"),
            (super::u::P_BAR, "P_bar"),
        ];
        assert_eq!(inputs.len(), INPUTS.len());
        for (i, name) in inputs {
            assert_eq!(INPUTS[i].name, name);
        }
        let modes = [
            (super::z::Z_FC, "z_fc"),
            (super::z::Z_MA, "z_ma"),
            (super::z::Z_EC, "z_ec"),
            (super::z::Z_ST, "z_st"),
        ];
        for (i, name) in modes {
            assert_eq!(INTEGER_INPUTS[i].name, name);
        }
        let disturbances = [
            (super::w::T_A, "t_a"),
            (super::w::S_RA, "S_ra"),
            (super::w::P_D, "P_d"),
            (super::w::Q_O, "Q_o"),
        ];
        for (i, name) in disturbances {
            assert_eq!(DISTURBANCES[i].name, name);
        }
        for (i, name) in [(super::y::P_SL, "P_sl"), (super::y::T_BR, "t_br")] {
            assert_eq!(OUTPUTS[i].name, name);
        }
    }
}
