//! Checks of the export against the engine's own objective and solve.

use plant_model::variables::INPUTS;
use plant_model::{Plant, NU, NW, NX, NZ};

use super::*;
use crate::dempc::slow::{SlowModel, SlowObjective};
use crate::prediction::{example, power_agent, EconomicData, PowerStage};
use crate::prediction::{PlantSubsystem, PowerObjective};
use mpc::problem::StateBound;
use mpc::problem::{DiscreteDynamics, Objective, Ocp, StageInput};
use mpc::sqp::SqpSettings;
use mpc::Rk4;

/// Fast subsystem 1 of Table 3 (x1..x5, x16, x18; u1, u7), a 5 kW step of the instruction,
/// a soft upper bound on the battery current (inactive: with an active soft bound the engine
/// converges linearly and hits its iteration limit, which `export` refuses).
fn instance_input(n: usize) -> (Ocp<Rk4<PlantSubsystem>, PowerObjective>, StageInput) {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let mut ocp = power_agent(&plant, &op, &example::spec(n)).unwrap();
    ocp.constraints.state_bounds.push(StateBound {
        index: 6,
        min: f64::NEG_INFINITY,
        max: 50.0,
    });
    let sub = ocp.objective.model.clone();
    let p = example::stage_params(&sub, &op, &test_stage(&plant, &op)).unwrap();
    let mut input = StageInput::new(sub.own_states(&op.x), sub.own_inputs(&op.u), vec![p; n + 1]);
    input.bypass_rate[2] = true;
    (ocp, input)
}

#[test]
fn exported_instance_is_consistent_and_round_trips() {
    let (ocp, input) = instance_input(4);
    let inst = export("fast1", "test", 0.0, &ocp, &input, SqpSettings::default()).unwrap();
    assert_eq!(inst.format, FORMAT);
    assert_eq!(inst.stages.len(), 5);
    assert_eq!(inst.costs.len(), 5);
    assert_eq!(inst.guess.u[0], input.u_prev);
    for (a, b) in inst.solution.plan.x[0].iter().zip(&input.x0) {
        assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
    }
    assert!(inst.solution.plan.cost < inst.guess.cost);
    assert_eq!(inst.bypass_rate, vec![false, false, true, false]);
    assert_eq!(inst.soft_bounds[0].lower, vec![None; 4]);
    assert_eq!(inst.soft_bounds[0].upper, vec![Some(50.0); 4]);
    assert!(matches!(inst.model, Model::SubsystemRk4 { ref aux, .. } if aux.is_empty()));
    assert_eq!(inst.model.substeps(), ocp.dynamics.substeps());
    assert!(inst.guess.algebraic.is_empty());
    // The held vectors are the plant's: z as integers, w as given.
    assert_eq!(inst.stages[0].z, vec![1, 1, 1, 1]);
    let json = serde_json::to_string(&inst).unwrap();
    let back: Instance = serde_json::from_str(&json).unwrap();
    assert_eq!(back, inst);
    // The terminal cost of a power agent is empty; stage costs name P_sl and the fuel inputs.
    assert_eq!(inst.costs[4], StageCost::default());
    assert_eq!(inst.costs[0].squares[0].signal.name, "P_sl");
    assert_eq!(inst.costs[0].linear[1].signal.name, "G_ff");
}

/// A document of the first format version (no auxiliary decisions, no second signals, no
/// algebraic states) still reads.
#[test]
fn documents_without_the_new_fields_read() {
    let (ocp, input) = instance_input(4);
    let inst = export("fast1", "old", 0.0, &ocp, &input, SqpSettings::default()).unwrap();
    let mut v = serde_json::to_value(&inst).unwrap();
    v["model"].as_object_mut().unwrap().remove("aux");
    assert!(v["costs"][0]["squares"][0].get("minus").is_none());
    assert!(v["guess"].get("algebraic").is_none());
    let back: Instance = serde_json::from_value(v).unwrap();
    assert_eq!(back, inst);
}

/// The supervisory upper layer on the whole plant at its nominal point: a 5 kW step of the
/// instruction, a C_soc reference above the state, the comfort band 21..23 degC.
fn upper_instance(
    n: usize,
) -> (
    crate::supervisory::upper::UpperOcp,
    StageInput,
    plant_model::OperatingPoint,
) {
    use crate::supervisory::upper::{upper_input, upper_ocp, UpperSettings, UpperStage};
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let settings = UpperSettings {
        horizon: n,
        ..UpperSettings::default()
    };
    let ocp = upper_ocp(&plant, &op, &settings).unwrap();
    let stage = UpperStage {
        z: op.z,
        w: op.w,
        data: economic_data(&plant, &op),
        band: [21.0, 23.0],
    };
    let input = upper_input(
        ocp.dynamics.model(),
        &vec![stage; n + 1],
        &op.x,
        &op.u,
        Some(op.z),
    )
    .unwrap();
    (ocp, input, op)
}

#[test]
fn upper_layer_exports_its_set_point_as_an_auxiliary_decision() {
    // N = 1: longer horizons need more than the engine's iteration budget from the cold
    // guess (its line search takes steps of 1/64 to 1/256 on this problem).
    let (ocp, input, op) = upper_instance(1);
    // The step tolerance is in the problem's typical magnitudes (1e-6 of each variable).
    let settings = SqpSettings {
        max_iter: 400,
        tol_step: 1e-6,
        ..SqpSettings::default()
    };
    let inst = export("upper", "test", 0.0, &ocp, &input, settings).unwrap();
    let Model::SubsystemRk4 {
        ref states,
        ref inputs,
        ref aux,
        ..
    } = inst.model
    else {
        panic!("{:?}", inst.model);
    };
    assert_eq!(states.len(), NX);
    assert_eq!(inputs.len(), NU);
    assert_eq!(aux, &[Y_SP_NAME.to_string()]);
    // Decisions are the 7 inputs and y_sp, bounded by the comfort band.
    assert_eq!(inst.u_min[0].len(), NU + 1);
    assert_eq!((inst.u_min[0][NU], inst.u_max[0][NU]), (21.0, 23.0));
    assert!(inst.rate_limits.iter().all(|r| r.input < NU));
    for u in &inst.solution.plan.u {
        assert!((21.0 - 1e-6..=23.0 + 1e-6).contains(&u[NU]), "{u:?}");
    }
    // J_2 of eq. (5b): a square of t_br minus the set-point decision.
    let comfort = inst.costs[0]
        .squares
        .iter()
        .find(|s| s.minus.is_some())
        .unwrap();
    assert_eq!(comfort.signal.name, "t_br");
    assert_eq!(comfort.minus.as_ref().unwrap().kind, SignalKind::Aux);
    // The storage references reach the terminal cost; the optimum beats the guess.
    assert_eq!(inst.costs[1].squares.len(), 2);
    assert!(inst.solution.plan.cost < inst.guess.cost);
    assert_eq!(inst.stages[0].x, op.x.to_vec());
    let back: Instance = serde_json::from_str(&serde_json::to_string(&inst).unwrap()).unwrap();
    assert_eq!(back, inst);
}

#[test]
fn an_upper_description_without_the_set_point_is_refused() {
    let (ocp, input, _) = upper_instance(2);
    let bad = redescribed(&ocp, |o, k, p| {
        let mut c = o.stage_cost(k, p);
        for s in &mut c.squares {
            s.minus = None; // (t_br - 0)^2 instead of (t_br - y_sp)^2
        }
        c
    });
    let err = export("x", "", 0.0, &bad, &input, SqpSettings::default()).unwrap_err();
    assert!(matches!(err, ExportError::Description { .. }), "{err}");
}

/// The prices and instruction of every test instance: an instruction 5 kW above the power
/// `P_sl` at `op`.
fn test_stage(plant: &Plant, op: &plant_model::OperatingPoint) -> PowerStage {
    example::power_step(plant, op, 1.5).unwrap()
}

/// The economic stage data of the whole-plant instances: [`test_stage`], a C_soc reference
/// above the state at `op`, the day-ahead inputs at `op`.
fn economic_data(plant: &Plant, op: &plant_model::OperatingPoint) -> EconomicData {
    use plant_model::index::x::{C_SOC, C_SOT};
    EconomicData {
        stage: test_stage(plant, op),
        soc_ref: op.x[C_SOC] + 0.05,
        sot_ref: op.x[C_SOT],
        u_day: op.u,
    }
}

/// The slow EMPC over the Table 3 slow states at the nominal point, N = 1, the weights of
/// the DEMPC, a C_soc reference above the state, the comfort band 21..23 degC.
fn slow_instance() -> (Ocp<SlowModel, SlowObjective>, StageInput) {
    use crate::dempc::slow::slow_stage_params;
    use mpc::Constraints;
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let slow = vec![16, 18, 19, 20, 22];
    let mag = plant.typical_magnitudes(&op);
    let model = SlowModel::new(
        plant.clone(),
        slow.clone(),
        std::array::from_fn(|i| mag[i]),
        60.0,
    );
    let range = |i: usize| INPUTS[i].max - INPUTS[i].min;
    let objective = SlowObjective {
        model: model.clone(),
        alpha_1: 1.0,
        alpha_2: 50.0,
        alpha_3: 1.0,
        r_storage: [2000.0, 2000.0],
        r_u: std::array::from_fn(|i| 0.01 / (range(i) * range(i))),
        storage_index: [0, 1],
        t_br_index: 4,
    };
    let mut u_min: Vec<f64> = INPUTS.iter().map(|v| v.min.min(0.0)).collect();
    let mut u_max: Vec<f64> = INPUTS.iter().map(|v| v.max).collect();
    u_min.push(21.0);
    u_max.push(23.0);
    let ocp = Ocp::new(model, objective, 1, Constraints::boxes(u_min, u_max)).unwrap();
    let p = slow_stage_params(&op.x, &op.z, &op.w, &economic_data(&plant, &op).pack());
    let mut u_prev = op.u.to_vec();
    u_prev.push(22.0);
    let x0 = slow.iter().map(|&i| op.x[i]).collect();
    (ocp, StageInput::new(x0, u_prev, vec![p; 2]))
}

#[test]
fn slow_empc_exports_its_steady_state_as_algebraic_states() {
    let (ocp, input) = slow_instance();
    let settings = SqpSettings {
        max_iter: 30,
        hessian: mpc::HessianOptions {
            economic_exact: false,
            ..Default::default()
        },
        ..SqpSettings::default()
    };
    // The description is checked against the engine inside export, converged or not.
    let inst = export_with("slow", "test", 0.0, &ocp, &input, None, settings, false).unwrap();
    let Model::SteadyStateRk4 {
        ref states,
        ref algebraic,
        ref inputs,
        ref aux,
        substeps,
        dt,
    } = inst.model
    else {
        panic!("{:?}", inst.model);
    };
    assert_eq!(states, &[16, 18, 19, 20, 22]);
    assert_eq!(algebraic.len(), NX - 5);
    assert_eq!((inputs.len(), aux.len(), substeps, dt), (NU, 1, 1, 60.0));
    assert!(inst.solution.plan.cost < inst.guess.cost);
    // The algebraic states of the guess solve (11c): the plant's fast derivatives vanish.
    let plant = Plant::default();
    for (traj, what) in [(&inst.guess, "guess"), (&inst.solution.plan, "plan")] {
        assert_eq!(traj.algebraic.len(), 1, "{what}");
        let mut x = [0.0; NX];
        for (&i, &v) in states.iter().zip(&traj.x[0]) {
            x[i] = v;
        }
        for (&i, &v) in algebraic.iter().zip(&traj.algebraic[0]) {
            x[i] = v;
        }
        let u: [f64; NU] = std::array::from_fn(|i| traj.u[0][i]);
        let st = &inst.stages[0];
        let z: [i32; NZ] = std::array::from_fn(|i| st.z[i]);
        let w: [f64; NW] = std::array::from_fn(|i| st.w[i]);
        let dx = plant.derivatives(&x, &u, &z, &w).unwrap();
        let mag = plant.typical_magnitudes(&plant.nominal().unwrap());
        for &i in algebraic {
            assert!(
                dx[i].abs() < 1e-6 * mag[i],
                "{what}: dx{} = {}",
                i + 1,
                dx[i]
            );
        }
    }
    // The terminal cost reads slow states only (no steady state at stage N).
    assert!(inst.costs[1]
        .squares
        .iter()
        .all(|s| s.signal.kind == SignalKind::X));
    let back: Instance = serde_json::from_str(&serde_json::to_string(&inst).unwrap()).unwrap();
    assert_eq!(back, inst);
    // A refused description: comfort on the wrong slow state.
    let bad = redescribed(&ocp, |o, k, p| {
        let mut o = o.clone();
        o.t_br_index = 3;
        o.stage_cost(k, p)
    });
    let err = export_with("x", "", 0.0, &bad, &input, None, settings, false).unwrap_err();
    assert!(matches!(err, ExportError::Description { .. }), "{err}");
}

/// `O` minimized as it is, described with `edit` applied to its stage costs: a description
/// that drifts from the objective it describes.
#[derive(Clone)]
struct Redescribed<O> {
    inner: O,
    edit: fn(&O, usize, &[f64]) -> StageCost,
}
impl<O: Objective> Objective for Redescribed<O> {
    fn n_residuals(&self) -> usize {
        self.inner.n_residuals()
    }
    fn residuals<T: mpc::Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        self.inner.residuals(k, x, u, p, r)
    }
    fn economic<T: mpc::Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
        self.inner.economic(k, x, u, p)
    }
    fn n_terminal_residuals(&self) -> usize {
        self.inner.n_terminal_residuals()
    }
    fn terminal_residuals<T: mpc::Scalar>(&self, x: &[T], p: &[f64], r: &mut [T]) {
        self.inner.terminal_residuals(x, p, r)
    }
    fn terminal_economic<T: mpc::Scalar>(&self, x: &[T], p: &[f64]) -> T {
        self.inner.terminal_economic(x, p)
    }
}
impl<O: DescribeObjective> DescribeObjective for Redescribed<O> {
    fn stage_cost(&self, k: usize, p: &[f64]) -> StageCost {
        (self.edit)(&self.inner, k, p)
    }
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        self.inner.terminal_cost(p)
    }
}

/// `ocp` with its description edited by `edit`.
fn redescribed<D: DiscreteDynamics + Clone, O: DescribeObjective + Clone>(
    ocp: &Ocp<D, O>,
    edit: fn(&O, usize, &[f64]) -> StageCost,
) -> Ocp<D, Redescribed<O>> {
    Ocp::new(
        ocp.dynamics.clone(),
        Redescribed {
            inner: ocp.objective.clone(),
            edit,
        },
        ocp.horizon,
        ocp.constraints.clone(),
    )
    .unwrap()
}

#[test]
fn a_wrong_description_is_refused() {
    let (ocp, input) = instance_input(3);
    let drifted = redescribed(&ocp, |o, k, p| {
        let mut c = o.stage_cost(k, p);
        c.linear.pop(); // forgets the fuel of G_fm
        c
    });
    let err = export("x", "", 0.0, &drifted, &input, SqpSettings::default()).unwrap_err();
    assert!(matches!(err, ExportError::Description { .. }), "{err}");
    let mut bad = input.clone();
    bad.params.pop();
    assert!(matches!(
        export("x", "", 0.0, &ocp, &bad, SqpSettings::default()),
        Err(ExportError::Problem(_))
    ));
}
