//! Small dense kernels that work in place, so the hot path allocates nothing.

use nalgebra::{Dim, Matrix, RawStorage, RawStorageMut};

/// In-place Cholesky factorization `A = L Lᵀ` of the leading `n × n` block of `a` (lower
/// triangle read and overwritten with `L`). On failure returns the pivot that was not positive.
pub fn cholesky_in_place<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(a: &mut Matrix<f64, R, C, S>, n: usize) -> Result<(), (usize, f64)> {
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
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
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
    for c in 0..m {
        for i in 0..n {
            let mut s = b[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = b[(i, c)];
            for k in i + 1..n {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
    }
}
