//! Small dense kernels on stack arrays (dimension at most [`MAX_DIM`]): the null vector of
//! `M − 1` directions, an LU factorization with partial pivoting, affine bases of point sets and
//! the next `k`-subset. Nothing here allocates.

// Loops over the first `m` coordinates of fixed arrays index several of them at once, as the
// formulas do.
#![allow(clippy::needless_range_loop)]

/// The largest task dimension the polytopes support (a spatial wrench or twist).
pub(crate) const MAX_DIM: usize = 6;

/// A point or direction of at most [`MAX_DIM`] coordinates (the first `M` used).
pub(crate) type Vec6 = [f64; MAX_DIM];

/// `aᵀb` over the first `m` coordinates.
#[inline]
pub(crate) fn dot(a: &Vec6, b: &Vec6, m: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..m {
        s += a[i] * b[i];
    }
    s
}

/// `‖a‖₂` over the first `m` coordinates.
#[inline]
pub(crate) fn norm(a: &Vec6, m: usize) -> f64 {
    dot(a, a, m).sqrt()
}

/// The largest `|vᵢⱼ|` over the points (first `m` coordinates): the scale of the tolerances.
pub(crate) fn scale_of(points: &[Vec6], m: usize) -> f64 {
    points.iter().flat_map(|v| v[..m].iter()).fold(0.0, |a: f64, x| a.max(x.abs()))
}

/// Advances `idx` (strictly increasing, each `< n`) to the next `k`-subset of `0..n` in
/// lexicographic order; `false` after the last one.
pub(crate) fn next_subset(idx: &mut [usize], n: usize) -> bool {
    let k = idx.len();
    let mut i = k;
    while i > 0 {
        i -= 1;
        if idx[i] < n - k + i {
            idx[i] += 1;
            for j in i + 1..k {
                idx[j] = idx[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// `C(n, k)`, saturating at `usize::MAX`.
pub(crate) fn binomial(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut c: u128 = 1;
    for i in 0..k {
        c = c * (n - i) as u128 / (i + 1) as u128;
        if c > usize::MAX as u128 {
            return usize::MAX;
        }
    }
    c as usize
}

/// The unit vector orthogonal to the `r = m − 1` unit-length `rows` (m ≤ 6) into `out`, and the
/// smallest remainder `min_k |R_kk|` (of a row after projecting off the previous ones: how far
/// the rows are from dependent, which bounds the normal's sensitivity `≈ ε / min |R_kk|`); `None`
/// when the rows are linearly dependent (a remainder at or below `tol`). Householder QR of the `m × r` matrix with the rows as columns:
/// the last column of `Q = H₁ ⋯ H_r` is orthogonal to them, and is computed as `H₁(⋯(H_r e_m))`
/// (`≈ 2m r²` flops, backward stable; the dimension is a constant of each monomorphized copy).
/// For `m = 1` (no rows) it is `[1]`.
pub(crate) fn null_vector(rows: &[Vec6], m: usize, tol: f64, out: &mut Vec6) -> Option<f64> {
    debug_assert!(rows.len() + 1 == m);
    match m {
        1 => null_vector_of::<1>(rows, tol, out),
        2 => null_vector_of::<2>(rows, tol, out),
        3 => null_vector_of::<3>(rows, tol, out),
        4 => null_vector_of::<4>(rows, tol, out),
        5 => null_vector_of::<5>(rows, tol, out),
        6 => null_vector_of::<6>(rows, tol, out),
        _ => None,
    }
}

fn null_vector_of<const M: usize>(rows: &[Vec6], tol: f64, out: &mut Vec6) -> Option<f64> {
    let r = M - 1;
    let mut margin = f64::INFINITY;
    // a[k] holds column k (row k of the input); reflector k is stored in a[k][k..] with its
    // scale β in beta[k].
    let mut a = [[0.0; M]; M];
    for k in 0..r {
        a[k].copy_from_slice(&rows[k][..M]);
    }
    let mut beta = [0.0; M];
    for k in 0..r {
        let mut norm2 = 0.0;
        for i in k..M {
            norm2 += a[k][i] * a[k][i];
        }
        let norm = norm2.sqrt();
        // The remainder of row k off the span of rows 0..k is R_kk = ∓‖a[k][k..]‖.
        if norm.is_nan() || norm <= tol {
            return None;
        }
        margin = margin.min(norm);
        let alpha = if a[k][k] >= 0.0 { -norm } else { norm };
        // v = x − α e₁ (no cancellation: α has the opposite sign of x₁), H = I − β v vᵀ.
        a[k][k] -= alpha;
        let vtv = norm2 - 2.0 * alpha * (a[k][k] + alpha) + alpha * alpha;
        beta[k] = 2.0 / vtv;
        let (done, rest) = a.split_at_mut(k + 1);
        let v = &done[k];
        for col in rest.iter_mut().take(r - k - 1) {
            let mut d = 0.0;
            for i in k..M {
                d += v[i] * col[i];
            }
            let f = beta[k] * d;
            for i in k..M {
                col[i] -= f * v[i];
            }
        }
    }
    let mut n = [0.0; M];
    n[M - 1] = 1.0;
    for k in (0..r).rev() {
        let v = &a[k];
        let mut d = 0.0;
        for i in k..M {
            d += v[i] * n[i];
        }
        let f = beta[k] * d;
        for i in k..M {
            n[i] -= f * v[i];
        }
    }
    let len = n.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    *out = [0.0; MAX_DIM];
    for i in 0..M {
        out[i] = n[i] / len;
    }
    Some(margin)
}

/// An `m×m` LU factorization with partial pivoting, `P A = L U` in place.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lu {
    a: [Vec6; MAX_DIM],
    /// Reciprocals of the pivots.
    inv: Vec6,
    piv: [usize; MAX_DIM],
    m: usize,
}

impl Lu {
    /// Factors the `m` rows `rows` (`m` coordinates each); `None` when a pivot is at or below
    /// `tol` (the rows are, to that tolerance, linearly dependent).
    pub(crate) fn new(rows: &[Vec6], m: usize, tol: f64) -> Option<Lu> {
        let mut a = [[0.0; MAX_DIM]; MAX_DIM];
        a[..m].copy_from_slice(&rows[..m]);
        let mut piv = [0, 1, 2, 3, 4, 5];
        for k in 0..m {
            let mut p = k;
            for i in k + 1..m {
                if a[i][k].abs() > a[p][k].abs() {
                    p = i;
                }
            }
            if a[p][k].abs() <= tol {
                return None;
            }
            a.swap(k, p);
            piv.swap(k, p);
            let inv = 1.0 / a[k][k];
            for i in k + 1..m {
                let f = a[i][k] * inv;
                a[i][k] = f;
                for j in k + 1..m {
                    a[i][j] -= f * a[k][j];
                }
            }
        }
        let mut inv = [0.0; MAX_DIM];
        for k in 0..m {
            inv[k] = 1.0 / a[k][k];
        }
        Some(Lu { a, inv, piv, m })
    }

    /// `|det A|`: the product of the pivots' magnitudes.
    pub(crate) fn abs_det(&self) -> f64 {
        self.inv[..self.m].iter().map(|i| 1.0 / i.abs()).product()
    }

    /// Solves `A x = rhs` (rhs in the original row order).
    pub(crate) fn solve(&self, rhs: &Vec6) -> Vec6 {
        let m = self.m;
        let mut x = [0.0; MAX_DIM];
        for i in 0..m {
            let mut s = rhs[self.piv[i]];
            for j in 0..i {
                s -= self.a[i][j] * x[j];
            }
            x[i] = s;
        }
        for i in (0..m).rev() {
            let mut s = x[i];
            for j in i + 1..m {
                s -= self.a[i][j] * x[j];
            }
            x[i] = s * self.inv[i];
        }
        x
    }
}

/// An orthonormal basis (modified Gram–Schmidt, re-orthogonalized) of the differences
/// `pᵢ − p₀` of the points `pts` (`m` coordinates); a difference whose remainder is at or below
/// `tol` adds nothing. Returns the number of basis vectors (the affine dimension), at most `m`.
pub(crate) fn affine_basis<'a>(pts: impl IntoIterator<Item = &'a Vec6>, m: usize, tol: f64, basis: &mut [Vec6; MAX_DIM]) -> usize {
    affine_basis_upto(pts, m, m, tol, basis)
}

/// [`affine_basis`], stopping as soon as `stop` (≤ m) basis vectors are found.
pub(crate) fn affine_basis_upto<'a>(pts: impl IntoIterator<Item = &'a Vec6>, m: usize, stop: usize, tol: f64, basis: &mut [Vec6; MAX_DIM]) -> usize {
    let mut it = pts.into_iter();
    let Some(p0) = it.next() else { return 0 };
    let mut k = 0;
    for p in it {
        if k == stop {
            break;
        }
        let mut d = [0.0; MAX_DIM];
        for i in 0..m {
            d[i] = p[i] - p0[i];
        }
        for _ in 0..2 {
            for b in basis.iter().take(k) {
                let c = dot(&d, b, m);
                for i in 0..m {
                    d[i] -= c * b[i];
                }
            }
        }
        let len = norm(&d, m);
        if len > tol {
            for i in 0..m {
                d[i] /= len;
            }
            basis[k] = d;
            k += 1;
        }
    }
    k
}

/// The rank of the unit-length `dirs` (`m` coordinates): Gram–Schmidt with threshold `tol`.
pub(crate) fn rank_of<'a>(dirs: impl IntoIterator<Item = &'a Vec6>, m: usize, tol: f64) -> usize {
    let mut basis = [[0.0; MAX_DIM]; MAX_DIM];
    let mut k = 0;
    for v in dirs {
        if k == m {
            break;
        }
        let mut d = *v;
        for _ in 0..2 {
            for b in basis.iter().take(k) {
                let c = dot(&d, b, m);
                for i in 0..m {
                    d[i] -= c * b[i];
                }
            }
        }
        let len = norm(&d, m);
        if len > tol {
            for i in 0..m {
                d[i] /= len;
            }
            basis[k] = d;
            k += 1;
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_vector_is_orthogonal() {
        let rows = [[1.0, 2.0, 0.5, 0.0, 0.0, 0.0], [0.0, 1.0, -1.0, 0.0, 0.0, 0.0]];
        let mut n = [0.0; 6];
        assert!(null_vector(&rows, 3, 1e-12, &mut n).is_some());
        assert!(dot(&n, &rows[0], 3).abs() < 1e-14 && dot(&n, &rows[1], 3).abs() < 1e-14);
        assert!((norm(&n, 3) - 1.0).abs() < 1e-14);
        assert!(null_vector(&[rows[0], rows[0]], 3, 1e-12, &mut n).is_none());
        assert!(null_vector(&[], 1, 1e-12, &mut n).is_some() && n[0] == 1.0);
    }

    #[test]
    fn null_vector_of_random_rows_in_every_dimension() {
        // Unit rows from a small LCG; in every dimension the null vector is unit and orthogonal
        // to every row, and a row in the span of the others is reported dependent.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for m in 2..=MAX_DIM {
            for _ in 0..200 {
                let mut rows = [[0.0; MAX_DIM]; MAX_DIM];
                for row in rows.iter_mut().take(m - 1) {
                    for x in row.iter_mut().take(m) {
                        *x = next();
                    }
                    let l = norm(row, m);
                    row.iter_mut().for_each(|x| *x /= l);
                }
                let mut n = [0.0; MAX_DIM];
                assert!(null_vector(&rows[..m - 1], m, 1e-12, &mut n).is_some());
                assert!((norm(&n, m) - 1.0).abs() < 1e-14);
                assert!(n[m..].iter().all(|&x| x == 0.0));
                for row in &rows[..m - 1] {
                    assert!(dot(&n, row, m).abs() < 1e-14, "m = {m}: {}", dot(&n, row, m));
                }
                if m > 2 {
                    // The last row a combination of the first two (of the first alone for m = 3).
                    let w = if m > 3 { -0.8 } else { 0.0 };
                    let mut d = [0.0; MAX_DIM];
                    for i in 0..m {
                        d[i] = 0.6 * rows[0][i] + w * rows[1][i];
                    }
                    let l = norm(&d, m);
                    d.iter_mut().for_each(|x| *x /= l);
                    rows[m - 2] = d;
                    assert!(null_vector(&rows[..m - 1], m, 1e-12, &mut n).is_none(), "m = {m}");
                }
            }
        }
    }

    #[test]
    fn subsets_and_binomials() {
        let mut idx = [0, 1, 2];
        let mut count = 1;
        while next_subset(&mut idx, 7) {
            count += 1;
        }
        assert_eq!(count, binomial(7, 3));
        assert_eq!(binomial(7, 6), 7);
        assert_eq!(binomial(3, 5), 0);
    }

    #[test]
    fn lu_solves() {
        let rows = [[0.0, 2.0, 0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]];
        let lu = Lu::new(&rows, 2, 1e-12).unwrap();
        let x = lu.solve(&[2.0, 3.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((x[0] - 2.0).abs() < 1e-14 && (x[1] - 1.0).abs() < 1e-14);
    }
}
