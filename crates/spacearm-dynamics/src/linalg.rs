//! Small dense kernels that work in place, so the hot path allocates nothing.
//!
//! Pivots are inverted once and multiplied (a division costs several multiplications and
//! serializes the substitutions); the multi-column solves run row by row across the columns, so
//! the independent columns overlap instead of each waiting on its own chain.

use nalgebra::{Dim, Matrix, Matrix3, Matrix6, RawStorage, RawStorageMut};

/// In-place Cholesky factorization `A = L Lᵀ` of the leading `n × n` block of `a` (lower
/// triangle read and overwritten with `L`). On failure returns the pivot that was not positive.
pub fn cholesky_in_place<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(a: &mut Matrix<f64, R, C, S>, n: usize) -> Result<(), (usize, f64)> {
    factor(a, n, |_, _| ())
}

/// The column-by-column Cholesky of [`cholesky_in_place`]; `pivot(j, 1 / L_jj)` per column.
#[inline(always)]
fn factor<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(a: &mut Matrix<f64, R, C, S>, n: usize, mut pivot: impl FnMut(usize, f64)) -> Result<(), (usize, f64)> {
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err((j, d));
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        let inv = 1.0 / d;
        pivot(j, inv);
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s * inv;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ X = B` in place for the leading `n` rows of the first `m` columns of `b`.
pub fn cholesky_solve_in_place<RL: Dim, CL: Dim, SL: RawStorage<f64, RL, CL>, R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
    l: &Matrix<f64, RL, CL, SL>,
    n: usize,
    b: &mut Matrix<f64, R, C, S>,
    m: usize,
) {
    for i in 0..n {
        let inv = 1.0 / l[(i, i)];
        for c in 0..m {
            let mut s = b[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = s * inv;
        }
    }
    for i in (0..n).rev() {
        let inv = 1.0 / l[(i, i)];
        for c in 0..m {
            let mut s = b[(i, c)];
            for k in i + 1..n {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s * inv;
        }
    }
}

/// [`cholesky_in_place`] of a whole 6×6 matrix (fixed size: unrolled, no bounds checks);
/// returns the reciprocals of the pivots for [`lower6_solve`].
pub fn cholesky6(a: &mut Matrix6<f64>) -> Result<[f64; 6], (usize, f64)> {
    let mut inv = [0.0; 6];
    factor(a, 6, |j, r| inv[j] = r)?;
    Ok(inv)
}

/// [`cholesky6`] for a 3×3 matrix.
pub fn cholesky3(a: &mut Matrix3<f64>) -> Result<[f64; 3], (usize, f64)> {
    let mut inv = [0.0; 3];
    factor(a, 3, |j, r| inv[j] = r)?;
    Ok(inv)
}

/// `B ← L⁻¹ B` for `b` a column-major stack of 6-vectors (`b.len()` a multiple of 6), `L` and
/// `inv` from [`cholesky6`].
pub fn lower6_solve(l: &Matrix6<f64>, inv: &[f64; 6], b: &mut [f64]) {
    for col in b.chunks_exact_mut(6) {
        for i in 0..6 {
            let mut s = col[i];
            for k in 0..i {
                s -= l[(i, k)] * col[k];
            }
            col[i] = s * inv[i];
        }
    }
}
