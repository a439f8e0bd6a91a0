//! Time constants of a linearized system (paper section 3.2; spec section 5).
//!
//! Works on any square Jacobian, not only the plant's.

use nalgebra::DMatrix;

/// Diagonal time constants -1/J_ii, s; `None` where J_ii >= 0 (integrators, unstable nodes).
pub fn diagonal_time_constants(a: &DMatrix<f64>) -> Vec<Option<f64>> {
    (0..a.nrows())
        .map(|i| {
            let d = a[(i, i)];
            (d < 0.0).then(|| -1.0 / d)
        })
        .collect()
}

/// Eigenvalue-based time constants: for each state i, -1/Re(lambda_k) of the mode k with the
/// largest participation factor |v_ik w_ki| (right eigenvector v_k, left eigenvector w_k,
/// normalized so that w_k v_k = 1); for a repeated eigenvalue, the diagonal of the spectral
/// projector on its eigenspace.
///
/// States whose Jacobian column is exactly zero (pure integrators at this point, such as the
/// storages when their flows vanish) own a zero eigenvalue and get `None`; the remaining modes
/// are computed on the submatrix of the other states, whose spectrum is unchanged by the
/// integrators. Complex modes use their real part. Returns `None` for a state whose dominant
/// mode is not stable.
pub fn eigen_time_constants(a: &DMatrix<f64>) -> Vec<Option<f64>> {
    let n = a.nrows();
    let active: Vec<usize> = (0..n)
        .filter(|&j| (0..n).any(|i| a[(i, j)] != 0.0))
        .collect();
    let mut out = vec![None; n];
    if active.is_empty() {
        return out;
    }
    let m = active.len();
    let sub = DMatrix::from_fn(m, m, |r, c| a[(active[r], active[c])]);
    let eig = sub.clone().complex_eigenvalues();
    let mut lambdas: Vec<f64> = eig.iter().map(|l| l.re).collect();
    lambdas.sort_by(f64::total_cmp);
    // Group repeated eigenvalues: a mode of multiplicity r owns an r-dimensional eigenspace,
    // and the participation of state i in it is the i-th diagonal entry of the spectral
    // projector V (W^T V)^-1 W^T, with V and W bases of the right and left null spaces of
    // (A - lambda I), taken from the SVD.
    let scale = sub.amax().max(f64::MIN_POSITIVE);
    let mut clusters: Vec<(f64, usize)> = Vec::new();
    for &l in &lambdas {
        match clusters.last_mut() {
            Some((c, r)) if (l - *c).abs() <= 1e-9 * scale => *r += 1,
            _ => clusters.push((l, 1)),
        }
    }
    let null_basis = |mat: DMatrix<f64>, r: usize| -> Option<DMatrix<f64>> {
        let svd = mat.svd(false, true);
        let v_t = svd.v_t?;
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
        let rows: Vec<_> = order
            .iter()
            .take(r)
            .map(|&k| v_t.row(k).transpose())
            .collect();
        Some(DMatrix::from_columns(&rows))
    };
    let mut participation = DMatrix::<f64>::zeros(m, clusters.len());
    let mut modes = Vec::with_capacity(clusters.len());
    for (k, &(lambda, r)) in clusters.iter().enumerate() {
        modes.push(lambda);
        let shifted = &sub - DMatrix::identity(m, m) * lambda;
        let (Some(v), Some(w)) = (
            null_basis(shifted.clone(), r),
            null_basis(shifted.transpose(), r),
        ) else {
            continue;
        };
        let Some(inv) = (w.transpose() * &v).try_inverse() else {
            continue;
        };
        let projector = &v * inv * w.transpose();
        for i in 0..m {
            participation[(i, k)] = projector[(i, i)].abs();
        }
    }
    for (r, &i) in active.iter().enumerate() {
        let (k, _) = participation.row(r).iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |best, (k, &p)| {
                if p > best.1 {
                    (k, p)
                } else {
                    best
                }
            },
        );
        let lambda = modes[k];
        out[i] = (lambda < 0.0).then(|| -1.0 / lambda);
    }
    out
}
