//! Cholesky `A = L Lᵀ` (plain and diagonally pivoted) and the triangular solves with `L`.
//!
//! One loop ([`cholesky`]) for every size: the fixed-size entry points ([`cholesky6`],
//! [`cholesky3`]) call it with constant dimensions, which the compiler unrolls (as fast as
//! nalgebra's `Cholesky<f64, U6>` there, `linalg/chol6_factor/*`).

use nalgebra::{Dim, IsContiguous, Matrix, Matrix3, Matrix6, RawStorage, RawStorageMut};

use super::Pivot;

/// Cholesky `A = L Lᵀ` of the leading `n × n` block of the column-major `a` (leading dimension
/// `ld ≥ n`) in place: the lower triangle is read and overwritten with `L`, the strict upper
/// triangle is left alone. Column by column, each entry a dot product of two rows of `L`
/// (`L_ij = (A_ij − Σ_k L_ik L_jk) / L_jj`); `pivot(j, 1 / L_jj)` is called for each column (the
/// solves multiply by these reciprocals: a division costs several multiplications and would
/// serialize the substitutions).
///
/// This form against the left-looking one (column updates `A_{j:n,j} −= L_jk L_{j:n,k}`) in the
/// capability crate's `linalg` bench: the same at 6×6, 1.5× faster at 7×7 and 13×13.
///
/// A pivot `L_jj²` that is NaN, infinite or `≤ min_pivot` stops the factorization and is
/// returned ([`Pivot`]); `min_pivot = 0` is the textbook test, a relative tolerance
/// (`tol · max A_ii`) also rejects the ~ε-sized pivots rounding leaves in a singular matrix.
///
/// Panics when `a` is shorter than `ld · (n − 1) + n` or `ld < n` (a caller's shape bug, not a
/// numerical condition).
#[inline(always)]
pub fn cholesky(a: &mut [f64], ld: usize, n: usize, min_pivot: f64, mut pivot: impl FnMut(usize, f64)) -> Result<(), Pivot> {
    assert!(ld >= n && (n == 0 || a.len() >= ld * (n - 1) + n), "cholesky: {n}×{n} does not fit a slice of {} with leading dimension {ld}", a.len());
    for j in 0..n {
        let mut d = a[j * ld + j];
        for k in 0..j {
            d -= a[k * ld + j] * a[k * ld + j];
        }
        if d.is_nan() || d <= min_pivot || d.is_infinite() {
            return Err(Pivot { index: j, value: d });
        }
        let d = d.sqrt();
        a[j * ld + j] = d;
        let r = 1.0 / d;
        pivot(j, r);
        for i in j + 1..n {
            let mut s = a[j * ld + i];
            for k in 0..j {
                s -= a[k * ld + i] * a[k * ld + j];
            }
            a[j * ld + i] = s * r;
        }
    }
    Ok(())
}

/// [`cholesky`] in its left-looking column form: `L_{j:n,j} = A_{j:n,j} − Σ_{k<j} L_jk L_{j:n,k}`,
/// each term a contiguous column update that vectorizes, then the scaling by `1 / L_jj`. The same
/// result, pivots, callbacks and errors. Slower than [`cholesky`] at the sizes of one arm (its
/// updates are short), much faster for long chains: at `n = 112` the dot products of [`cholesky`]
/// walk rows of a column-major matrix, a stride of `ld` per term.
pub fn cholesky_by_columns(a: &mut [f64], ld: usize, n: usize, min_pivot: f64, mut pivot: impl FnMut(usize, f64)) -> Result<(), Pivot> {
    assert!(ld >= n && (n == 0 || a.len() >= ld * (n - 1) + n), "cholesky_by_columns: {n}×{n} does not fit a slice of {} with leading dimension {ld}", a.len());
    for j in 0..n {
        let (left, right) = a.split_at_mut(j * ld);
        let col = &mut right[j..n];
        // Four columns of L per pass over the column (one load and store of each entry per four
        // updates instead of per update), subtracted in the order of the one-at-a-time loop, so
        // the result is the same to the bit: 1.7× fewer instructions at n = 112.
        let mut quads = left.chunks_exact(4 * ld);
        for lk in &mut quads {
            let (c0, rest) = lk.split_at(ld);
            let (c1, rest) = rest.split_at(ld);
            let (c2, c3) = rest.split_at(ld);
            let (l0, l1, l2, l3) = (c0[j], c1[j], c2[j], c3[j]);
            let (c0, c1, c2, c3) = (&c0[j..n], &c1[j..n], &c2[j..n], &c3[j..n]);
            for ((((x, a0), a1), a2), a3) in col.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
                *x = *x - l0 * a0 - l1 * a1 - l2 * a2 - l3 * a3;
            }
        }
        for lk in quads.remainder().chunks_exact(ld) {
            let ljk = lk[j];
            for (x, l) in col.iter_mut().zip(&lk[j..n]) {
                *x -= ljk * l;
            }
        }
        let d = col[0];
        if d.is_nan() || d <= min_pivot || d.is_infinite() {
            return Err(Pivot { index: j, value: d });
        }
        let d = d.sqrt();
        col[0] = d;
        let r = 1.0 / d;
        pivot(j, r);
        for x in &mut col[1..] {
            *x *= r;
        }
    }
    Ok(())
}

/// [`cholesky`] of the leading `n × n` block of a contiguous (column-major) nalgebra matrix,
/// e.g. a `DMatrix` or a `Matrix6` holding a smaller task block. Errors with the first pivot
/// that is not positive.
pub fn cholesky_in_place<R: Dim, C: Dim, S: RawStorageMut<f64, R, C> + IsContiguous>(a: &mut Matrix<f64, R, C, S>, n: usize) -> Result<(), Pivot> {
    let ld = a.nrows();
    cholesky(a.as_mut_slice(), ld, n, 0.0, |_, _| ())
}

/// [`cholesky`] of a whole 6×6 matrix with pivots `L_jj² > min_pivot`; returns the
/// reciprocals of the pivots for [`lower_solve`] / [`upper_solve`].
#[inline]
pub fn cholesky6(a: &mut Matrix6<f64>, min_pivot: f64) -> Result<[f64; 6], Pivot> {
    let mut inv = [0.0; 6];
    cholesky(a.as_mut_slice(), 6, 6, min_pivot, |j, r| inv[j] = r)?;
    Ok(inv)
}

/// [`cholesky6`] for a 3×3 matrix.
#[inline]
pub fn cholesky3(a: &mut Matrix3<f64>, min_pivot: f64) -> Result<[f64; 3], Pivot> {
    let mut inv = [0.0; 3];
    cholesky(a.as_mut_slice(), 3, 3, min_pivot, |j, r| inv[j] = r)?;
    Ok(inv)
}

/// `B ← L⁻¹ B` for the `n`-row columns of `b` (column-major, leading dimension `ldb`, every
/// column of the slice: `b.len()` a multiple of `ldb`), `L` the lower triangle of the column-major
/// `l` (leading dimension `ld`) and `inv[k] = 1 / L_kk` ([`cholesky`]).
///
/// Row by row across the columns: the columns' substitution chains are independent and overlap
/// (the `linalg` bench of `spacearm-capability`: 2.9× faster than column after column on 7×7
/// with 6 columns).
#[inline]
pub fn lower_solve(l: &[f64], ld: usize, inv: &[f64], n: usize, b: &mut [f64], ldb: usize) {
    lower_solve_by(l, ld, |k| inv[k], n, b, ldb);
}

/// `B ← L⁻ᵀ B` (arguments as [`lower_solve`]).
#[inline]
pub fn upper_solve(l: &[f64], ld: usize, inv: &[f64], n: usize, b: &mut [f64], ldb: usize) {
    upper_solve_by(l, ld, |k| inv[k], n, b, ldb);
}

/// `B ← (L Lᵀ)⁻¹ B` ([`lower_solve`] then [`upper_solve`]).
#[inline]
pub fn cholesky_solve(l: &[f64], ld: usize, inv: &[f64], n: usize, b: &mut [f64], ldb: usize) {
    lower_solve(l, ld, inv, n, b, ldb);
    upper_solve(l, ld, inv, n, b, ldb);
}

/// [`lower_solve`] with the reciprocal of pivot `k` given by `recip(k)` (called once per row).
#[inline(always)]
fn lower_solve_by(l: &[f64], ld: usize, recip: impl Fn(usize) -> f64, n: usize, b: &mut [f64], ldb: usize) {
    let cols = b.len() / ldb.max(1);
    for i in 0..n {
        let r = recip(i);
        for c in 0..cols {
            let col = &mut b[c * ldb..c * ldb + n];
            let mut s = col[i];
            for k in 0..i {
                s -= l[k * ld + i] * col[k];
            }
            col[i] = s * r;
        }
    }
}

/// [`upper_solve`] with the reciprocal of pivot `k` given by `recip(k)` (called once per row):
/// row `i` of `Lᵀ` is the contiguous column `i` of `L`.
#[inline(always)]
fn upper_solve_by(l: &[f64], ld: usize, recip: impl Fn(usize) -> f64, n: usize, b: &mut [f64], ldb: usize) {
    let cols = b.len() / ldb.max(1);
    for i in (0..n).rev() {
        let r = recip(i);
        let li = &l[i * ld + i + 1..i * ld + n];
        for c in 0..cols {
            let col = &mut b[c * ldb..c * ldb + n];
            let (head, tail) = col.split_at_mut(i + 1);
            let s: f64 = li.iter().zip(tail.iter()).map(|(l, x)| l * x).sum();
            head[i] = (head[i] - s) * r;
        }
    }
}

/// Solves `L Lᵀ X = B` in place for the leading `n` rows of the first `m` columns of `b`, `L` the
/// lower triangle of the leading `n × n` block of `l` ([`cholesky_in_place`]).
pub fn cholesky_solve_in_place<RL: Dim, CL: Dim, SL: RawStorage<f64, RL, CL> + IsContiguous, R: Dim, C: Dim, S: RawStorageMut<f64, R, C> + IsContiguous>(
    l: &Matrix<f64, RL, CL, SL>,
    n: usize,
    b: &mut Matrix<f64, R, C, S>,
    m: usize,
) {
    let (ld, ldb) = (l.nrows(), b.nrows());
    let l = l.as_slice();
    let b = &mut b.as_mut_slice()[..ldb * m];
    let recip = |k: usize| 1.0 / l[k * ld + k];
    lower_solve_by(l, ld, recip, n, b, ldb);
    upper_solve_by(l, ld, recip, n, b, ldb);
}

/// `B ← L⁻¹ B` for the leading `n` rows of the first `m` columns of `b`, `L` the lower triangle
/// of the leading `n × n` block of `l` ([`cholesky_in_place`]).
pub fn lower_solve_in_place<RL: Dim, CL: Dim, SL: RawStorage<f64, RL, CL> + IsContiguous, R: Dim, C: Dim, S: RawStorageMut<f64, R, C> + IsContiguous>(
    l: &Matrix<f64, RL, CL, SL>,
    n: usize,
    b: &mut Matrix<f64, R, C, S>,
    m: usize,
) {
    let (ld, ldb) = (l.nrows(), b.nrows());
    let l = l.as_slice();
    lower_solve_by(l, ld, |k| 1.0 / l[k * ld + k], n, &mut b.as_mut_slice()[..ldb * m], ldb);
}

/// Solves `A x = b` for a symmetric positive definite 6×6 `A` (its lower triangle is read) by
/// [`cholesky6`] with pivots `L_jj² > rtol · max A_ii`. Errors with the first pivot that is not.
pub fn solve_spd6(mut a: Matrix6<f64>, mut b: nalgebra::Vector6<f64>, rtol: f64) -> Result<nalgebra::Vector6<f64>, Pivot> {
    let tol = rtol * a.diagonal().amax();
    let inv = cholesky6(&mut a, tol)?;
    cholesky_solve(a.as_slice(), 6, &inv, 6, b.as_mut_slice(), 6);
    Ok(b)
}

/// Cholesky of the leading `m × m` (`m ≤ 6`) of the symmetric `s` with diagonal pivoting (the
/// largest remaining pivot first): `Pᵀ S P = Rᵀ R`, `R` upper triangular with a non-increasing
/// positive diagonal, `P` given by `perm` (column `k` of `S P` is column `perm[k]` of `S`). For
/// `S = AᵀA` this is the `R` of `A`'s column-pivoted QR ([`super::householder_qr_pivoted`]) up to
/// the signs of its rows. Errors with the step and the pivot when a pivot is not positive and
/// finite (a rank-deficient `S`: the remaining Schur complement is zero to rounding).
pub fn pivoted_cholesky(s: &Matrix6<f64>, m: usize, perm: &mut [usize; 6]) -> Result<Matrix6<f64>, Pivot> {
    *perm = [0, 1, 2, 3, 4, 5];
    let m = m.min(6);
    // The Schur complement stays in the original indexing; row k of R is kept by original
    // column (`rows[k][i]`) until the order of the later pivots is known.
    let mut w = [[0.0f64; 6]; 6];
    for (i, wi) in w.iter_mut().enumerate().take(m) {
        for (j, x) in wi.iter_mut().enumerate().take(m) {
            *x = s[(i, j)];
        }
    }
    let mut rows = [[0.0f64; 6]; 6];
    let mut done = [false; 6];
    for k in 0..m {
        let mut best = usize::MAX;
        for j in 0..m {
            if !done[j] && (best == usize::MAX || w[j][j] > w[best][best]) {
                best = j;
            }
        }
        // Some j is not done while k < m, so `best < m`.
        let d = w[best][best];
        if !(d > 0.0 && d.is_finite()) {
            return Err(Pivot { index: k, value: d });
        }
        done[best] = true;
        perm[k] = best;
        let d = d.sqrt();
        let inv = 1.0 / d;
        let mut row = [0.0f64; 6];
        row[best] = d;
        for j in 0..m {
            if !done[j] {
                row[j] = w[best][j] * inv;
            }
        }
        for i in 0..m {
            if !done[i] {
                for j in 0..m {
                    if !done[j] {
                        w[i][j] -= row[i] * row[j];
                    }
                }
            }
        }
        rows[k] = row;
    }
    let mut r = Matrix6::zeros();
    for (k, row) in rows.iter().enumerate().take(m) {
        for l in k..m {
            r[(k, l)] = row[perm[l]];
        }
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random symmetric positive definite `n × n` matrix (column-major), `B Bᵀ + n I`.
    fn spd(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let b: Vec<f64> = (0..n * n).map(|_| next()).collect();
        let mut a = vec![0.0; n * n];
        for c in 0..n {
            for r in 0..n {
                a[c * n + r] = (0..n).map(|k| b[k * n + r] * b[k * n + c]).sum::<f64>() + if r == c { n as f64 } else { 0.0 };
            }
        }
        a
    }

    /// The column form, blocked by four columns, against its one-column-at-a-time definition
    /// (bit for bit: the same subtractions in the same order) and against the dot-product form
    /// and `L Lᵀ = A` (to rounding), for sizes around the blocking (n mod 4 = 0..3) and a chain's.
    #[test]
    fn column_form_matches_its_definition_and_the_dot_form() {
        for n in (1..=21).chain([64, 113]) {
            let a = spd(n, n as u64);
            let (mut by_columns, mut dots, mut plain) = (a.clone(), a.clone(), a.clone());
            let mut inv = vec![0.0; n];
            cholesky_by_columns(&mut by_columns, n, n, 0.0, |j, r| inv[j] = r).unwrap();
            cholesky(&mut dots, n, n, 0.0, |_, _| ()).unwrap();
            // The unblocked left-looking loop.
            for j in 0..n {
                for k in 0..j {
                    let ljk = plain[k * n + j];
                    for i in j..n {
                        plain[j * n + i] -= ljk * plain[k * n + i];
                    }
                }
                let d = plain[j * n + j].sqrt();
                plain[j * n + j] = d;
                for i in j + 1..n {
                    plain[j * n + i] *= 1.0 / d;
                }
            }
            for c in 0..n {
                assert_eq!(inv[c], 1.0 / by_columns[c * n + c], "n = {n}: pivot reciprocal {c}");
                for r in c..n {
                    let (x, y, z) = (by_columns[c * n + r], plain[c * n + r], dots[c * n + r]);
                    assert_eq!(x.to_bits(), y.to_bits(), "n = {n}: L[{r},{c}] = {x} against the unblocked {y}");
                    assert!((x - z).abs() <= 1e-13 * (n as f64), "n = {n}: L[{r},{c}] = {x} against the dot form {z}");
                }
            }
            for c in 0..n {
                for r in c..n {
                    let llt: f64 = (0..=c).map(|k| by_columns[k * n + r] * by_columns[k * n + c]).sum();
                    assert!((llt - a[c * n + r]).abs() <= 1e-12 * (n as f64), "n = {n}: (L Lᵀ)[{r},{c}]");
                }
            }
        }
        // A pivot that is not positive stops it, naming the column.
        let mut a = spd(9, 3);
        a[5 * 9 + 5] = -1e3;
        assert_eq!(cholesky_by_columns(&mut a, 9, 9, 0.0, |_, _| ()).unwrap_err().index, 5);
    }
}
