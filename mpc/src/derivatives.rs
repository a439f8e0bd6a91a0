//! Exact derivatives by forward-mode automatic differentiation (`num-dual`).
//!
//! First derivatives use vector duals with [`CHUNK`] directions per pass, so a Jacobian with `m`
//! columns costs `ceil(m / CHUNK)` evaluations of the function (the integrator included);
//! [`jacobian_of`] picks the width from `m`, so that the MPCs' stage Jacobians take one pass.
//! A Jacobian whose sparsity is known goes by column compression ([`Compression`]): as many
//! directions as groups of columns that share no row.
//! Second derivatives use hyper-dual numbers, one pass per entry of the upper triangle.

use nalgebra::{Const, DMatrix, SymmetricEigen, U1};
use num_dual::{DualSVec64, HyperDual64, HyperDualSVec64};

use plant_model::Scalar;

/// Directions per forward pass of a Jacobian whose input is wider than one pass of
/// [`jacobian_of`] takes: four, one AVX register of derivatives. On the supervisory upper
/// layer's stages (30 inputs, the whole plant under RK4) eight passes of four cost less than
/// four of eight, two of 15 or one of 30 (`ies bench --kinds upper --qp-path condensed` at 13:30,
/// median of a converged solve, alternating runs: width 4 78-85 ms, 6 80-81, 8 103-116, 10
/// 122-127, 15 135-141, 30 180-215; the same Jacobians to the last bit).
pub const CHUNK: usize = 4;

/// A function `R^m -> R^nout` written once for every scalar type (numbers, dual numbers), so
/// that [`jacobian_of`] can choose the dual numbers' width.
pub trait VectorFn {
    /// `out = g(v)`.
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]);
}

/// Value and Jacobian of `g: R^m -> R^nout` at `v`: `value` gets `g(v)`, `jac` (`nout x m`)
/// gets `dg/dv`. As many directions per pass as `v` has entries, up to 13 (the fast agents' and
/// the slow EMPC's stages: one pass; passes of [`CHUNK`] cost 2 to 4 times as much there,
/// `ies bench --kinds fast1,fast2,fast3,slow --qp-path condensed` medians fast1 1.5 ms against
/// 5.3 to 6.7, slow 31 against 76 to 85); wider inputs go by [`CHUNK`].
pub fn jacobian_of(
    v: &[f64],
    nout: usize,
    g: &impl VectorFn,
    value: &mut [f64],
    jac: &mut DMatrix<f64>,
) {
    fn pass<const W: usize>(
        v: &[f64],
        nout: usize,
        g: &impl VectorFn,
        value: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) {
        chunked::<W>(v, nout, |vd, out| g.eval(vd, out), value, jac);
    }
    match dense_width(v.len()) {
        6 => pass::<6>(v, nout, g, value, jac),
        7 => pass::<7>(v, nout, g, value, jac),
        8 => pass::<8>(v, nout, g, value, jac),
        9 => pass::<9>(v, nout, g, value, jac),
        10 => pass::<10>(v, nout, g, value, jac),
        13 => pass::<13>(v, nout, g, value, jac),
        _ => pass::<CHUNK>(v, nout, g, value, jac),
    }
}

/// The directions per pass [`jacobian_of`] takes for `m` columns: one pass up to 13, passes
/// of [`CHUNK`] beyond. Every dual operation costs its width, so the fast agents' stages (6, 7
/// and 9 columns, terminal 5 to 7) take their own width rather than the next of 8, 10, 13
/// (the derivatives are the same to the bit: each direction's arithmetic is its own).
pub fn dense_width(m: usize) -> usize {
    match m {
        0..=6 => 6,
        7 => 7,
        8 => 8,
        9 => 9,
        10 => 10,
        11..=13 => 13,
        _ => CHUNK,
    }
}

/// The forward passes with `W` directions each.
fn chunked<const W: usize>(
    v: &[f64],
    nout: usize,
    g: impl Fn(&[DualSVec64<W>], &mut [DualSVec64<W>]),
    value: &mut [f64],
    jac: &mut DMatrix<f64>,
) {
    let m = v.len();
    debug_assert_eq!(jac.shape(), (nout, m));
    let mut vd: Vec<DualSVec64<W>> = v.iter().map(|&x| DualSVec64::from_re(x)).collect();
    let mut out = vec![DualSVec64::<W>::from_re(0.0); nout];
    let mut c0 = 0;
    loop {
        let c1 = (c0 + W).min(m);
        for (i, d) in vd.iter_mut().enumerate() {
            *d = DualSVec64::from_re(v[i]);
            if (c0..c1).contains(&i) {
                *d = d.derivative(i - c0);
            }
        }
        g(&vd, &mut out);
        for (r, o) in out.iter().enumerate() {
            if c0 == 0 {
                value[r] = o.re;
            }
            let eps = o.eps.unwrap_generic(Const::<W>, U1);
            for c in c0..c1 {
                jac[(r, c)] = eps[c - c0];
            }
        }
        if c1 >= m {
            break;
        }
        c0 = c1;
    }
}

/// Column compression of a Jacobian whose sparsity is known (Curtis, Powell and Reid 1974):
/// columns that share no row are seeded in one direction of the dual numbers, so a pass of
/// [`CHUNK`] directions finds [`CHUNK`] groups of columns at once. The groups are a greedy
/// colouring of the columns, the densest first; no fewer groups than the densest row has
/// entries are possible.
#[derive(Debug, Clone, PartialEq)]
pub struct Compression {
    rows: Vec<Vec<usize>>,
    group: Vec<usize>,
    groups: usize,
}

impl Compression {
    /// The compression of a Jacobian with `cols` columns whose row `r` may be non-zero only in
    /// the columns `rows[r]`; `None` when a row names a column outside `0..cols`.
    pub fn new(mut rows: Vec<Vec<usize>>, cols: usize) -> Option<Self> {
        for r in &mut rows {
            r.sort_unstable();
            r.dedup();
        }
        if rows.iter().flatten().any(|&c| c >= cols) {
            return None;
        }
        let mut degree = vec![0usize; cols];
        for &c in rows.iter().flatten() {
            degree[c] += 1;
        }
        let mut order: Vec<usize> = (0..cols).collect();
        order.sort_by_key(|&c| std::cmp::Reverse(degree[c]));
        // Each row's groups so far; a column takes the first group none of its rows holds.
        let mut taken: Vec<Vec<usize>> = vec![Vec::new(); rows.len()];
        let mut col_rows: Vec<Vec<usize>> = vec![Vec::new(); cols];
        for (r, row) in rows.iter().enumerate() {
            for &c in row {
                col_rows[c].push(r);
            }
        }
        let mut group = vec![usize::MAX; cols];
        let mut groups = 0;
        for c in order {
            if col_rows[c].is_empty() {
                continue;
            }
            let g = (0..)
                .find(|g| col_rows[c].iter().all(|&r| !taken[r].contains(g)))
                .unwrap_or(0);
            for &r in &col_rows[c] {
                taken[r].push(g);
            }
            group[c] = g;
            groups = groups.max(g + 1);
        }
        Some(Self {
            rows,
            group,
            groups,
        })
    }

    /// The columns row `r` may be non-zero in (sorted).
    pub fn rows(&self) -> &[Vec<usize>] {
        &self.rows
    }

    /// Directions of the dual numbers a Jacobian takes (the groups of columns).
    pub fn directions(&self) -> usize {
        self.groups
    }

    /// Value and Jacobian of `g: R^m -> R^nout` at `v` (`nout` the pattern's rows): `value`
    /// gets `g(v)`, `entries[r][i]` the derivative of output `r` by column `rows()[r][i]`.
    /// Up to 12 groups in one pass of as many directions, more by passes of [`CHUNK`] (the
    /// whole plant's 12 groups under RK4 in the upper layer: one pass of 12 against three of
    /// four, `ies bench --kinds upper` at 13:30 alternating, 44.0 / 40.5 ms against 71.5 /
    /// 72.2, where the dense forward mode takes 69.9 / 59.1).
    pub fn jacobian(
        &self,
        v: &[f64],
        g: &impl VectorFn,
        value: &mut [f64],
        entries: &mut [Vec<f64>],
    ) {
        match self.groups {
            0..=4 => self.passes::<4>(v, g, value, entries),
            5..=8 => self.passes::<8>(v, g, value, entries),
            9..=12 => self.passes::<12>(v, g, value, entries),
            _ => self.passes::<CHUNK>(v, g, value, entries),
        }
    }

    /// [`Self::jacobian`] by passes of `W` groups.
    fn passes<const W: usize>(
        &self,
        v: &[f64],
        g: &impl VectorFn,
        value: &mut [f64],
        entries: &mut [Vec<f64>],
    ) {
        let nout = self.rows.len();
        let mut vd: Vec<DualSVec64<W>> = v.iter().map(|&x| DualSVec64::from_re(x)).collect();
        let mut out = vec![DualSVec64::<W>::from_re(0.0); nout];
        let mut g0 = 0;
        loop {
            let g1 = g0 + W;
            for ((d, &x), &gi) in vd.iter_mut().zip(v).zip(&self.group) {
                *d = DualSVec64::from_re(x);
                if gi >= g0 && gi < g1 {
                    *d = d.derivative(gi - g0);
                }
            }
            g.eval(&vd, &mut out);
            for ((o, row), (e, val)) in out
                .iter()
                .zip(&self.rows)
                .zip(entries.iter_mut().zip(value.iter_mut()))
            {
                if g0 == 0 {
                    *val = o.re;
                }
                let eps = o.eps.unwrap_generic(Const::<W>, U1);
                for (e, &c) in e.iter_mut().zip(row) {
                    let gc = self.group[c];
                    if gc >= g0 && gc < g1 {
                        *e = eps[gc - g0];
                    }
                }
            }
            if g1 >= self.groups {
                break;
            }
            g0 = g1;
        }
    }
}

/// A function `R^m -> R` written once for every scalar type, so that [`hessian_of`] can choose
/// the hyper-dual numbers' width.
pub trait ScalarFn {
    /// `g(v)`.
    fn eval<T: Scalar>(&self, v: &[T]) -> T;
}

/// Rows and columns per block of [`hessian_of`]: one pass of hyper-dual numbers with
/// `HESSIAN_BLOCK` directions in each of its two parts finds a block of
/// `HESSIAN_BLOCK x HESSIAN_BLOCK` entries.
pub const HESSIAN_BLOCK: usize = 8;

/// Exact Hessian of a scalar `g` at `v` (symmetric, both triangles filled), by blocks of
/// [`HESSIAN_BLOCK`] rows and columns: the blocks on and above the diagonal, one pass each (the
/// supervisory upper layer's stages, 31 variables: 10 passes instead of the 496 of
/// [`hessian`], the same entries).
pub fn hessian_of(v: &[f64], g: &impl ScalarFn) -> DMatrix<f64> {
    const B: usize = HESSIAN_BLOCK;
    let m = v.len();
    let mut h = DMatrix::zeros(m, m);
    let mut vd: Vec<HyperDualSVec64<B, B>> =
        v.iter().map(|&x| HyperDualSVec64::from_re(x)).collect();
    for r0 in (0..m).step_by(B) {
        for c0 in (r0..m).step_by(B) {
            for (l, d) in vd.iter_mut().enumerate() {
                *d = HyperDualSVec64::from_re(v[l]);
                if (r0..r0 + B).contains(&l) {
                    *d = d.derivative1(l - r0);
                }
                if (c0..c0 + B).contains(&l) {
                    *d = d.derivative2(l - c0);
                }
            }
            let block = g.eval(&vd).eps1eps2.unwrap_generic(Const::<B>, Const::<B>);
            for i in 0..B.min(m - r0) {
                for j in 0..B.min(m - c0) {
                    h[(r0 + i, c0 + j)] = block[(i, j)];
                    h[(c0 + j, r0 + i)] = block[(i, j)];
                }
            }
        }
    }
    h
}

/// Exact Hessian of a scalar `g` at `v` (symmetric, both triangles filled).
pub fn hessian(v: &[f64], g: impl Fn(&[HyperDual64]) -> HyperDual64) -> DMatrix<f64> {
    let m = v.len();
    let mut h = DMatrix::zeros(m, m);
    let mut vd: Vec<HyperDual64> = v.iter().map(|&x| HyperDual64::from_re(x)).collect();
    for i in 0..m {
        for j in i..m {
            for (l, d) in vd.iter_mut().enumerate() {
                let e1 = if l == i { 1.0 } else { 0.0 };
                let e2 = if l == j { 1.0 } else { 0.0 };
                *d = HyperDual64::new(v[l], e1, e2, 0.0);
            }
            let hij = g(&vd).eps1eps2;
            h[(i, j)] = hij;
            h[(j, i)] = hij;
        }
    }
    h
}

/// Makes a symmetric matrix positive semidefinite by raising its eigenvalues to at least
/// `floor` (`floor >= 0`); returns how many eigenvalues were raised.
pub fn clip_eigenvalues(h: &mut DMatrix<f64>, floor: f64) -> usize {
    let eig = SymmetricEigen::new(h.clone());
    let clipped = eig.eigenvalues.iter().filter(|&&l| l < floor).count();
    if clipped == 0 {
        return 0;
    }
    let lam = eig.eigenvalues.map(|l| l.max(floor));
    let q = &eig.eigenvectors;
    *h = q * DMatrix::from_diagonal(&lam) * q.transpose();
    clipped
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scalar;
    use num_dual::DualNum;

    fn g<T: Scalar>(v: &[T], out: &mut [T]) {
        // 10 inputs so that several chunks of CHUNK are needed.
        let s: T = v.iter().copied().sum();
        out[0] = v[0].sin() * v[9] + s * s;
        out[1] = (v[3] * v[8]).exp() - v[5].powi(3);
    }

    #[test]
    fn chunked_jacobian_matches_hand_derivatives() {
        let v: Vec<f64> = (0..10).map(|i| 0.1 * i as f64 - 0.3).collect();
        let mut val = [0.0; 2];
        let mut jac = DMatrix::zeros(2, 10);
        chunked::<CHUNK>(&v, 2, g, &mut val, &mut jac);
        let mut f = [0.0; 2];
        g(&v, &mut f);
        assert_eq!(val, f);
        let s: f64 = v.iter().sum();
        for c in 0..10 {
            let mut d0 = 2.0 * s;
            if c == 0 {
                d0 += v[0].cos() * v[9];
            }
            if c == 9 {
                d0 += v[0].sin();
            }
            let e = (v[3] * v[8]).exp();
            let d1 = match c {
                3 => e * v[8],
                8 => e * v[3],
                5 => -3.0 * v[5] * v[5],
                _ => 0.0,
            };
            assert!((jac[(0, c)] - d0).abs() < 1e-14 && (jac[(1, c)] - d1).abs() < 1e-14);
        }
    }

    struct G;
    impl VectorFn for G {
        fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
            let s: T = v.iter().copied().sum();
            out[0] = v[0].sin() * v[v.len() - 1] + s * s;
            out[1] = (v[1] * v[v.len() / 2]).exp() - v[v.len() - 2].powi(3);
        }
    }

    #[test]
    fn every_width_gives_the_same_jacobian() {
        // Widths 6 to 10 and 13 in one pass, and 31 inputs in chunks: the same to the bit.
        for m in [3, 6, 7, 8, 9, 10, 12, 13, 31] {
            let v: Vec<f64> = (0..m).map(|i| 0.05 * i as f64 - 0.4).collect();
            let (mut want_val, mut got_val) = ([0.0; 2], [0.0; 2]);
            let (mut want, mut got) = (DMatrix::zeros(2, m), DMatrix::zeros(2, m));
            chunked::<CHUNK>(&v, 2, |vd, out| G.eval(vd, out), &mut want_val, &mut want);
            jacobian_of(&v, 2, &G, &mut got_val, &mut got);
            assert_eq!(got_val, want_val, "m = {m}");
            assert_eq!(got, want, "m = {m}");
            assert!(got.row(0).iter().all(|d| *d != 0.0), "m = {m}: {got}");
        }
    }

    #[test]
    fn the_compression_groups_columns_that_share_no_row() {
        // Rows {0, 1}, {1, 2}, {3}: columns 0 and 2 (and 3) can share a direction.
        let c = Compression::new(vec![vec![1, 0], vec![1, 2], vec![3]], 5).unwrap();
        assert_eq!(c.directions(), 2);
        assert_eq!(c.rows()[0], vec![0, 1]);
        for (r, row) in c.rows().iter().enumerate() {
            for (i, &a) in row.iter().enumerate() {
                for &b in &row[i + 1..] {
                    assert_ne!(c.group[a], c.group[b], "row {r}");
                }
            }
        }
        assert_eq!(
            c.group[4],
            usize::MAX,
            "a column no row reads takes no direction"
        );
        assert!(Compression::new(vec![vec![5]], 5).is_none());
        // The compressed Jacobian of a function with that pattern is the dense one's entries.
        struct H;
        impl VectorFn for H {
            fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
                out[0] = v[0] * v[1];
                out[1] = v[1].sin() + v[2].powi(2);
                out[2] = v[3].exp();
            }
        }
        let v = [0.3, -1.1, 0.7, 0.2, 9.0];
        let (mut val, mut dense) = ([0.0; 3], DMatrix::zeros(3, 5));
        jacobian_of(&v, 3, &H, &mut val, &mut dense);
        let mut got = [0.0; 3];
        let mut entries: Vec<Vec<f64>> = c.rows().iter().map(|r| vec![0.0; r.len()]).collect();
        c.jacobian(&v, &H, &mut got, &mut entries);
        assert_eq!(got, val);
        for (r, row) in c.rows().iter().enumerate() {
            for (&col, &e) in row.iter().zip(&entries[r]) {
                assert_eq!(e, dense[(r, col)]);
            }
        }
    }

    struct Wide;
    impl ScalarFn for Wide {
        fn eval<T: Scalar>(&self, v: &[T]) -> T {
            let mut out = [T::from(0.0); 2];
            g(&v[..10], &mut out);
            out[0] * out[1] + v[12] * v[3] * v[19] + (v[17] * v[11]).sin()
        }
    }

    #[test]
    fn the_blocked_hessian_is_the_entrywise_one() {
        // 20 variables: blocks of 8 on and above the diagonal, the last ones partial.
        let v: Vec<f64> = (0..20).map(|i| 0.07 * i as f64 - 0.4).collect();
        let blocked = hessian_of(&v, &Wide);
        let entrywise = hessian(&v, |w| Wide.eval(w));
        assert!(entrywise.amax() > 0.1);
        assert!((&blocked - &entrywise).amax() <= 1e-14 * entrywise.amax());
        assert_eq!(blocked, blocked.transpose());
    }

    #[test]
    fn hessian_matches_hand_derivatives_and_clipping_gives_psd() {
        let v = [0.7, -1.2];
        // g = x^2 y + sin(y): H = [[2y, 2x], [2x, -sin y]].
        let mut h = hessian(&v, |w| w[0] * w[0] * w[1] + w[1].sin());
        let want = [[2.0 * v[1], 2.0 * v[0]], [2.0 * v[0], -v[1].sin()]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((h[(i, j)] - want[i][j]).abs() < 1e-14);
            }
        }
        let raised = clip_eigenvalues(&mut h, 0.0);
        assert_eq!(raised, 1, "one negative eigenvalue (det < 0)");
        let eig = SymmetricEigen::new(h.clone());
        assert!(eig.eigenvalues.iter().all(|&l| l >= -1e-12));
        // The positive part is kept: trace grows by exactly the clipped negative eigenvalue.
        let orig = SymmetricEigen::new(DMatrix::from_row_slice(
            2,
            2,
            &[want[0][0], want[0][1], want[1][0], want[1][1]],
        ));
        let pos: f64 = orig.eigenvalues.iter().filter(|&&l| l > 0.0).sum();
        assert!((h.trace() - pos).abs() < 1e-12);
    }
}
