//! Householder QR (plain and column-pivoted) of an `n × m` column-major matrix in place, `Qᵀ B`,
//! and the Gram-matrix shortcut `AᵀA = RᵀR` with its accuracy test.

use nalgebra::Matrix6;

/// Householder QR `A = Q R` of the `n × m` column-major `a` (leading dimension `n`, any `n`, `m`)
/// in place: `R` (`min(n, m) × m`, upper trapezoidal) in the upper triangle, the reflector
/// vectors below it (LAPACK `geqr2` layout, `v₀ = 1` implicit), their factors in
/// `tau[..min(n, m)]` (`τ = 0`: no reflection). Read `R` with [`upper6`], apply `Qᵀ` with
/// [`apply_qt`].
pub fn householder_qr_in_place(a: &mut [f64], n: usize, m: usize, tau: &mut [f64]) {
    for k in 0..n.min(m) {
        householder_step(a, n, m, k, tau);
    }
}

/// [`householder_qr_in_place`] for `m ≤ 6`, returning `R` as the leading block of a `Matrix6`.
pub fn householder_qr(a: &mut [f64], n: usize, m: usize, tau: &mut [f64]) -> Matrix6<f64> {
    householder_qr_in_place(a, n, m, tau);
    upper6(a, n, m)
}

/// Reflector `k` of the QR: zeroes column `k` below the diagonal, updates columns `k+1..m`.
fn householder_step(a: &mut [f64], n: usize, m: usize, k: usize, tau: &mut [f64]) {
    let (head, tail) = a.split_at_mut((k + 1) * n);
    let col = &mut head[k * n..];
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
    for cj in tail.chunks_exact_mut(n).take(m - k - 1) {
        reflect(&mut cj[k..], v, t);
    }
}

/// `c ← (I − τ u uᵀ) c` with `u = [1; v]` (a Householder reflector; `c` empty: nothing).
#[inline]
fn reflect(c: &mut [f64], v: &[f64], t: f64) {
    let Some((top, below)) = c.split_first_mut() else { return };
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

/// The upper triangle of the leading `min(n, m) × m` block (`m ≤ 6`) of the column-major `a`
/// (leading dimension `n`), e.g. the `R` of [`householder_qr_in_place`], zero elsewhere.
pub fn upper6(a: &[f64], n: usize, m: usize) -> Matrix6<f64> {
    let mut r = Matrix6::zeros();
    for (j, col) in a.chunks_exact(n).take(m.min(6)).enumerate() {
        for (i, x) in col.iter().take(j + 1).enumerate() {
            r[(i, j)] = *x;
        }
    }
    r
}

/// [`householder_qr_in_place`] with column pivoting (the remaining column of largest norm
/// first): `A P = Q R`, `P` given by `perm[..m]` (column `k` of `A P` is column `perm[k]` of `A`;
/// `perm.len() ≥ m`). The columns of `a` are permuted in place. Makes `R` graded (non-increasing
/// `|R_kk|`), so [`super::right_singular`] on it converges in fewer sweeps.
pub fn householder_qr_pivoted_in_place(a: &mut [f64], n: usize, m: usize, tau: &mut [f64], perm: &mut [usize]) {
    for (k, p) in perm.iter_mut().enumerate().take(m) {
        *p = k;
    }
    let norm_below = |col: &[f64], k: usize| col[k..].iter().map(|x| x * x).sum::<f64>();
    for k in 0..n.min(m) {
        // Norms of the remaining columns below row k, recomputed at each step (downdating them
        // loses accuracy).
        let mut best = k;
        let mut best_norm = norm_below(&a[k * n..(k + 1) * n], k);
        for j in k + 1..m {
            let nj = norm_below(&a[j * n..(j + 1) * n], k);
            if nj > best_norm {
                best = j;
                best_norm = nj;
            }
        }
        if best != k {
            let (left, right) = a.split_at_mut(best * n);
            left[k * n..(k + 1) * n].swap_with_slice(&mut right[..n]);
            perm.swap(k, best);
        }
        householder_step(a, n, m, k, tau);
    }
}

/// [`householder_qr_pivoted_in_place`] for `m ≤ 6`, returning `R` as [`householder_qr`] does.
pub fn householder_qr_pivoted(a: &mut [f64], n: usize, m: usize, tau: &mut [f64], perm: &mut [usize; 6]) -> Matrix6<f64> {
    *perm = [0, 1, 2, 3, 4, 5];
    householder_qr_pivoted_in_place(a, n, m, tau, perm);
    upper6(a, n, m)
}

/// `B ← Qᵀ B` for every `n`-row column of the column-major `b` (`b.len()` a multiple of `n`),
/// `Q` from [`householder_qr_in_place`] of the `n × m` `qr` (its reflectors and `tau`).
pub fn apply_qt(qr: &[f64], tau: &[f64], n: usize, m: usize, b: &mut [f64]) {
    for (k, v) in qr.chunks_exact(n).take(n.min(m)).enumerate() {
        let t = tau[k];
        if t == 0.0 {
            continue;
        }
        let v = &v[k + 1..];
        for bj in b.chunks_exact_mut(n) {
            reflect(&mut bj[k..], v, t);
        }
    }
}

/// `B ← Q B` for every `n`-row column of the column-major `b`, the inverse of [`apply_qt`]: the
/// reflectors of `qr` (from [`householder_qr_in_place`], or its pivoted form) in reverse order.
/// On `B = [X; 0]` this forms `Q₁ X` (the thin factor times `X`) without forming `Q₁`.
pub fn apply_q(qr: &[f64], tau: &[f64], n: usize, m: usize, b: &mut [f64]) {
    for (k, v) in qr.chunks_exact(n).take(n.min(m)).enumerate().rev() {
        let t = tau[k];
        if t == 0.0 {
            continue;
        }
        let v = &v[k + 1..];
        for bj in b.chunks_exact_mut(n) {
            reflect(&mut bj[k..], v, t);
        }
    }
}

/// `AᵀA` (leading `m × m`, `m ≤ 6`, both triangles) of the `n × m` column-major `a`.
pub fn gram(a: &[f64], n: usize, m: usize) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for (j, aj) in a.chunks_exact(n).take(m.min(6)).enumerate() {
        for (i, ai) in a.chunks_exact(n).take(j + 1).enumerate() {
            let x: f64 = ai.iter().zip(aj).map(|(p, q)| p * q).sum();
            s[(i, j)] = x;
            s[(j, i)] = x;
        }
    }
    s
}

/// `R` (upper, leading `m × m`) with `AᵀA = RᵀR` for the `n × m` column-major `a` (`n ≥ m`,
/// `m ≤ 6`): the `R` of `A`'s QR up to the signs of its rows, by Cholesky of [`gram`]. `None`
/// when `n < m` or the Cholesky fails; check [`gram_accurate`] before trusting it.
pub fn gram_factor(a: &[f64], n: usize, m: usize) -> Option<Matrix6<f64>> {
    if n < m || m > 6 {
        return None;
    }
    let mut l = gram(a, n, m);
    super::cholesky(l.as_mut_slice(), 6, m, 0.0, |_, _| ()).ok()?;
    let mut r = Matrix6::zeros();
    for j in 0..m {
        for i in 0..=j {
            r[(i, j)] = l[(j, i)];
        }
    }
    Some(r)
}

/// Whether a result formed from a Gram matrix `AᵀA` (`n × m` `a`, condition number `κ(A)` at
/// most `kappa`) keeps the accuracy of the orthogonal route: its relative error grows as
/// `m n ε κ²` (the Gram matrix squares `κ`), held here
/// below [`GRAM_RTOL`].
pub fn gram_accurate(kappa: f64, n: usize, m: usize) -> bool {
    kappa.is_finite() && (n * m) as f64 * f64::EPSILON * kappa * kappa <= GRAM_RTOL
}

/// The relative error a Gram-matrix shortcut may add to a result (see [`gram_accurate`]); the
/// callers fall back to Householder QR beyond it.
pub const GRAM_RTOL: f64 = 1e-11;
