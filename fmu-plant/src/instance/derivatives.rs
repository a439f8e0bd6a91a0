//! `fmi2GetDirectionalDerivative`: one forward-mode AD evaluation of the plant model.

use num_dual::Dual64;
use plant_model::{NU, NW, NX};

use super::PlantInstance;
use crate::types::Status;
use crate::variables::{name_of, role_of, Role};

impl PlantInstance {
    /// `fmi2GetDirectionalDerivative`: the exact directional derivative by one forward-mode AD
    /// evaluation of the model (`Dual64`). Knowns: states, continuous inputs, disturbances;
    /// unknowns: derivatives, states, P_sl and the unit quantities.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        const F: &str = "fmi2GetDirectionalDerivative";
        let c = &self.core;
        let mut x: [Dual64; NX] = std::array::from_fn(|i| Dual64::from_re(c.x[i]));
        let mut u: [Dual64; NU] = std::array::from_fn(|i| Dual64::from_re(c.u[i]));
        let mut w: [Dual64; NW] = std::array::from_fn(|i| Dual64::from_re(c.w[i]));
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            if !dv.is_finite() {
                return self.error(&format!(
                    "{F}: seed {dv} for value reference {vr} is not finite"
                ));
            }
            match role_of(vr) {
                Some(Role::State(i)) => x[i].eps += dv,
                Some(Role::Input(i)) => u[i].eps += dv,
                Some(Role::Disturbance(i)) => w[i].eps += dv,
                Some(role) => {
                    return self.error(&format!(
                        "{F}: {} (vr {vr}) cannot be a known (only states, inputs and disturbances can)",
                        name_of(role)
                    ))
                }
                None => return self.error(&format!("{F}: unknown value reference {vr}")),
            }
        }
        let ev = c.plant.evaluate(&x, &u, &c.z, &w);
        let q = ev.q.values();
        for (&vr, out) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            let d = match role_of(vr) {
                Some(Role::Derivative(i)) => ev.dx[i].eps,
                Some(Role::State(i)) => x[i].eps,
                Some(Role::Output(i)) => ev.y[i].eps,
                Some(Role::Quantity(i)) => q[i].eps,
                Some(role) => {
                    return self.error(&format!(
                        "{F}: {} (vr {vr}) cannot be an unknown (only derivatives and outputs can)",
                        name_of(role)
                    ))
                }
                None => return self.error(&format!("{F}: unknown value reference {vr}")),
            };
            if !d.is_finite() {
                return self.error(&format!(
                    "{F}: the derivative of {} is not finite at t = {} s",
                    name_of(role_of(vr).unwrap_or(Role::Output(0))),
                    c.time
                ));
            }
            *out = d;
        }
        Status::Ok
    }
}
