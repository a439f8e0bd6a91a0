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
    let m = nx + nu;
    let mut h = DMatrix::<f64>::zeros(nv, nv);
    let mut f = DVector::<f64>::zeros(nv);
    // `P_(k+1)` (`nx x nx`) and `p_(k+1)`, column-major, and the stage's products (the
    // matrices are small: plain loops, no allocation per stage).
    let hn = data.hess[n].as_slice();
    let mut p_mat = hn.to_vec();
    let mut p_vec: Vec<f64> = (0..nx)
        .map(|i| data.grad[n][i] + (0..nx).map(|j| hn[j * nx + i] * xi[n][j]).sum::<f64>())
        .collect();
    let mut g = vec![0.0; m];
    let mut pb = vec![0.0; nx * nu];
    let mut pa = vec![0.0; nx * nx];
    let mut mk = vec![0.0; nu * nx];
    let mut next_p = vec![0.0; nx * nx];
    let mut next_v = vec![0.0; nx];
    for k in (0..n).rev() {
        let hk = data.hess[k].as_slice();
        let jac = data.jac[k].as_slice();
        let a = |i: usize, j: usize| jac[j * nx + i];
        let b = |i: usize, j: usize| jac[(nx + j) * nx + i];
        let hkv = |i: usize, j: usize| hk[j * m + i];
        // g = H_k [xi_k; 0] + grad_k.
        for (i, gi) in g.iter_mut().enumerate() {
            *gi = data.grad[k][i] + (0..nx).map(|j| hkv(i, j) * xi[k][j]).sum::<f64>();
        }
        // f_c[k] = gu_k + B^T p.
        for j in 0..nu {
            f[k * nu + j] = g[nx + j] + (0..nx).map(|i| b(i, j) * p_vec[i]).sum::<f64>();
        }
        // P B, then the diagonal block R + B^T P B.
        for j in 0..nu {
            for i in 0..nx {
                pb[j * nx + i] = (0..nx).map(|l| p_mat[l * nx + i] * b(l, j)).sum();
            }
        }
        for j in 0..nu {
            for i in 0..nu {
                let btpb: f64 = (0..nx).map(|l| b(l, i) * pb[j * nx + l]).sum();
                h[(k * nu + i, k * nu + j)] = hkv(nx + i, nx + j) + btpb;
            }
        }
        if k > 0 {
            // M_k = (P B)^T A + S^T, then the blocks M_k G_(k,j) of every earlier input.
            for j in 0..nx {
                for i in 0..nu {
                    mk[j * nu + i] =
                        hkv(nx + i, j) + (0..nx).map(|l| pb[i * nx + l] * a(l, j)).sum::<f64>();
                }
            }
            let gk = gam[k].as_slice();
            for c in 0..k * nu {
                let col = &gk[c * nx..(c + 1) * nx];
                for i in 0..nu {
                    let v: f64 = (0..nx).map(|l| mk[l * nu + i] * col[l]).sum();
                    h[(k * nu + i, c)] = v;
                    h[(c, k * nu + i)] = v;
                }
            }
        }
        // p_k = gx_k + A^T p_(k+1),  P_k = Q_k + A^T P_(k+1) A.
        for (j, v) in next_v.iter_mut().enumerate() {
            *v = g[j] + (0..nx).map(|i| a(i, j) * p_vec[i]).sum::<f64>();
        }
        // (A^T P) A, in the order of the sum over the stages' products.
        for j in 0..nx {
            for i in 0..nx {
                pa[j * nx + i] = (0..nx).map(|l| a(l, i) * p_mat[j * nx + l]).sum();
            }
        }
        for j in 0..nx {
            for i in 0..nx {
                next_p[j * nx + i] =
                    hkv(i, j) + (0..nx).map(|l| pa[l * nx + i] * a(l, j)).sum::<f64>();
            }
        }
        std::mem::swap(&mut p_vec, &mut next_v);
        std::mem::swap(&mut p_mat, &mut next_p);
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
