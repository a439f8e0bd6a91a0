//! Condensed economic-MPC QPs of the project's shapes (fast agents 7x2x10, 6x1x12, 5x1x10 and
//! the whole plant 23x7x12, states x inputs x horizon): an LTV thermal chain with stage-wise
//! perturbed linearizations, input bounds, rate limits, hard and soft state bounds (an exact L1
//! slack penalty: no curvature on the slacks, solved with proximal weights on them), an economic
//! linear term and a tracking term, over a short closed loop. Each QP is solved cold, warm from the previous sample's shifted working
//! set, and by clarabel.

mod common;

use std::time::Instant;

use common::{assert_agrees, clarabel, rel_diff, Problem, INF};
use dense_qp::{ActiveConstraint, Constraint, Solver, Status, Vectors, WarmStart};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// States with a soft upper bound (the first `SOFT` states of the chain).
const SOFT: usize = 2;
const RATE: f64 = 0.15;
/// Proximal weight of the slacks.
const PROX: f64 = 1.0;

struct Plant {
    nx: usize,
    nu: usize,
    n: usize,
    a: Vec<DMatrix<f64>>,
    b: Vec<DMatrix<f64>>,
    c: DVector<f64>,
    d: DVector<f64>,
    xss: DVector<f64>,
    xmax: DVector<f64>,
}

fn plant(nx: usize, nu: usize, n: usize, seed: u64) -> Plant {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut ac = DMatrix::<f64>::zeros(nx, nx);
    for i in 0..nx {
        let k = 0.3 + 0.2 * r.random_range(0.0..1.0);
        ac[(i, i)] -= 0.05 + 0.05 * r.random_range(0.0..1.0);
        if i + 1 < nx {
            ac[(i, i)] -= k;
            ac[(i, i + 1)] += k;
            ac[(i + 1, i + 1)] -= k;
            ac[(i + 1, i)] += k;
        }
    }
    let mut bc = DMatrix::from_fn(nx, nu, |_, _| 0.05 * r.random_range(0.0..1.0));
    for j in 0..nu {
        bc[(r.random_range(0..nx), j)] += 0.5 + r.random_range(0.0..1.0);
    }
    let mut a = Vec::new();
    let mut b = Vec::new();
    for _ in 0..n {
        let acs = ac.map(|v: f64| v * (1.0 + 0.05 * r.random_range(-1.0..1.0)));
        // Fourth-order Taylor of exp(Ac dt) and of its integral, dt = 1.
        let mut ad = DMatrix::identity(nx, nx);
        let mut s = DMatrix::identity(nx, nx);
        let mut t = DMatrix::identity(nx, nx);
        let mut ti = DMatrix::identity(nx, nx);
        for p in 1..5 {
            t = t * &acs / p as f64;
            ad += &t;
            ti = ti * &acs / (p + 1) as f64;
            s += &ti;
        }
        a.push(ad);
        b.push(s * bc.map(|v: f64| v * (1.0 + 0.05 * r.random_range(-1.0..1.0))));
    }
    let c = DVector::from_fn(nx, |_, _| 0.2 * r.random_range(0.0..1.0));
    let d = DVector::from_fn(nu, |_, _| 0.5 + r.random_range(0.0..1.0));
    let lhs = DMatrix::identity(nx, nx) - &a[0];
    let xss = lhs
        .lu()
        .solve(&(&b[0] * DVector::from_element(nu, 0.5)))
        .unwrap();
    let xmax = xss.map(|v| v.max(0.1) + 0.08);
    Plant {
        nx,
        nu,
        n,
        a,
        b,
        c,
        d,
        xss,
        xmax,
    }
}

/// The condensed QP of one sample: variables `w = [u_0..u_{N-1}, s_1..s_N]`; rows: rate limits
/// (`nu` per stage), then per stage the states (`nx` rows, `x >= 0`, and `<= xmax` for the hard
/// ones), then the soft bounds `x_i - s_i <= xmax_i` (`SOFT` per stage).
fn condensed(p: &Plant, x0: &DVector<f64>, um1: &DVector<f64>, t0: usize) -> Problem {
    let (nx, nu, n) = (p.nx, p.nu, p.n);
    let (nuv, nsv) = (nu * n, SOFT * n);
    let nv = nuv + nsv;
    // x_{k+1} = phi_k + gam_k w (k = 0..N-1).
    let mut phi = Vec::new();
    let mut gam = Vec::new();
    let (mut xp, mut gp) = (x0.clone(), DMatrix::<f64>::zeros(nx, nv));
    for k in 0..n {
        xp = &p.a[k] * &xp;
        let mut g = &p.a[k] * &gp;
        let mut block = g.columns_mut(k * nu, nu);
        block += &p.b[k];
        gp = g.clone();
        phi.push(xp.clone());
        gam.push(g);
    }
    let (wy, wdu, wx, rho) = (10.0, 1.0, 1.0, 50.0);
    let mut h = DMatrix::<f64>::zeros(nv, nv);
    let mut f = DVector::<f64>::zeros(nv);
    for k in 0..n {
        let t = (t0 + k) as f64;
        let rf = (p.c.dot(&p.xss) + p.d.sum() * 0.5)
            * (1.0 + 0.8 * (2.0 * std::f64::consts::PI * t / 30.0).sin());
        let price = 3.0 * (2.0 * std::f64::consts::PI * t / 25.0 + 1.0).sin();
        // y = c' x_{k+1} + d' u_k = g' w + y0.
        let mut g = gam[k].transpose() * &p.c;
        for j in 0..nu {
            g[k * nu + j] += p.d[j];
        }
        let y0 = p.c.dot(&phi[k]);
        h += &g * g.transpose() * (2.0 * wy);
        f += &g * (2.0 * wy * (y0 - rf) + price);
        // wx |x_{k+1} - xss|^2.
        h += gam[k].transpose() * &gam[k] * (2.0 * wx);
        f += gam[k].transpose() * (&phi[k] - &p.xss) * (2.0 * wx);
        // wdu |u_k - u_{k-1}|^2.
        for j in 0..nu {
            let i = k * nu + j;
            h[(i, i)] += 2.0 * wdu;
            if k > 0 {
                let q = i - nu;
                h[(q, q)] += 2.0 * wdu;
                h[(i, q)] -= 2.0 * wdu;
                h[(q, i)] -= 2.0 * wdu;
            } else {
                f[i] -= 2.0 * wdu * um1[j];
            }
        }
        for i in 0..SOFT {
            f[nuv + k * SOFT + i] += rho;
        }
    }
    let rows = nuv + n * (nx + SOFT);
    let mut a = DMatrix::<f64>::zeros(rows, nv);
    let mut row_lower = vec![-RATE; rows];
    let mut row_upper = vec![RATE; rows];
    for k in 0..n {
        for j in 0..nu {
            let r = k * nu + j;
            a[(r, r)] = 1.0;
            if k > 0 {
                a[(r, r - nu)] = -1.0;
            } else {
                row_lower[r] = um1[j] - RATE;
                row_upper[r] = um1[j] + RATE;
            }
        }
        let base = nuv + k * (nx + SOFT);
        for i in 0..nx {
            a.row_mut(base + i).copy_from(&gam[k].row(i));
            row_lower[base + i] = -phi[k][i];
            row_upper[base + i] = if i < SOFT { INF } else { p.xmax[i] - phi[k][i] };
        }
        for i in 0..SOFT {
            let r = base + nx + i;
            a.row_mut(r).copy_from(&gam[k].row(i));
            a[(r, nuv + k * SOFT + i)] = -1.0;
            row_lower[r] = -INF;
            row_upper[r] = p.xmax[i] - phi[k][i];
        }
    }
    let mut lower = vec![0.0; nv];
    let mut upper = vec![1.0; nv];
    for v in upper.iter_mut().skip(nuv) {
        *v = INF;
    }
    lower.iter_mut().skip(nuv).for_each(|v| *v = 0.0);
    Problem {
        h: (&h + h.transpose()) * 0.5,
        a,
        f: f.as_slice().to_vec(),
        row_lower,
        row_upper,
        lower,
        upper,
    }
}

/// The previous sample's working set moved one stage earlier (stage 0 dropped, the last stage
/// repeats nothing): the warm start an MPC gives its next QP.
fn shifted(p: &Plant, set: &[ActiveConstraint]) -> Vec<ActiveConstraint> {
    let (nx, nu, n) = (p.nx, p.nu, p.n);
    let nuv = nu * n;
    let stage_rows = nx + SOFT;
    set.iter()
        .filter_map(|a| {
            let constraint = match a.constraint {
                Constraint::Bound(j) if j < nuv => (j >= nu).then(|| Constraint::Bound(j - nu)),
                Constraint::Bound(j) => (j - nuv >= SOFT).then(|| Constraint::Bound(j - SOFT)),
                Constraint::Row(r) if r < nuv => (r >= 2 * nu).then(|| Constraint::Row(r - nu)),
                Constraint::Row(r) => {
                    (r - nuv >= stage_rows).then(|| Constraint::Row(r - stage_rows))
                }
            }?;
            Some(ActiveConstraint {
                constraint,
                side: a.side,
            })
        })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `x_tol`: the largest relative difference of the solution allowed (see the whole-plant test).
fn closed_loop(nx: usize, nu: usize, n: usize, steps: usize, x_tol: f64) {
    let p = plant(nx, nu, n, (nx * 100 + nu * 10 + n) as u64);
    let mut noise = ChaCha8Rng::seed_from_u64(1);
    let mut x0 = &p.xss * 0.9;
    let mut um1 = DVector::from_element(nu, 0.5);
    let mut solver = Solver::new(Default::default()).unwrap();
    let prox: Vec<f64> = (0..n * (nu + SOFT))
        .map(|j| if j < n * nu { 0.0 } else { PROX })
        .collect();
    let mut previous: Option<Vec<ActiveConstraint>> = None;
    let (mut t_cold, mut t_warm, mut it_cold, mut it_warm) = (vec![], vec![], 0, 0);
    let mut active = 0;
    let mut infeasible = 0;
    for step in 0..steps {
        let qp = condensed(&p, &x0, &um1, step);
        let what = format!("{nx}x{nu}x{n} step {step}");
        let t = Instant::now();
        solver.set_matrices_proximal(&qp.h, &qp.a, &prox).unwrap();
        let v: Vectors<'_> = qp.vectors();
        let cold = solver.solve(&v, WarmStart::Cold).unwrap();
        t_cold.push(t.elapsed().as_secs_f64());
        let o = clarabel(&qp);
        assert_agrees(&qp, &cold, &o, x_tol, x_tol < 1e-5, &what);
        if let Some(prev) = &previous {
            let start = shifted(&p, prev);
            let t = Instant::now();
            solver.set_matrices_proximal(&qp.h, &qp.a, &prox).unwrap();
            let warm = solver.solve(&v, WarmStart::ActiveSet(&start)).unwrap();
            t_warm.push(t.elapsed().as_secs_f64());
            assert_eq!(warm.status, cold.status, "{what}: warm status");
            if cold.status == Status::Optimal {
                assert!(rel_diff(&warm.x, &cold.x) < 1e-9, "{what}: warm x");
                let dy = rel_diff(&warm.row_multipliers, &cold.row_multipliers);
                // Where the point is only weakly determined (the whole plant, see its test) the
                // multipliers need not be unique: there the warm solve's own KKT conditions.
                if x_tol < 1e-5 {
                    assert!(dy < 1e-8, "{what}: warm multipliers differ by {dy:e}");
                } else {
                    common::assert_kkt(&qp, &warm, 1e-7, &what);
                }
            }
            it_warm += warm.iterations;
            it_cold += cold.iterations;
        }
        if cold.status != Status::Optimal {
            // The hard state bounds and rate limits cannot both be met (clarabel agrees, see
            // above): hold the input, as a controller's fallback would.
            infeasible += 1;
            previous = None;
            x0 = &p.a[0] * &x0 + &p.b[0] * &um1;
            continue;
        }
        active += cold.active_set.len();
        previous = Some(cold.active_set.clone());
        // Apply u_0 to the nominal stage-0 model with a little noise.
        let u0 = DVector::from_column_slice(&cold.x[..nu]);
        x0 = &p.a[0] * &x0
            + &p.b[0] * &u0
            + DVector::from_fn(nx, |_, _| 0.003 * noise.random_range(-1.0..1.0));
        um1 = u0;
    }
    eprintln!(
        "{nx}x{nu}x{n}: {infeasible} infeasible, mean active {:.1}, iterations cold {:.1} warm {:.1}, median setup+solve cold {:.0} us warm {:.0} us",
        active as f64 / steps as f64,
        it_cold as f64 / (steps - 1) as f64,
        it_warm as f64 / (steps - 1) as f64,
        median(&mut t_cold) * 1e6,
        median(&mut t_warm) * 1e6
    );
    assert!(
        active >= steps,
        "{nx}x{nu}x{n}: the QPs must have active constraints"
    );
    assert!(
        2 * infeasible < steps,
        "{nx}x{nu}x{n}: {infeasible} of {steps} QPs infeasible"
    );
    assert!(
        it_warm < it_cold,
        "{nx}x{nu}x{n}: warm {it_warm} vs cold {it_cold}"
    );
}

#[test]
fn fast_agent_shapes_agree_with_clarabel() {
    closed_loop(7, 2, 10, 25, 1e-6);
    closed_loop(6, 1, 12, 25, 1e-6);
    closed_loop(5, 1, 10, 25, 1e-6);
}

#[test]
fn whole_plant_shape_agrees_with_clarabel() {
    // Nearly flat directions: clarabel's point (at its tightest tolerances) differs from ours by
    // up to 1e-5 in some inputs with an objective that is higher, not lower, by 4e-13 relative;
    // the objective and our KKT conditions are the test there.
    closed_loop(23, 7, 12, 12, 1e-4);
}
