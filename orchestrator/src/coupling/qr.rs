//! The filtered QR factorization of the quasi-Newton accelerators
//! ([`super::iqn_ils`], [`super::iqn_imvj`]).
//!
//! The secant columns ΔR of the residual differences are scaled value by
//! value (the step's scale, [`super::accelerator`]) and orthogonalized in the
//! order given (newest first) by modified Gram–Schmidt. A column whose
//! component orthogonal to the ones kept before it is below `filter` × its
//! own norm is dropped (preCICE's QR2 filter), which keeps the least-squares
//! problems well conditioned. The result solves min ‖V z − b‖₂ on the kept
//! columns: z = R⁻¹ Qᵀ b.

use super::vector::{dot, norm};

/// Q R of the kept, scaled columns (module docs).
#[derive(Debug, Clone, Default)]
pub struct FilteredQr {
    /// Orthonormal columns, one per kept column.
    q: Vec<Vec<f64>>,
    /// Column j of R (length j + 1).
    r: Vec<Vec<f64>>,
    /// Index (in the order given) of each kept column.
    kept: Vec<usize>,
}

impl FilteredQr {
    /// Factors `columns` (unscaled) scaled by `scale`, with the filter.
    pub fn new<'a>(
        columns: impl IntoIterator<Item = &'a [f64]>,
        scale: &[f64],
        filter: f64,
    ) -> Self {
        let mut qr = Self::default();
        for (index, col) in columns.into_iter().enumerate() {
            let mut v: Vec<f64> = col.iter().zip(scale).map(|(a, k)| a * k).collect();
            let original = norm(&v);
            if original == 0.0 {
                continue;
            }
            let mut coef = Vec::with_capacity(qr.q.len() + 1);
            for qi in &qr.q {
                let c = dot(qi, &v);
                for (vi, qv) in v.iter_mut().zip(qi) {
                    *vi -= c * qv;
                }
                coef.push(c);
            }
            let rest = norm(&v);
            if rest < filter * original {
                continue;
            }
            v.iter_mut().for_each(|vi| *vi /= rest);
            coef.push(rest);
            qr.q.push(v);
            qr.r.push(coef);
            qr.kept.push(index);
        }
        qr
    }

    /// Whether no column was kept.
    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    /// The indices (in the order given to [`FilteredQr::new`]) of the kept columns.
    pub fn kept(&self) -> &[usize] {
        &self.kept
    }

    /// z = R⁻¹ Qᵀ b for an already scaled `b`: the least-squares weights of
    /// the kept columns, in the order of [`FilteredQr::kept`].
    pub fn solve_scaled(&self, b: &[f64]) -> Vec<f64> {
        let rhs: Vec<f64> = self.q.iter().map(|qi| dot(qi, b)).collect();
        self.back_substitute(rhs)
    }

    /// Solves R z = `rhs`.
    fn back_substitute(&self, mut z: Vec<f64>) -> Vec<f64> {
        back_substitute(&self.r, &mut z);
        z
    }

    /// The rows of R⁻¹ Qᵀ (one per kept column, each as long as a column):
    /// the pseudo-inverse of the scaled, kept columns.
    pub fn pseudo_inverse_rows(&self) -> Vec<Vec<f64>> {
        let n = self.kept.len();
        let len = self.q.first().map_or(0, Vec::len);
        // R⁻¹ Qᵀ = (row i) Σ_j (R⁻¹)_ij q_jᵀ; R⁻¹ column by column.
        let mut rows = vec![vec![0.0; len]; n];
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let rinv_col = self.back_substitute(e);
            for (i, &c) in rinv_col.iter().enumerate() {
                if c != 0.0 {
                    for (ri, qj) in rows[i].iter_mut().zip(&self.q[j]) {
                        *ri += c * qj;
                    }
                }
            }
        }
        rows
    }
}

/// Solves R z = b in place, R upper triangular given by its columns
/// (`r[j]` of length j + 1).
fn back_substitute(r: &[Vec<f64>], z: &mut [f64]) {
    for i in (0..z.len()).rev() {
        let later: f64 = r[i + 1..]
            .iter()
            .zip(&z[i + 1..])
            .map(|(rj, zj)| rj[i] * zj)
            .sum();
        z[i] = (z[i] - later) / r[i][i];
    }
}

/// The same least-squares problem from the Gram matrix of the scaled
/// columns, kept from iteration to iteration: a column's inner products with
/// the others are formed once, when it is added, so an iteration costs one
/// inner product per column and a Cholesky factorization of the (small)
/// Gram matrix, where the QR of [`FilteredQr`] costs m² inner products for m
/// columns. The Cholesky factor of the Gram matrix of the kept columns, in
/// the order given, is the R of their QR, and its pivot is the norm of a
/// column's part orthogonal to the columns kept before it: the filter is the
/// same as [`FilteredQr`]'s (rounding aside: with the filter at 1e-2 the
/// squared condition number of the Gram matrix stays far from harm).
#[derive(Debug, Clone, Default)]
pub struct GramCache {
    /// The scaled columns, in the order added.
    scaled: Vec<Vec<f64>>,
    /// Inner products: `gram[i][j]` for j ≤ i.
    gram: Vec<Vec<f64>>,
}

/// R of the kept columns and their indices ([`GramCache::factor`]).
#[derive(Debug, Clone, Default)]
pub struct GramFactor {
    /// Column j of R (length j + 1).
    r: Vec<Vec<f64>>,
    /// The kept columns, by their index in the cache.
    kept: Vec<usize>,
}

impl GramCache {
    /// Forgets every column.
    pub fn clear(&mut self) {
        self.scaled.clear();
        self.gram.clear();
    }

    /// Adds a column (already scaled); its index is the number of columns before it.
    pub fn push(&mut self, scaled: Vec<f64>) -> usize {
        let row: Vec<f64> = self
            .scaled
            .iter()
            .map(|c| dot(c, &scaled))
            .chain(std::iter::once(dot(&scaled, &scaled)))
            .collect();
        self.scaled.push(scaled);
        self.gram.push(row);
        self.scaled.len() - 1
    }

    fn g(&self, i: usize, j: usize) -> f64 {
        if j <= i {
            self.gram[i][j]
        } else {
            self.gram[j][i]
        }
    }

    /// The filtered Cholesky factor of the columns `order` (indices of the
    /// cache), taken in that order.
    pub fn factor(&self, order: &[usize], filter: f64) -> GramFactor {
        let mut f = GramFactor::default();
        for &c in order {
            let original2 = self.g(c, c);
            if original2 <= 0.0 {
                continue;
            }
            let mut coef = Vec::with_capacity(f.kept.len() + 1);
            let mut rest2 = original2;
            for (k, &ck) in f.kept.iter().enumerate() {
                let mut v = self.g(ck, c);
                for (l, rl) in coef.iter().enumerate() {
                    v -= f.r[k][l] * rl;
                }
                let v = v / f.r[k][k];
                rest2 -= v * v;
                coef.push(v);
            }
            if rest2 <= 0.0 || rest2 < filter * filter * original2 {
                continue;
            }
            coef.push(rest2.sqrt());
            f.r.push(coef);
            f.kept.push(c);
        }
        f
    }

    /// z = R⁻¹ Qᵀ b of the kept columns of `f` for an already scaled `b`
    /// (Qᵀ b = R⁻ᵀ Vᵀ b), in the order of [`GramFactor::kept`].
    pub fn solve_scaled(&self, f: &GramFactor, b: &[f64]) -> Vec<f64> {
        let y: Vec<f64> = f.kept.iter().map(|&c| dot(&self.scaled[c], b)).collect();
        self.solve_products(f, y)
    }

    /// Cached columns.
    pub fn len(&self) -> usize {
        self.scaled.len()
    }

    /// Whether no column is cached.
    pub fn is_empty(&self) -> bool {
        self.scaled.is_empty()
    }

    /// The scaled column of cache index `c`.
    pub fn column(&self, c: usize) -> &[f64] {
        &self.scaled[c]
    }

    /// [`GramCache::solve_scaled`] from the inner products Vᵀ b of the kept
    /// columns with b (`dot(column(c), b)` for c in [`GramFactor::kept`]),
    /// when they are known already.
    pub fn solve_products(&self, f: &GramFactor, mut y: Vec<f64>) -> Vec<f64> {
        let n = f.kept.len();
        // Rᵀ y = Vᵀ b.
        for i in 0..n {
            let mut acc = y[i];
            for (k, yk) in y.iter().enumerate().take(i) {
                acc -= f.r[i][k] * yk;
            }
            y[i] = acc / f.r[i][i];
        }
        back_substitute(&f.r, &mut y);
        y
    }
}

impl GramFactor {
    /// Whether no column was kept.
    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    /// The kept columns, by their index in the cache.
    pub fn kept(&self) -> &[usize] {
        &self.kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: for two independent columns the least-squares weights of a
    /// right-hand side in their span are its exact coordinates; the
    /// pseudo-inverse rows applied to it give the same.
    #[test]
    fn solves_a_consistent_system_exactly() {
        let a = [1.0, 2.0, 0.0];
        let b = [0.0, 1.0, 1.0];
        let rhs: Vec<f64> = (0..3).map(|i| 2.0 * a[i] - 3.0 * b[i]).collect();
        let qr = FilteredQr::new([&a[..], &b[..]], &[1.0; 3], 1e-6);
        assert_eq!(qr.kept(), &[0, 1]);
        let z = qr.solve_scaled(&rhs);
        assert!(
            (z[0] - 2.0).abs() < 1e-12 && (z[1] + 3.0).abs() < 1e-12,
            "{z:?}"
        );
        let p = qr.pseudo_inverse_rows();
        for (row, want) in p.iter().zip([2.0, -3.0]) {
            assert!((dot(row, &rhs) - want).abs() < 1e-12);
        }
    }

    /// Reference: the Gram route solves the same least-squares problem as
    /// the QR (to rounding, 1e-10 here), with the same columns filtered out,
    /// in any order of the columns.
    #[test]
    fn the_gram_route_matches_the_qr() {
        let cols: Vec<Vec<f64>> = vec![
            vec![1.0, 2.0, 0.0, 1.0],
            vec![0.0, 1.0, 1.0, -1.0],
            vec![2.0, 4.0, 0.0, 2.0 + 1e-9],
            vec![0.5, -1.0, 3.0, 0.0],
        ];
        let scale = [2.0, 0.5, 1.0, 3.0];
        let b = [1.0, -2.0, 0.5, 4.0];
        let mut cache = GramCache::default();
        for c in &cols {
            cache.push(c.iter().zip(&scale).map(|(a, k)| a * k).collect());
        }
        for order in [[0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1]] {
            let qr = FilteredQr::new(order.iter().map(|&i| cols[i].as_slice()), &scale, 1e-2);
            let f = cache.factor(&order, 1e-2);
            let kept: Vec<usize> = qr.kept().iter().map(|&i| order[i]).collect();
            assert_eq!(f.kept(), kept.as_slice(), "order {order:?}");
            let bs: Vec<f64> = b.iter().zip(&scale).map(|(a, k)| a * k).collect();
            let (zq, zg) = (qr.solve_scaled(&bs), cache.solve_scaled(&f, &bs));
            for (p, q) in zq.iter().zip(&zg) {
                assert!((p - q).abs() < 1e-10 * (1.0 + p.abs()), "{zq:?} vs {zg:?}");
            }
        }
    }

    /// Reference: a zero column and one parallel to a kept one carry no
    /// information and are dropped.
    #[test]
    fn drops_zero_and_dependent_columns() {
        let a = [1.0, 1.0];
        let z = [0.0, 0.0];
        let b = [2.0, 2.0 + 1e-9];
        let qr = FilteredQr::new([&a[..], &z[..], &b[..]], &[1.0; 2], 1e-2);
        assert_eq!(qr.kept(), &[0]);
    }
}
