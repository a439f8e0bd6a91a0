//! The KPIs of a served session: the paper's indices of eq. (14) from [`crate::kpi`], and
//! BOPTEST's core KPIs where they map onto the IES.
//!
//! | key | meaning here | unit |
//! |---|---|---|
//! | `E_p`, `E_t`, `E_e`, `E_glb`, `delta_c_es` | [`crate::kpi`]: eq. (14a) to (14d), 5 s samples | kW, K, CAD, 1, CAD |
//! | `tdis_tot` | thermal discomfort: the time integral of t_br's distance to the comfort band, E_t x 5 s / 3600 | K h |
//! | `cost_tot` | operating cost: -E_e, the day's net cost of eq. (5c) with the storage correction | CAD (the whole site, not per m2) |
//! | `ener_tot` | energy use: natural gas burnt (u1 + u2) at its lower heating value [`GAS_LHV_MJ_PER_KG`] | kWh (the whole site) |
//! | `time_rat` | computational time ratio: the client's wall time between one `/advance` reply and the next request, over the simulated time of the steps | s/s |
//! | `emis_tot`, `idis_tot`, `pele_tot`, `pgas_tot`, `pdih_tot` | not defined for this test case (no emission factors, no air quality, no peak-demand tariffs) | `null` |

use serde_json::{json, Map, Value};

use crate::kpi::FinalKpis;

/// Lower heating value of the natural gas, MJ/kg: the value the plant's nominal micro-turbine
/// fuel flow is derived with (plant-model `units/mtab.rs`, eta_mt = 0.28 at LHV 50 MJ/kg).
pub const GAS_LHV_MJ_PER_KG: f64 = 50.0;

/// Sums a session keeps beside the paper's indices.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CoreSums {
    /// Natural gas burnt, kg.
    pub gas_kg: f64,
    /// Client wall time between replies and the next `/advance`, s.
    pub client_wall_s: f64,
    /// Simulated time of the steps those gaps preceded, s.
    pub client_sim_s: f64,
}

/// The `/kpi` payload.
pub fn payload(paper: &FinalKpis, sample_s: f64, core: &CoreSums) -> Map<String, Value> {
    let time_rat = (core.client_sim_s > 0.0).then(|| core.client_wall_s / core.client_sim_s);
    let v = json!({
        "E_p": paper.e_p,
        "E_t": paper.e_t,
        "E_e": paper.e_e,
        "E_glb": paper.e_glb,
        "delta_c_es": paper.delta_c_es,
        "tdis_tot": paper.e_t * sample_s / 3600.0,
        "cost_tot": -paper.e_e,
        "ener_tot": core.gas_kg * GAS_LHV_MJ_PER_KG / 3.6,
        "time_rat": time_rat,
        "emis_tot": null,
        "idis_tot": null,
        "pele_tot": null,
        "pgas_tot": null,
        "pdih_tot": null,
    });
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_core_kpis_follow_from_the_paper_s_and_the_sums() {
        let paper = FinalKpis {
            e_p: 100.0,
            e_t: 720.0,
            e_e: 12.5,
            e_glb: 0.0,
            delta_c_es: 1.0,
            e_e_linear_fine: 12.0,
        };
        let core = CoreSums {
            gas_kg: 3.6,
            client_wall_s: 2.0,
            client_sim_s: 100.0,
        };
        let p = payload(&paper, 5.0, &core);
        // 720 samples of 1 K for 5 s each: 1 K h.
        assert_eq!(p["tdis_tot"], json!(1.0));
        assert_eq!(p["cost_tot"], json!(-12.5));
        // 3.6 kg x 50 MJ/kg = 180 MJ = 50 kWh.
        assert!((p["ener_tot"].as_f64().unwrap() - 50.0).abs() < 1e-12);
        assert_eq!(p["time_rat"], json!(0.02));
        assert!(p["emis_tot"].is_null());
        let none = payload(&paper, 5.0, &CoreSums::default());
        assert!(none["time_rat"].is_null());
    }
}
