//! Dense kernels for the task-space sizes (`M ≤ 6` columns) on caller-owned buffers, so the fast
//! capability path ([`crate::workspace`]) allocates nothing: Householder QR of an `N×M` matrix,
//! a one-sided Jacobi SVD of an `M×M` one, triangular inverses.

use nalgebra::{DMatrix, Matrix6};

/// Householder QR of the leading `n × m` block of `a` (`n ≥ m`), in place: `R` in the upper
/// triangle, the reflector vectors below it (LAPACK `geqr2` layout, `v₀ = 1` implicit), their
/// factors in `tau`. Returns `R` as the leading `m × m` block of a `Matrix6`.
pub(crate) fn householder_qr(a: &mut DMatrix<f64>, n: usize, m: usize, tau: &mut [f64; 6]) -> Matrix6<f64> {
    for k in 0..m {
        householder_step(a, n, m, k, tau);
    }
    upper(a, m)
}

/// Reflector `k` of the QR: zeroes column `k` below the diagonal, updates columns `k+1..m`.
fn householder_step(a: &mut DMatrix<f64>, n: usize, m: usize, k: usize, tau: &mut [f64; 6]) {
    let ld = a.nrows();
    let a = a.as_mut_slice();
    let (head, tail) = a.split_at_mut((k + 1) * ld);
    let col = &mut head[k * ld..k * ld + n];
    let norm_sq: f64 = col[k + 1..].iter().map(|x| x * x).sum();
    let alpha = col[k];
    if norm_sq == 0.0 {
        tau[k] = 0.0;
        return;
    }
    let norm = (alpha * alpha + norm_sq).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    let scale = 1.0 / (alpha - beta);
    for x in col[k + 1..].iter_mut() {
        *x *= scale;
    }
    let t = (beta - alpha) / beta;
    tau[k] = t;
    col[k] = beta;
    let v = &col[k + 1..];
    // Apply H = I − τ v vᵀ to the remaining columns.
    for j in 0..m - k - 1 {
        let cj = &mut tail[j * ld + k..j * ld + n];
        // `cj` has n − k ≥ 1 entries (k < n), so the split always succeeds.
        let Some((top, below)) = cj.split_first_mut() else { continue };
        let mut s = *top;
        for (x, vi) in below.iter().zip(v) {
            s += vi * x;
        }
        s *= t;
        *top -= s;
        for (x, vi) in below.iter_mut().zip(v) {
            *x -= s * vi;
        }
    }
}

/// The upper triangle of the leading `m × m` block.
fn upper(a: &DMatrix<f64>, m: usize) -> Matrix6<f64> {
    let mut r = Matrix6::zeros();
    for j in 0..m {
        for i in 0..=j {
            r[(i, j)] = a[(i, j)];
        }
    }
    r
}

/// [`householder_qr`] with column pivoting (largest remaining column first): `A P = Q R`, `P`
/// given by `perm` (column `k` of `A P` is column `perm[k]` of `A`). The columns of `a` are
/// permuted in place. Makes `R` graded, so [`right_singular`] on it converges in fewer sweeps.
pub(crate) fn householder_qr_pivoted(a: &mut DMatrix<f64>, n: usize, m: usize, tau: &mut [f64; 6], perm: &mut [usize; 6]) -> Matrix6<f64> {
    *perm = [0, 1, 2, 3, 4, 5];
    let mut norms = [0.0f64; 6];
    for (j, nj) in norms.iter_mut().enumerate().take(m) {
        *nj = (0..n).map(|i| a[(i, j)] * a[(i, j)]).sum();
    }
    for k in 0..m {
        let mut best = k;
        for j in k + 1..m {
            if norms[j] > norms[best] {
                best = j;
            }
        }
        if best != k {
            a.swap_columns(k, best);
            norms.swap(k, best);
            perm.swap(k, best);
        }
        householder_step(a, n, m, k, tau);
        // Remaining norms below row k (recomputed: downdating loses accuracy).
        for (j, nj) in norms.iter_mut().enumerate().take(m).skip(k + 1) {
            *nj = (k + 1..n).map(|i| a[(i, j)] * a[(i, j)]).sum();
        }
    }
    upper(a, m)
}

/// `b ← Qᵀ b` for the leading `n × m` block of `b`, `Q` from [`householder_qr`] of `qr`.
pub(crate) fn apply_qt(qr: &DMatrix<f64>, tau: &[f64; 6], n: usize, m: usize, b: &mut DMatrix<f64>) {
    for k in 0..m {
        if tau[k] == 0.0 {
            continue;
        }
        for j in 0..m {
            let mut s = b[(k, j)];
            for i in k + 1..n {
                s += qr[(i, k)] * b[(i, j)];
            }
            s *= tau[k];
            b[(k, j)] -= s;
            for i in k + 1..n {
                b[(i, j)] -= s * qr[(i, k)];
            }
        }
    }
}

/// Inverse of the upper-triangular leading `m × m` block of `r` (upper triangular; entries may be
/// ±∞/NaN when `r` is singular: the caller checks).
pub(crate) fn upper_inverse(r: &Matrix6<f64>, m: usize) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    for j in 0..m {
        x[(j, j)] = 1.0 / r[(j, j)];
        for i in (0..j).rev() {
            let mut s = 0.0;
            for k in i + 1..=j {
                s += r[(i, k)] * x[(k, j)];
            }
            x[(i, j)] = -s / r[(i, i)];
        }
    }
    x
}

/// Frobenius norm of the leading `m × m` block.
pub(crate) fn frobenius(a: &Matrix6<f64>, m: usize) -> f64 {
    let mut s = 0.0;
    for j in 0..m {
        for i in 0..m {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

/// Sweeps after which [`jacobi_svd`] gives up (it converges quadratically, in 5–8 for `M = 6`).
const MAX_SWEEPS: usize = 40;

/// One-sided (Hestenes) Jacobi SVD of the leading `m × m` block of `b`: rotates its columns until
/// they are orthogonal, `B V = U Σ`. Returns the singular values (unsorted, index `j` ↔ column `j`
/// of `v`) and `V` (orthogonal), or `None` on non-finite input or no convergence. Each singular
/// value has a small relative error (Demmel & Veselić), better than the Golub–Kahan SVD.
pub(crate) fn jacobi_svd(b: &Matrix6<f64>, m: usize) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a = [[0.0f64; 6]; 6]; // columns
    for (j, col) in a.iter_mut().enumerate().take(m) {
        for (i, x) in col.iter_mut().enumerate().take(m) {
            *x = b[(i, j)];
        }
    }
    let mut v = [[0.0f64; 6]; 6];
    for (j, col) in v.iter_mut().enumerate().take(m) {
        col[j] = 1.0;
    }
    let mut norms = [0.0f64; 6];
    for j in 0..m {
        norms[j] = a[j][..m].iter().map(|x| x * x).sum();
    }
    let tol = f64::EPSILON * m as f64;
    // Columns this small against ‖B‖_F are zero to working precision: rotating them only chases
    // rounding (a rank-deficient B would never converge).
    let floor = (f64::EPSILON * f64::EPSILON) * norms[..m].iter().sum::<f64>();
    let mut converged = false;
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..m {
            for q in p + 1..m {
                let (alpha, beta) = (norms[p], norms[q]);
                let gamma: f64 = (0..m).map(|i| a[p][i] * a[q][i]).sum();
                if gamma == 0.0 || alpha <= floor || beta <= floor || gamma.abs() <= tol * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for i in 0..m {
                    let (x, y) = (a[p][i], a[q][i]);
                    a[p][i] = c * x - s * y;
                    a[q][i] = s * x + c * y;
                    let (x, y) = (v[p][i], v[q][i]);
                    v[p][i] = c * x - s * y;
                    v[q][i] = s * x + c * y;
                }
                norms[p] = alpha - t * gamma;
                norms[q] = beta + t * gamma;
            }
        }
        if !norms[..m].iter().all(|x| x.is_finite()) {
            return None;
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let mut sigma = [0.0f64; 6];
    let mut vm = Matrix6::zeros();
    for j in 0..m {
        // Recompute the norms: the running updates drift.
        sigma[j] = a[j][..m].iter().map(|x| x * x).sum::<f64>().sqrt();
        for i in 0..m {
            vm[(i, j)] = v[j][i];
        }
    }
    Some((sigma, vm))
}

/// Singular values and right singular vectors of the leading `m × m` block of `b`, by one-sided
/// Jacobi on the columns of `bᵀ` (`bᵀ W = U Σ` makes `b = W Σ Uᵀ`: the right singular vectors are
/// the normalized final columns, no rotation accumulated). On the triangular factor of a QR this
/// converges in fewer sweeps than on `b` itself (Drmač & Veselić's preconditioning). Falls back to
/// [`jacobi_svd`] when a singular value is zero to working precision (its column gives no
/// direction). `None` as [`jacobi_svd`].
pub(crate) fn right_singular(b: &Matrix6<f64>, m: usize) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a = [[0.0f64; 6]; 6]; // columns of bᵀ = rows of b
    for (j, col) in a.iter_mut().enumerate().take(m) {
        for (i, x) in col.iter_mut().enumerate().take(m) {
            *x = b[(j, i)];
        }
    }
    let mut norms = [0.0f64; 6];
    for j in 0..m {
        norms[j] = a[j][..m].iter().map(|x| x * x).sum();
    }
    let tol = f64::EPSILON * m as f64;
    let floor = (f64::EPSILON * f64::EPSILON) * norms[..m].iter().sum::<f64>();
    let mut converged = false;
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..m {
            for q in p + 1..m {
                let (alpha, beta) = (norms[p], norms[q]);
                let mut gamma = 0.0;
                for i in 0..m {
                    gamma += a[p][i] * a[q][i];
                }
                if gamma == 0.0 || alpha <= floor || beta <= floor || gamma.abs() <= tol * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                let [cp, cq] = a.get_disjoint_mut([p, q]).ok()?;
                for i in 0..m {
                    let (x, y) = (cp[i], cq[i]);
                    cp[i] = c * x - s * y;
                    cq[i] = s * x + c * y;
                }
                norms[p] = alpha - t * gamma;
                norms[q] = beta + t * gamma;
            }
        }
        if !norms[..m].iter().all(|x| x.is_finite()) {
            return None;
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let mut sigma = [0.0f64; 6];
    let mut w = Matrix6::zeros();
    for j in 0..m {
        sigma[j] = a[j][..m].iter().map(|x| x * x).sum::<f64>().sqrt();
    }
    let largest = sigma[..m].iter().copied().fold(0.0, f64::max);
    if sigma[..m].iter().any(|&s| s <= f64::EPSILON * largest) {
        return jacobi_svd(b, m);
    }
    for j in 0..m {
        for i in 0..m {
            w[(i, j)] = a[j][i] / sigma[j];
        }
    }
    Some((sigma, w))
}

/// Indices `0..m` sorted by `sigma` descending (stable: ties keep index order).
pub(crate) fn descending(sigma: &[f64; 6], m: usize) -> [usize; 6] {
    let mut idx = [0, 1, 2, 3, 4, 5];
    for k in 1..m {
        let mut j = k;
        while j > 0 && sigma[idx[j - 1]] < sigma[idx[j]] {
            idx.swap(j - 1, j);
            j -= 1;
        }
    }
    idx
}
