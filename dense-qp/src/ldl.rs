//! `G = L D L^T` of the working set's Gram matrix `G = N_W N_W^T` (`L` unit lower triangular),
//! kept up to date as constraints enter (a new last row) and leave (a rank-one update of the
//! trailing block, Gill, Golub, Murray and Saunders 1974, method C1).

/// The factorization, with room for `cap` constraints (at most `n` independent ones exist).
#[derive(Debug, Clone, Default)]
pub(crate) struct Ldl {
    cap: usize,
    k: usize,
    /// Row-major `cap x cap`; entry `(i, j)`, `j < i`, of `L` at `i * cap + j`.
    l: Vec<f64>,
    d: Vec<f64>,
    /// Scratch for [`Ldl::remove`].
    z: Vec<f64>,
}

impl Ldl {
    /// Empties the factorization and makes room for `cap` constraints.
    pub fn reset(&mut self, cap: usize) {
        self.k = 0;
        if self.cap != cap {
            self.cap = cap;
            self.l = vec![0.0; cap * cap];
            self.d = vec![0.0; cap];
            self.z = vec![0.0; cap];
        }
    }

    /// Whether another constraint fits.
    pub fn is_full(&self) -> bool {
        self.k == self.cap
    }

    /// For the Gram column `g = N_W n_j` of a candidate constraint: writes the new row of `L`,
    /// `r = D^{-1} L^{-1} g`, into `r` and returns `r^T D r`, so that the candidate's pivot is
    /// `|n_j|^2 - r^T D r`.
    pub fn new_row(&self, g: &[f64], r: &mut [f64]) -> f64 {
        let k = self.k;
        // Forward solve L y = g (y kept in r), then r = D^{-1} y.
        for i in 0..k {
            let row = &self.l[i * self.cap..i * self.cap + i];
            r[i] = g[i] - crate::factor::dot(row, &r[..i]);
        }
        let mut schur = 0.0;
        for (ri, d) in r[..k].iter_mut().zip(&self.d) {
            let y = *ri;
            *ri = y / d;
            schur += y * *ri;
        }
        schur
    }

    /// Appends a constraint with row `r` (from [`Ldl::new_row`]) and pivot `pivot > 0`.
    pub fn push(&mut self, r: &[f64], pivot: f64) {
        let k = self.k;
        self.l[k * self.cap..k * self.cap + k].copy_from_slice(&r[..k]);
        self.d[k] = pivot;
        self.k += 1;
    }

    /// Solves `L D L^T x = b` in place (first entries, one per constraint).
    pub fn solve(&self, b: &mut [f64]) {
        let k = self.k;
        for i in 0..k {
            let row = &self.l[i * self.cap..i * self.cap + i];
            b[i] -= crate::factor::dot(row, &b[..i]);
        }
        for (bi, d) in b[..k].iter_mut().zip(&self.d) {
            *bi /= d;
        }
        self.back(b);
    }

    /// Solves `L^T x = b` in place.
    pub fn back(&self, b: &mut [f64]) {
        for i in (0..self.k).rev() {
            let bi = b[i];
            let row = &self.l[i * self.cap..i * self.cap + i];
            for (bj, l) in b[..i].iter_mut().zip(row) {
                *bj -= l * bi;
            }
        }
    }

    /// Removes constraint `p`: the rows and columns after it move up one place, and the
    /// trailing block absorbs `d_p l_p l_p^T` (`l_p`: column `p` of `L` below the diagonal).
    pub fn remove(&mut self, p: usize) {
        let (k, cap) = (self.k, self.cap);
        debug_assert!(p < k);
        let mut alpha = self.d[p];
        for i in p + 1..k {
            self.z[i - p - 1] = self.l[i * cap + p];
        }
        // Shift rows p+1.. up one place, dropping column p.
        for i in p + 1..k {
            let (dst, src) = ((i - 1) * cap, i * cap);
            for j in 0..p {
                self.l[dst + j] = self.l[src + j];
            }
            for j in p + 1..i {
                self.l[dst + j - 1] = self.l[src + j];
            }
            self.d[i - 1] = self.d[i];
        }
        self.k -= 1;
        // Rank-one update of the trailing block (new indices p..k-1) with alpha z z^T.
        let k = self.k;
        for j in p..k {
            let zj = self.z[j - p];
            let dj = self.d[j];
            let dnew = dj + alpha * zj * zj;
            let beta = zj * alpha / dnew;
            alpha *= dj / dnew;
            self.d[j] = dnew;
            for r in j + 1..k {
                let lrj = self.l[r * cap + j];
                self.z[r - p] -= zj * lrj;
                self.l[r * cap + j] = lrj + beta * self.z[r - p];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A Gram matrix of `k` random-ish independent vectors in R^6.
    fn vectors() -> Vec<Vec<f64>> {
        (0..5)
            .map(|i| {
                (0..6)
                    .map(|j| {
                        ((i * 7 + j * 3) % 11) as f64 * 0.3 - 1.2 + if i == j { 2.0 } else { 0.0 }
                    })
                    .collect()
            })
            .collect()
    }

    fn gram(vs: &[Vec<f64>]) -> DMatrix<f64> {
        DMatrix::from_fn(vs.len(), vs.len(), |i, j| {
            vs[i].iter().zip(&vs[j]).map(|(a, b)| a * b).sum()
        })
    }

    /// Appends `v` to a factorization of the vectors `before`.
    fn append(f: &mut Ldl, before: &[Vec<f64>], v: &[f64]) {
        let mut r = vec![0.0; 6];
        let g: Vec<f64> = before
            .iter()
            .map(|w| w.iter().zip(v).map(|(a, b)| a * b).sum())
            .collect();
        let schur = f.new_row(&g, &mut r);
        let nv: f64 = v.iter().map(|a| a * a).sum();
        f.push(&r, nv - schur);
    }

    fn build(vs: &[Vec<f64>]) -> Ldl {
        let mut f = Ldl::default();
        f.reset(6);
        for (k, v) in vs.iter().enumerate() {
            append(&mut f, &vs[..k], v);
        }
        f
    }

    fn reconstruct(f: &Ldl) -> DMatrix<f64> {
        let k = f.k;
        let l = DMatrix::from_fn(k, k, |i, j| match i.cmp(&j) {
            std::cmp::Ordering::Equal => 1.0,
            std::cmp::Ordering::Greater => f.l[i * f.cap + j],
            std::cmp::Ordering::Less => 0.0,
        });
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&f.d[..k]));
        &l * d * l.transpose()
    }

    #[test]
    fn appending_rows_factors_the_gram_matrix_and_solves() {
        let vs = vectors();
        let f = build(&vs);
        let g = gram(&vs);
        assert!((reconstruct(&f) - &g).amax() < 1e-12);
        let mut b = vec![1.0, -2.0, 0.5, 3.0, -1.0, 0.0];
        let rhs = nalgebra::DVector::from_column_slice(&b[..5]);
        f.solve(&mut b);
        let x = nalgebra::DVector::from_column_slice(&b[..5]);
        assert!((&g * x - rhs).amax() < 1e-10);
    }

    #[test]
    fn removing_any_constraint_equals_factoring_without_it() {
        let vs = vectors();
        for p in 0..vs.len() {
            let mut f = build(&vs);
            f.remove(p);
            let mut rest = vs.clone();
            rest.remove(p);
            assert!(
                (reconstruct(&f) - gram(&rest)).amax() < 1e-11,
                "removing {p}"
            );
            // And the updated factorization keeps accepting rows.
            append(&mut f, &rest, &vs[p]);
            rest.push(vs[p].clone());
            assert!((reconstruct(&f) - gram(&rest)).amax() < 1e-11);
        }
    }
}
