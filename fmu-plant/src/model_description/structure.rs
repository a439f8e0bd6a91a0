//! The `ModelStructure` dependencies, sampled from the model itself (see the parent module).

use std::collections::BTreeSet;

use num_dual::Dual64;
use plant_model::{OperatingPoint, Params, Plant, NQ, NU, NW, NX, NY, NZ};

use crate::variables::{FmuVariable, Role, PARAMETERS};

/// Dependency sets of every unknown, as 0-based positions of knowns in the table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Structure {
    /// For dx\[i\]: positions of the states and inputs it depends on.
    pub derivatives: Vec<BTreeSet<usize>>,
    /// For y1 = P_sl.
    pub p_sl: BTreeSet<usize>,
    /// For each unit quantity.
    pub quantities: Vec<BTreeSet<usize>>,
    /// Extra dependencies on parameters for the initial unknowns: dx\[i\] ...
    pub derivative_params: Vec<BTreeSet<usize>>,
    /// ... P_sl ...
    pub p_sl_params: BTreeSet<usize>,
    /// ... and the quantities.
    pub quantity_params: Vec<BTreeSet<usize>>,
}

/// The three points at which the dependency structure is sampled.
#[must_use]
pub fn sample_points(op: &OperatingPoint) -> Vec<OperatingPoint> {
    let mut points = vec![op.clone()];
    for z_st in [1, 0] {
        let mut p = op.clone();
        // MT/AB increments, battery RC voltage and current off zero.
        for i in 5..9 {
            p.x[i] = 0.5;
        }
        p.x[15] = 0.01;
        p.x[17] = 20.0;
        // Storage flowing (G_stu), battery power reference nonzero.
        p.u[5] = 0.5;
        p.u[6] = 10.0;
        p.z[3] = z_st;
        points.push(p);
    }
    points
}

/// All values an unknown can take: dx, y, quantities, flattened.
fn flat(plant: &Plant, p: &OperatingPoint) -> Vec<f64> {
    let ev = plant.evaluate(&p.x, &p.u, &p.z, &p.w);
    ev.dx
        .iter()
        .chain(&ev.y)
        .chain(&ev.q.values())
        .copied()
        .collect()
}

/// Computes the dependency structure of `plant` (see the module docs).
#[must_use]
pub fn structure(plant: &Plant, op: &OperatingPoint, table: &[FmuVariable]) -> Structure {
    let n_out = NX + NY + NQ;
    let mut deps: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n_out];
    let mut param_deps: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n_out];
    let pos = |role: Role| table.iter().position(|v| v.role == role);
    let points = sample_points(op);
    for p in &points {
        // Differentiable knowns: one Dual64 evaluation per known.
        for j in 0..NX + NU + NW {
            let mut x: [Dual64; NX] = std::array::from_fn(|i| Dual64::from_re(p.x[i]));
            let mut u: [Dual64; NU] = std::array::from_fn(|i| Dual64::from_re(p.u[i]));
            let mut w: [Dual64; NW] = std::array::from_fn(|i| Dual64::from_re(p.w[i]));
            let role = if j < NX {
                x[j].eps = 1.0;
                Role::State(j)
            } else if j < NX + NU {
                u[j - NX].eps = 1.0;
                Role::Input(j - NX)
            } else {
                w[j - NX - NU].eps = 1.0;
                Role::Disturbance(j - NX - NU)
            };
            let ev = plant.evaluate(&x, &u, &p.z, &w);
            let partials = ev
                .dx
                .iter()
                .chain(&ev.y)
                .chain(&ev.q.values())
                .map(|d| d.eps)
                .collect::<Vec<_>>();
            if let Some(k) = pos(role) {
                for (o, d) in partials.iter().enumerate() {
                    if *d != 0.0 {
                        deps[o].insert(k);
                    }
                }
            }
        }
        // Integer inputs: flip each z.
        let base = flat(plant, p);
        for i in 0..NZ {
            let mut q = p.clone();
            q.z[i] = 1 - q.z[i];
            let flipped = flat(plant, &q);
            if let Some(k) = pos(Role::IntegerInput(i)) {
                for (o, (a, b)) in base.iter().zip(&flipped).enumerate() {
                    if a.to_bits() != b.to_bits() {
                        deps[o].insert(k);
                    }
                }
            }
        }
        // Parameters: scale each by 1.001.
        for (i, spec) in PARAMETERS.iter().enumerate() {
            let mut params: Params = plant.params.clone();
            (spec.set)(&mut params, (spec.get)(&plant.params) * 1.001);
            let perturbed = flat(&Plant::new(params), p);
            if let Some(k) = pos(Role::Parameter(i)) {
                for (o, (a, b)) in base.iter().zip(&perturbed).enumerate() {
                    if a.to_bits() != b.to_bits() {
                        param_deps[o].insert(k);
                    }
                }
            }
        }
    }
    Structure {
        derivatives: deps[..NX].to_vec(),
        p_sl: deps[NX].clone(),
        quantities: deps[NX + NY..].to_vec(),
        derivative_params: param_deps[..NX].to_vec(),
        p_sl_params: param_deps[NX].clone(),
        quantity_params: param_deps[NX + NY..].to_vec(),
    }
}
