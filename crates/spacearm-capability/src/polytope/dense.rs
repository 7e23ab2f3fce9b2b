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

/// The unit vector orthogonal to the `r = m − 1` unit-length `rows` (m ≤ 6); `false` when the
/// rows are linearly dependent (a Gram–Schmidt remainder at or below `tol`). The rows are
/// orthonormalized (modified Gram–Schmidt, twice), then the coordinate axis `e_j` with the
/// largest remainder `1 − Σₖ qₖⱼ²` (at least `1/m`, as the remainders sum to 1) is projected off
/// them and normalized. For `m = 1` (no rows) it is `[1]`.
pub(crate) fn null_vector(rows: &[Vec6], m: usize, tol: f64, out: &mut Vec6) -> bool {
    let r = rows.len();
    debug_assert!(r + 1 == m);
    let mut q = [[0.0; MAX_DIM]; MAX_DIM];
    for k in 0..r {
        let mut d = rows[k];
        for _ in 0..2 {
            for b in q.iter().take(k) {
                let c = dot(&d, b, m);
                for i in 0..m {
                    d[i] -= c * b[i];
                }
            }
        }
        let len = norm(&d, m);
        if len.is_nan() || len <= tol {
            return false;
        }
        for i in 0..m {
            d[i] /= len;
        }
        q[k] = d;
    }
    let mut best = (0, f64::NEG_INFINITY);
    for j in 0..m {
        let rest = 1.0 - q.iter().take(r).map(|b| b[j] * b[j]).sum::<f64>();
        if rest > best.1 {
            best = (j, rest);
        }
    }
    let mut n = [0.0; MAX_DIM];
    n[best.0] = 1.0;
    for _ in 0..2 {
        for b in q.iter().take(r) {
            let c = dot(&n, b, m);
            for i in 0..m {
                n[i] -= c * b[i];
            }
        }
    }
    let len = norm(&n, m);
    if !(len.is_finite() && len > 0.0) {
        return false;
    }
    for i in 0..m {
        n[i] /= len;
    }
    *out = n;
    true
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
        assert!(null_vector(&rows, 3, 1e-12, &mut n));
        assert!(dot(&n, &rows[0], 3).abs() < 1e-14 && dot(&n, &rows[1], 3).abs() < 1e-14);
        assert!((norm(&n, 3) - 1.0).abs() < 1e-14);
        assert!(!null_vector(&[rows[0], rows[0]], 3, 1e-12, &mut n));
        assert!(null_vector(&[], 1, 1e-12, &mut n) && n[0] == 1.0);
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
