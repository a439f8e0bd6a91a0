//! Performance indices of the paper's eq. (14), accumulated over a closed-loop run.
//!
//! Sampling and units (stated in every report):
//! - `E_p = sum_k |y1(k) - (1 + xi(k)) y_e^b(k)|`, kW, one term per control sample
//!   (the fast sample, 5 s: 17,280 terms in 24 h). This is `sum_k J_1(k)^(1/2)`, eq. (5a).
//! - `E_t = sum_k dist(y2(k), [y_sp,t^min(k), y_sp,t^max(k)])`, K, per control sample.
//! - `E_e = sum_k -J_3(k) dt + Delta C_es`, CAD (eq. 14c): the profit of eq. (5c) integrated
//!   over time, with prices in CAD/MWh turned into CAD by the sample's energy (kW x dt / 3.6e6
//!   MWh) and the fuel cost p_f (CAD/kg) times the fuel burnt (kg/s x dt), plus the end-of-day
//!   value of the energy left in the storages. The fine is eq. (5c)'s as written, squared:
//!   `p_pn ||y1 - (1 + xi) y_e^b||^2 dt`, p_pn read per kW of deviation squared (CAD/MWh per
//!   kW), as the controllers' objectives price it (`p_pn / 1000 (y1 - P)^2` CAD/h).
//! - `E_e_linear_fine`: the same profit with the fine on the energy not delivered as
//!   instructed, `p_pn |y1 - (1 + xi) y_e^b| dt` (an amount of money in CAD; reported beside
//!   E_e, never inside E_glb).
//! - `E_glb = beta_1 E_p + beta_2 E_t - beta_3 E_e` with the paper's normalization factors
//!   beta = (0.05, 3.5, 10).

use serde::{Deserialize, Serialize};

/// Seconds per hour over kW per MW: kW x s x this = MWh.
const MWH_PER_KW_S: f64 = 1.0 / 3.6e6;

/// The paper's normalization factors of E_glb (section 5.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Normalization {
    /// Weight of E_p.
    pub beta_1: f64,
    /// Weight of E_t.
    pub beta_2: f64,
    /// Weight of E_e.
    pub beta_3: f64,
}

impl Default for Normalization {
    fn default() -> Self {
        Self {
            beta_1: 0.05,
            beta_2: 3.5,
            beta_3: 10.0,
        }
    }
}

impl Normalization {
    /// E_glb = beta_1 E_p + beta_2 E_t - beta_3 E_e (paper eq. 14d).
    pub fn e_glb(&self, e_p: f64, e_t: f64, e_e: f64) -> f64 {
        self.beta_1 * e_p + self.beta_2 * e_t - self.beta_3 * e_e
    }
}

/// What the indices need from one control sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Length of the sample, s.
    pub dt_s: f64,
    /// Power delivered to the grid y1 = P_sl, kW.
    pub p_sl_kw: f64,
    /// Building temperature y2 = t_br, degC.
    pub t_br_degc: f64,
    /// Real-time regulation factor xi.
    pub xi: f64,
    /// Planned baseline y_e^b, kW.
    pub baseline_kw: f64,
    /// Comfort band [y_sp,t^min, y_sp,t^max], degC.
    pub comfort_degc: (f64, f64),
    /// Microgrid load w3 = P_d, kW.
    pub p_d_kw: f64,
    /// Natural gas burnt u1 + u2, kg/s.
    pub fuel_kg_s: f64,
    /// Microgrid price p_mg, CAD/MWh.
    pub p_mg: f64,
    /// Wholesale price p_se, CAD/MWh.
    pub p_se: f64,
    /// Compensation for grid response p_cm, CAD/MWh.
    pub p_cm: f64,
    /// Fine for failing the instruction p_pn, CAD/MWh.
    pub p_pn: f64,
    /// Natural gas price p_f, CAD/kg.
    pub p_f: f64,
}

impl Sample {
    /// The instruction (1 + xi) y_e^b, kW.
    pub fn instruction_kw(&self) -> f64 {
        (1.0 + self.xi) * self.baseline_kw
    }

    /// |y1 - (1 + xi) y_e^b|, kW.
    pub fn power_deviation_kw(&self) -> f64 {
        (self.p_sl_kw - self.instruction_kw()).abs()
    }

    /// Distance of y2 to the comfort band, K (zero inside).
    pub fn comfort_violation_k(&self) -> f64 {
        let (lo, hi) = self.comfort_degc;
        (lo - self.t_br_degc).max(self.t_br_degc - hi).max(0.0)
    }

    fn energy_mwh(&self, kw: f64) -> f64 {
        kw * self.dt_s * MWH_PER_KW_S
    }

    /// Profit over the sample before the fine, CAD: the first four terms of -J_3 (eq. 5c).
    fn gross_profit_cad(&self) -> f64 {
        self.p_mg * self.energy_mwh(self.p_d_kw)
            + self.p_se * self.energy_mwh(self.p_sl_kw)
            + self.p_cm * self.energy_mwh(self.xi.abs() * self.baseline_kw)
            - self.p_f * self.fuel_kg_s * self.dt_s
    }

    /// Profit over the sample, -J_3 dt (eq. 5c with its squared fine), CAD.
    pub fn profit_cad(&self) -> f64 {
        let d = self.power_deviation_kw();
        self.gross_profit_cad() - self.p_pn * self.energy_mwh(d * d)
    }

    /// Profit over the sample with the fine on the undelivered energy instead, CAD.
    pub fn profit_linear_fine_cad(&self) -> f64 {
        self.gross_profit_cad() - self.p_pn * self.energy_mwh(self.power_deviation_kw())
    }
}

/// Running sums of the indices.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Kpis {
    /// E_p, kW summed over control samples.
    #[serde(rename = "E_p")]
    pub e_p: f64,
    /// E_t, K summed over control samples.
    #[serde(rename = "E_t")]
    pub e_t: f64,
    /// Profit so far (eq. 5c), CAD, without the end-of-day storage correction.
    pub profit_cad: f64,
    /// Profit so far with the linear fine, CAD, without the storage correction.
    pub profit_linear_fine_cad: f64,
    /// Number of samples added.
    pub samples: u64,
}

impl Kpis {
    /// Adds one control sample.
    pub fn add(&mut self, s: &Sample) {
        self.e_p += s.power_deviation_kw();
        self.e_t += s.comfort_violation_k();
        self.profit_cad += s.profit_cad();
        self.profit_linear_fine_cad += s.profit_linear_fine_cad();
        self.samples += 1;
    }

    /// The final indices with the end-of-day storage correction `delta_c_es` (CAD).
    pub fn finish(&self, delta_c_es: f64, norm: &Normalization) -> FinalKpis {
        let e_e = self.profit_cad + delta_c_es;
        FinalKpis {
            e_p: self.e_p,
            e_t: self.e_t,
            e_e,
            e_glb: norm.e_glb(self.e_p, self.e_t, e_e),
            delta_c_es,
            e_e_linear_fine: self.profit_linear_fine_cad + delta_c_es,
        }
    }
}

/// The indices of eq. (14) at the end of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FinalKpis {
    /// E_p, kW summed over control samples.
    #[serde(rename = "E_p")]
    pub e_p: f64,
    /// E_t, K summed over control samples.
    #[serde(rename = "E_t")]
    pub e_t: f64,
    /// E_e, CAD.
    #[serde(rename = "E_e")]
    pub e_e: f64,
    /// E_glb.
    #[serde(rename = "E_glb")]
    pub e_glb: f64,
    /// The end-of-day storage correction inside E_e, CAD.
    pub delta_c_es: f64,
    /// E_e with the fine on the undelivered energy (linear), CAD: an extra column, not in
    /// E_glb.
    #[serde(rename = "E_e_linear_fine")]
    pub e_e_linear_fine: f64,
}

/// Share of a reference run's E_glb, percent (the paper's Tables 5 and 6 give each problem as
/// a percentage of P4).
pub fn percent_of(e_glb: f64, reference: f64) -> f64 {
    100.0 * e_glb / reference
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's Tables 5 and 6 satisfy E_glb = 0.05 E_p + 3.5 E_t - 10 E_e (to the rounding
    /// of the printed E_e), and their percentages are shares of P4.
    #[test]
    fn paper_tables_satisfy_the_identity() {
        let norm = Normalization::default();
        // (E_p, E_t, E_e, E_glb, percent), as the study's tables print them.
        let table_5 = crate::tables::paper_table(1).unwrap();
        let table_6 = crate::tables::paper_table(2).unwrap();
        // Every value is printed to one decimal (or fewer): the identity holds within the
        // rounding of its terms, half a unit of the last digit each, times its weight.
        let rounding = 0.05 * (norm.beta_1 + norm.beta_2 + norm.beta_3 + 1.0);
        for table in [table_5, table_6] {
            let p4 = table[3].3;
            for (e_p, e_t, e_e, e_glb, pct) in table {
                let residual = (norm.e_glb(e_p, e_t, e_e) - e_glb).abs();
                assert!(
                    residual <= rounding + 1e-9,
                    "E_glb {e_glb}: residual {residual}"
                );
                assert!((percent_of(e_glb, p4) - pct).abs() <= 0.05 + 1e-9);
            }
        }
    }

    fn sample() -> Sample {
        Sample {
            dt_s: 5.0,
            p_sl_kw: 90.0,
            t_br_degc: 26.5,
            xi: 0.1,
            baseline_kw: 80.0,
            comfort_degc: (22.0, 26.0),
            p_d_kw: 57.5,
            fuel_kg_s: 7.2e-3,
            p_mg: 80.0,
            p_se: 20.0,
            p_cm: 30.0,
            p_pn: 30.0,
            p_f: 0.2,
        }
    }

    #[test]
    fn one_sample_by_hand() {
        let s = sample();
        assert!((s.instruction_kw() - 88.0).abs() < 1e-12);
        assert!((s.power_deviation_kw() - 2.0).abs() < 1e-12);
        assert!((s.comfort_violation_k() - 0.5).abs() < 1e-12);
        let mwh = 5.0 / 3.6e6;
        let gross = 80.0 * 57.5 * mwh + 20.0 * 90.0 * mwh + 30.0 * 8.0 * mwh - 0.2 * 7.2e-3 * 5.0;
        // Eq. (5c): the fine on the squared deviation (2 kW -> 4 kW^2).
        assert!((s.profit_cad() - (gross - 30.0 * 4.0 * mwh)).abs() < 1e-15);
        assert!((s.profit_linear_fine_cad() - (gross - 30.0 * 2.0 * mwh)).abs() < 1e-15);
        // A deviation below 1 kW is fined less when squared, above 1 kW more.
        let small = Sample { p_sl_kw: 88.5, ..s };
        assert!(small.profit_cad() > small.profit_linear_fine_cad());
        assert!(s.profit_cad() < s.profit_linear_fine_cad());
        let below = Sample {
            t_br_degc: 21.0,
            ..s
        };
        assert!((below.comfort_violation_k() - 1.0).abs() < 1e-12);
        let inside = Sample {
            t_br_degc: 24.0,
            ..s
        };
        assert_eq!(inside.comfort_violation_k(), 0.0);
    }

    #[test]
    fn sums_over_a_day_and_the_storage_correction() {
        let mut k = Kpis::default();
        let s = sample();
        for _ in 0..17_280 {
            k.add(&s);
        }
        assert_eq!(k.samples, 17_280);
        assert!((k.e_p - 2.0 * 17_280.0).abs() < 1e-6);
        assert!((k.e_t - 0.5 * 17_280.0).abs() < 1e-6);
        let f = k.finish(-3.0, &Normalization::default());
        assert!((f.e_e - (17_280.0 * s.profit_cad() - 3.0)).abs() < 1e-9);
        assert!((f.e_e_linear_fine - (17_280.0 * s.profit_linear_fine_cad() - 3.0)).abs() < 1e-9);
        assert!((f.e_glb - (0.05 * f.e_p + 3.5 * f.e_t - 10.0 * f.e_e)).abs() < 1e-9);
    }
}
