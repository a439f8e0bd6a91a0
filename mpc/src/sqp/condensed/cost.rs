//! The condensed QP's Hessian and linear term, by the backward recursion of the states' cost.
//!
//! With `G_(l,j) = A_(l-1) .. A_(j+1) B_j` the sensitivity of `d_x_l` to `d_u_j` (block `j` of
//! `Gamma_l`), the stage blocks `H_k = [Q_k S_k; S_k^T R_k]` and the stage gradients at
//! `[xi_k; 0]`, `g_k = H_k [xi_k; 0] + grad_k = [gx_k; gu_k]`, the condensed cost has
//!
//! ```text
//! H_c[k, k] = R_k + B_k^T P_(k+1) B_k,
//! H_c[k, j] = M_k G_(k,j)  (j < k),   M_k = B_k^T P_(k+1) A_k + S_k^T,
//! f_c[k]    = gu_k + B_k^T p_(k+1),
//! ```
//!
//! where `P_N = Q_N`, `P_k = Q_k + A_k^T P_(k+1) A_k` and `p_N = gx_N`, `p_k = gx_k +
//! A_k^T p_(k+1)` collect the cost of every later state. This costs `O(N^2 nu^2 nx)` against the
//! `O(N^3 nu^2 (nx + nu))` of summing `T_k^T H_k T_k` over the stages.

use nalgebra::{DMatrix, DVector};

use super::StageData;

/// The Hessian (both triangles) and linear term of the condensed QP in the unscaled variables
/// `[d_u0 .. d_u(N-1), slacks]` (`nv` of them; the slacks get their cost `data.slack_weight`
/// and no curvature), from the stages' `xi_k` and `Gamma_k` (`gam[k]`, `nx x N nu`).
pub(super) fn condensed_cost(
    data: &StageData<'_>,
    xi: &[DVector<f64>],
    gam: &[DMatrix<f64>],
    (nx, nu, n, nv): (usize, usize, usize, usize),
) -> (DMatrix<f64>, DVector<f64>) {
    let nuv = n * nu;
    let mut h = DMatrix::<f64>::zeros(nv, nv);
    let mut f = DVector::<f64>::zeros(nv);
    let hn = &data.hess[n];
    let mut p_mat = hn.clone();
    let mut p_vec = hn * &xi[n] + DVector::from_column_slice(&data.grad[n]);
    for k in (0..n).rev() {
        let hk = &data.hess[k];
        let a = data.jac[k].columns(0, nx);
        let b = data.jac[k].columns(nx, nu);
        let g = hk.columns(0, nx) * &xi[k] + DVector::from_column_slice(&data.grad[k]);
        let fk = g.rows(nx, nu) + b.transpose() * &p_vec;
        f.rows_mut(k * nu, nu).copy_from(&fk);
        let pb = &p_mat * b;
        let diag = hk.view((nx, nx), (nu, nu)) + b.transpose() * &pb;
        h.view_mut((k * nu, k * nu), (nu, nu)).copy_from(&diag);
        if k > 0 {
            let m = pb.transpose() * a + hk.view((nx, 0), (nu, nx));
            let block = m * gam[k].columns(0, k * nu);
            h.view_mut((k * nu, 0), (nu, k * nu)).copy_from(&block);
            h.view_mut((0, k * nu), (k * nu, nu))
                .copy_from(&block.transpose());
        }
        p_vec = g.rows(0, nx) + a.transpose() * &p_vec;
        p_mat = hk.view((0, 0), (nx, nx)) + a.transpose() * &p_mat * a;
    }
    for j in nuv..nv {
        f[j] = data.slack_weight;
    }
    (h, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random number in (-1, 1).
    fn noise(i: usize) -> f64 {
        ((i as f64 * 12.9898).sin() * 43758.5453).fract()
    }

    #[test]
    fn the_recursion_equals_the_sum_over_the_stages() {
        let (nx, nu, n, ns) = (3, 2, 5, 1);
        let (nuv, nv) = (n * nu, n * (nu + ns));
        let mut seed = 0;
        let mut next = || {
            seed += 1;
            noise(seed)
        };
        let jac: Vec<DMatrix<f64>> = (0..n)
            .map(|_| DMatrix::from_fn(nx, nx + nu, |_, _| next()))
            .collect();
        let hess: Vec<DMatrix<f64>> = (0..=n)
            .map(|k| {
                let d = if k < n { nx + nu } else { nx };
                let r = DMatrix::from_fn(d, d, |_, _| next());
                r.transpose() * r
            })
            .collect();
        let grad: Vec<Vec<f64>> = (0..=n)
            .map(|k| {
                (0..if k < n { nx + nu } else { nx })
                    .map(|_| next())
                    .collect()
            })
            .collect();
        let xi: Vec<DVector<f64>> = (0..=n)
            .map(|_| DVector::from_fn(nx, |_, _| next()))
            .collect();
        let mut gam = vec![DMatrix::<f64>::zeros(nx, nuv)];
        for k in 0..n {
            let mut g = jac[k].columns(0, nx) * &gam[k];
            g.columns_mut(k * nu, nu).copy_from(&jac[k].columns(nx, nu));
            gam.push(g);
        }
        let data = StageData {
            jac: &jac,
            defect: vec![vec![0.0; nx]; n],
            hess: &hess,
            grad: &grad,
            x0_step: vec![0.0; nx],
            slack_weight: 7.0,
            convex: true,
        };
        let (h, f) = condensed_cost(&data, &xi, &gam, (nx, nu, n, nv));
        // The sum of `T_k^T H_k T_k` and `T_k^T (H_k [xi_k; 0] + grad_k)`, `T_k = [Gamma_k; E_k]`.
        let mut h_ref = DMatrix::<f64>::zeros(nv, nv);
        let mut f_ref = DVector::<f64>::zeros(nv);
        for k in 0..=n {
            let d = if k < n { nx + nu } else { nx };
            let mut t = DMatrix::<f64>::zeros(d, nv);
            t.view_mut((0, 0), (nx, nuv)).copy_from(&gam[k]);
            let mut z = DVector::<f64>::zeros(d);
            z.rows_mut(0, nx).copy_from(&xi[k]);
            if k < n {
                for i in 0..nu {
                    t[(nx + i, k * nu + i)] = 1.0;
                }
            }
            h_ref += t.transpose() * &hess[k] * &t;
            f_ref += t.transpose() * (&hess[k] * z + DVector::from_column_slice(&grad[k]));
        }
        for j in nuv..nv {
            f_ref[j] = 7.0;
        }
        assert!(
            (&h - &h_ref).amax() < 1e-12 * h_ref.amax(),
            "{h} vs {h_ref}"
        );
        assert!(
            (&f - &f_ref).amax() < 1e-12 * f_ref.amax(),
            "{f} vs {f_ref}"
        );
    }
}
