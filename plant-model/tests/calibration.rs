//! The plant against the paper's Table 1 and Table 2 and the spec's off-design figures.

#![allow(clippy::needless_range_loop)] // index loops over several parallel arrays read best
use plant_model::variables::{state_index, STATES};
use plant_model::{analysis, Plant, NU, NX};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

/// Paper Table 1 (and the baseline P_sl = 80 kW of section 5), reproduced within 0.1 %.
#[test]
fn nominal_point_reproduces_table_1() {
    let plant = Plant::default();
    let op = plant.nominal().expect("nominal equilibrium");
    let ev = plant.evaluate_checked(&op.x, &op.u, &op.z, &op.w).unwrap();
    let q = ev.q;
    let table_1 = [
        ("P_pv", q.p_pv, 44.0),
        ("P_fc", q.p_fc, 40.0),
        ("P_mt", q.p_mt, 80.0),
        ("P_cp", q.p_cp, 12.6),
        ("P_pmp", q.p_pmp, 13.9),
        ("Q_ab", q.q_ab, 75.0),
        ("Q_ec", q.q_ec, 50.0),
        ("Q_sl", q.q_sl, 125.0),
        ("t_ab", q.t_ab, 7.0),
        ("t_ec", q.t_ec, 7.0),
        ("t_sl", q.t_sl, 7.0),
        ("t_cp", q.t_cp, 7.0),
        ("t_re", op.x[21], 12.0),
        ("t_hp", q.t_hp, 12.0),
        ("P_sl", ev.y[0], 80.0),
    ];
    for (name, got, want) in table_1 {
        assert!(rel(got, want) < 1e-3, "{name}: {got} vs Table 1 {want}");
    }
    assert!(q.p_ba.abs() < 1e-9 && q.q_st.abs() < 1e-9);
    // It is an equilibrium: every derivative vanishes (relative to the state's magnitude).
    for (i, d) in ev.dx.iter().enumerate() {
        assert!(d.abs() / op.x[i].abs().max(1.0) < 1e-12, "f{} = {d}", i + 1);
    }
}

/// Newton finds the same equilibrium from a start far from it, and the answer is not the
/// start: perturbing the start by 20 % changes nothing.
#[test]
fn equilibrium_is_independent_of_the_start() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let mut start = op.x;
    for (i, v) in start.iter_mut().enumerate() {
        if ![16, 18, 19, 20].contains(&i) {
            *v = *v * 1.2 + 0.5;
        }
    }
    let again = plant.equilibrium(start, op.u, op.z, op.w).unwrap();
    for i in 0..NX {
        assert!(
            (again.x[i] - op.x[i]).abs() <= 1e-8 * op.x[i].abs().max(1.0),
            "{}: {} vs {}",
            STATES[i].name,
            again.x[i],
            op.x[i]
        );
    }
}

/// Paper Table 2: diagonal time constants within 1 % for the 19 non-integrating states and the
/// characteristic times of the integrating states within 1 %. The eigen/participation values
/// are the spec's column (b).
#[test]
fn time_constants_reproduce_table_2() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let a = plant.jacobians(&op).a;
    let diagonal = analysis::diagonal_time_constants(&a);
    let eigen = analysis::eigen_time_constants(&a);
    let characteristic = plant.characteristic_times();
    let table_2 = [
        0.8, 5.0, 2.9, 78.0, 26.0, 20.0, 130.0, 80.0, 70.0, 1.2, 1.5, 23.3, 1.2, 1.5, 19.6, 6.2,
        14865.0, 0.8, 18000.0, 18000.0, 18000.0, 20.0, 12652.0,
    ];
    // Spec section 5, column (b): dominant eigenmode by participation.
    let eigen_spec = [
        0.8, 5.0, 2.91, 78.3, 26.1, 20.0, 130.0, 80.0, 198.8, 0.756, 4.84, 53.2, 0.784, 4.17, 48.7,
        6.2, 0.0, 0.8, 0.0, 0.0, 0.0, 14.75, 9671.0,
    ];
    for i in 0..NX {
        let name = STATES[i].name;
        if [16, 18, 19, 20].contains(&i) {
            assert_eq!(diagonal[i], None, "{name} is an integrator");
            assert_eq!(eigen[i], None, "{name} owns a zero eigenvalue");
            let t = characteristic[i].expect("characteristic time");
            assert!(rel(t, table_2[i]) < 0.01, "{name}: {t} vs {}", table_2[i]);
        } else {
            let t = diagonal[i].expect("stable diagonal");
            assert!(rel(t, table_2[i]) < 0.01, "{name}: {t} vs {}", table_2[i]);
            let e = eigen[i].expect("stable dominant mode");
            assert!(
                rel(e, eigen_spec[i]) < 0.01,
                "{name}: eigen {e} vs {}",
                eigen_spec[i]
            );
            assert!(characteristic[i].is_none());
        }
    }
}

/// The exact Jacobians agree with central finite differences (relative 1e-6 on entries above
/// 1e-8 of the row's largest), at the nominal point and at an off-design point where the
/// storage and battery are active.
#[test]
fn ad_jacobians_match_central_differences() {
    let plant = Plant::default();
    let nominal = plant.nominal().unwrap();
    let mut active = nominal.clone();
    active.u[5] = 0.6; // G_stu
    active.u[6] = -15.0; // P_bar
    active.x[17] = 30.0; // I_ba
    active.x[15] = 0.02; // v_cap
    active.u[3] = 3100.0;
    active.z[3] = 0;
    for op in [nominal, active] {
        let j = plant.jacobians(&op);
        let f = |x: &[f64; NX], u: &[f64; NU], w: &[f64; 4]| {
            let ev = plant.evaluate(x, u, &op.z, w);
            let mut v = ev.dx.to_vec();
            v.extend(ev.y);
            v
        };
        let typical = plant.typical_magnitudes(&op);
        let n_in = NX + NU + 4;
        let mut fd = vec![vec![0.0; n_in]; NX + 2];
        for col in 0..n_in {
            let h = 1e-6 * typical[col];
            let (mut xp, mut up, mut wp) = (op.x, op.u, op.w);
            let (mut xm, mut um, mut wm) = (op.x, op.u, op.w);
            if col < NX {
                xp[col] += h;
                xm[col] -= h;
            } else if col < NX + NU {
                up[col - NX] += h;
                um[col - NX] -= h;
            } else {
                wp[col - NX - NU] += h;
                wm[col - NX - NU] -= h;
            }
            let (fp, fm) = (f(&xp, &up, &wp), f(&xm, &um, &wm));
            for row in 0..NX + 2 {
                fd[row][col] = (fp[row] - fm[row]) / (2.0 * h);
            }
        }
        for row in 0..NX + 2 {
            let exact: Vec<f64> = (0..n_in)
                .map(|col| match (row < NX, col < NX) {
                    (true, true) => j.a[(row, col)],
                    (true, false) => j.b[(row, col - NX)],
                    (false, true) => j.c[(row - NX, col)],
                    (false, false) => j.d[(row - NX, col - NX)],
                })
                .collect();
            let scale = exact
                .iter()
                .zip(&typical)
                .map(|(v, s)| (v * s).abs())
                .fold(0.0, f64::max);
            for col in 0..n_in {
                let (e, d) = (exact[col], fd[row][col]);
                if (e * typical[col]).abs() > 1e-8 * scale {
                    assert!(
                        rel(d, e) < 1e-6,
                        "row {row} col {col}: AD {e} vs FD {d} (rel {})",
                        rel(d, e)
                    );
                }
            }
        }
    }
}

/// Off-design steady states of the spec's section 7 (t_br free): an independent check that
/// the units interact as the reconstruction intends.
#[test]
fn off_design_steady_states_match_the_spec() {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let steady = |u_index: usize, factor: f64| {
        let mut u = op.u;
        u[u_index] *= factor;
        let s = plant.equilibrium(op.x, u, op.z, op.w).unwrap();
        let ev = plant.evaluate(&s.x, &s.u, &s.z, &s.w);
        (ev.q, s.x)
    };
    // (input, factor, P_mt, P_cp, Q_ab, Q_ec, t_re, t_br) from the spec's table.
    let rows = [
        (1, 0.5, 30.00, 12.95, 50.90, 55.57, 15.63, 25.85),
        (1, 1.2, 100.00, 12.44, 84.61, 47.84, 10.54, 23.25),
        (2, 0.5, 80.00, 12.83, 59.71, 53.51, 14.31, 25.18),
        (3, 0.5, 80.00, 6.00, 81.61, 32.16, 14.20, 25.12),
        (4, 0.5, 80.00, 12.38, 76.08, 47.07, 12.36, 24.18),
    ];
    for (i, factor, p_mt, p_cp, q_ab, q_ec, t_re, t_br) in rows {
        let (q, x) = steady(i, factor);
        let checks = [
            ("P_mt", q.p_mt, p_mt),
            ("P_cp", q.p_cp, p_cp),
            ("Q_ab", q.q_ab, q_ab),
            ("Q_ec", q.q_ec, q_ec),
            ("t_re", x[state_index("t_re").unwrap()], t_re),
            ("t_br", x[state_index("t_br").unwrap()], t_br),
        ];
        for (name, got, want) in checks {
            // The spec prints two decimals.
            assert!(
                (got - want).abs() <= 0.006 + 1e-3 * want.abs(),
                "u{} x {factor}: {name} = {got}, spec {want}",
                i + 1
            );
        }
    }
    let mut w = op.w;
    w[1] = 500.0;
    let q = plant.evaluate(&op.x, &op.u, &op.z, &w).q;
    assert!(
        (q.p_pv - 23.63).abs() < 0.01,
        "P_pv at 500 W/m2 = {}",
        q.p_pv
    );
}
