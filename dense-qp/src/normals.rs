//! The constraints' normals in the transformed variables, `n_c = L^{-1} a_c`, each found the
//! first time the constraint enters a working set after the matrices were set, and kept for
//! every later solve with the same matrices.
//!
//! Only the constraints that enter a working set need their normal (the test for a violated
//! constraint works on `A` itself, [`Factorization::values`]); on an MPC's QP, with tens to
//! hundreds of rows and a handful active, finding them all at each factorization cost more than
//! the solves.

use crate::factor::{dot, Factorization};

/// The normals found so far (column-major, `n` entries per constraint) and their squared norms.
#[derive(Debug, Clone, Default)]
pub(crate) struct Normals {
    n: usize,
    data: Vec<f64>,
    norm2: Vec<f64>,
    ready: Vec<bool>,
}

impl Normals {
    /// Forgets every normal: the matrices of `fz` were set.
    pub fn reset(&mut self, fz: &Factorization) {
        let (n, total) = (fz.n, fz.n + fz.m);
        self.n = n;
        self.data.resize(n * total, 0.0);
        self.norm2.resize(total, 0.0);
        self.ready.clear();
        self.ready.resize(total, false);
    }

    /// Finds constraint `c`'s normal if it is not known yet.
    pub fn ensure(&mut self, fz: &Factorization, c: usize) {
        if self.ready[c] {
            return;
        }
        let n = self.n;
        let column = &mut self.data[c * n..(c + 1) * n];
        fz.normal_into(c, column);
        self.norm2[c] = nalgebra::DVectorView::from_slice(column, n).norm_squared();
        self.ready[c] = true;
    }

    /// The normal of constraint `c` (bounds `0..n`, then rows), found by [`Normals::ensure`].
    pub fn normal(&self, c: usize) -> &[f64] {
        debug_assert!(self.ready[c], "normal of constraint {c} not found yet");
        &self.data[c * self.n..(c + 1) * self.n]
    }

    /// `|n_c|^2`.
    pub fn norm2(&self, c: usize) -> f64 {
        debug_assert!(self.ready[c]);
        self.norm2[c]
    }

    /// `n_c^T n_d` (both found; the entries above the later start of the two are zero).
    pub fn gram(&self, fz: &Factorization, c: usize, d: usize) -> f64 {
        let s = fz.start(c).max(fz.start(d));
        dot(&self.normal(c)[s..], &self.normal(d)[s..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn a_normal_is_found_once_and_forgotten_with_the_matrices() {
        let h = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let a = DMatrix::from_row_slice(2, 3, &[1.0, -2.0, 0.5, 0.3, 0.0, 1.0]);
        let fz = Factorization::new(&h, &a, &[0.0; 3]).unwrap();
        let mut normals = Normals::default();
        normals.reset(&fz);
        // Found in any order, each equals the transformation of its own constraint.
        for c in [4, 1, 3, 0, 2, 4] {
            normals.ensure(&fz, c);
            let mut direct = [0.0; 3];
            fz.normal_into(c, &mut direct);
            assert_eq!(normals.normal(c), direct);
            assert!((normals.gram(&fz, c, c) - normals.norm2(c)).abs() < 1e-12);
        }
        // n_3^T n_0 = a_1^T H^{-1} e_0.
        let hinv = h.clone().try_inverse().unwrap();
        let expected: f64 = (0..3).map(|j| a[(0, j)] * hinv[(j, 0)]).sum();
        assert!((normals.gram(&fz, 3, 0) - expected).abs() < 1e-12);
        // New matrices: nothing is known until found again.
        let fz2 = Factorization::new(&(h * 2.0), &a, &[0.0; 3]).unwrap();
        normals.reset(&fz2);
        assert!(!normals.ready.iter().any(|&r| r));
        normals.ensure(&fz2, 3);
        let mut direct = [0.0; 3];
        fz2.normal_into(3, &mut direct);
        assert_eq!(normals.normal(3), direct);
    }
}
