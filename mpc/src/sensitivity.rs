//! The sensitivities of an [`Rk4`](crate::Rk4) step by the chain rule through its stages, from
//! the continuous model's Jacobians found by column compression
//! ([`Compression`](crate::derivatives::Compression)).
//!
//! Forward-mode AD through the whole step carries every column of `[x; u]` through every
//! evaluation of the right-hand side: on the whole plant (23 states, 8 inputs) eight passes of
//! four directions, each through all of the step's evaluations. The same derivatives follow
//! from the stages' own Jacobians `J = df/d[x; u]` at the stage points: with `S = dx/d[x0; u]`
//! at the substep's start (`[I 0]` at the first),
//!
//! ```text
//! dk_1 = J_1 [S; E]                     at (x, u)
//! dk_2 = J_2 [S + h/2 dk_1; E]          at (x + h/2 k_1, u)
//! dk_3 = J_3 [S + h/2 dk_2; E]          at (x + h/2 k_2, u)
//! dk_4 = J_4 [S + h dk_3; E]            at (x + h k_3, u)
//! S   += h/6 (dk_1 + 2 dk_2 + 2 dk_3 + dk_4)
//! ```
//!
//! (`E = [0 I]` picks the inputs), and a stage's `J` takes only as many directions as the
//! compression has groups (12 on the whole plant: three passes instead of eight), the products
//! running over `J`'s pattern. The values are the step's own (the same operations in the same
//! order), the derivatives the same up to rounding.

use nalgebra::DMatrix;

use crate::derivatives::{Compression, VectorFn};
use crate::problem::ContinuousDynamics;
use crate::Scalar;

/// `F(x, u; p)` of `substeps` RK4 steps of `h = dt / substeps` into `value` and its Jacobian
/// `[dF/dx dF/du]` (`nx x (nx + nu)`) into `jac`, the model's Jacobians by `compression`
/// (its rows the model's states, its columns `[x; u]`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn rk4_step_jacobian<M: ContinuousDynamics>(
    model: &M,
    compression: &Compression,
    dt: f64,
    substeps: usize,
    x: &[f64],
    u: &[f64],
    p: &[f64],
    value: &mut [f64],
    jac: &mut DMatrix<f64>,
) {
    let (nx, nu) = (x.len(), u.len());
    let m = nx + nu;
    let h = dt / substeps as f64;
    let rows = compression.rows();
    let rhs = RhsOf { model, p, nx };
    // Row-major nx x m blocks: the state's sensitivity, the trial point's and the four slopes'.
    let mut s = vec![0.0; nx * m];
    for i in 0..nx {
        s[i * m + i] = 1.0;
    }
    let mut st = vec![0.0; nx * m];
    let mut dk = [
        vec![0.0; nx * m],
        vec![0.0; nx * m],
        vec![0.0; nx * m],
        vec![0.0; nx * m],
    ];
    let mut k = [vec![0.0; nx], vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]];
    let mut entries: Vec<Vec<f64>> = rows.iter().map(|r| vec![0.0; r.len()]).collect();
    let mut v = vec![0.0; m];
    v[nx..].copy_from_slice(u);
    value.copy_from_slice(x);
    // The trial point's offset along the previous slope per stage (RK4's tableau).
    let offsets = [0.0, 0.5 * h, 0.5 * h, h];
    for _ in 0..substeps {
        for stage in 0..4 {
            if stage == 0 {
                v[..nx].copy_from_slice(value);
            } else {
                let a = offsets[stage];
                let (prev_k, prev_dk) = (&k[stage - 1], &dk[stage - 1]);
                for i in 0..nx {
                    v[i] = value[i] + prev_k[i] * a;
                }
                for ((t, s0), d) in st.iter_mut().zip(&s).zip(prev_dk) {
                    *t = s0 + d * a;
                }
            }
            // The trial point's sensitivity: the substep's own at the first stage.
            let trial: &[f64] = if stage == 0 { &s } else { &st };
            compression.jacobian(&v, &rhs, &mut k[stage], &mut entries);
            // dk = J [trial; E] over J's pattern.
            let out = &mut dk[stage];
            out.fill(0.0);
            for ((cols, vals), row) in rows.iter().zip(&entries).zip(out.chunks_exact_mut(m)) {
                for (&c, &jv) in cols.iter().zip(vals) {
                    if jv == 0.0 {
                        continue;
                    }
                    if c < nx {
                        for (o, t) in row.iter_mut().zip(&trial[c * m..(c + 1) * m]) {
                            *o += jv * t;
                        }
                    } else {
                        row[c] += jv;
                    }
                }
            }
        }
        for i in 0..nx {
            value[i] += (k[0][i] + (k[1][i] + k[2][i]) * 2.0 + k[3][i]) * (h / 6.0);
        }
        for (j, s0) in s.iter_mut().enumerate() {
            *s0 += (dk[0][j] + (dk[1][j] + dk[2][j]) * 2.0 + dk[3][j]) * (h / 6.0);
        }
    }
    for r in 0..nx {
        for c in 0..m {
            jac[(r, c)] = s[r * m + c];
        }
    }
}

/// A model's right-hand side `f(x, u; p)` as a function of `v = [x; u]`.
pub struct RhsOf<'a, M> {
    /// The model.
    pub model: &'a M,
    /// The parameters.
    pub p: &'a [f64],
    /// Number of states (`v[..nx]` is `x`).
    pub nx: usize,
}

impl<M: ContinuousDynamics> VectorFn for RhsOf<'_, M> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        self.model.rhs(&v[..self.nx], &v[self.nx..], self.p, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::forward_step_jacobian;
    use crate::problem::DiscreteDynamics;
    use crate::{Rk4, Scalar};

    /// A nonlinear chain of 16 states and 4 inputs: state `i` reads itself, its left neighbour
    /// and input `i % 4` (20 columns, a pattern of three per row).
    struct Chain;
    impl ContinuousDynamics for Chain {
        fn nx(&self) -> usize {
            16
        }
        fn nu(&self) -> usize {
            4
        }
        fn np(&self) -> usize {
            1
        }
        fn rhs<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], dx: &mut [T]) {
            for i in 0..16 {
                let left = if i == 0 { x[15] } else { x[i - 1] };
                dx[i] = -x[i] * (1.0 + p[0]) + (left * 0.3).sin() + u[i % 4] * x[i].cos();
            }
        }
        fn jacobian_pattern(&self) -> Option<Vec<Vec<usize>>> {
            Some(
                (0..16)
                    .map(|i| vec![i, (i + 15) % 16, 16 + i % 4])
                    .collect(),
            )
        }
    }

    #[test]
    fn the_chain_rule_through_the_stages_equals_forward_mode_through_the_step() {
        let rk = Rk4::new(Chain, 0.7, 3).unwrap();
        assert!(rk.compresses(), "20 columns in 3 passes of 4 against 5");
        let x: Vec<f64> = (0..16).map(|i| 0.1 * i as f64 - 0.5).collect();
        let u = [0.3, -0.2, 0.9, 0.1];
        let p = [0.25];
        let (mut v0, mut v1) = (vec![0.0; 16], vec![0.0; 16]);
        let (mut j0, mut j1) = (DMatrix::zeros(16, 20), DMatrix::zeros(16, 20));
        forward_step_jacobian(&rk, &x, &u, &p, &mut v0, &mut j0);
        rk.step_jacobian(&x, &u, &p, &mut v1, &mut j1);
        assert_eq!(v0, v1, "the step's own values");
        let mut stepped = vec![0.0; 16];
        rk.step(&x, &u, &p, &mut stepped);
        assert_eq!(v1, stepped);
        let scale = j0.amax();
        assert!(scale > 0.1);
        assert!(
            (&j0 - &j1).amax() <= 1e-14 * scale,
            "{}",
            (&j0 - &j1).amax()
        );
    }

    #[test]
    fn a_pattern_of_the_wrong_shape_is_refused() {
        struct Bad;
        impl ContinuousDynamics for Bad {
            fn nx(&self) -> usize {
                2
            }
            fn nu(&self) -> usize {
                1
            }
            fn np(&self) -> usize {
                0
            }
            fn rhs<T: Scalar>(&self, x: &[T], _u: &[T], _p: &[f64], dx: &mut [T]) {
                dx.copy_from_slice(x);
            }
            fn jacobian_pattern(&self) -> Option<Vec<Vec<usize>>> {
                Some(vec![vec![0], vec![3]])
            }
        }
        assert!(Rk4::new(Bad, 1.0, 1).is_err());
    }
}
